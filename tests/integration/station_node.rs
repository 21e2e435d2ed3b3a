//! The real station node in other configurations: 0x91 explicit receives decode as their
//! 0x90 twins, 0x88 AT answers are counted and parsed, the station asks its node over a real
//! pseudo-terminal and a confirmed fix changes it; a site that requires encryption believes
//! no unencrypted frame.

use std::time::{Duration, Instant};

use pns_station::app::Serial;
use pns_station::link::LinkConfig;
use pns_station::link::probe::ProbeResult;
use pns_station::model::alerts::AlertKind;
use pns_station::model::node;
use pns_station::protocol::xbee::{
    ApiMode, DATA_CLUSTER, DATA_ENDPOINT, DIGI_PROFILE, Frame, FrameKind,
};
use pns_station::protocol::{Decoder, Event};
use pns_station::sim::network::Simulation;
use pns_station::sim::pty::PtyNode;
use pns_station::sim::scenario::Scenario;
use pns_station::sim::scenario::station_for;

use crate::util::scenario;

/// Every 0x90 of a simulated walk, and the same frames as 0x91 on Digi's data endpoints.
fn twins(src_endpoint: u8) -> (Vec<u8>, Vec<u8>) {
    let mut sim = Simulation::new(scenario("square-walk"));
    sim.run_until(60.0);
    let wire = sim.take_wire();
    let mut dec = pns_station::protocol::xbee::FrameDecoder::new(ApiMode::Escaped);
    dec.push(&wire);
    let (mut plain, mut explicit) = (Vec::new(), Vec::new());
    while let Some(f) = dec.next_frame() {
        if let Ok(Frame::ZigbeeRx {
            src64,
            src16,
            options,
            data,
        }) = f
        {
            Frame::ZigbeeRx {
                src64,
                src16,
                options,
                data,
            }
            .encode(ApiMode::Escaped, &mut plain);
            Frame::ExplicitRx {
                src64,
                src16,
                src_endpoint,
                dst_endpoint: DATA_ENDPOINT,
                cluster: DATA_CLUSTER,
                profile: DIGI_PROFILE,
                options,
                data,
            }
            .encode(ApiMode::Escaped, &mut explicit);
        }
    }
    (plain, explicit)
}

fn messages(wire: &[u8]) -> (Vec<pns_station::protocol::pns::Packet>, Decoder) {
    let mut dec = Decoder::new(ApiMode::Escaped);
    let mut out = Vec::new();
    dec.decode(wire, |ev| {
        if let Event::Received(r) = ev {
            out.push(r.packet);
        }
    });
    (out, dec)
}

#[test]
fn explicit_receives_decode_as_their_0x90_twins() {
    let (plain, explicit) = twins(DATA_ENDPOINT);
    let (a, _) = messages(&plain);
    let (b, dec) = messages(&explicit);
    assert!(a.len() > 100, "{} messages", a.len());
    assert_eq!(a, b);
    assert_eq!(
        dec.frame_stats().accepted(FrameKind::ExplicitRx),
        b.len() as u64
    );
    // The JSON names the frame.
    let mut dec = Decoder::new(ApiMode::Escaped);
    let mut line = Vec::new();
    dec.decode(&explicit, |ev| {
        if let (Event::Received(r), true) = (ev, line.is_empty()) {
            pns_station::protocol::json::write_received(&mut line, &r);
        }
    });
    let line = String::from_utf8(line).expect("utf-8");
    assert!(line.contains("\"frame\":\"explicit_rx\""), "{line}");
}

#[test]
fn an_explicit_receive_off_the_data_endpoints_is_unhandled() {
    // Endpoint 0: the ZigBee Device Object, not data.
    let (_, zdo) = twins(0x00);
    let (msgs, dec) = messages(&zdo);
    assert!(msgs.is_empty());
    assert_eq!(dec.frame_stats().accepted(FrameKind::ExplicitRx), 0);
    assert!(dec.frame_stats().accepted(FrameKind::Unhandled) > 100);
}

