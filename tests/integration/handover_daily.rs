//! The handover from the recorder's daily logs: the recorder starts a log at UTC midnight,
//! so a night's evening is in yesterday's log, and at a site east of UTC a local day's first
//! hours too. A daily log opened alone (the morning's) takes them from the folder's other
//! logs, through the command and in the window alike.

use std::path::{Path, PathBuf};

use egui_kittest::kittest::Queryable as _;

use super::handover::{NOT_RECORDED_MIN, night_from_23, shown, temp};

/// The night of [`night_from_23`] at a site in `timezone`, simulated into daily logs in
/// `dir/logs`: the two logs, in time order.
fn daily_logs(dir: &Path, timezone: &str) -> Vec<PathBuf> {
    let text = night_from_23().replace(r#"timezone: "UTC""#, &format!("timezone: {timezone:?}"));
    assert!(text.contains(timezone), "the scenario names its zone");
    let scenario = dir.join("night.ron");
    std::fs::write(&scenario, &text).expect("scenario");
    let logs = dir.join("logs");
    pns_station::cli::simulate::to_dir(
        pns_station::sim::scenario::Scenario::load(&scenario).expect("scenario"),
        &logs,
    )
    .expect("daily logs");
    let mut daily: Vec<_> = std::fs::read_dir(&logs)
        .expect("logs")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "pnslog"))
        .collect();
    daily.sort();
    assert_eq!(daily.len(), 2, "{daily:?}");
    daily
}

/// `pns-station handover` of the morning's log alone.
fn handover_of(dir: &Path, log: &Path) -> serde_json::Value {
    crate::util::station_json(&[
        "handover".as_ref(),
        log.as_os_str(),
        "--out".as_ref(),
        dir.join("out").as_os_str(),
    ])
}

/// A daily log opened alone (the morning's): the evening before is taken from the folder's
/// log of the day before, as the recorder wrote them, so the night is recorded whole.
#[test]
fn a_daily_log_opened_alone_takes_the_evening_from_the_log_before() {
    let _children = crate::util::children();
    let dir = temp("daily");
    let daily = daily_logs(&dir, "UTC");
    let v = handover_of(&dir, &daily[1]);
    assert_eq!(v["date"], "2026-03-01", "{v}");
    // Only 22:00–23:00 and 05:00–07:00 not recorded: 23:00–00:00 is in the evening's log.
    assert_eq!(
        v["not_recorded_min"].as_f64(),
        Some(NOT_RECORDED_MIN),
        "{v}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The same night at a site an hour east of UTC (Berlin, 00:00–06:00 local): the morning's
/// daily log begins at 01:00 local, the local day's first hour is in the log before; opened
/// alone, that hour is taken from there, and only 22:00–00:00 and 06:00–07:00 are not
/// recorded (240 minutes, without it).
#[test]
fn a_daily_log_east_of_utc_takes_its_days_first_hour_from_the_log_before() {
    let _children = crate::util::children();
    let dir = temp("daily-east");
    let daily = daily_logs(&dir, "Europe/Berlin");
    let v = handover_of(&dir, &daily[1]);
    assert_eq!(v["date"], "2026-03-01", "{v}");
    assert_eq!(v["not_recorded_min"].as_f64(), Some(180.0), "{v}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The window, of that Berlin morning's log opened alone: the day shown is held from 01:00
/// only, so its first hour is taken from the log before too.
#[test]
fn the_window_takes_the_days_first_hour_from_the_log_before_east_of_utc() {
    let _children = crate::util::children();
    let dir = temp("daily-east-window");
    let daily = daily_logs(&dir, "Europe/Berlin");
    let mut h = crate::gui::harness_in(&dir.join("station"));
    crate::gui::open_log_at(&mut h, &daily[1]);
    crate::gui::tracks_caught_up(&mut h);
    h.get_by_label("Shift handover…").click();
    shown(&mut h, "Shift of 2026-03-01, 22:00 to 07:00 on 2026-03-02");
    shown(&mut h, "Not recorded: 180 min");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Alerts acknowledged while reviewing that Berlin morning are handed over acknowledged: the
/// day shown, replayed again with the log before, keeps what the review said of its alerts.
#[test]
fn alerts_acknowledged_in_review_stay_acknowledged_when_the_day_is_replayed_again() {
    let _children = crate::util::children();
    let dir = temp("daily-east-acks");
    let daily = daily_logs(&dir, "Europe/Berlin");
    let mut h = crate::gui::harness_in(&dir.join("station"));
    crate::gui::open_log_at(&mut h, &daily[1]);
    h.state_mut().session().seek(f64::INFINITY);
    crate::gui::tracks_caught_up(&mut h);
    h.run_steps(3);
    h.get_by_label_contains("Alerts:").click();
    h.run_steps(3);
    h.get_by_label("Acknowledge all").click();
    h.run_steps(3);
    h.get_by_label("Shift handover…").click();
    shown(&mut h, "Not recorded: 180 min");
    h.run_steps(2);
    assert!(
        h.query_all_by_label_contains("acknowledged at").count() > 0,
        "the alerts' answers are handed over"
    );
    assert_eq!(
        h.query_all_by_label_contains("NOT acknowledged").count(),
        0,
        "an alert acknowledged in review is handed over as not"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
