//! The simulated network end to end: scenarios load, the stream decodes to exactly what the
//! simulation says it sent less what the radio dropped, sample logs regenerate bit for bit,
//! a pseudo-terminal carries every frame, and a CONFIG downlink is applied and answered.

use std::collections::HashMap;
use std::io::Read as _;
use std::path::{Path, PathBuf};

use pns_station::cli::simulate::simulate_to_log;
use pns_station::protocol::pns::{Body, Config, Header, Message, Packet};
use pns_station::protocol::xbee::{ApiMode, Frame};
use pns_station::protocol::{Decoder, Event};
use pns_station::record::{Records, parse_header};
use pns_station::sim::network::Simulation;
use pns_station::sim::scenario::Scenario;
use pns_station::sim::truth::Truth;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn scenario(name: &str) -> Scenario {
    Scenario::load(&root().join(format!("assets/scenarios/{name}.ron"))).expect("scenario loads")
}

fn gunzip_if(path: &Path) -> Vec<u8> {
    let bytes = std::fs::read(path).expect("read");
    if bytes.starts_with(&[0x1F, 0x8B]) {
        let mut out = Vec::new();
        flate2::read::MultiGzDecoder::new(&bytes[..])
            .read_to_end(&mut out)
            .expect("gunzip");
        out
    } else {
        bytes
    }
}

/// (beacon, wearer, seq) of every relay in a log, and BEACON_STATUS count.
fn relays_in(log: &[u8]) -> (Vec<(u16, u16, u16)>, usize, Decoder) {
    let (header, start) = parse_header(log).expect("header");
    let mut dec = Decoder::new(header.mode);
    let mut relays = Vec::new();
    let mut beacon_status = 0;
    for r in Records::new(log, start) {
        dec.push(r.bytes);
        while let Some(ev) = dec.next_event() {
            if let Event::Received(rx) = ev {
                match rx.packet {
                    Packet::Relay(rel) => {
                        relays.push((rel.header.node, rel.inner.header.node, rel.inner.header.seq));
                    }
                    Packet::Message(m) if matches!(m.body, Body::BeaconStatus(_)) => {
                        beacon_status += 1;
                    }
                    Packet::Message(_) => {}
                }
            }
        }
    }
    (relays, beacon_status, dec)
}

fn expected_relays(truth: &Truth) -> Vec<(u16, u16, u16)> {
    truth
        .messages
        .iter()
        .flat_map(|m| m.relayed_by.iter().map(move |b| (*b, m.node, m.seq)))
        .collect()
}

#[test]
fn every_shipped_scenario_loads() {
    for name in ["square-walk", "care-home-day", "stress"] {
        let s = scenario(name);
        assert_eq!(s.name, name);
    }
    assert_eq!(scenario("care-home-day").wearers.len(), 4);
    assert_eq!(scenario("care-home-day").site.beacons.len(), 5);
    assert_eq!(scenario("stress").wearers.len(), 50);
}

#[test]
fn bad_scenarios_say_what_and_where() {
    let e = Scenario::from_ron("Scenario(name: 1)", "x.ron").expect_err("bad");
    assert!(e.to_string().starts_with("x.ron:1:"), "{e}");
    let text = std::fs::read_to_string(root().join("assets/scenarios/square-walk.ron"))
        .expect("read")
        .replace("stride_m: 0.714", "stride_m: 2.5");
    let e = Scenario::from_ron(&text, "y.ron").expect_err("bad stride");
    assert!(e.to_string().contains("stride_m 2.5"), "{e}");
}

#[test]
fn the_stream_carries_exactly_what_was_sent_less_what_the_radio_dropped() {
    let (log, truth) = simulate_to_log(scenario("square-walk"));
    let (mut got, beacon_status, dec) = relays_in(&log);
    let mut want = expected_relays(&truth);
    got.sort_unstable();
    want.sort_unstable();
    assert_eq!(got, want);
    assert_eq!(beacon_status as u64, truth.beacon_messages);
    assert_eq!(dec.frame_stats().rejected_total(), 0);
    assert_eq!(dec.message_stats().rejected_total(), 0);
    // The firmware (the paper's method at the waist) counts the 80 m walk's steps.
    let true_steps = truth.step_times.len() as f64;
    let counted = f64::from(truth.final_step_total[0].1);
    assert!(
        (counted - true_steps).abs() <= 0.03 * true_steps,
        "{counted} of {true_steps}"
    );
}

