//! PNS messages through the whole decoder: round trips in both modes, every invalid kind of
//! protocol.md §3 with its own reason, wrap points, and random and mutated input.

use pns_station::protocol::pns::{
    Activity, BeaconStatus, Body, Config, ConfigAck, Fall, FallAck, Header, Message, MessageError,
    MessageKind, NO_HEADING, Packet, Raw, Relay, Status, Step,
};
use pns_station::protocol::xbee::{ApiMode, Frame, FrameDecoder, MAX_CANDIDATE_WIRE_BYTES};
use pns_station::protocol::{Decoder, Event, Received};
use proptest::prelude::*;

const MODES: [ApiMode; 2] = [ApiMode::Unescaped, ApiMode::Escaped];

fn header(node: u16, seq: u16, time_ms: u32) -> Header {
    Header { node, seq, time_ms }
}

/// One message of every type, with values that exercise escaping (0x7E, 0x7D, 0x11, 0x13).
fn every_body() -> Vec<Body> {
    let mut samples = [[0i16; 3]; 8];
    for (i, s) in samples.iter_mut().enumerate() {
        *s = [i as i16 * 125 - 500, 0x7E7D, -2000];
    }
    vec![
        Body::Step(Step {
            step_total: 0x7E7D_1113,
            heading1: 3599,
            heading2: NO_HEADING,
            north_cm: -12_345,
            east_cm: 0x7E,
        }),
        Body::Step(Step {
            step_total: 1,
            heading1: 0,
            heading2: 1800,
            north_cm: i32::MIN,
            east_cm: i32::MAX,
        }),
        Body::Activity(Activity {
            minute: u32::MAX,
            counts: 2100,
            steps: 113,
        }),
        Body::Raw(Raw {
            rate_hz: 50,
            heading1: 900,
            heading2: 2700,
            n: 8,
            samples,
        }),
        Body::Raw(Raw {
            rate_hz: 200,
            heading1: 1,
            heading2: NO_HEADING,
            n: 1,
            samples: [
                [1000, -1000, 17],
                [0; 3],
                [0; 3],
                [0; 3],
                [0; 3],
                [0; 3],
                [0; 3],
                [0; 3],
            ],
        }),
        Body::Status(Status {
            battery_mv: 3700,
            flags: 0b101,
            config_crc: Config::default().crc(),
            fw_major: 1,
            fw_minor: 3,
            reserved: 0,
        }),
        Body::BeaconStatus(BeaconStatus {
            battery_mv: 0x117E,
            flags: 1,
            reserved: 0,
        }),
        Body::Config(Config::default()),
        Body::ConfigAck(ConfigAck {
            config_crc: 0x1311_7D7E,
            result: 1,
        }),
        Body::Fall(Fall {
            fall_id: 0x7E7D,
            impact_mg: 4100,
            tilt_ddeg: 1800,
            still_s: 255,
            flags: 1,
        }),
        Body::FallAck(FallAck { fall_id: 0x1113 }),
    ]
}

fn every_packet() -> Vec<Packet> {
    let mut out = Vec::new();
    for (i, body) in every_body().into_iter().enumerate() {
        let msg = Message {
            header: header(i as u16 + 1, 0x7E7D, 0x1113_7E7D),
            body,
        };
        out.push(Packet::Message(msg));
        if !matches!(body, Body::Config(_) | Body::FallAck(_)) {
            out.push(Packet::Relay(Relay {
                header: header(101, i as u16, 5000),
                rssi_dbm: -62,
                inner: msg,
            }));
        }
    }
    out
}

