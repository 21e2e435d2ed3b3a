//! The JSON lines of protocol.md §5 as the streaming writer prints them: each line byte for byte
//! what `serde_json` prints for the object written out by hand here, and every line of a decoded
//! log valid JSON.

use std::path::PathBuf;

use pns_station::protocol::json::{write_counts, write_received};
use pns_station::protocol::pns::{
    Activity, BeaconStatus, Body, Config, ConfigAck, Header, Message, MessageError, MessageKind,
    NO_HEADING, Packet, Raw, Relay, Status, Step,
};
use pns_station::protocol::xbee::{ApiMode, FrameKind, Reject};
use pns_station::protocol::{Decoder, Event, LinkInfo, Received};
use serde_json::{Map, Value, json};

fn line(r: &Received) -> String {
    let mut out = Vec::new();
    write_received(&mut out, r);
    String::from_utf8(out).expect("UTF-8")
}

fn zigbee(packet: Packet) -> Received {
    Received {
        link: LinkInfo {
            kind: FrameKind::ZigbeeRx,
            src64: Some(0x0013_A200_41A7_B2C3),
            src16: Some(0x7D33),
            rssi_dbm: None,
            options: 1,
        },
        packet,
    }
}

fn rx64(packet: Packet) -> Received {
    Received {
        link: LinkInfo {
            kind: FrameKind::Rx64,
            src64: Some(1),
            src16: None,
            rssi_dbm: Some(-48),
            options: 0,
        },
        packet,
    }
}

fn rx16(packet: Packet) -> Received {
    Received {
        link: LinkInfo {
            kind: FrameKind::Rx16,
            src64: None,
            src16: Some(0x0003),
            rssi_dbm: Some(-255),
            options: 255,
        },
        packet,
    }
}

fn msg(node: u16, seq: u16, time_ms: u32, body: Body) -> Message {
    Message {
        header: Header { node, seq, time_ms },
        body,
    }
}

fn step(heading2: u16) -> Message {
    msg(
        3,
        0xFFFF,
        52_000,
        Body::Step(Step {
            step_total: 41,
            heading1: 1234,
            heading2,
            north_cm: i32::MIN,
            east_cm: i32::MAX,
        }),
    )
}

fn raw(n: u8, heading2: u16) -> Message {
    let mut samples = [[0i16; 3]; 8];
    samples[0] = [12, -1000, 980];
    samples[1] = [i16::MIN, i16::MAX, 0];
    msg(
        4,
        0,
        0,
        Body::Raw(Raw {
            rate_hz: 200,
            heading1: 0,
            heading2,
            n,
            samples,
        }),
    )
}

