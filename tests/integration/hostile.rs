//! What a hostile radio, a full disk or a bad file does to the station (issue 13), one probe a
//! test at test size.

use std::os::unix::fs::PermissionsExt as _;
use std::path::{Path, PathBuf};

fn fresh_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pns-hostile-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn mode_of(p: &Path) -> u32 {
    std::fs::metadata(p)
        .unwrap_or_else(|e| panic!("{}: {e}", p.display()))
        .permissions()
        .mode()
        & 0o777
}

/// Every file under `dir` is 0600 and every folder 0700.
fn assert_private(dir: &Path) {
    let mut stack = vec![dir.to_path_buf()];
    let mut files = 0;
    while let Some(d) = stack.pop() {
        assert_eq!(mode_of(&d), 0o700, "{} is not 0700", d.display());
        for e in std::fs::read_dir(&d).expect("read").flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                files += 1;
                assert_eq!(mode_of(&p), 0o600, "{} is not 0600", p.display());
            }
        }
    }
    assert!(files > 0, "nothing was written under {}", dir.display());
}

#[test]
fn logs_journals_settings_and_reports_are_private() {
    let root = fresh_dir("private");
    let station_dir = root.join("config").join("pns-station");
    // Settings, through a session, as the GUI's Apply writes them.
    let log = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sample-logs/square-walk.pnslog");
    let mut s = pns_station::app::Session::new(
        pns_station::app::Feed::None("test".into()),
        station_dir.join("wearers.ron"),
    );
    s.open_log(&log);
    let mut c = s.feed.station().expect("station").wearers[&1]
        .config
        .clone();
    c.stride_m = 0.75;
    let said = s.apply_settings(c);
    assert!(said.starts_with("Applied and saved"), "{said}");
    // A day report.
    let dir = s.report_dir.clone();
    s.export_report(&dir);
    assert!(s.report_message.contains("written"), "{}", s.report_message);
    // A recorder's log and an alert journal, in the logs folder.
    let logs = station_dir.join("logs");
    let mut r = pns_station::record::writer::Recorder::new(
        &logs,
        pns_station::protocol::xbee::ApiMode::Escaped,
        "test",
    )
    .expect("recorder");
    r.write(1_772_495_998.0, &[0x7E, 0x00]).expect("write");
    drop(r);
    let mut j = pns_station::record::journal::Journal::open_in(&logs).expect("journal");
    let st = s.feed.station().expect("station");
    if let Some(a) = st.alerts.list.first() {
        j.append(&pns_station::record::journal::JournalEntry::of(
            a,
            pns_station::record::journal::JournalEvent::Raised,
            a.raised_s,
        ))
        .expect("append");
    }
    assert_private(&root.join("config"));
}

fn station() -> std::process::Command {
    crate::util::station_command()
}

fn sample(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("sample-logs")
        .join(name)
}