fn wire_of(mode: ApiMode, frames: &[Frame<'_>]) -> Vec<u8> {
    let mut wire = Vec::new();
    for f in frames {
        f.encode(mode, &mut wire);
    }
    wire
}

fn received(mode: ApiMode, wire: &[u8]) -> (Vec<Received>, Decoder) {
    let mut dec = Decoder::new(mode);
    dec.push(wire);
    dec.finish();
    let mut got = Vec::new();
    while let Some(ev) = dec.next_event() {
        if let Event::Received(r) = ev {
            got.push(r);
        }
    }
    (got, dec)
}

#[test]
fn every_message_type_round_trips_in_every_frame_type_and_mode() {
    let packets = every_packet();
    let kinds: std::collections::HashSet<_> = packets.iter().map(Packet::kind).collect();
    assert_eq!(kinds.len(), MessageKind::ALL.len(), "every type is covered");
    for mode in MODES {
        for p in &packets {
            let rf = p.to_bytes();
            let frames = [
                Frame::ZigbeeRx {
                    src64: 0x0013_A200_41A7_B2C3,
                    src16: 0x7D33,
                    options: 1,
                    data: &rf,
                },
                Frame::Rx64 {
                    src64: 0x0013_A200_4000_7E11,
                    rssi_dbm: -48,
                    options: 0,
                    data: &rf,
                },
                Frame::Rx16 {
                    src16: 0x1313,
                    rssi_dbm: -90,
                    options: 2,
                    data: &rf,
                },
            ];
            let (got, dec) = received(mode, &wire_of(mode, &frames));
            assert_eq!(got.len(), 3, "{mode:?} {p:?}");
            for r in &got {
                assert_eq!(r.packet, *p, "{mode:?}");
            }
            assert_eq!(got[0].link.src16, Some(0x7D33));
            assert_eq!(got[1].link.rssi_dbm, Some(-48));
            assert_eq!(got[2].link.src64, None);
            assert_eq!(dec.message_stats().accepted(p.kind()), 3);
            assert_eq!(dec.message_stats().rejected_total(), 0);
        }
    }
}

#[test]
fn sequence_and_device_time_decode_at_their_wrap_points() {
    for (seq, time_ms) in [(0xFFFF, u32::MAX), (0, 0), (0xFFFF, 0), (0, u32::MAX)] {
        let p = Packet::Message(Message {
            header: header(0xFFFF, seq, time_ms),
            body: Body::Activity(Activity::default()),
        });
        assert_eq!(Packet::decode(&p.to_bytes()), Ok(p));
    }
}

#[test]
fn transmit_request_carries_config_downlink() {
    let cfg = Message {
        header: header(7, 3, 0),
        body: Body::Config(Config::default()),
    };
    let rf = cfg.to_bytes();
    for mode in MODES {
        let tx = Frame::TransmitRequest {
            frame_id: 0x7E,
            dst64: 0x0013_A200_4000_0007,
            dst16: 0xFFFE,
            radius: 0,
            options: 0,
            data: &rf,
        };
        let wire = wire_of(mode, &[tx]);
        let mut dec = FrameDecoder::new(mode);
        dec.push(&wire);
        assert_eq!(dec.next_frame(), Some(Ok(tx)));
        assert_eq!(Packet::decode(&rf), Ok(Packet::Message(cfg)));
    }
}

/// Builds a message of type `ty` with `body` bytes after a header (version `version`).
fn raw_message(version: u8, ty: u8, body: &[u8]) -> Vec<u8> {
    let mut m = vec![version, ty, 0, 9, 0, 1, 0, 0, 0, 100];
    m.extend_from_slice(body);
    m
}

fn step_body(h1: u16, h2: u16) -> Vec<u8> {
    let mut b = vec![0, 0, 0, 5];
    b.extend_from_slice(&h1.to_be_bytes());
    b.extend_from_slice(&h2.to_be_bytes());
    b.extend_from_slice(&[0; 8]);
    b
}

fn raw_body(rate: u16, n: u8, samples: usize) -> Vec<u8> {
    let mut b = rate.to_be_bytes().to_vec();
    b.extend_from_slice(&[0, 10, 0xFF, 0xFF, n]);
    b.extend(std::iter::repeat_n(0, 6 * samples));
    b
}

fn relay_of(m: Option<u8>, inner: &[u8]) -> Vec<u8> {
    let mut b = vec![0xC2, m.unwrap_or(inner.len() as u8)];
    b.extend_from_slice(inner);
    raw_message(1, 0x10, &b)
}

#[test]
#[allow(clippy::too_many_lines)] // one table of cases, one per line
fn every_invalid_kind_is_rejected_with_its_own_reason() {
    let good_step = raw_message(1, 0x01, &step_body(10, NO_HEADING));
    let cases: Vec<(&str, Vec<u8>, MessageError)> = vec![
        ("empty", vec![], MessageError::ShortHeader),
        (
            "9-byte header",
            vec![1, 1, 0, 0, 0, 0, 0, 0, 0],
            MessageError::ShortHeader,
        ),
        (
            "version 2",
            raw_message(2, 0x01, &step_body(0, 0)),
            MessageError::BadVersion,
        ),
        (
            "version 0",
            raw_message(0, 0x02, &[0; 10]),
            MessageError::BadVersion,
        ),
        (
            "type 0x06",
            raw_message(1, 0x06, &[0; 10]),
            MessageError::UnknownType,
        ),
        (
            "type 0x23",
            raw_message(1, 0x23, &[0; 2]),
            MessageError::UnknownType,
        ),
        (
            "type 0x00",
            raw_message(1, 0x00, &[]),
            MessageError::UnknownType,
        ),
        (
            "step 15 bytes",
            raw_message(1, 0x01, &[0; 15]),
            MessageError::BadLength,
        ),
        (
            "step 17 bytes",
            raw_message(1, 0x01, &[0; 17]),
            MessageError::BadLength,
        ),
        (
            "activity 9",
            raw_message(1, 0x02, &[0; 9]),
            MessageError::BadLength,
        ),
        (
            "status 11",
            raw_message(1, 0x04, &[0; 11]),
            MessageError::BadLength,
        ),
        (
            "beacon status 3",
            raw_message(1, 0x11, &[0; 3]),
            MessageError::BadLength,
        ),
        (
            "config 8",
            raw_message(1, 0x20, &[0; 8]),
            MessageError::BadLength,
        ),
        (
            "config ack 6",
            raw_message(1, 0x21, &[0; 6]),
            MessageError::BadLength,
        ),
        (
            "raw short of its samples",
            raw_message(1, 0x03, &raw_body(50, 3, 2)),
            MessageError::BadLength,
        ),
        (
            "raw without count",
            raw_message(1, 0x03, &[0, 50, 0, 0]),
            MessageError::BadLength,
        ),
        (
            "relay without m",
            raw_message(1, 0x10, &[0xC2]),
            MessageError::BadLength,
        ),
        (
            "heading1 3600",
            raw_message(1, 0x01, &step_body(3600, NO_HEADING)),
            MessageError::BadHeading,
        ),
        (
            "heading1 0xFFFF",
            raw_message(1, 0x01, &step_body(0xFFFF, 0)),
            MessageError::BadHeading,
        ),
        (
            "heading2 3600",
            raw_message(1, 0x01, &step_body(0, 3600)),
            MessageError::BadHeading,
        ),
        (
            "raw heading 4000",
            raw_message(1, 0x03, &{
                let mut b = raw_body(50, 1, 1);
                b[2..4].copy_from_slice(&4000u16.to_be_bytes());
                b
            }),
            MessageError::BadHeading,
        ),
        (
            "raw n 0",
            raw_message(1, 0x03, &raw_body(50, 0, 0)),
            MessageError::BadSampleCount,
        ),
        (
            "raw n 9",
            raw_message(1, 0x03, &raw_body(50, 9, 9)),
            MessageError::BadSampleCount,
        ),
        (
            "raw rate 0",
            raw_message(1, 0x03, &raw_body(0, 1, 1)),
            MessageError::BadRate,
        ),
        (
            "raw rate 201",
            raw_message(1, 0x03, &raw_body(201, 2, 2)),
            MessageError::BadRate,
        ),
        (
            "relay m too big",
            relay_of(Some(27), &good_step),
            MessageError::BadRelayLength,
        ),
        (
            "relay m too small",
            relay_of(Some(25), &good_step),
            MessageError::BadRelayLength,
        ),
        (
            "relay m 9",
            relay_of(None, &good_step[..9]),
            MessageError::BadRelayLength,
        ),
        (
            "relay m 73",
            relay_of(None, &[1; 73]),
            MessageError::BadRelayLength,
        ),
        (
            "relay of relay",
            relay_of(None, &relay_of(None, &[1, 2, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0])),
            MessageError::NestedRelay,
        ),
        (
            "relay of bad version",
            relay_of(None, &raw_message(3, 0x01, &step_body(0, 0))),
            MessageError::BadInner,
        ),
        (
            "relay of bad heading",
            relay_of(None, &raw_message(1, 0x01, &step_body(3600, 0))),
            MessageError::BadInner,
        ),
        (
            "fall tilt 1801",
            raw_message(1, 0x05, &[0, 1, 0x10, 0, 0x07, 0x09, 3, 0]),
            MessageError::BadFall,
        ),
        (
            "fall flag bit 1",
            raw_message(1, 0x05, &[0, 1, 0x10, 0, 0x03, 0x84, 3, 2]),
            MessageError::BadFall,
        ),
        (
            "fall short",
            raw_message(1, 0x05, &[0, 1, 0x10, 0, 0x03, 0x84, 3]),
            MessageError::BadLength,
        ),
        (
            "fall_ack long",
            raw_message(1, 0x22, &[0, 1, 0]),
            MessageError::BadLength,
        ),
        (
            "relay of short step",
            relay_of(None, &raw_message(1, 0x01, &[0; 12])),
            MessageError::BadInner,
        ),
    ];
    // Each alone, decoded directly.
    for (what, bytes, want) in &cases {
        assert_eq!(Packet::decode(bytes), Err(*want), "{what}");
    }
    // All together through the stream decoder, between good messages: each counted under its
    // own reason, the good ones all delivered.
    for mode in MODES {
        let mut wire = Vec::new();
        for (_, bytes, _) in &cases {
            for rf in [&good_step, bytes] {
                Frame::ZigbeeRx {
                    src64: 1,
                    src16: 2,
                    options: 0,
                    data: rf,
                }
                .encode(mode, &mut wire);
            }
        }
        let (got, dec) = received(mode, &wire);
        assert_eq!(
            got.len(),
            cases.len(),
            "{mode:?}: good messages all delivered"
        );
        for reason in MessageError::ALL {
            let want = cases.iter().filter(|c| c.2 == reason).count() as u64;
            assert!(want > 0, "{reason} has a case");
            assert_eq!(
                dec.message_stats().rejected(reason),
                want,
                "{mode:?} {reason}"
            );
        }
    }
}

#[test]
fn config_ranges_are_checked_separately_from_decoding() {
    let mut c = Config::default();
    assert_eq!(c.check(), Ok(()));
    c.stride_mm = 1501;
    assert!(c.check().is_err());
    // Out-of-range values still decode: the wearer, not the decoder, refuses them.
    let m = Message {
        header: header(1, 1, 1),
        body: Body::Config(c),
    };
    assert_eq!(Packet::decode(&m.to_bytes()), Ok(Packet::Message(m)));
}

fn drain_all(dec: &mut Decoder) -> usize {
    let mut n = 0;
    while dec.next_event().is_some() {
        n += 1;
    }
    n
}

fn valid_stream(seed: u64, mode: ApiMode) -> Vec<u8> {
    pns_station::sample::stream(seed, 600, mode).0
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 50_000, failure_persistence: None, ..ProptestConfig::default() })]

    /// Random bytes: never a panic, never more than one candidate held.
    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..600),
                                chunk in 1usize..80, escaped in any::<bool>()) {
        let mode = if escaped { ApiMode::Escaped } else { ApiMode::Unescaped };
        let mut dec = Decoder::new(mode);
        for c in bytes.chunks(chunk) {
            dec.push(c);
            drain_all(&mut dec);
            prop_assert!(dec.buffered() <= MAX_CANDIDATE_WIRE_BYTES,
                         "{} bytes held", dec.buffered());
        }
        dec.finish();
        drain_all(&mut dec);
        prop_assert_eq!(dec.buffered(), 0);
        let s = dec.frame_stats();
        prop_assert_eq!(s.bytes, bytes.len() as u64);
    }

    /// Mutated valid streams (bytes flipped, inserted, removed): never a panic, memory bounded.
    #[test]
    fn mutated_streams_never_panic(seed in any::<u64>(), escaped in any::<bool>(),
                                   edits in proptest::collection::vec((any::<u16>(), any::<u8>(), 0u8..3), 1..12),
                                   chunk in 1usize..80) {
        let mode = if escaped { ApiMode::Escaped } else { ApiMode::Unescaped };
        let mut wire = valid_stream(seed, mode);
        for (at, byte, op) in edits {
            let at = usize::from(at) % (wire.len() + 1);
            match op {
                0 if at < wire.len() => wire[at] = byte,
                1 => wire.insert(at, byte),
                _ if at < wire.len() => { wire.remove(at); }
                _ => {}
            }
        }
        let mut dec = Decoder::new(mode);
        for c in wire.chunks(chunk) {
            dec.push(c);
            drain_all(&mut dec);
            // Memory bounded: what is held back between pushes is at most one candidate.
            prop_assert!(dec.buffered() <= MAX_CANDIDATE_WIRE_BYTES,
                         "{} bytes held", dec.buffered());
        }
        dec.finish();
        drain_all(&mut dec);
        prop_assert_eq!(dec.buffered(), 0);
        prop_assert_eq!(dec.frame_stats().bytes, wire.len() as u64);
    }

    /// Garbage without a delimiter between frames costs nothing: every frame comes through.
    #[test]
    fn garbage_between_frames_loses_nothing(seed in any::<u64>(), escaped in any::<bool>(),
                                            garbage in proptest::collection::vec(0u8..0x7E, 0..40)) {
        let mode = if escaped { ApiMode::Escaped } else { ApiMode::Unescaped };
        let (clean, packets) = pns_station::sample::stream(seed, 300, mode);
        let mut wire = garbage.clone();
        // Insert the garbage again after every delimiter-led frame boundary we can see.
        let mut dec = FrameDecoder::new(mode);
        dec.push(&clean);
        dec.finish();
        let mut frames = Vec::new();
        while let Some(Ok(f)) = dec.next_frame() {
            let mut one = Vec::new();
            f.encode(mode, &mut one);
            frames.push(one);
        }
        for f in &frames {
            wire.extend_from_slice(f);
            wire.extend_from_slice(&garbage);
        }
        let mut d = Decoder::new(mode);
        d.push(&wire);
        d.finish();
        let mut got = Vec::new();
        while let Some(ev) = d.next_event() {
            if let Event::Received(r) = ev { got.push(r.packet); }
        }
        prop_assert_eq!(got, packets);
    }

    /// Mode 2: a frame cut short anywhere never hides the good frame after it.
    #[test]
    fn truncated_frame_never_hides_the_next_in_mode_2(seed in any::<u64>(), cut in any::<u16>()) {
        let (_, packets) = pns_station::sample::stream(seed, 1, ApiMode::Escaped);
        let packets = &packets[..1];
        let rf = packets[0].to_bytes();
        let clean = wire_of(ApiMode::Escaped, &[Frame::ZigbeeRx { src64: 7, src16: 0x7E7E, options: 0, data: &rf }]);
        let cut = 1 + usize::from(cut) % (clean.len() - 1);
        let mut wire = clean[..cut].to_vec();
        wire.extend_from_slice(&clean);
        let mut d = Decoder::new(ApiMode::Escaped);
        d.push(&wire);
        d.finish();
        let mut got = Vec::new();
        while let Some(ev) = d.next_event() {
            if let Event::Received(r) = ev { got.push(r.packet); }
        }
        prop_assert_eq!(&got[..], packets);
        prop_assert_eq!(d.frame_stats().rejected_candidates(), 1);
    }
}

#[test]
fn a_flood_of_delimiters_keeps_memory_bounded() {
    for mode in MODES {
        let mut dec = FrameDecoder::new(mode);
        // Lengths just under the limit keep every candidate open as long as possible.
        let chunk: Vec<u8> = [0x7E, 0x02, 0x00].repeat(100);
        for _ in 0..1000 {
            dec.push(&chunk);
            while dec.next_frame().is_some() {}
            assert!(
                dec.buffered() <= MAX_CANDIDATE_WIRE_BYTES,
                "{}",
                dec.buffered()
            );
        }
    }
}