/// Every message kind and frame kind, with the object `serde_json` would print for it.
#[allow(clippy::too_many_lines)] // one table of cases, each message beside its object
fn cases() -> Vec<(Received, Value)> {
    let step_json = |h2: Value| {
        json!({"type":"step","node":3,"seq":65535,"time_ms":52000,"step_total":41,
               "heading1":1234,"heading2":h2,"north_cm":-2_147_483_648i64,"east_cm":2_147_483_647})
    };
    let raw2 = json!({"type":"raw","node":4,"seq":0,"time_ms":0,"rate_hz":200,"heading1":0,
                      "heading2":null,"n":2,"samples":[[12,-1000,980],[-32768,32767,0]]});
    let zigbee_link = |m: Value| {
        json!({"frame":"zigbee_rx","src64":"0013A20041A7B2C3","src16":"7D33","rssi":null,
               "options":1,"msg":m})
    };
    let rx64_link = |m: Value| {
        json!({"frame":"rx64","src64":"0000000000000001","src16":null,"rssi":-48,"options":0,
               "msg":m})
    };
    let rx16_link = |m: Value| json!({"frame":"rx16","src64":null,"src16":"0003","rssi":-255,"options":255,"msg":m});
    let relay = |inner: Message| {
        Packet::Relay(Relay {
            header: Header {
                node: 101,
                seq: 9,
                time_ms: u32::MAX,
            },
            rssi_dbm: i8::MIN,
            inner,
        })
    };
    let relay_json = |m: u32, inner: Value| {
        json!({"type":"relay","node":101,"seq":9,"time_ms":4_294_967_295u32,"rssi":-128,
               "m":m,"inner":inner})
    };
    vec![
        (
            rx64(Packet::Message(step(NO_HEADING))),
            rx64_link(step_json(Value::Null)),
        ),
        (
            rx16(Packet::Message(step(3599))),
            rx16_link(step_json(json!(3599))),
        ),
        (
            zigbee(relay(step(NO_HEADING))),
            zigbee_link(relay_json(26, step_json(Value::Null))),
        ),
        (
            zigbee(Packet::Message(raw(2, NO_HEADING))),
            zigbee_link(raw2.clone()),
        ),
        (
            zigbee(relay(raw(2, NO_HEADING))),
            zigbee_link(relay_json(29, raw2)),
        ),
        (
            rx64(Packet::Message(raw(1, 1800))),
            rx64_link(
                json!({"type":"raw","node":4,"seq":0,"time_ms":0,"rate_hz":200,
                             "heading1":0,"heading2":1800,"n":1,"samples":[[12,-1000,980]]}),
            ),
        ),
        (
            rx16(Packet::Message(msg(
                3,
                1,
                60_000,
                Body::Activity(Activity {
                    minute: u32::MAX,
                    counts: 650,
                    steps: 98,
                }),
            ))),
            rx16_link(json!({"type":"activity","node":3,"seq":1,"time_ms":60000,
                             "minute":4_294_967_295u32,"counts":650,"steps":98})),
        ),
        (
            zigbee(relay(msg(
                7,
                10,
                20,
                Body::Status(Status {
                    battery_mv: 3700,
                    flags: 5,
                    config_crc: 0xDEAD_BEEF,
                    fw_major: 1,
                    fw_minor: 3,
                    reserved: 0,
                }),
            ))),
            zigbee_link(relay_json(
                20,
                json!({"type":"status","node":7,"seq":10,"time_ms":20,"battery_mv":3700,
                       "flags":5,"config_crc":3_735_928_559u32,"fw_major":1,"fw_minor":3,
                       "reserved":0}),
            )),
        ),
        (
            zigbee(Packet::Message(msg(
                101,
                2,
                3,
                Body::BeaconStatus(BeaconStatus {
                    battery_mv: 0,
                    flags: 1,
                    reserved: 255,
                }),
            ))),
            zigbee_link(
                json!({"type":"beacon_status","node":101,"seq":2,"time_ms":3,
                               "battery_mv":0,"flags":1,"reserved":255}),
            ),
        ),
        (
            rx64(Packet::Message(msg(
                0,
                0,
                0,
                Body::Config(Config {
                    stride_mm: 700,
                    threshold_mg2: 1300,
                    window: 10,
                    compass_mode: 2,
                    comp_a_ddeg: -35,
                    raw_stream: 0,
                }),
            ))),
            rx64_link(
                json!({"type":"config","node":0,"seq":0,"time_ms":0,"stride_mm":700,
                             "threshold_mg2":1300,"window":10,"compass_mode":2,
                             "comp_a_ddeg":-35,"raw_stream":0}),
            ),
        ),
        (
            rx16(Packet::Message(msg(
                65535,
                65535,
                1,
                Body::ConfigAck(ConfigAck {
                    config_crc: 0,
                    result: 1,
                }),
            ))),
            rx16_link(
                json!({"type":"config_ack","node":65535,"seq":65535,"time_ms":1,
                             "config_crc":0,"result":1}),
            ),
        ),
    ]
}