#[test]
fn at_answers_are_counted_and_parsed() {
    let mut wire = Vec::new();
    Frame::AtResponse {
        frame_id: 7,
        command: *b"VR",
        status: 0,
        value: &[0x40, 0x61],
    }
    .encode(ApiMode::Unescaped, &mut wire);
    let mut dec = Decoder::new(ApiMode::Unescaped);
    let mut got = Vec::new();
    dec.decode(&wire, |ev| got.push(ev));
    assert_eq!(dec.frame_stats().accepted(FrameKind::AtResponse), 1);
    let [Event::AtResponse(a)] = got[..] else {
        panic!("{got:?}")
    };
    assert_eq!((a.frame_id, a.command, a.status), (7, *b"VR", 0));
    assert_eq!(a.number(), Some(0x4061));
}

#[test]
fn the_station_asks_its_node_and_a_confirmed_fix_changes_it() {
    let mut sc = long_walk();
    sc.node.ao = 1;
    let mut node = PtyNode::open(Simulation::new(sc.clone())).expect("pty");
    let mut serial = station_at(&node, &sc, 115_200, ApiMode::Escaped, None);
    drive(&mut node, &mut serial, Duration::from_secs(20), |s| {
        s.station.node.number(*b"AI").is_some() && !s.station.wearers[&1].steps.is_empty()
    });
    let st = &serial.station;
    assert_eq!(st.node.number(*b"AO"), Some(1), "{:?}", st.node.facts());
    assert!(
        !st.wearers[&1].steps.is_empty(),
        "a coordinator with AO = 1 shows its wearers"
    );
    assert_eq!(st.wearers[&1].encrypted, Some(true));
    let findings = st.node.findings();
    assert_eq!(findings.len(), 1, "{findings:?}");
    assert!(findings[0].problem.contains("AO = 1"));
    // The user confirms the fix: AO 0, WR, and the queries again.
    assert!(serial.write(node::fix_frames(&findings[0].commands, serial.mode)));
    let steps_before = serial.station.wearers[&1].steps.len();
    drive(&mut node, &mut serial, Duration::from_secs(20), |s| {
        s.station.node.number(*b"AO") == Some(0)
            && s.station.wearers[&1].steps.len() > steps_before
            && s.stats.frames.accepted(FrameKind::ZigbeeRx) > 0
    });
    let st = &serial.station;
    assert_eq!(st.node.number(*b"AO"), Some(0));
    assert!(st.node.findings().is_empty());
    assert!(st.wearers[&1].steps.len() > steps_before, "still walking");
    assert!(
        serial.stats.frames.accepted(FrameKind::ZigbeeRx) > 0,
        "0x90 after the fix: {:?}",
        FrameKind::ALL.map(|k| serial.stats.frames.accepted(k))
    );
}

#[test]
fn a_site_that_requires_encryption_believes_no_unencrypted_frame() {
    for ee in [0, 1] {
        let mut sc = scenario("square-walk");
        sc.node.ee = ee;
        sc.site.require_encrypted = true;
        let mut st = station_for(&sc);
        let mut sim = Simulation::new(sc.clone());
        sim.run_until(120.0);
        let mut dec = Decoder::new(ApiMode::Escaped);
        st.ingest(&mut dec, sc.start_unix_s as f64 + 120.0, &sim.take_wire());
        let untrusted = st
            .alerts
            .list
            .iter()
            .filter(|a| a.kind == AlertKind::Untrusted)
            .count();
        if ee == 0 {
            assert!(st.untrusted.messages > 100, "{}", st.untrusted.messages);
            assert!(st.wearers[&1].steps.is_empty(), "no wearer moves");
            assert_eq!(untrusted, 1, "one alert");
            assert!(st.alerts.list[0].detail.contains("not believed"));
        } else {
            assert_eq!(st.untrusted.messages, 0);
            assert!(!st.wearers[&1].steps.is_empty());
            assert_eq!(untrusted, 0);
        }
    }
}

