//! The live link over real pseudo-terminals: the simulator writes, the link thread reads
//! through serialport, records every byte, and the model matches the simulator's truth; the
//! plug is pulled and the link comes back within 2 s with every byte in the log.

use std::io::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use pns_station::link::{LinkConfig, LinkEvent, LinkHandle};
use pns_station::model::Station;
use pns_station::protocol::Event;
use pns_station::record::{Records, parse_header};
use pns_station::sim::network::Simulation;
use pns_station::sim::scenario::station_for;

use crate::util::scenario;

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pns-link-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Drains link events into the station until `done` or the deadline; returns what it saw.
fn pump(
    link: &LinkHandle,
    station: &mut Station,
    until: Instant,
    mut done: impl FnMut(&Station) -> bool,
) -> Vec<String> {
    let mut notes = Vec::new();
    while Instant::now() < until && !done(station) {
        match link.recv_timeout(Duration::from_millis(20)) {
            Some(LinkEvent::Events(batch)) => {
                for (t, ev) in &batch {
                    station.apply(*t, ev);
                }
            }
            Some(LinkEvent::Connected(d)) => notes.push(format!("connected {d}")),
            Some(LinkEvent::Disconnected(w)) => notes.push(format!("disconnected {w}")),
            Some(LinkEvent::Stopped(e)) => panic!("link stopped: {e:?}"),
            Some(LinkEvent::Stats(_) | LinkEvent::Bytes(..) | LinkEvent::Probe(_)) | None => {}
        }
    }
    notes
}

fn wait_connected(link: &LinkHandle) {
    let until = Instant::now() + Duration::from_secs(5);
    while Instant::now() < until {
        if let Some(LinkEvent::Connected(_)) = link.recv_timeout(Duration::from_millis(20)) {
            std::thread::sleep(Duration::from_millis(50));
            return;
        }
    }
    panic!("the link did not connect");
}

/// Every byte the logs in `dir` hold, in order (not the alert journal beside them).
pub(crate) fn logged_bytes(dir: &std::path::Path) -> Vec<u8> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("dir")
        .flatten()
        .map(|e| e.path())
        // The logs, not the alert journal beside them.
        .filter(|p| p.to_string_lossy().contains(".pnslog"))
        .collect();
    files.sort();
    let mut out = Vec::new();
    for f in files {
        let b = std::fs::read(&f).expect("log");
        let (_, start) = parse_header(&b).expect("header");
        for r in Records::new(&b, start) {
            out.extend_from_slice(r.bytes);
        }
    }
    out
}

#[test]
fn live_link_matches_the_simulators_truth() {
    let sc = scenario("square-walk");
    let (mut master, slave) = serialport::TTYPort::pair().expect("pty");
    let path = serialport::SerialPort::name(&slave).expect("name");
    let dir = temp_dir("live");
    let mut cfg = LinkConfig::new(&path);
    cfg.record_dir = Some(dir.clone());
    let link = LinkHandle::start(cfg, || {}).expect("link");
    let mut station = station_for(&sc);
    // Wait for the link to open the port before writing (it clears stale input on open).
    wait_connected(&link);
    let mut sim = Simulation::new(sc.clone());
    let mut written = Vec::new();
    while !sim.is_done() {
        sim.run_until(sim.time_s() + 5.0);
        let b = sim.take_wire();
        master.write_all(&b).expect("write");
        written.extend_from_slice(&b);
    }
    let truth = sim.into_truth();
    let firmware_steps = u64::from(truth.final_step_total[0].1);
    pump(
        &link,
        &mut station,
        Instant::now() + Duration::from_secs(10),
        |st| st.wearers[&1].total_steps() >= firmware_steps && !st.wearers[&1].minutes.is_empty(),
    );
    let w = &station.wearers[&1];
    assert_eq!(
        w.total_steps(),
        firmware_steps,
        "steps exactly as the firmware counted"
    );
    // (Minutes land in wall-clock minutes; the simulator ran faster than real time here, so
    // the station rightly files them together. Which device minutes arrived is what counts.)
    assert!(!w.minutes.is_empty());
    let p = w.position();
    let (e, n) = (p.east_m, p.north_m);
    let (oe, on) = w.onboard_position().expect("steps");
    assert!((e - oe).abs() < 0.02 && (n - on).abs() < 0.02);
    drop(link);
    let logged = logged_bytes(&dir);
    assert_eq!(logged.len(), written.len());
    assert!(logged == written, "the log holds every byte");
    drop(slave);
}

