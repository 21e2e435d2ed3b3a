//! The XBee framing corpus (tests/data/xbee, made with Digi's own library): every stream, in
//! both modes, yields exactly the expected frames in order and the expected number of
//! rejected candidates, whatever the chunking.

use pns_station::protocol::xbee::{ApiMode, Frame, FrameDecoder, encode_frame_data};
use serde_json::Value;

use crate::util::{Item, corpus_dir, frame_items, hex, unhex};

const STREAMS: [&str; 6] = [
    "frames_api1",
    "frames_api2",
    "mixed_api1",
    "mixed_api2",
    "hard_api1",
    "hard_api2",
];

fn load(name: &str) -> (Vec<u8>, Value) {
    let dir = corpus_dir();
    let wire = std::fs::read(dir.join(format!("{name}.bin"))).expect("corpus stream");
    let text = std::fs::read_to_string(dir.join(format!("{name}.expected.json")))
        .expect("corpus expectation");
    (
        wire,
        serde_json::from_str(&text).expect("expectation is JSON"),
    )
}

fn mode_of(exp: &Value) -> ApiMode {
    ApiMode::from_ap(exp["api_mode"].as_u64().expect("api_mode") as u8).expect("mode 1 or 2")
}

#[test]
fn every_stream_yields_exactly_the_expected_frames() {
    for name in STREAMS {
        let (wire, exp) = load(name);
        let mode = mode_of(&exp);
        let items = frame_items(mode, &wire, 1 << 16);
        let got: Vec<String> = items
            .iter()
            .filter_map(|i| match i {
                Item::Frame(d) => Some(hex(d)),
                Item::Rejected(_) => None,
            })
            .collect();
        let want: Vec<String> = exp["frames"]
            .as_array()
            .expect("frames")
            .iter()
            .map(|f| f["frame_data_hex"].as_str().expect("hex").to_uppercase())
            .collect();
        assert_eq!(got.len(), want.len(), "{name}: frame count");
        assert_eq!(got, want, "{name}: frames");
        let rejected = items
            .iter()
            .filter(|i| matches!(i, Item::Rejected(r) if r.is_framing()))
            .count();
        assert_eq!(
            rejected as u64,
            exp["rejected_count"].as_u64().expect("count"),
            "{name}: rejected candidates"
        );
    }
}

#[test]
fn hard_streams_recover_all_158_frames() {
    for name in ["hard_api1", "hard_api2"] {
        let (wire, exp) = load(name);
        let mut dec = FrameDecoder::new(mode_of(&exp));
        dec.push(&wire);
        dec.finish();
        while dec.next_frame().is_some() {}
        assert_eq!(dec.stats().accepted_total(), 158, "{name}");
        assert_eq!(
            dec.stats().rejected_candidates(),
            exp["rejected_count"].as_u64().expect("count"),
            "{name}"
        );
    }
}