/// Connects a station to the node at `baud` in `mode` (recording into `logs`) and waits for
/// the port to open.
fn station_at(
    node: &PtyNode,
    sc: &Scenario,
    baud: u32,
    mode: ApiMode,
    logs: Option<&std::path::Path>,
) -> Serial {
    let mut cfg = LinkConfig::new(&node.path());
    cfg.baud = baud;
    cfg.mode = mode;
    cfg.record_dir = logs.map(std::path::Path::to_path_buf);
    let mut s = Serial::connect(cfg, station_for(sc), || {}).expect("link");
    let until = Instant::now() + Duration::from_secs(5);
    while !s.status.starts_with("connected") && Instant::now() < until {
        s.wait(Duration::from_millis(5));
    }
    s
}

/// Runs the node a second of its day each 15 ms of the clock, until `done` or `wall`.
fn drive(node: &mut PtyNode, serial: &mut Serial, wall: Duration, done: impl Fn(&Serial) -> bool) {
    let until = Instant::now() + wall;
    while Instant::now() < until && !done(serial) {
        // While the link probes, the node's guard and command-mode times are of the clock's
        // order (a tenth of a second of its day per step), not sixty times shorter.
        let t = node.sim.time_s() + if serial.probing { 0.1 } else { 1.0 };
        node.step(t).expect("pty");
        std::thread::sleep(Duration::from_millis(15));
        serial.drain(Duration::from_millis(2));
    }
}

fn walking(s: &Serial) -> bool {
    s.answered
        && s.station
            .wearers
            .get(&1)
            .is_some_and(|w| !w.steps.is_empty())
}

/// The square walk, walked for hours: long enough for every step of a test.
fn long_walk() -> Scenario {
    let mut sc = scenario("square-walk");
    sc.duration_s = 86_400.0;
    for a in &mut sc.wearers[0].schedule {
        if let pns_station::sim::scenario::Activity::Walk { laps, .. } = a {
            *laps = 2000;
        }
    }
    sc
}

#[test]
fn a_node_at_another_baud_is_found_and_then_shows_its_wearer() {
    let mut sc = long_walk();
    sc.node.bd = 3; // 9600
    let mut node = PtyNode::open(Simulation::new(sc.clone())).expect("pty");
    let mut serial = station_at(&node, &sc, 115_200, ApiMode::Escaped, None);
    drive(&mut node, &mut serial, Duration::from_secs(6), |s| {
        s.unanswered_s().is_some()
    });
    assert!(serial.unanswered_s().is_some(), "the silence is noticed");
    assert!(
        serial
            .station
            .wearers
            .get(&1)
            .is_none_or(|w| w.steps.is_empty())
    );
    assert!(serial.probe());
    drive(&mut node, &mut serial, Duration::from_secs(30), |s| {
        !s.probing
    });
    assert_eq!(
        serial.probe,
        Some(ProbeResult::Api {
            baud: 9600,
            mode: ApiMode::Escaped
        })
    );
    drop(serial);
    let mut serial = station_at(&node, &sc, 9600, ApiMode::Escaped, None);
    drive(&mut node, &mut serial, Duration::from_secs(10), walking);
    assert!(walking(&serial), "at the baud found, the wearer shows");
}