#[test]
fn pulling_the_plug_reconnects_within_2_s_and_loses_no_logged_byte() {
    let dir = temp_dir("plug");
    let link_path = dir.join("ttyPNS");
    // No child process may inherit this PTY's master while it is unplugged.
    let _unplugging = crate::util::CHILDREN
        .write()
        .unwrap_or_else(std::sync::PoisonError::into_inner);
    let (mut m1, s1) = serialport::TTYPort::pair().expect("pty");
    std::os::unix::fs::symlink(serialport::SerialPort::name(&s1).expect("name"), &link_path)
        .expect("symlink");
    let logs = dir.join("logs");
    let mut cfg = LinkConfig::new(link_path.to_str().expect("utf-8"));
    cfg.record_dir = Some(logs.clone());
    let link = LinkHandle::start(cfg, || {}).expect("link");
    let mut station = Station::default();
    let connected = |st: &Station| st.wearers.contains_key(&1);
    wait_connected(&link);
    let mut sim = Simulation::new(scenario("square-walk"));
    sim.run_until(40.0);
    let a = sim.take_wire();
    m1.write_all(&a).expect("write A");
    pump(
        &link,
        &mut station,
        Instant::now() + Duration::from_secs(5),
        connected,
    );
    std::thread::sleep(Duration::from_millis(200));
    // Pull the plug: the device disappears; a new one appears under the same stable name.
    let pulled = Instant::now();
    drop(m1);
    drop(s1);
    let (mut m2, s2) = serialport::TTYPort::pair().expect("pty 2");
    std::fs::remove_file(&link_path).expect("unlink");
    std::os::unix::fs::symlink(serialport::SerialPort::name(&s2).expect("name"), &link_path)
        .expect("symlink 2");
    let mut reconnected = None;
    while pulled.elapsed() < Duration::from_secs(5) && reconnected.is_none() {
        match link.recv_timeout(Duration::from_millis(10)) {
            Some(LinkEvent::Connected(_)) => reconnected = Some(pulled.elapsed()),
            Some(LinkEvent::Events(b)) => {
                for (t, ev) in &b {
                    station.apply(*t, ev);
                }
            }
            _ => {}
        }
    }
    let took = reconnected.expect("reconnected");
    assert!(took <= Duration::from_secs(2), "reconnected after {took:?}");
    std::thread::sleep(Duration::from_millis(100));
    sim.run_until(150.0);
    let b = sim.take_wire();
    m2.write_all(&b).expect("write B");
    let steps_before = station
        .wearers
        .get(&1)
        .map_or(0, pns_station::model::WearerState::total_steps);
    pump(
        &link,
        &mut station,
        Instant::now() + Duration::from_secs(5),
        |st| st.wearers[&1].total_steps() > steps_before + 50,
    );
    std::thread::sleep(Duration::from_millis(300));
    drop(link);
    let mut all = a.clone();
    all.extend_from_slice(&b);
    assert_eq!(
        logged_bytes(&logs),
        all,
        "every byte that arrived is in the log"
    );
    drop(s2);
    let _ = Event::ModemStatus(0);
}

#[test]
fn a_port_that_does_not_exist_is_reported_and_retried_not_fatal() {
    let link = LinkHandle::start(LinkConfig::new("/dev/pns-no-such-port"), || {}).expect("link");
    let mut failures = 0;
    let until = Instant::now() + Duration::from_secs(2);
    while Instant::now() < until {
        if let Some(LinkEvent::Disconnected(why)) = link.recv_timeout(Duration::from_millis(50)) {
            assert!(why.contains("/dev/pns-no-such-port"), "{why}");
            failures += 1;
        }
    }
    assert!(failures >= 2, "retried with back-off: {failures}");
    let t = Instant::now();
    drop(link);
    assert!(t.elapsed() < Duration::from_millis(500), "stops promptly");
}

#[test]
fn what_arrived_a_second_before_kill_9_is_in_the_log() {
    let dir = temp_dir("kill9");
    let (mut master, slave) = serialport::TTYPort::pair().expect("pty");
    let path = serialport::SerialPort::name(&slave).expect("name");
    let _children = crate::util::children();
    let mut child = crate::util::station_command()
        .args(["record", "--port", &path, "--out"])
        .arg(&dir)
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("record starts");
    // Wait for the log file to appear (the port is open).
    let until = Instant::now() + Duration::from_secs(5);
    while std::fs::read_dir(&dir).map_or(0, Iterator::count) == 0 && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_millis(100));
    let mut sim = Simulation::new(scenario("square-walk"));
    sim.run_until(60.0);
    let bytes = sim.take_wire();
    master.write_all(&bytes).expect("write");
    std::thread::sleep(Duration::from_millis(1100));
    child.kill().expect("kill -9");
    let _ = child.wait();
    let logged = logged_bytes(&dir);
    assert_eq!(logged.len(), bytes.len());
    assert!(logged == bytes, "the log holds what arrived");
    drop(slave);
}

