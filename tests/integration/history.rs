//! The days kept (`pns-station days`, and the live station's builder): a summary per resident
//! per day, the same as the day report's figures, built once and kept, rebuilt when missing or
//! damaged, and the same whether the command or the station's own builder made it.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn days(logs: &Path, out: &Path) -> serde_json::Value {
    crate::util::station_json(&[
        "days".as_ref(),
        logs.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ])
}

fn resident<'a>(day: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    day["residents"]
        .as_array()
        .expect("residents")
        .iter()
        .find(|r| r["name"] == name)
        .unwrap_or_else(|| panic!("no {name} in {day}"))
}

/// The care-home day's summaries: what the scenario did (Mrs Kim to the bathroom at 03:00,
/// where she falls; up for breakfast at 07:13; Mr Park's twenty minutes in the garden), and
/// each resident's steps and rooms as the day report has them.
#[test]
fn the_care_home_day_is_kept_as_the_day_report_has_it() {
    let _children = crate::util::children();
    let dir = std::env::temp_dir().join(format!("pns-days-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let log = root().join("sample-logs/care-home-day.pnslog.gz");
    let first = days(&log, &dir.join("days"));
    let file = dir.join("days/2026-03-02.json");
    assert_eq!(first["written"][0], file.display().to_string(), "{first}");
    let text = std::fs::read_to_string(&file).expect("day file");
    let day: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(day["date"], "2026-03-02");
    assert_eq!(day["covered_min"], 1440);
    let kim = resident(&day, "Mrs Kim");
    assert_eq!(kim["night_bathroom_visits"], 1, "{kim}");
    assert_eq!(kim["falls"], 1, "{kim}");
    let up = kim["up_s"].as_f64().expect("up");
    let at = |hh: f64, mm: f64| 1_772_409_600.0 + hh * 3600.0 + mm * 60.0;
    assert!((at(7.0, 0.0)..at(7.0, 30.0)).contains(&up), "{kim}");
    let park = resident(&day, "Mr Park");
    let garden = park["rooms"]
        .as_array()
        .expect("rooms")
        .iter()
        .find(|r| r[0] == "Garden")
        .and_then(|r| r[1].as_f64())
        .expect("garden");
    assert!((19.0..25.0).contains(&garden), "{park}");
    assert_eq!(park["night_bathroom_visits"], 0, "{park}");
    // The day report of the same logs says the same steps.
    let report_dir = dir.join("report");
    let report = crate::util::station_json(&[
        "report".as_ref(),
        log.as_os_str(),
        "--out".as_ref(),
        report_dir.as_os_str(),
    ]);
    for w in report["wearers"].as_array().expect("wearers") {
        let name = w["name"].as_str().expect("name");
        assert_eq!(resident(&day, name)["steps"], w["steps"], "{name}");
        assert_eq!(
            resident(&day, name)["distance_m"],
            w["distance_m"],
            "{name}"
        );
    }
    // Again: kept, not written.
    let again = days(&log, &dir.join("days"));
    assert_eq!(
        again["written"].as_array().map(Vec::len),
        Some(0),
        "{again}"
    );
    assert_eq!(again["kept"][0], "2026-03-02", "{again}");
    assert_eq!(std::fs::read_to_string(&file).expect("kept"), text);
    // Damaged: named, with its line, and built again the same.
    std::fs::write(&file, "{\"v\":1,\n\"date\": oops").expect("damage");
    let mended = days(&log, &dir.join("days"));
    let problem = mended["problems"][0].as_str().expect("problem");
    assert!(problem.contains("2026-03-02.json: line 2"), "{problem}");
    assert_eq!(std::fs::read_to_string(&file).expect("rebuilt"), text);
    // Missing: built again the same.
    std::fs::remove_file(&file).expect("remove");
    days(&log, &dir.join("days"));
    assert_eq!(std::fs::read_to_string(&file).expect("rebuilt"), text);
    // The live station's builder, on a folder of its logs, writes the very same file.
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).expect("logs");
    let bytes = pns_station::files::read_maybe_gz(&log).expect("log");
    std::fs::write(logs.join("pns-20260302-000000.000.pnslog"), bytes).expect("copy");
    let built = pns_station::station::days::build_days(
        &logs,
        &dir.join("no-site.ron"),
        &dir.join("wearers.ron"),
        (0.0, at(48.0, 0.0)),
    )
    .expect("built");
    assert_eq!(built.written.len(), 1, "{built:?}");
    assert_eq!(
        std::fs::read_to_string(logs.join("days/2026-03-02.json")).expect("live"),
        text
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A live station (its core on its own thread, no window drawn) on a serial port, whose logs
/// folder holds a day that is over: the core builds that day's summaries beside its logs, on
/// its own, the same as `pns-station days` builds them from the same log and site.
#[test]
fn a_live_station_keeps_the_days_its_logs_hold() {
    use pns_station::app::Feed;
    let _children = crate::util::children();
    let dir = std::env::temp_dir().join(format!("pns-days-live-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let station = dir.join("station");
    let logs = station.join("logs");
    std::fs::create_dir_all(&logs).expect("dirs");
    // The station's site is the care home's (its floor plan found where it is).
    let site = std::fs::read_to_string(root().join("assets/scenarios/care-home-day.ron"))
        .expect("scenario")
        .replace(
            "floorplans/care-home.png",
            &root()
                .join("assets/floorplans/care-home.png")
                .display()
                .to_string(),
        );
    std::fs::write(station.join("site.ron"), &site).expect("site");
    let log = root().join("sample-logs/care-home-day.pnslog.gz");
    let bytes = pns_station::files::read_maybe_gz(&log).expect("log");
    std::fs::write(logs.join("pns-20260302-000000.000.pnslog"), bytes).expect("copy");
    let mut app = pns_station::ui::App::new(
        pns_station::ui::Persisted::default(),
        Feed::None("test".into()),
        station.join("wearers.ron"),
    );
    let mut sim =
        pns_station::sim::network::Simulation::new(crate::util::scenario("care-home-day"));
    sim.run_until(10.0);
    let node = pns_station::sim::pty::PtyNode::open(sim).expect("pty");
    {
        let mut core = app.core.lock();
        let wake = core.waker().as_fn();
        let refused = core.session.connect_serial(
            &node.path(),
            115_200,
            pns_station::protocol::xbee::ApiMode::Escaped,
            wake,
        );
        assert!(refused.is_none(), "{refused:?}");
    }
    app.start_core(|| {}).expect("core thread");
    let until = std::time::Instant::now() + std::time::Duration::from_mins(2);
    let built = loop {
        if let Some(last) = app.core.lock().daily.last.clone() {
            break last;
        }
        assert!(std::time::Instant::now() < until, "no days built");
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let built = built.expect("built");
    assert_eq!(built.written.len(), 1, "{built:?}");
    let live = std::fs::read_to_string(logs.join("days/2026-03-02.json")).expect("live");
    // The command on the same log with the same site.
    let copy = dir.join("copy");
    std::fs::create_dir_all(&copy).expect("copy dir");
    std::fs::write(
        copy.join("care-home-day.pnslog"),
        pns_station::files::read_maybe_gz(&log).expect("log"),
    )
    .expect("copy");
    std::fs::write(copy.join("care-home-day.pnslog.site.ron"), &site).expect("site");
    days(&copy.join("care-home-day.pnslog"), &dir.join("days"));
    assert_eq!(
        std::fs::read_to_string(dir.join("days/2026-03-02.json")).expect("command"),
        live
    );
    drop(app);
    drop(node);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A resident's change is a "changed" alert: listed at once and over (a note, not a
/// condition), needing an acknowledgement like any other, listed once for the same words, and
/// two changes of one resident on one day are two alerts.
#[test]
fn a_change_from_the_usual_is_a_gentle_alert_listed_once() {
    use pns_station::model::alerts::{AlertKind, Alerts};
    let mut alerts = Alerts::default();
    let end = 1_772_582_400.0;
    alerts.changed(
        2,
        end,
        "2026-03-20 — fewer steps: 900 steps (3-day mean), usually 1325".into(),
    );
    alerts.changed(
        2,
        end,
        "2026-03-20 — fewer steps: 900 steps (3-day mean), usually 1325".into(),
    );
    alerts.changed(
        2,
        end,
        "2026-03-20 — up later: 07:53 (3-day mean), usually 07:17".into(),
    );
    let listed: Vec<_> = alerts
        .all()
        .filter(|a| a.kind == AlertKind::Changed)
        .collect();
    assert_eq!(listed.len(), 2, "{listed:?}");
    assert_ne!(listed[0].key(), listed[1].key());
    assert!(
        listed
            .iter()
            .all(|a| a.cleared_s.is_some() && a.needs_attention())
    );
    assert!(!AlertKind::Changed.urgent());
    assert_eq!(alerts.unacknowledged().count(), 2);
}

/// The live station's builder at midnight: during the day it builds nothing of it (the day is
/// not over), and the first look after midnight builds it; later looks that day build nothing
/// again. The station's clock is given (a day's midnight cannot be waited for in a test).
#[test]
fn a_live_station_builds_the_day_once_its_midnight_has_passed() {
    use pns_station::app::Feed;
    let _children = crate::util::children();
    let dir = std::env::temp_dir().join(format!("pns-days-midnight-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let station = dir.join("station");
    let logs = station.join("logs");
    std::fs::create_dir_all(&logs).expect("dirs");
    let log = root().join("sample-logs/square-walk.pnslog");
    std::fs::copy(&log, logs.join("pns-20260302-000000.000.pnslog")).expect("copy");
    std::fs::copy(
        root().join("sample-logs/square-walk.pnslog.site.ron"),
        logs.join("pns-20260302-000000.000.pnslog.site.ron"),
    )
    .expect("copy");
    let app = pns_station::ui::App::new(
        pns_station::ui::Persisted::default(),
        Feed::None("test".into()),
        station.join("wearers.ron"),
    );
    let mut sim = pns_station::sim::network::Simulation::new(crate::util::scenario("square-walk"));
    sim.run_until(1.0);
    let node = pns_station::sim::pty::PtyNode::open(sim).expect("pty");
    let mut core = app.core.lock();
    let wake = core.waker().as_fn();
    let refused = core.session.connect_serial(
        &node.path(),
        115_200,
        pns_station::protocol::xbee::ApiMode::Escaped,
        wake,
    );
    assert!(refused.is_none(), "{refused:?}");
    // The station's clock: 2026-03-02 (UTC, the site's zone) at noon, then past midnight.
    let noon = 1_772_409_600.0 + 12.0 * 3600.0;
    let look = |core: &mut pns_station::station::Core, t: f64| {
        let pns_station::station::Core { daily, session, .. } = core;
        daily.tick_at(session, t);
        let until = std::time::Instant::now() + std::time::Duration::from_mins(2);
        while daily.building() {
            assert!(std::time::Instant::now() < until, "the build never ended");
            std::thread::sleep(std::time::Duration::from_millis(20));
            daily.tick_at(session, t);
        }
        daily.last.clone().expect("a build").expect("built")
    };
    let day = logs.join("days/2026-03-02.json");
    let at_noon = look(&mut core, noon);
    assert!(at_noon.written.is_empty(), "{at_noon:?}");
    assert!(!day.exists());
    let after = look(&mut core, noon + 12.0 * 3600.0 + 5.0);
    assert_eq!(after.written, vec![day.clone()], "{after:?}");
    let kept = std::fs::read_to_string(&day).expect("the day");
    assert!(kept.contains("\"date\": \"2026-03-02\"") || kept.contains("\"date\":\"2026-03-02\""));
    // Later that day: no second build (the last one stands).
    let pns_station::station::Core { daily, session, .. } = &mut *core;
    daily.tick_at(session, noon + 13.0 * 3600.0);
    assert!(!daily.building());
    drop(core);
    drop(node);
    let _ = std::fs::remove_dir_all(&dir);
}
