//! The day report as a user runs it: `pns-station report` on a simulated day writes a
//! per-wearer CSV, a per-minute CSV that a spreadsheet opens, an alerts CSV and a PNG chart;
//! a day split over two logs gives the same report; bad input gets a clear message; the GUI's
//! Export button writes the same files.

use std::path::{Path, PathBuf};
use std::process::Command;

use pns_station::cli::simulate::simulate_to_log;
use pns_station::record::{Records, parse_header, write_record};
use pns_station::replay::Replay;
use pns_station::sim::scenario::Scenario;
use pns_station::sim::scenario::station_for;
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("pns-report-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("dir");
    d
}

fn report(args: &[&Path], out: &Path) -> (i32, String, String) {
    let _children = crate::util::children();
    let o = Command::new(env!("CARGO_BIN_EXE_pns-station"))
        .arg("report")
        .args(args)
        .arg("--out")
        .arg(out)
        .output()
        .expect("run");
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn alerts_day_log(dir: &Path) -> (PathBuf, Replay) {
    let sc = Scenario::load(&root().join("assets/scenarios/alerts-day.ron")).expect("scenario");
    let (log, _) = simulate_to_log(sc.clone());
    let path = dir.join("alerts-day.pnslog");
    std::fs::write(&path, &log).expect("write");
    let mut r = Replay::from_bytes(log, station_for(&sc)).expect("log");
    r.run_to_end();
    (path, r)
}

#[test]
fn a_days_report_has_its_figures_its_minutes_its_alerts_and_a_chart() {
    let dir = temp("day");
    let (log, replay) = alerts_day_log(&dir);
    let out = dir.join("out");
    let (code, stdout, stderr) = report(&[&log], &out);
    assert_eq!(code, 0, "{stderr}");
    let v: Value = serde_json::from_str(&stdout).expect("one JSON object");
    assert_eq!(v["day"], "2026-03-02");
    assert_eq!(v["alerts"], 5);
    let st = replay.station();
    for w in v["wearers"].as_array().expect("wearers") {
        let id = w["id"].as_u64().expect("id") as u16;
        assert_eq!(w["steps"].as_u64(), Some(st.wearers[&id].total_steps()));
    }

    // Per wearer: a header and one row each, with the same steps.
    let csv = |name: &str| {
        let text = std::fs::read_to_string(out.join(name)).expect("csv");
        text.strip_prefix('\u{feff}')
            .expect("a byte-order mark, so a spreadsheet reads UTF-8")
            .to_owned()
    };
    let wearers = csv("report-2026-03-02-wearers.csv");
    let lines: Vec<&str> = wearers.lines().collect();
    assert!(
        lines[0].starts_with("id,name,steps,distance_m,"),
        "{}",
        lines[0]
    );
    assert_eq!(lines.len(), 5);
    let kim: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(kim[1], "Mrs Kim");
    assert_eq!(
        kim[2].parse::<u64>().ok(),
        Some(st.wearers[&1].total_steps())
    );

    // Per minute: a header and 1440 rows; the cells are the station's minutes.
    let minutes = csv("report-2026-03-02-minutes.csv");
    let rows: Vec<Vec<&str>> = minutes.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 1441);
    assert_eq!(rows[0][0], "time");
    assert_eq!(rows[0][1], "Mrs Kim counts");
    assert!(rows.iter().all(|r| r.len() == 1 + 3 * 4));
    // 10:00 (minute 600): received for everyone (the scenario runs 08:00-16:00).
    let day_min: i64 = 1_772_409_600 / 60;
    let row = &rows[1 + 600];
    assert_eq!(row[0], "2026-03-02T10:00:00+00:00");
    let m = st.wearers[&1].minutes[&(day_min + 600)];
    assert_eq!(row[1].parse::<u32>().ok(), Some(m.counts));
    // 03:00: nothing received, empty cells.
    assert_eq!(rows[1 + 180][1], "");

    let alerts = csv("report-2026-03-02-alerts.csv");
    assert_eq!(alerts.lines().count(), 6, "{alerts}");
    assert!(alerts.contains("Mrs Kim,inactive,"), "{alerts}");
    assert!(
        alerts.contains("beacon East rooms,beacon silent,"),
        "{alerts}"
    );

    // The chart: a row per wearer, walking green and alert red in it, hatching where the log
    // does not reach.
    let png = image::open(out.join("report-2026-03-02.png"))
        .expect("a PNG")
        .to_rgb8();
    assert_eq!(png.dimensions(), (200 + 1440 + 24, 84 + 4 * 160 + 40));
    let has = |c: [u8; 3]| png.pixels().filter(|p| p.0 == c).count();
    assert!(has([0x2e, 0xa0, 0x43]) > 50, "walking bars");
    assert!(has([210, 30, 30]) > 200, "alert marks");
    // Before 08:00 and after 16:00 the log has no record: hatched "not recorded" (every
    // other pixel), not the pink of "nothing received" while the station listened.
    assert!(
        has([236, 236, 236]) > 4 * 900 * 40,
        "not recorded before 08:00 and after 16:00"
    );
    assert!(
        has([250, 228, 228]) < 4 * 100 * 92,
        "not drawn as nothing received"
    );
}