#[test]
fn a_closed_standard_output_ends_a_command_quietly() {
    let _children = crate::util::children();
    for args in [
        vec!["replay", "--summary"],
        vec!["decode"],
        vec!["report", "--out"],
    ] {
        let (reader, writer) = std::io::pipe().expect("pipe");
        drop(reader); // the reader has left before anything is written
        let mut cmd = station();
        cmd.args(&args);
        if args[0] == "report" {
            cmd.arg(fresh_dir("closed-report"));
        }
        let o = cmd
            .arg(sample("square-walk.pnslog"))
            .stdout(writer)
            .output()
            .expect("run");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

#[test]
fn a_full_standard_output_is_an_error_that_says_so() {
    let _children = crate::util::children();
    let full = std::fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .expect("/dev/full");
    let o = station()
        .args(["replay", "--summary"])
        .arg(sample("square-walk.pnslog"))
        .stdout(full)
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("cannot write standard output"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn a_missing_argument_is_named() {
    let o = station().args(["replay"]).output().expect("run");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("<LOG>"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}

#[test]
fn simulate_says_what_it_wrote_in_json() {
    let dir = fresh_dir("simulate-json");
    std::fs::create_dir_all(&dir).expect("dir");
    let out = dir.join("walk.pnslog");
    let o = station()
        .args(["simulate", "--scenario"])
        .arg(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/square-walk.ron"))
        .arg("--out")
        .arg(&out)
        .output()
        .expect("run");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("JSON on stdout");
    assert_eq!(v["log"].as_str(), Some(out.to_str().expect("utf-8")));
    assert!(v["log_bytes"].as_u64().is_some_and(|n| n > 0), "{v}");
}

#[test]
fn record_refuses_what_is_not_a_serial_port_and_a_folder_it_cannot_write() {
    let _children = crate::util::children();
    let out = fresh_dir("record-refuses");
    let file = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml");
    let not_a_folder = file.join("logs");
    let (_master, slave) = serialport::TTYPort::pair().expect("pty");
    let pty = serialport::SerialPort::name(&slave).expect("name");
    let cases: [(&str, &Path, &str); 5] = [
        ("/dev/null", &out, "serial device"),
        (file.to_str().expect("utf-8"), &out, "not a serial device"),
        ("/tmp", &out, "not a serial device"),
        ("/dev/pns-station-no-such-port", &out, "--wait"),
        (&pty, &not_a_folder, "cannot write logs"),
    ];
    for (port, dir, says) in cases {
        let o = station()
            .args(["record", "--seconds", "5", "--port", port, "--out"])
            .arg(dir)
            .output()
            .expect("run");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{port}: {err}");
        assert!(err.contains(says), "{port}: {err}");
        assert_eq!(err.lines().count(), 1, "{port}: {err}");
    }
    drop(slave);
}

#[test]
fn a_log_from_a_fifo_is_read_once() {
    let _children = crate::util::children();
    let dir = fresh_dir("fifo");
    std::fs::create_dir_all(&dir).expect("dir");
    let fifo = dir.join("walk.pnslog");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo");
    assert!(made.success());
    let mut child = station()
        .args(["replay", "--summary"])
        .arg(&fifo)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("replay");
    let bytes = std::fs::read(sample("square-walk.pnslog")).expect("sample");
    let writer = {
        let fifo = fifo.clone();
        std::thread::Builder::new()
            .name("fifo writer".into())
            .spawn(move || {
                // A second open (the old probe-then-open) would wait here for ever.
                if let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(&fifo) {
                    use std::io::Write as _;
                    let _ = f.write_all(&bytes);
                }
            })
            .expect("thread")
    };
    let until = std::time::Instant::now() + std::time::Duration::from_secs(30);
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break Some(s);
        }
        if std::time::Instant::now() > until {
            let _ = child.kill();
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    let o = child.wait_with_output().expect("output");
    assert!(status.is_some(), "replay of a FIFO hung");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    assert!(
        v["wearers"].as_array().is_some_and(|w| !w.is_empty()),
        "{v}"
    );
    writer.join().expect("writer");
}

/// Every number of a RON text, by byte range (not inside strings or comments).
fn numbers_in(text: &str) -> Vec<std::ops::Range<usize>> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let (mut i, mut in_str) = (0, false);
    while i < b.len() {
        let c = b[i];
        if in_str {
            in_str = c != b'"' || b[i - 1] == b'\\';
            i += 1;
            continue;
        }
        if c == b'"' {
            in_str = true;
            i += 1;
        } else if c == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if c.is_ascii_digit()
            && (i == 0 || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_'))
        {
            let start = if i > 0 && b[i - 1] == b'-' { i - 1 } else { i };
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'.' || b[i] == b'_') {
                i += 1;
            }
            if !text[start..i].starts_with("0x") {
                out.push(start..i);
            }
        } else {
            i += 1;
        }
    }
    out
}

fn line_col(text: &str, at: usize) -> (usize, usize) {
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let col = at - before.rfind('\n').map_or(0, |n| n + 1) + 1;
    (line, col)
}

#[test]
fn nan_or_inf_in_any_number_of_a_scenario_or_settings_file_is_named_by_line_and_column() {
    let text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/square-walk.ron"),
    )
    .expect("scenario");
    let numbers = numbers_in(&text);
    assert!(numbers.len() > 20, "{} numbers", numbers.len());
    for r in &numbers {
        for bad in ["NaN", "inf", "1e999"] {
            let broken = format!("{}{bad}{}", &text[..r.start], &text[r.end..]);
            let e = pns_station::sim::scenario::Scenario::from_ron(&broken, "s.ron")
                .expect_err("a non-finite number is refused");
            let (line, col) = line_col(&broken, r.start);
            assert!(
                e.to_string().starts_with(&format!("s.ron:{line}:{col}:")),
                "{bad} at {line}:{col}: {e}"
            );
        }
    }
    // A settings file as the station writes it.
    let dir = fresh_dir("nan-settings");
    let mut s = pns_station::app::Session::new(
        pns_station::app::Feed::None("test".into()),
        dir.join("wearers.ron"),
    );
    s.open_log(&sample("square-walk.pnslog"));
    let c = s.feed.station().expect("station").wearers[&1]
        .config
        .clone();
    s.apply_settings(c);
    let path = dir.join("wearers.ron");
    let saved = std::fs::read_to_string(&path).expect("saved");
    pns_station::config::parse_settings(&saved, &path).expect("the saved file reads back");
    for r in numbers_in(&saved) {
        let broken = format!("{}NaN{}", &saved[..r.start], &saved[r.end..]);
        let e = pns_station::config::parse_settings(&broken, &path).expect_err("NaN refused");
        let (line, col) = line_col(&broken, r.start);
        assert!(e.contains(&format!("wearers.ron:{line}:{col}:")), "{e}");
    }
}

#[test]
fn times_out_of_any_calendar_are_refused_in_a_log_header_a_scenario_and_a_truth_file() {
    // A log header that starts at i64::MAX µs.
    let mut log = std::fs::read(sample("square-walk.pnslog")).expect("log");
    log[12..20].copy_from_slice(&i64::MAX.to_le_bytes());
    assert!(pns_station::record::parse_header(&log).is_err());
    let dir = fresh_dir("times");
    std::fs::create_dir_all(&dir).expect("dir");
    let bad_log = dir.join("far.pnslog");
    std::fs::write(&bad_log, &log).expect("write");
    let o = station()
        .args(["replay", "--summary"])
        .arg(&bad_log)
        .output()
        .expect("run");
    assert_eq!(
        o.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // A scenario and a truth file at the end of time.
    let text = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/square-walk.ron"),
    )
    .expect("scenario");
    let far = text.replacen(
        "Scenario(",
        "Scenario(\n    start_unix_s: 9223372036854775807,",
        1,
    );
    assert!(pns_station::sim::scenario::Scenario::from_ron(&far, "far.ron").is_err());
    let truth = std::fs::read_to_string(sample("square-walk.pnslog.truth.json")).expect("truth");
    let mut v: serde_json::Value = serde_json::from_str(&truth).expect("json");
    v["start_unix_s"] = serde_json::json!(i64::MAX);
    let far_truth = dir.join("far.truth.json");
    std::fs::write(&far_truth, v.to_string()).expect("write");
    assert!(pns_station::sim::truth::Truth::load(&far_truth).is_err());
}

/// A STEP from `node` (relayed by `beacon` when given) on the wire.
fn step_frame(node: u16, beacon: Option<u16>, wire: &mut Vec<u8>) {
    use pns_station::protocol::pns::{Body, Header, Message, NO_HEADING, Packet, Relay, Step};
    let inner = Message {
        header: Header {
            node,
            seq: 1,
            time_ms: 1000,
        },
        body: Body::Step(Step {
            step_total: 1,
            heading1: 900,
            heading2: NO_HEADING,
            north_cm: 0,
            east_cm: 70,
        }),
    };
    let packet = match beacon {
        None => Packet::Message(inner),
        Some(b) => Packet::Relay(Relay {
            header: Header {
                node: b,
                seq: node,
                time_ms: 1000,
            },
            rssi_dbm: -60,
            inner,
        }),
    };
    let mut rf = Vec::new();
    packet.encode(&mut rf);
    pns_station::protocol::xbee::Frame::ZigbeeRx {
        src64: 0x0013_A200_0000_0000 | u64::from(node),
        src16: 0x1000,
        options: 1,
        data: &rf,
    }
    .encode(pns_station::protocol::xbee::ApiMode::Escaped, wire);
}

#[test]
fn a_flood_of_wearer_and_beacon_ids_keeps_the_state_bounded_and_raises_one_alert() {
    use pns_station::model::unknown::{MAX_BEACONS, MAX_UNKNOWN, MAX_WEARERS};
    // No site: the first wearers and beacons heard are followed, up to the caps.
    let mut wire = Vec::new();
    for id in 1..=60_000u16 {
        step_frame(id, None, &mut wire);
    }
    for b in 0..=u16::MAX {
        step_frame(7, Some(b), &mut wire);
    }
    let mut st = pns_station::model::Station::default();
    let mut dec =
        pns_station::protocol::Decoder::new(pns_station::protocol::xbee::ApiMode::Escaped);
    st.ingest(&mut dec, 1_772_409_600.0, &wire);
    assert_eq!(dec.message_stats().accepted_total(), 60_000 + 65_536);
    assert_eq!(st.wearers.len(), MAX_WEARERS);
    assert_eq!(st.beacons.len(), MAX_BEACONS);
    assert_eq!(st.unknown.units.len(), MAX_UNKNOWN);
    assert_eq!(
        st.unknown.more + st.unknown.units.values().map(|u| u.heard).sum::<u64>(),
        (60_000 - MAX_WEARERS as u64) + (65_536 - MAX_BEACONS as u64),
        "every message of a unit not followed is counted"
    );
    let unknown: Vec<_> = st
        .alerts
        .list
        .iter()
        .filter(|a| a.kind == pns_station::model::alerts::AlertKind::UnknownUnits)
        .collect();
    assert_eq!(unknown.len(), 1, "one alert");
    // A site that lists its wearers and beacons follows those only.
    let sc = pns_station::sim::scenario::Scenario::load(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/square-walk.ron"),
    )
    .expect("scenario");
    let mut site = pns_station::sim::scenario::station_for(&sc);
    let (wearers, beacons) = (site.wearers.len(), site.beacons.len());
    let mut dec =
        pns_station::protocol::Decoder::new(pns_station::protocol::xbee::ApiMode::Escaped);
    site.ingest(&mut dec, 1_772_409_600.0, &wire);
    assert_eq!((site.wearers.len(), site.beacons.len()), (wearers, beacons));
    assert!(site.unknown.units.len() == MAX_UNKNOWN && site.unknown.more > 0);
}

fn gzip(bytes: &[u8]) -> Vec<u8> {
    use std::io::Write as _;
    let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::best());
    e.write_all(bytes).expect("gzip");
    e.finish().expect("gzip")
}

#[test]
fn a_gzip_bomb_is_stopped_at_the_cap_and_what_is_not_a_log_at_once() {
    let _children = crate::util::children();
    let dir = fresh_dir("bomb");
    std::fs::create_dir_all(&dir).expect("dir");
    // 64 MB of a log's worth of zeros behind a real header: 64 kB on disk.
    let mut log = std::fs::read(sample("square-walk.pnslog")).expect("log");
    log.resize(64 << 20, 0);
    let bomb = dir.join("bomb.pnslog.gz");
    std::fs::write(&bomb, gzip(&log)).expect("write");
    for args in [vec!["replay", "--summary"], vec!["decode"]] {
        let o = station()
            .args(&args)
            .arg(&bomb)
            .env("PNS_STATION_MAX_INPUT_MB", "8")
            .output()
            .expect("run");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains("more than 8 MB"), "{args:?}: {err}");
    }
    // A real header and nothing after it but zeros: no record to find, refused at the cap
    // all the same (not read to its end).
    let (_, start) = pns_station::record::parse_header(&log).expect("header");
    let mut empty = log[..start].to_vec();
    empty.resize(64 << 20, 0);
    let hollow = dir.join("hollow.pnslog.gz");
    std::fs::write(&hollow, gzip(&empty)).expect("write");
    let o = station()
        .args(["replay", "--summary"])
        .arg(&hollow)
        .env("PNS_STATION_MAX_INPUT_MB", "8")
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("more than 8 MB"), "{err}");
    // Gzipped zeros are not a log: refused after the first bytes, whatever their size.
    let zeros = dir.join("zeros.pnslog.gz");
    std::fs::write(&zeros, gzip(&vec![0u8; 32 << 20])).expect("write");
    let o = station()
        .args(["replay", "--summary"])
        .arg(&zeros)
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("not a pns-station log"), "{err}");
}