#[test]
fn a_wearer_out_of_range_loses_messages_but_not_minutes() {
    let (log, truth) = simulate_to_log({
        let mut s = scenario("square-walk");
        // Walk 100 m away from every beacon and back.
        s.wearers[0].schedule = vec![
            pns_station::sim::scenario::Activity::Sit { s: 90.0 },
            pns_station::sim::scenario::Activity::Walk {
                path: vec![(0.0, 100.0), (0.0, 0.0)],
                laps: 1,
            },
            pns_station::sim::scenario::Activity::Sit { s: 400.0 },
        ];
        s.duration_s = 900.0;
        // Receivers of a shorter range than the default's (about 37 m at −86 dBm).
        s.radio.sensitivity_dbm = -86.0;
        s
    });
    assert!(
        truth.messages.iter().any(|m| m.relayed_by.is_empty()),
        "something was dropped"
    );
    let minutes_sent: std::collections::BTreeSet<u32> =
        truth.minutes_sent.iter().map(|m| m.minute).collect();
    let (header, start) = parse_header(&log).expect("header");
    let mut dec = Decoder::new(header.mode);
    let mut minutes_got = std::collections::BTreeSet::new();
    for r in Records::new(&log, start) {
        dec.push(r.bytes);
        while let Some(ev) = dec.next_event() {
            if let Event::Received(rx) = ev
                && let Body::Activity(a) = rx.packet.origin().body
            {
                minutes_got.insert(a.minute);
            }
        }
    }
    assert_eq!(minutes_got, minutes_sent);
}

#[test]
fn sample_logs_regenerate_bit_for_bit() {
    for (name, file) in [
        ("square-walk", "square-walk.pnslog"),
        ("care-home-day", "care-home-day.pnslog.gz"),
    ] {
        let (log, truth) = simulate_to_log(scenario(name));
        let path = root().join("sample-logs").join(file);
        let stored = gunzip_if(&path);
        assert!(
            stored == log,
            "{file} differs from a fresh simulation of {name}: regenerate it (README)"
        );
        let truth_file = pns_station::cli::simulate::truth_path(&path);
        let fresh = serde_json::to_vec(&truth).expect("truth JSON");
        assert!(
            gunzip_if(&truth_file) == fresh,
            "{} differs",
            truth_file.display()
        );
    }
}

#[test]
fn config_downlink_is_applied_and_answered() {
    let mut sim = Simulation::new(scenario("square-walk"));
    sim.run_until(5.0);
    let _ = sim.take_wire();
    let new = Config {
        stride_mm: 650,
        ..Config::default()
    };
    let bad = Config {
        stride_mm: 2000,
        ..Config::default()
    };
    let mut downlink = Vec::new();
    for (id, c) in [(1u8, new), (2, bad)] {
        let rf = Message {
            header: Header {
                node: 1,
                seq: u16::from(id),
                time_ms: 0,
            },
            body: Body::Config(c),
        }
        .to_bytes();
        Frame::TransmitRequest {
            frame_id: id,
            dst64: 0x0013_A200_40B2_0001,
            dst16: 0xFFFE,
            radius: 0,
            options: 0,
            data: &rf,
        }
        .encode(ApiMode::Escaped, &mut downlink);
    }
    sim.write_downlink(&downlink);
    sim.run_until(40.0);
    let mut dec = Decoder::new(ApiMode::Escaped);
    dec.push(&sim.take_wire());
    let mut acks = HashMap::new();
    let mut statuses = Vec::new();
    let mut crc_in_status = None;
    while let Some(ev) = dec.next_event() {
        match ev {
            Event::TransmitStatus {
                frame_id, delivery, ..
            } => statuses.push((frame_id, delivery)),
            Event::Received(r) => match r.packet.origin().body {
                Body::ConfigAck(a) => {
                    acks.insert(r.packet.origin().header.seq, (a.result, a.config_crc));
                }
                Body::Status(s) => crc_in_status = Some(s.config_crc),
                _ => {}
            },
            _ => {}
        }
    }
    assert_eq!(statuses, vec![(1, 0), (2, 0)]);
    let mut results: Vec<_> = acks.values().copied().collect();
    results.sort_unstable();
    assert_eq!(
        results,
        vec![(0, new.crc()), (1, new.crc())],
        "applied, then rejected"
    );
    assert_eq!(crc_in_status, Some(new.crc()));
}