/// A site without a `timezone` keeps the system's: with `TZ=Asia/Seoul` the report's day is
/// the Seoul day, and its minutes are Seoul's wall clock. (The scenario runs 08:00–16:00 UTC,
/// which is 17:00–01:00 in Seoul: the first local day holds 17:00 to midnight.)
#[test]
fn with_tz_seoul_the_reports_day_and_times_are_seouls() {
    let dir = temp("seoul");
    let (log, replay) = alerts_day_log(&dir);
    let text =
        std::fs::read_to_string(root().join("assets/scenarios/alerts-day.ron")).expect("scenario");
    let site = dir.join("site.ron");
    std::fs::write(&site, text.replace("timezone: \"UTC\",", "")).expect("site");
    let out = dir.join("out");
    let _children = crate::util::children();
    let o = Command::new(env!("CARGO_BIN_EXE_pns-station"))
        .arg("report")
        .arg(&log)
        .arg("--site")
        .arg(&site)
        .arg("--out")
        .arg(&out)
        .env("TZ", "Asia/Seoul")
        .output()
        .expect("run");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    let v: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["day"], "2026-03-02");
    assert_eq!(v["timezone"], "Asia/Seoul");
    let minutes = std::fs::read_to_string(out.join("report-2026-03-02-minutes.csv")).expect("csv");
    let rows: Vec<Vec<&str>> = minutes.lines().map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 1441);
    assert_eq!(rows[1][0], "2026-03-02T00:00:00+09:00");
    // 17:30 in Seoul is 08:30 UTC: Mrs Kim's minute then.
    let row = &rows[1 + 17 * 60 + 30];
    assert_eq!(row[0], "2026-03-02T17:30:00+09:00");
    let utc_min: i64 = 1_772_409_600 / 60 + 8 * 60 + 30;
    let m = replay.station().wearers[&1].minutes[&utc_min];
    assert_eq!(row[1].parse::<u32>().ok(), Some(m.counts));
    // 12:00 in Seoul (03:00 UTC): nothing yet.
    assert_eq!(rows[1 + 12 * 60][1], "");
    // Steps only of the local day: those before 15:00 UTC.
    let st = replay.station();
    let kim = &v["wearers"][0];
    assert_eq!(
        kim["steps"].as_u64(),
        Some(st.wearers[&1].steps_between(1_772_377_200.0, 1_772_463_600.0))
    );
}

#[test]
fn a_day_split_over_two_logs_reports_as_one() {
    let dir = temp("split");
    let (log, _) = alerts_day_log(&dir);
    let bytes = std::fs::read(&log).expect("log");
    let (_, start) = parse_header(&bytes).expect("header");
    let records: Vec<_> = Records::new(&bytes, start).collect();
    let half = records.len() / 2;
    let mut a = bytes[..start].to_vec();
    let mut b = bytes[..start].to_vec();
    for (i, r) in records.iter().enumerate() {
        write_record(if i < half { &mut a } else { &mut b }, r.t_us, r.bytes);
    }
    // Given in the wrong order: the report orders them by time.
    let (pa, pb) = (dir.join("a.pnslog"), dir.join("b.pnslog"));
    std::fs::write(&pa, a).expect("write");
    std::fs::write(&pb, b).expect("write");
    let (c1, whole, e1) = report(&[&log], &dir.join("whole"));
    let (c2, split, e2) = report(&[&pb, &pa], &dir.join("split"));
    assert_eq!((c1, c2), (0, 0), "{e1}{e2}");
    let files =
        |s: &str| -> Value { serde_json::from_str::<Value>(s).expect("json")["wearers"].clone() };
    assert_eq!(files(&whole), files(&split));
    for f in ["wearers.csv", "minutes.csv", "alerts.csv"] {
        let name = format!("report-2026-03-02-{f}");
        assert!(
            std::fs::read(dir.join("whole").join(&name)).expect("whole")
                == std::fs::read(dir.join("split").join(&name)).expect("split"),
            "{name} differs"
        );
    }
}

#[test]
fn bad_input_gets_a_clear_message_and_exit_2() {
    let dir = temp("bad");
    let missing = dir.join("nope.pnslog");
    let (code, _, err) = report(&[&missing], &dir);
    assert_eq!(code, 2);
    assert!(err.contains("nope.pnslog"), "{err}");
    let text = dir.join("notes.txt");
    std::fs::write(&text, "not a log").expect("write");
    let (code, _, err) = report(&[&text], &dir);
    assert_eq!(code, 2);
    assert!(err.contains("not a session log"), "{err}");
    let log = root().join("sample-logs/square-walk.pnslog");
    let _children = crate::util::children();
    let o = Command::new(env!("CARGO_BIN_EXE_pns-station"))
        .args(["report", log.to_str().expect("utf-8"), "--day", "March 2nd"])
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("run");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("YYYY-MM-DD"));
}