#[test]
fn typed_fields_match_the_library() {
    for name in STREAMS {
        let (_, exp) = load(name);
        for f in exp["frames"].as_array().expect("frames") {
            let data = unhex(f["frame_data_hex"].as_str().expect("hex"));
            let frame = Frame::parse(&data).expect("corpus frames fit their type");
            let s = |k: &str| f[k].as_str().map(str::to_uppercase);
            let n = |k: &str| f[k].as_u64();
            match frame {
                Frame::ZigbeeRx {
                    src64,
                    src16,
                    options,
                    data,
                } => {
                    assert_eq!(Some(format!("{src64:016X}")), s("src64"));
                    assert_eq!(Some(format!("{src16:04X}")), s("src16"));
                    assert_eq!(Some(u64::from(options)), n("rx_options"));
                    assert_eq!(Some(hex(data)), s("payload_hex"));
                }
                Frame::Rx64 {
                    src64,
                    rssi_dbm,
                    options,
                    data,
                } => {
                    assert_eq!(Some(format!("{src64:016X}")), s("src64"));
                    assert_eq!(Some(i64::from(rssi_dbm)), f["rssi_dbm"].as_i64());
                    assert_eq!(Some(u64::from(options)), n("rx_options"));
                    assert_eq!(Some(hex(data)), s("payload_hex"));
                }
                Frame::Rx16 {
                    src16,
                    rssi_dbm,
                    options,
                    data,
                } => {
                    assert_eq!(Some(format!("{src16:04X}")), s("src16"));
                    assert_eq!(Some(i64::from(rssi_dbm)), f["rssi_dbm"].as_i64());
                    assert_eq!(Some(u64::from(options)), n("rx_options"));
                    assert_eq!(Some(hex(data)), s("payload_hex"));
                }
                Frame::TransmitStatus {
                    frame_id,
                    dst16,
                    retries,
                    delivery,
                    discovery,
                } => {
                    assert_eq!(Some(u64::from(frame_id)), n("frame_id"));
                    assert_eq!(Some(format!("{dst16:04X}")), s("dst16"));
                    assert_eq!(Some(u64::from(retries)), n("retry_count"));
                    assert_eq!(Some(u64::from(delivery)), n("delivery_status"));
                    assert_eq!(Some(u64::from(discovery)), n("discovery_status"));
                }
                Frame::ModemStatus { status } => {
                    assert_eq!(Some(u64::from(status)), n("modem_status"));
                }
                Frame::TransmitRequest {
                    frame_id,
                    dst64,
                    dst16,
                    radius,
                    options,
                    data,
                } => {
                    assert_eq!(Some(u64::from(frame_id)), n("frame_id"));
                    assert_eq!(Some(format!("{dst64:016X}")), s("dst64"));
                    assert_eq!(Some(format!("{dst16:04X}")), s("dst16"));
                    assert_eq!(Some(u64::from(radius)), n("broadcast_radius"));
                    assert_eq!(Some(u64::from(options)), n("tx_options"));
                    assert_eq!(Some(hex(data)), s("payload_hex"));
                }
                Frame::ExplicitRx {
                    src64,
                    src16,
                    src_endpoint,
                    dst_endpoint,
                    cluster,
                    profile,
                    options,
                    data,
                } => {
                    assert_eq!(Some(format!("{src64:016X}")), s("src64"));
                    assert_eq!(Some(format!("{src16:04X}")), s("src16"));
                    assert_eq!(Some(u64::from(src_endpoint)), n("src_endpoint"));
                    assert_eq!(Some(u64::from(dst_endpoint)), n("dst_endpoint"));
                    assert_eq!(Some(u64::from(cluster)), n("cluster_id"));
                    assert_eq!(Some(u64::from(profile)), n("profile_id"));
                    assert_eq!(Some(u64::from(options)), n("rx_options"));
                    assert_eq!(Some(hex(data)), s("payload_hex"));
                }
                Frame::AtResponse {
                    frame_id,
                    command,
                    status,
                    value,
                } => {
                    assert_eq!(Some(u64::from(frame_id)), n("frame_id"));
                    assert_eq!(
                        Some(String::from_utf8_lossy(&command).into()),
                        s("at_command")
                    );
                    assert_eq!(Some(u64::from(status)), n("at_status"));
                    assert_eq!(Some(hex(value)), s("payload_hex"));
                }
                Frame::AtCommand {
                    frame_id,
                    command,
                    parameter,
                } => {
                    assert_eq!(Some(u64::from(frame_id)), n("frame_id"));
                    assert_eq!(
                        Some(String::from_utf8_lossy(&command).into()),
                        s("at_command")
                    );
                    assert_eq!(Some(hex(parameter)), s("payload_hex"));
                }
                Frame::TxStatus { .. } | Frame::Unhandled { .. } => {}
            }
        }
    }
}

#[test]
fn every_chunk_size_gives_the_same_result() {
    for name in STREAMS {
        let (wire, exp) = load(name);
        let mode = mode_of(&exp);
        let whole = frame_items(mode, &wire, wire.len());
        for chunk in 1..=64 {
            assert!(
                frame_items(mode, &wire, chunk) == whole,
                "{name}: chunks of {chunk} differ from one push"
            );
        }
    }
}

#[test]
fn encoder_reproduces_every_vector_in_both_modes() {
    let text = std::fs::read_to_string(corpus_dir().join("vectors.json")).expect("vectors");
    let v: Value = serde_json::from_str(&text).expect("JSON");
    let vectors = v["vectors"].as_array().expect("vectors");
    assert!(vectors.len() >= 150);
    for vec in vectors {
        let data = unhex(vec["frame_data_hex"].as_str().expect("hex"));
        for (mode, key) in [
            (ApiMode::Unescaped, "api1_hex"),
            (ApiMode::Escaped, "api2_hex"),
        ] {
            // From the raw frame data, and from the typed frame: both must give Digi's bytes.
            let mut out = Vec::new();
            encode_frame_data(&data, mode, &mut out);
            let want = vec[key].as_str().expect("hex").to_uppercase();
            assert_eq!(hex(&out), want, "{key}");
            let mut typed = Vec::new();
            Frame::parse(&data).expect("fits").encode(mode, &mut typed);
            assert_eq!(hex(&typed), want, "{key} (typed)");
        }
    }
}