#[test]
fn every_frame_crosses_a_real_pseudo_terminal() {
    use serialport::SerialPort as _;
    let (mut master, slave) = serialport::TTYPort::pair().expect("pty pair");
    let path = slave.name().expect("pty name");
    let mut port = serialport::new(&path, 115_200)
        .timeout(std::time::Duration::from_millis(50))
        .open()
        .expect("open the slave by its name");
    let _ = port.clear(serialport::ClearBuffer::Input);
    let mut sim = Simulation::new(scenario("square-walk"));
    let mut writer = Some(
        std::thread::Builder::new()
            .name("pty-writer".into())
            .spawn(move || {
                use std::io::Write as _;
                let mut sent = 0usize;
                while !sim.is_done() {
                    sim.run_until(sim.time_s() + 1.0);
                    let b = sim.take_wire();
                    master.write_all(&b).expect("write master");
                    sent += b.len();
                }
                let _ = master.flush();
                (sent, sim.into_truth(), master)
            })
            .expect("thread"),
    );
    let mut dec = Decoder::new(ApiMode::Escaped);
    let mut buf = [0u8; 4096];
    let mut got = 0usize;
    let mut relays = Vec::new();
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    let mut result = None;
    while std::time::Instant::now() < deadline {
        match port.read(&mut buf) {
            Ok(n) => {
                got += n;
                dec.push(&buf[..n]);
                while let Some(ev) = dec.next_event() {
                    if let Event::Received(r) = ev
                        && let Packet::Relay(rel) = r.packet
                    {
                        relays.push((rel.header.node, rel.inner.header.node, rel.inner.header.seq));
                    }
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
            Err(e) => panic!("read: {e}"),
        }
        if writer
            .as_ref()
            .is_some_and(std::thread::JoinHandle::is_finished)
        {
            result = writer.take().map(|w| w.join().expect("writer thread"));
        }
        if let Some((sent, _, _)) = &result
            && got >= *sent
        {
            break;
        }
    }
    let (sent, truth, _master) = result.expect("writer finished");
    assert_eq!(got, sent, "every byte arrived");
    let mut want = expected_relays(&truth);
    relays.sort_unstable();
    want.sort_unstable();
    assert_eq!(relays, want);
    drop(slave);
}

#[test]
fn raw_streaming_feeds_a_calibration_walk() {
    let mut sc = scenario("square-walk");
    sc.wearers[0].config.raw_stream = 1;
    sc.duration_s = 50.0;
    let (log, truth) = simulate_to_log(sc.clone());
    let mut r =
        pns_station::replay::Replay::from_bytes(log, pns_station::sim::scenario::station_for(&sc))
            .expect("log");
    r.run_to_end();
    let w = &r.station().wearers[&1];
    assert_eq!(w.raw_rate_hz, Some(50));
    let span = w.raw.back().expect("raw").0 - w.raw.front().expect("raw").0;
    assert!(span > 45.0, "{span} s of samples");
    let samples: Vec<[f64; 3]> = w.raw.iter().map(|s| s.1).collect();
    let walked = truth.step_times.len();
    let (lo, hi) = pns_station::algo::steps::threshold_range(&samples, 10, walked).expect("range");
    assert!(lo < hi, "{lo}..{hi} for {walked} steps");
}
