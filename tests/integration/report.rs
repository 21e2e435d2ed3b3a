//! The day report as a user runs it: `pns-station report` on a simulated day writes a
//! per-wearer CSV, a per-minute CSV that a spreadsheet opens, an alerts CSV and a PNG chart;
//! a day split over two logs gives the same report; bad input gets a clear message; the GUI's
//! Export button writes the same files.

use std::path::{Path, PathBuf};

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
    let o = crate::util::station_command()
        .arg("report")
        .args(args)
        .arg("--out")
        .arg(out)
        // No wearers' settings of this machine's user.
        .env("XDG_CONFIG_HOME", out.join("config"))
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
    let o = crate::util::station_command()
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
    assert!(err.contains("not a pns-station log"), "{err}");
    let log = root().join("sample-logs/square-walk.pnslog");
    let _children = crate::util::children();
    let o = crate::util::station_command()
        .args(["report", log.to_str().expect("utf-8"), "--day", "March 2nd"])
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("run");
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("YYYY-MM-DD"));
}

/// `report` on the command line and *Export day report* in the window are one function on
/// one session: with the site beside the log (a room renamed in it), a wearer's stride saved
/// by the caregiver, an alert acknowledged live and another in an earlier review, and the
/// zone alerts from the corrected tracks, they write the same files, byte for byte.
#[test]
fn the_command_line_report_is_the_windows_export_byte_for_byte() {
    let dir = temp("same");
    let logs = dir.join("logs");
    let station = dir.join("station");
    std::fs::create_dir_all(&logs).expect("logs");
    let log = logs.join("care-home-day.pnslog.gz");
    std::fs::copy(root().join("sample-logs/care-home-day.pnslog.gz"), &log).expect("log");
    let site = std::fs::read_to_string(root().join("assets/scenarios/care-home-day.ron"))
        .expect("site")
        .replace("Room(name: \"Lounge\"", "Room(name: \"Day room\"");
    std::fs::write(pns_station::app::site_path(&log), site).expect("site beside");
    // The caregiver's stride for Mrs Kim (the site says 0.6 m).
    let replay = pns_station::app::open_log(&log, None).expect("replay");
    let mut kim = replay.station().wearers[&1].config.clone();
    kim.stride_m = 0.75;
    let mut settings = pns_station::config::WearerSettings::load(station.join("wearers.ron"));
    settings.set(kim).expect("settings saved");
    // Two alerts of the day: one acknowledged live (the journal beside the log), one in an
    // earlier review (the station's replay journal, as the window writes it).
    let mut end = pns_station::app::open_log(&log, None).expect("replay");
    end.run_to_end();
    let alerts: Vec<_> = end.station().alerts.all().cloned().collect();
    assert!(alerts.len() >= 2, "{alerts:?}");
    let ack = |a: &pns_station::model::alerts::Alert| {
        pns_station::record::journal::JournalEntry::of(
            a,
            pns_station::record::journal::JournalEvent::Acknowledged,
            a.raised_s + 90.0,
        )
    };
    let mut live = pns_station::record::journal::Journal::open_file(
        &logs.join(pns_station::record::journal::FILE_NAME),
    )
    .expect("journal");
    live.append(&ack(&alerts[0])).expect("ack");
    let header = &end.header;
    let review = station.join("replays").join(format!(
        "replay-{}-{:08x}.jsonl",
        header.start_unix_us,
        pns_station::protocol::pns::crc32(header.source.as_bytes())
    ));
    std::fs::create_dir_all(review.parent().expect("dir")).expect("replays");
    pns_station::record::journal::Journal::open_file(&review)
        .expect("review journal")
        .append(&ack(&alerts[1]))
        .expect("ack");

    let cli = dir.join("cli");
    let o = {
        let _children = crate::util::children();
        crate::util::station_command()
            .arg("report")
            .arg(&log)
            .arg("--settings")
            .arg(station.join("wearers.ron"))
            .arg("--out")
            .arg(&cli)
            .env("XDG_CONFIG_HOME", dir.join("no-config"))
            .output()
            .expect("report")
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let gui = dir.join("gui");
    let mut h = crate::gui::harness_in(&station);
    crate::gui::open_log_at(&mut h, &log);
    for _ in 0..2000 {
        if h.state_mut().session().tracks_caught_up() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    assert!(
        h.state_mut().session().tracks_caught_up(),
        "the tracks never caught up"
    );
    crate::gui::export_into(&mut h, &gui);

    let names = |d: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .expect("report folder")
            .filter_map(|e| e.ok()?.file_name().into_string().ok())
            .filter(|n| n.starts_with("report-"))
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(&cli), names(&gui));
    // Six, and the falls of the day (Mrs Kim in the bathroom at 03:00).
    assert_eq!(names(&cli).len(), 7, "{:?}", names(&cli));
    for n in names(&cli) {
        assert!(
            std::fs::read(cli.join(&n)).expect("cli") == std::fs::read(gui.join(&n)).expect("gui"),
            "{n} differs between the command line and the window"
        );
    }
    // And they are of what was set up: the site beside, the stride, both acknowledgements.
    let rooms = std::fs::read_to_string(cli.join("report-2026-03-02-rooms.csv")).expect("rooms");
    assert!(
        rooms.contains("Day room") && !rooms.contains("Lounge"),
        "{rooms}"
    );
    let wearers =
        std::fs::read_to_string(cli.join("report-2026-03-02-wearers.csv")).expect("wearers");
    let kim_row = wearers
        .lines()
        .find(|l| l.contains("Mrs Kim"))
        .expect("Mrs Kim");
    let field = |row: &str, i: usize| -> f64 {
        row.split(',')
            .nth(i)
            .and_then(|v| v.parse().ok())
            .expect("number")
    };
    let header_row = wearers.lines().next().expect("header");
    let col = |name: &str| {
        header_row
            .split(',')
            .position(|h| h.contains(name))
            .unwrap_or_else(|| panic!("no {name} in {header_row}"))
    };
    let (steps, metres) = (
        field(kim_row, col("steps")),
        field(kim_row, col("distance")),
    );
    assert!(
        (metres - steps * 0.75).abs() < 0.1 * steps.max(1.0),
        "Mrs Kim walked {metres} m in {steps} steps: not the caregiver's 0.75 m stride"
    );
    let alerts_csv =
        std::fs::read_to_string(cli.join("report-2026-03-02-alerts.csv")).expect("alerts");
    let acked = alerts_csv
        .lines()
        .skip(1)
        .filter(|l| {
            l.split(',')
                .nth(col_of(&alerts_csv, "acknowledged"))
                .is_some_and(|v| !v.is_empty())
        })
        .count();
    assert!(acked >= 2, "{alerts_csv}");
}

/// The column of a CSV's header row whose name contains `name`.
fn col_of(csv: &str, name: &str) -> usize {
    let header = csv.lines().next().unwrap_or_default();
    header
        .split(',')
        .position(|h| h.contains(name))
        .unwrap_or_else(|| panic!("no {name} in {header}"))
}

/// A day split over two logs with the station off between them: the hours between are not
/// recorded (not "nothing received"), in the report of the folder.
#[test]
fn the_hours_between_two_logs_of_a_day_are_not_recorded() {
    let dir = temp("gap");
    let one = std::fs::read(root().join("sample-logs/square-walk.pnslog")).expect("log");
    let (header, start) = parse_header(&one).expect("header");
    for (k, shift_h) in [(0, 0i64), (1, 3)] {
        let mut h = header.clone();
        h.start_unix_us += shift_h * 3_600_000_000;
        let mut log = h.to_bytes();
        for r in Records::new(&one, start) {
            write_record(&mut log, r.t_us, r.bytes);
        }
        std::fs::write(dir.join(format!("part-{k}.pnslog")), log).expect("write");
    }
    let l = pns_station::app::Log::open(&dir).expect("the folder");
    let mut s = pns_station::app::Session::new(
        pns_station::app::Feed::Log(Box::new(l)),
        dir.join("station/wearers.ron"),
    );
    let report = s.day_report().expect("a report");
    let t0 = header.start_unix_us as f64 / 1e6;
    assert!(report.recorded(t0 + 60.0));
    assert!(!report.recorded(t0 + 3600.0), "the gap is not recorded");
    assert!(report.recorded(t0 + 3.0 * 3600.0 + 60.0));
    assert!(!report.recorded(t0 + 5.0 * 3600.0));
}