#[test]
fn half_a_gzipped_log_yields_the_records_before_the_cut() {
    let _children = crate::util::children();
    let dir = fresh_dir("half-gz");
    std::fs::create_dir_all(&dir).expect("dir");
    let whole = gzip(&std::fs::read(sample("square-walk.pnslog")).expect("log"));
    let half = dir.join("half.pnslog.gz");
    std::fs::write(&half, &whole[..whole.len() / 2]).expect("write");
    let o = station()
        .args(["replay", "--summary"])
        .arg(&half)
        .output()
        .expect("run");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let steps = v["wearers"][0]["steps"].as_u64().unwrap_or(0);
    assert!(steps > 0, "the first half's steps: {v}");
    let o = station().arg("decode").arg(&half).output().expect("run");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        o.stdout.split(|&b| b == b'\n').count() > 10,
        "the first half's messages"
    );
}

#[test]
fn the_report_of_a_flooded_day_keeps_its_chart_a_readable_size() {
    let mut wire = Vec::new();
    for id in 1..=1000u16 {
        step_frame(id, None, &mut wire);
    }
    let mut st = pns_station::model::Station::default();
    let mut dec =
        pns_station::protocol::Decoder::new(pns_station::protocol::xbee::ApiMode::Escaped);
    let t0 = 1_772_409_600.0;
    st.ingest(&mut dec, t0 + 3600.0, &wire);
    let report = pns_station::report::DayReport::of(&st, t0);
    assert_eq!(
        report.wearers.len(),
        pns_station::model::unknown::MAX_WEARERS
    );
    let dir = fresh_dir("flood-report");
    let files = report.write(&dir).expect("report");
    let png = files
        .iter()
        .find(|p| p.extension().is_some_and(|e| e == "png"))
        .expect("a chart");
    let img = image::open(png).expect("png");
    assert!(img.height() <= 8000, "{} px tall", img.height());
}