#[test]
fn each_line_is_what_serde_json_prints_for_the_same_object() {
    for (r, want) in cases() {
        let got = line(&r);
        assert_eq!(got, serde_json::to_string(&want).expect("JSON"), "{r:?}");
        let parsed: Value = serde_json::from_str(&got).expect("valid JSON");
        assert_eq!(parsed, want);
    }
}

#[test]
fn the_counts_are_what_serde_json_prints_for_the_same_object() {
    let (wire, packets) = pns_station::sample::stream(3, 50_000, ApiMode::Escaped);
    let mut dec = Decoder::new(ApiMode::Escaped);
    // Some garbage and a bad candidate too, so that not every count is zero.
    dec.push(&[0x00, 0x7E, 0x00, 0x02, 0x8A, 0x00, 0x00]);
    dec.push(&wire);
    dec.finish();
    while dec.next_event().is_some() {}
    let (frames, messages) = (dec.frame_stats(), dec.message_stats());
    assert_eq!(messages.accepted_total(), packets.len() as u64);
    let group = |it: &mut dyn Iterator<Item = (&'static str, u64)>| {
        Value::Object(
            it.map(|(k, v)| (k.to_owned(), v.into()))
                .collect::<Map<_, _>>(),
        )
    };
    let want = json!({
        "bytes": frames.bytes,
        "frames_accepted": group(&mut FrameKind::ALL.iter().map(|k| (k.name(), frames.accepted(*k)))),
        "frames_rejected": group(&mut Reject::ALL.iter().map(|r| (r.name(), frames.rejected(*r)))),
        "messages_accepted": group(&mut MessageKind::ALL.iter().map(|k| (k.name(), messages.accepted(*k)))),
        "messages_rejected": group(&mut MessageError::ALL.iter().map(|r| (r.name(), messages.rejected(*r)))),
    });
    let mut got = Vec::new();
    write_counts(&mut got, frames, messages);
    assert_eq!(
        String::from_utf8(got).expect("UTF-8"),
        serde_json::to_string(&want).expect("JSON")
    );
    assert_ne!(want["frames_rejected"]["bad_checksum"], 0, "{want}");
}

#[test]
fn a_decoded_stream_is_canonical_json_line_by_line() {
    // What serde_json reads back and prints again is the line itself: valid, compact JSON.
    let (wire, packets) = pns_station::sample::stream(11, 200_000, ApiMode::Escaped);
    let mut dec = Decoder::new(ApiMode::Escaped);
    dec.push(&wire);
    dec.finish();
    let mut n = 0;
    while let Some(ev) = dec.next_event() {
        if let Event::Received(r) = ev {
            let got = line(&r);
            let v: Value = serde_json::from_str(&got).expect("valid JSON");
            assert_eq!(serde_json::to_string(&v).expect("JSON"), got);
            n += 1;
        }
    }
    assert_eq!(n, packets.len());
}

#[test]
fn every_line_of_the_decoded_sample_logs_is_json() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sample-logs");
    for log in ["square-walk.pnslog", "care-home-day.pnslog.gz"] {
        let _children = crate::util::children();
        let out = crate::util::station_command()
            .arg("decode")
            .arg(root.join(log))
            .output()
            .expect("runs");
        assert_eq!(out.status.code(), Some(0), "{log}");
        let counts: Value = serde_json::from_slice(&out.stderr).expect("counts are JSON");
        let accepted: u64 = counts["messages_accepted"]
            .as_object()
            .expect("object")
            .values()
            .filter_map(Value::as_u64)
            .sum();
        let stdout = std::str::from_utf8(&out.stdout).expect("UTF-8");
        assert!(stdout.ends_with('\n'), "{log}");
        let mut n = 0;
        for l in stdout.lines() {
            let v: Value = serde_json::from_str(l).unwrap_or_else(|e| panic!("{log}: {e}: {l}"));
            assert!(v["msg"]["type"].is_string(), "{log}: {l}");
            n += 1;
        }
        assert_eq!(n, accepted, "{log}");
        assert!(n > 0, "{log}");
    }
}