#[test]
fn a_transparent_node_is_found_and_switched_to_api_mode_once_confirmed() {
    let mut sc = long_walk();
    sc.node.transparent = true;
    let mut node = PtyNode::open(Simulation::new(sc.clone())).expect("pty");
    let dir = std::env::temp_dir().join(format!("pns-node-tp-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut serial = station_at(&node, &sc, 115_200, ApiMode::Escaped, Some(&dir));
    drive(&mut node, &mut serial, Duration::from_secs(6), |s| {
        s.unanswered_s().is_some()
    });
    assert!(serial.probe());
    drive(&mut node, &mut serial, Duration::from_secs(40), |s| {
        !s.probing
    });
    assert_eq!(
        serial.probe,
        Some(ProbeResult::Transparent { baud: 115_200 })
    );
    assert!(
        node.sim.node().mode().is_none(),
        "the probe changed nothing"
    );
    // The user confirms.
    assert!(serial.switch_to_api(115_200));
    drive(&mut node, &mut serial, Duration::from_secs(20), |s| {
        !s.probing
    });
    assert_eq!(
        serial.probe,
        Some(ProbeResult::Switched {
            baud: 115_200,
            mode: ApiMode::Escaped
        })
    );
    assert_eq!(node.sim.node().mode(), Some(ApiMode::Escaped));
    // What the node writes from now on goes to a log of its own.
    drive(&mut node, &mut serial, Duration::from_secs(2), |_| false);
    drop(serial);
    let logs = std::fs::read_dir(&dir).expect("logs").count();
    assert_eq!(
        logs, 2,
        "the transparent bytes and the API frames in logs of their own"
    );
    let mut serial = station_at(&node, &sc, 115_200, ApiMode::Escaped, None);
    drive(&mut node, &mut serial, Duration::from_secs(10), walking);
    assert!(walking(&serial), "in API mode, the wearer shows");
}

#[test]
fn api_mode_1_against_a_mode_2_reader_is_named_and_fixed_with_a_new_log() {
    let mut sc = long_walk();
    sc.api_mode = 1;
    let mut node = PtyNode::open(Simulation::new(sc.clone())).expect("pty");
    let dir = std::env::temp_dir().join(format!("pns-node-ap-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let mut serial = station_at(&node, &sc, 115_200, ApiMode::Escaped, Some(&dir));
    drive(&mut node, &mut serial, Duration::from_secs(10), |s| {
        s.station.node.number(*b"AI").is_some()
    });
    let findings = serial.station.node.findings_reading(Some(ApiMode::Escaped));
    assert_eq!(findings.len(), 1, "{findings:?}");
    assert!(findings[0].problem.contains("API mode 1"));
    assert!(serial.write(node::fix_frames(&findings[0].commands, ApiMode::Escaped)));
    assert!(serial.new_log());
    drive(&mut node, &mut serial, Duration::from_secs(10), |s| {
        s.station.node.number(*b"AP") == Some(2) && walking(s)
    });
    assert_eq!(serial.station.node.number(*b"AP"), Some(2));
    assert!(walking(&serial));
    drive(&mut node, &mut serial, Duration::from_secs(2), |_| false);
    drop(serial);
    let logs = std::fs::read_dir(&dir).expect("logs").count();
    assert_eq!(logs, 2, "a log for each mode");
}

#[test]
fn a_router_is_named_and_made_the_coordinator_once_confirmed() {
    let mut sc = long_walk();
    sc.node.ce = 0;
    let mut node = PtyNode::open(Simulation::new(sc.clone())).expect("pty");
    let mut serial = station_at(&node, &sc, 115_200, ApiMode::Escaped, None);
    drive(&mut node, &mut serial, Duration::from_secs(10), |s| {
        s.station.node.number(*b"AI").is_some()
    });
    assert!(!walking(&serial), "a router alone hears nothing");
    let findings = serial.station.node.findings();
    assert!(
        findings[0].problem.contains("not a coordinator"),
        "{findings:?}"
    );
    assert!(
        findings[1].problem.contains("not on a network"),
        "{findings:?}"
    );
    assert!(serial.write(node::fix_frames(&findings[0].commands, ApiMode::Escaped)));
    drive(&mut node, &mut serial, Duration::from_secs(10), walking);
    assert!(walking(&serial), "the coordinator forms the network");
    assert!(serial.station.node.findings().is_empty());
}

#[test]
fn a_network_without_encryption_is_named_and_its_wearers_marked() {
    let mut sc = long_walk();
    sc.node.ee = 0;
    let mut node = PtyNode::open(Simulation::new(sc.clone())).expect("pty");
    let mut serial = station_at(&node, &sc, 115_200, ApiMode::Escaped, None);
    drive(&mut node, &mut serial, Duration::from_secs(10), |s| {
        walking(s) && s.station.node.number(*b"AI").is_some()
    });
    assert_eq!(serial.station.wearers[&1].encrypted, Some(false));
    let findings = serial.station.node.findings();
    assert_eq!(findings.len(), 1, "{findings:?}");
    assert!(findings[0].problem.contains("not encrypted"));
    // Encryption is the whole network's: the station sends nothing for it by itself.
    assert!(findings[0].commands.is_empty());
    assert!(findings[0].fix.contains("every beacon and unit"));
}