#[test]
fn the_recorder_starts_a_new_file_at_midnight_and_at_its_size_limit() {
    use pns_station::record::writer::Recorder;
    let dir = temp_dir("rotate");
    let mut r = Recorder::new(&dir, pns_station::protocol::xbee::ApiMode::Escaped, "test")
        .expect("recorder");
    r.set_max_bytes(8192);
    // 2026-03-02 23:59:58 UTC, then past midnight, then enough bytes to pass the size limit.
    let t0 = 1_772_495_998.0;
    let mut written = Vec::new();
    for (t, n) in [(t0, 100usize), (t0 + 1.0, 100), (t0 + 3.0, 100)] {
        let bytes = vec![0x55u8; n];
        r.write(t, &bytes).expect("write");
        written.extend_from_slice(&bytes);
    }
    assert_eq!(r.files.len(), 2, "a new file after midnight");
    for k in 0..100u32 {
        let bytes = vec![k as u8; 200];
        r.write(t0 + 4.0 + f64::from(k) * 0.01, &bytes)
            .expect("write");
        written.extend_from_slice(&bytes);
    }
    assert!(
        r.files.len() >= 4,
        "new files at the size limit: {}",
        r.files.len()
    );
    let files = r.files.clone();
    drop(r);
    for f in &files {
        assert!(
            std::fs::metadata(f).expect("file").len() <= 8192 + 300,
            "{}",
            f.display()
        );
    }
    let logged = logged_bytes(&dir);
    assert_eq!(logged.len(), written.len(), "nothing lost across files");
    assert!(logged == written, "the files hold the bytes in order");
}

#[test]
fn a_full_disk_stops_only_the_recording_and_what_waited_is_written_when_it_frees() {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, Ordering};
    let dir = temp_dir("disk-full");
    let (mut master, slave) = serialport::TTYPort::pair().expect("pty");
    let path = serialport::SerialPort::name(&slave).expect("name");
    let full = Arc::new(AtomicBool::new(true));
    let mut config = LinkConfig::new(&path);
    config.record_dir = Some(dir.clone());
    config.log_opener = Some(pns_station::record::writer::filling(full.clone()));
    let mut serial =
        pns_station::app::Serial::connect(config, Station::default(), || {}).expect("link");
    let until = Instant::now() + Duration::from_secs(5);
    while !serial.status.starts_with("connected") && Instant::now() < until {
        serial.wait(Duration::from_millis(20));
    }
    let mut sim = Simulation::new(scenario("square-walk"));
    sim.run_until(60.0);
    let bytes = sim.take_wire();
    let mut dec =
        pns_station::protocol::Decoder::new(pns_station::protocol::xbee::ApiMode::Escaped);
    let mut expected = 0u64;
    dec.decode(&bytes, |_| expected += 1);
    master.write_all(&bytes).expect("write");
    // Every event reaches the model while the disk is full; the recording says it stopped.
    let until = Instant::now() + Duration::from_secs(10);
    let stopped = |s: &pns_station::app::Serial| {
        s.station.alerts.list.iter().any(|a| {
            a.kind == pns_station::model::alerts::AlertKind::RecordingStopped
                && a.cleared_s.is_none()
        })
    };
    while (serial.events < expected || !stopped(&serial)) && Instant::now() < until {
        serial.wait(Duration::from_millis(20));
    }
    assert_eq!(serial.events, expected, "every event reached the model");
    assert!(stopped(&serial), "a 'recording stopped' alert");
    let problem = serial.stats.recording_problem.clone().unwrap_or_default();
    assert!(problem.contains("the disk is full"), "{problem}");
    assert!(
        serial.status.starts_with("connected"),
        "no reconnect: {}",
        serial.status
    );
    let files = std::fs::read_dir(&dir).expect("dir").count();
    assert_eq!(files, 0, "no empty log left behind");
    // Space again: what waited is written, the alert clears.
    full.store(false, Ordering::SeqCst);
    let until = Instant::now() + Duration::from_secs(15);
    while stopped(&serial) && Instant::now() < until {
        serial.wait(Duration::from_millis(20));
    }
    assert!(
        !stopped(&serial),
        "the alert clears when the disk takes the bytes again"
    );
    let until = Instant::now() + Duration::from_secs(3);
    while logged_bytes(&dir).len() < bytes.len() && Instant::now() < until {
        serial.wait(Duration::from_millis(20));
    }
    assert!(
        logged_bytes(&dir) == bytes,
        "the log holds every byte, in order"
    );
    drop(serial);
    drop(slave);
}
