//! The shift handover (`pns-station handover`, the day report's export, the *Shift handover*
//! window): the care-home day's night — 김영희 (the scenario's Mrs Kim) to the bathroom at
//! 03:00, where she falls, acknowledged by Nurse Ada in the journal beside the log — as a
//! page a browser prints, read back as text: the names as written (Korean, and one with `<`
//! and `&`), who acknowledged the fall and how fast, the bathroom visits the day summary
//! counts.

use std::path::{Path, PathBuf};

use egui_kittest::kittest::Queryable as _;
use pns_station::model::alerts::{Alert, AlertKind, FallCause};
use pns_station::record::journal::{FILE_NAME, Journal, JournalEntry, JournalEvent};

const KIM: &str = "김영희";
const PARK: &str = "Mr <Park> & Sons";

pub(crate) fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A folder with the care-home day's log, its site beside it (the residents renamed), and the
/// journal saying Nurse Ada acknowledged the fall, `answer_s` after it, as a near-miss.
/// Returns the log and the fall.
fn night_log(dir: &Path, answer_s: f64) -> (PathBuf, Alert) {
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).expect("logs");
    let log = logs.join("care-home-day.pnslog.gz");
    std::fs::copy(root().join("sample-logs/care-home-day.pnslog.gz"), &log).expect("log");
    let site = std::fs::read_to_string(root().join("assets/scenarios/care-home-day.ron"))
        .expect("site")
        .replace("\"Mrs Kim\"", &format!("{KIM:?}"))
        .replace("\"Mr Park\"", &format!("{PARK:?}"))
        .replace(
            "floorplans/care-home.png",
            &root()
                .join("assets/floorplans/care-home.png")
                .display()
                .to_string(),
        );
    std::fs::write(pns_station::app::site_path(&log), site).expect("site beside");
    let mut replay = pns_station::app::open_log(&log, None).expect("replay");
    replay.run_to_end();
    let fall = replay
        .station()
        .alerts
        .all()
        .find(|a| a.kind == AlertKind::Fall)
        .cloned()
        .expect("the fall");
    let mut answered = fall.clone();
    let f = answered.fall.as_mut().expect("fall facts");
    f.by = "Nurse Ada".into();
    f.cause = Some(FallCause::NearMiss);
    Journal::open_file(&logs.join(FILE_NAME))
        .expect("journal")
        .append(&JournalEntry::of(
            &answered,
            JournalEvent::Acknowledged,
            fall.raised_s + answer_s,
        ))
        .expect("ack");
    (log, fall)
}

pub(crate) fn temp(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pns-handover-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    dir
}

fn resident<'a>(v: &'a serde_json::Value, key: &str, name: &str) -> &'a serde_json::Value {
    v[key]
        .as_array()
        .expect("residents")
        .iter()
        .find(|r| r["name"] == name)
        .unwrap_or_else(|| panic!("no {name} in {v}"))
}

#[test]
fn the_handover_page_names_who_answered_the_fall_and_counts_the_days_visits() {
    let _children = crate::util::children();
    let dir = temp("cli");
    let answer_s = 200.0;
    let (log, fall) = night_log(&dir, answer_s);
    let zone = pns_station::days::Zone::utc();
    let out = dir.join("out");
    let v = crate::util::station_json(&[
        "handover".as_ref(),
        log.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
        "--days".as_ref(),
        dir.join("no-days").as_os_str(),
    ]);
    // The latest night the log holds whole: the one ending on its day's morning.
    assert_eq!(v["date"], "2026-03-01", "{v}");
    assert_eq!(v["shift"], "22:00-07:00", "{v}");
    let file = out.join("handover-2026-03-01.html");
    assert_eq!(v["file"], file.display().to_string(), "{v}");
    let page = std::fs::read_to_string(&file).expect("page");
    let text = pns_station::handover::html::visible_text(&page);
    // The names as written: Korean as is, the other escaped in the page and read back whole.
    assert!(text.contains(KIM) && text.contains(PARK), "{text}");
    assert!(page.contains("Mr &lt;Park&gt; &amp; Sons") && !page.contains("<Park>"));
    assert!(page.contains("<meta charset=\"utf-8\">") && page.contains("size: A4"));
    // The fall: when, where, who answered and after how long, what it was.
    let answer = format!(
        "fall at {} in Bathroom — acknowledged by Nurse Ada at {}, after {} min: near-miss",
        zone.hm(fall.raised_s),
        zone.hm(fall.raised_s + answer_s),
        (answer_s / 60.0).round()
    );
    assert!(text.contains(&answer), "no {answer:?} in {text}");
    let kim = resident(&v, "residents", KIM);
    // A near-miss, as the page counts it: beside the falls, not among them.
    assert_eq!(
        (&kim["falls"], &kim["near_misses"], &kim["false_alarms"]),
        (
            &serde_json::json!(0),
            &serde_json::json!(1),
            &serde_json::json!(0)
        ),
        "{kim}"
    );
    // The log starts at midnight: the two hours before it were not recorded.
    let log_start = zone.parse_day("2026-03-02").expect("day");
    let from = zone.parse_day("2026-03-01").expect("day") + 22.0 * 3600.0;
    assert_eq!(
        v["not_recorded_min"].as_f64(),
        Some(((log_start - from) / 60.0).round()),
        "{v}"
    );
    assert!(
        text.contains("still learning (0 of 14 days kept)"),
        "{text}"
    );

    // The day summary of the same log counts the same night-time bathroom visits (the
    // scenario has none after 22:00, so the day's night visits are this shift's).
    let days = dir.join("days");
    crate::util::station_json(&[
        "days".as_ref(),
        log.as_os_str(),
        "--out".as_ref(),
        days.as_os_str(),
    ]);
    let day: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(days.join("2026-03-02.json")).expect("day file"),
    )
    .expect("JSON");
    let summary = resident(&day, "residents", KIM);
    let visits = summary["night_bathroom_visits"].as_u64().expect("visits");
    assert!(visits >= 1, "{summary}");
    assert_eq!(
        kim["bathroom_visits"].as_u64(),
        Some(visits),
        "{kim} {summary}"
    );
    assert!(
        text.contains(&format!("Bathroom visits: {visits} — ")),
        "{text}"
    );
    // The days kept count the fall alerts raised; the handover, what they were found to be.
    let found = ["falls", "near_misses", "false_alarms"]
        .iter()
        .map(|k| kim[*k].as_u64().expect("a count"))
        .sum::<u64>();
    assert_eq!(summary["falls"].as_u64(), Some(found), "{kim} {summary}");

    // The day report writes the same page beside its files.
    let report = dir.join("report");
    let r = crate::util::station_json(&[
        "report".as_ref(),
        log.as_os_str(),
        "--out".as_ref(),
        report.as_os_str(),
    ]);
    let beside = report.join("handover-2026-03-01.html");
    assert!(
        r["files"]
            .as_array()
            .expect("files")
            .iter()
            .any(|f| f.as_str() == Some(beside.to_str().expect("utf-8"))),
        "{r}"
    );
    // The days kept are beside the log in neither run: the same page.
    assert_eq!(std::fs::read_to_string(&beside).expect("beside"), page);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Any alert acknowledged by a caregiver who gave their name is handed over with it: the
/// day shift's first inactivity, acknowledged by Nurse Ben two minutes on.
#[test]
fn an_alert_acknowledged_by_name_is_handed_over_with_the_name() {
    let _children = crate::util::children();
    let dir = temp("by-name");
    let (log, _) = night_log(&dir, 200.0);
    let mut replay = pns_station::app::open_log(&log, None).expect("replay");
    replay.run_to_end();
    let zone = pns_station::days::Zone::utc();
    let day = zone.parse_day("2026-03-02").expect("day");
    let mut inactive = replay
        .station()
        .alerts
        .all()
        .filter(|a| a.kind == AlertKind::Inactivity && a.raised_s > day + 7.0 * 3600.0)
        .min_by(|a, b| a.raised_s.total_cmp(&b.raised_s))
        .cloned()
        .expect("an inactivity in the day shift");
    inactive.acked_by = "Nurse Ben".into();
    let entry = JournalEntry::of(
        &inactive,
        JournalEvent::Acknowledged,
        inactive.raised_s + 120.0,
    );
    assert_eq!(entry.detail, "by Nurse Ben");
    let journal = log.parent().expect("folder").join(FILE_NAME);
    Journal::open_file(&journal)
        .expect("journal")
        .append(&entry)
        .expect("ack");
    // Read back: who, for this alert and for the fall (whose line says what it was too).
    let acks = pns_station::record::journal::acknowledgements(&pns_station::record::journal::read(
        &journal,
    ));
    assert!(
        acks.iter()
            .any(|a| a.1 == inactive.key() && a.2 == "Nurse Ben"),
        "{acks:?}"
    );
    assert!(
        acks.iter()
            .any(|a| a.1.kind == AlertKind::Fall && a.2 == "Nurse Ada"),
        "{acks:?}"
    );
    let out = dir.join("out");
    crate::util::station_json(&[
        "handover".as_ref(),
        log.as_os_str(),
        "--shift".as_ref(),
        "07:00-22:00".as_ref(),
        "--date".as_ref(),
        "2026-03-02".as_ref(),
        "--out".as_ref(),
        out.as_os_str(),
        "--days".as_ref(),
        dir.join("no-days").as_os_str(),
    ]);
    let page = std::fs::read_to_string(out.join("handover-2026-03-02.html")).expect("page");
    let text = pns_station::handover::html::visible_text(&page);
    let answer = format!(
        "inactive at {} ({}) — acknowledged by Nurse Ben at {}, after 2 min",
        zone.hm(inactive.raised_s),
        inactive.detail,
        zone.hm(inactive.raised_s + 120.0)
    );
    assert!(text.contains(&answer), "no {answer:?} in {text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_bad_shift_or_date_gets_a_clear_message_and_exit_2() {
    let _children = crate::util::children();
    let log = root().join("sample-logs/square-walk.pnslog");
    for (args, says) in [
        (vec!["--shift", "25:00-07:00"], "HH:MM-HH:MM"),
        (vec!["--shift", "07:00-07:00"], "must differ"),
        (vec!["--date", "2026-13-01"], "--date"),
        (
            vec!["--date", "1999-01-01"],
            "the logs hold nothing of the shift",
        ),
    ] {
        let o = crate::util::station_command()
            .arg("handover")
            .arg(&log)
            .args(&args)
            .arg("--out")
            .arg(std::env::temp_dir().join("pns-handover-never"))
            .output()
            .expect("runs");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
    }
}

/// Frames until the window shows `text` (the handover is worked out off the window's thread).
pub(crate) fn shown(h: &mut egui_kittest::Harness<'static, pns_station::ui::App>, text: &str) {
    use egui_kittest::kittest::Queryable as _;
    for _ in 0..3000 {
        h.run_steps(1);
        if h.query_by_label_contains(text).is_some() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    panic!("the window never showed {text:?}");
}

/// The window: *Shift handover…* opens last night's handover of the replayed day, the site
/// on top and each resident's lines (the Korean name as written), another shift typed is
/// worked out again, and *Save as HTML* writes the page the command writes.
#[test]
fn the_window_shows_last_nights_handover_and_saves_it() {
    let dir = temp("gui");
    let (log, fall) = night_log(&dir, 200.0);
    let station = dir.join("station");
    let mut h = crate::gui::harness_in(&station);
    crate::gui::open_log_at(&mut h, &log);
    assert!(crate::gui::tracks_caught_up(&mut h), "no tracks");
    h.get_by_label("Shift handover…").click();
    // Worked out on a thread of its own: the window says so meanwhile.
    shown(&mut h, "Shift of 2026-03-01, 22:00 to 07:00 on 2026-03-02");
    h.run_steps(4);
    let zone = pns_station::days::Zone::utc();
    // She was found to have had a near-miss: not counted among the falls, said beside them.
    h.get_by_label_contains(&format!("Falls: none · near-misses: 1 — {KIM} at"));
    let answer = format!(
        "fall at {} in Bathroom — acknowledged by Nurse Ada",
        zone.hm(fall.raised_s)
    );
    h.get_by_label_contains(&answer);
    h.get_by_label_contains("Bathroom visits: 1 — ");
    // Saved as the command saves it.
    let saved = dir.join("saved");
    h.get_by_label("Handover folder").focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Handover folder")
        .type_text(saved.to_str().expect("utf-8"));
    h.run_steps(2);
    h.get_by_label("Save as HTML").click();
    h.run_steps(3);
    let page = std::fs::read_to_string(saved.join("handover-2026-03-01.html")).expect("saved");
    let text = pns_station::handover::html::visible_text(&page);
    assert!(text.contains(KIM) && text.contains(&answer), "{text}");
    h.get_by_label_contains("Saved as");
    // Another shift: the small hours only.
    h.get_by_label("until").focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("until").type_text("02:00");
    h.run_steps(2);
    // Not shown yet: the window says the page below is of the other hours, and saves none.
    h.get_by_label_contains("press Show handover for 22:00-02:00");
    std::fs::remove_file(saved.join("handover-2026-03-01.html")).expect("remove");
    h.get_by_label("Save as HTML").click();
    h.run_steps(3);
    assert!(
        !saved.join("handover-2026-03-01.html").exists(),
        "the night's page saved for other hours"
    );
    // Half typed: which box, and how.
    h.get_by_label("until").focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("until").type_text("2");
    h.run_steps(2);
    h.get_by_label_contains("until: \"2\" is not a time of day");
    h.get_by_label("until").focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("until").type_text("02:00");
    h.run_steps(2);
    h.get_by_label("Show handover").click();
    shown(&mut h, "22:00 to 02:00 on 2026-03-02 (4 h");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The zones night begun at 23:00 (2026-03-01, UTC) and six hours long, its floor plan found.
pub(crate) fn night_from_23() -> String {
    std::fs::read_to_string(root().join("assets/scenarios/zones-night.ron"))
        .expect("scenario")
        .replace(
            "start_unix_s: 1772409600",
            &format!("start_unix_s: {NIGHT_START}"),
        )
        .replace("duration_s: 18000.0", "duration_s: 21600.0")
        .replace(
            "floorplans/care-home.png",
            &root()
                .join("assets/floorplans/care-home.png")
                .display()
                .to_string(),
        )
}

/// [`night_from_23`]'s start: 2026-03-01 23:00 UTC.
const NIGHT_START: i64 = 1_772_406_000;

/// The night shift's minutes [`night_from_23`] does not record: 22:00–23:00 and 05:00–07:00.
pub(crate) const NOT_RECORDED_MIN: f64 = 180.0;

/// A night the simulator recorded from 23:00 to 05:00 (the zones night, begun an hour before
/// midnight): Mrs Lee in her bathroom at 23:30, before midnight; Mr Park out into the garden
/// in the small hours. The handover joins the evening's day and the morning's: the visit is
/// counted (the two days' summaries count it once between them), Mr Park's zone alert is
/// there, not acknowledged, and the hours before and after the recording are not recorded;
/// the day report of the morning writes the very same page.
#[test]
fn a_night_across_midnight_joins_the_evening_and_the_morning() {
    let _children = crate::util::children();
    let dir = temp("midnight");
    let text = night_from_23()
        .replace("Lie(s: 11400.0)", "Lie(s: 1800.0)")
        .replace("Sit(s: 2400.0)", "Sit(s: 1200.0)");
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).expect("logs");
    let log = logs.join("night.pnslog");
    std::fs::write(pns_station::app::site_path(&log), &text).expect("site");
    let sc = pns_station::sim::scenario::Scenario::load(&pns_station::app::site_path(&log))
        .expect("scenario");
    let (bytes, _) = pns_station::cli::simulate::simulate_to_log(sc);
    std::fs::write(&log, bytes).expect("log");

    let out = dir.join("out");
    let v = crate::util::station_json(&[
        "handover".as_ref(),
        log.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert_eq!(v["date"], "2026-03-01", "{v}");
    // 22:00–23:00 and 05:00–07:00.
    assert_eq!(
        v["not_recorded_min"].as_f64(),
        Some(NOT_RECORDED_MIN),
        "{v}"
    );
    let lee = resident(&v, "residents", "Mrs Lee");
    let park = resident(&v, "residents", "Mr Park");
    assert!(park["alerts"].as_u64() >= Some(1), "{park}");
    let page = std::fs::read_to_string(out.join("handover-2026-03-01.html")).expect("page");
    let seen = pns_station::handover::html::visible_text(&page);
    assert!(seen.contains("entered at 0"), "{seen}");
    assert!(seen.contains("NOT acknowledged"), "{seen}");

    let days = dir.join("days");
    crate::util::station_json(&[
        "days".as_ref(),
        log.as_os_str(),
        "--out".as_ref(),
        days.as_os_str(),
    ]);
    let visits: u64 = ["2026-03-01", "2026-03-02"]
        .iter()
        .map(|d| {
            let day: serde_json::Value = serde_json::from_str(
                &std::fs::read_to_string(days.join(format!("{d}.json"))).expect("day file"),
            )
            .expect("JSON");
            resident(&day, "residents", "Mrs Lee")["night_bathroom_visits"]
                .as_u64()
                .expect("visits")
        })
        .sum();
    assert_eq!(visits, 1, "the scenario's one visit");
    assert_eq!(lee["bathroom_visits"].as_u64(), Some(visits), "{lee}");
    assert!(seen.contains("Bathroom visits: 1 — 23:3"), "{seen}");

    let report = dir.join("report");
    crate::util::station_json(&[
        "report".as_ref(),
        log.as_os_str(),
        "--day".as_ref(),
        "2026-03-02".as_ref(),
        "--out".as_ref(),
        report.as_os_str(),
    ]);
    assert_eq!(
        std::fs::read_to_string(report.join("handover-2026-03-01.html")).expect("beside"),
        page
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Live (the demo, the care-home day at 03:30): the handover is of the shift going on, until
/// now — Mrs Kim's fall at 03:00 in the bathroom, nobody has acknowledged it yet, her visit
/// there — and the evening before, which this station did not see, is not recorded.
#[test]
fn a_live_station_hands_over_the_shift_going_on() {
    let dir = temp("live");
    let demo = pns_station::app::Demo::new(crate::util::scenario("care-home-day"), 3.5 * 3600.0);
    let mut s = pns_station::app::Session::new(
        pns_station::app::Feed::Demo(Box::new(demo)),
        dir.join("wearers.ron"),
    );
    s.wait_for_tracks();
    let h = s
        .handover(pns_station::handover::Shift::NIGHT)
        .expect("handover");
    assert_eq!(h.date, "2026-03-01");
    let kim = h
        .residents
        .iter()
        .find(|r| r.name == "Mrs Kim")
        .expect("Mrs Kim");
    assert_eq!(kim.falls.len(), 1, "{kim:?}");
    assert_eq!(kim.falls[0].acked_s, None);
    assert_eq!(kim.bathroom.len(), 1, "{kim:?}");
    let text = h.text();
    assert!(text.contains("in Bathroom — NOT acknowledged"), "{text}");
    assert!(
        text.contains("Not recorded: 120 min (22:00–00:00)"),
        "{text}"
    );
    assert!(text.contains("so far, until 03:30"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A window on the live demo of the care-home day begun at `at_s` into it (nothing drawn yet).
fn live_demo_at(dir: &Path, at_s: f64) -> egui_kittest::Harness<'static, pns_station::ui::App> {
    let mut h = crate::gui::harness_in(dir);
    h.state_mut().session().set_feed(
        pns_station::app::Feed::Demo(Box::new(pns_station::app::Demo::new(
            crate::util::scenario("care-home-day"),
            at_s,
        ))),
        None,
    );
    h.run_steps(2);
    h
}

/// Runs the live demo on to `t_s` of its day.
fn advance_demo(h: &mut egui_kittest::Harness<'static, pns_station::ui::App>, t_s: f64) {
    if let pns_station::app::Feed::Demo(d) = &mut h.state_mut().session().feed {
        d.advance(t_s);
    }
}

/// The window keeps up with a live shift going on: a minute on, it is worked out again
/// (the one shown kept meanwhile) and tells of the shift until the new now.
#[test]
fn the_window_keeps_up_with_a_live_shift_going_on() {
    let dir = temp("keep-up");
    let mut h = live_demo_at(&dir, 3.5 * 3600.0);
    h.get_by_label("Shift handover…").click();
    shown(&mut h, "so far, until 03:30");
    advance_demo(&mut h, 3.5 * 3600.0 + 150.0);
    shown(&mut h, "so far, until 03:32");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Opened in the afternoon, the window shows the day's shift so far, the one being handed
/// over, not last night's.
#[test]
fn opened_in_the_afternoon_the_window_shows_the_days_shift_so_far() {
    let dir = temp("afternoon");
    let mut h = live_demo_at(&dir, 15.0 * 3600.0);
    h.get_by_label("Shift handover…").click();
    shown(&mut h, "07:00 to 22:00");
    shown(&mut h, "so far, until 15:00");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A window left open on hours it chose moves on to the shift being handed over: opened at
/// 09:54 on the night, it shows the day's so far from 10:00.
#[test]
fn a_window_left_open_moves_on_to_the_shift_being_handed_over() {
    let dir = temp("left-open");
    let mut h = live_demo_at(&dir, 9.9 * 3600.0);
    h.get_by_label("Shift handover…").click();
    shown(&mut h, "22:00 to 07:00");
    advance_demo(&mut h, 10.0 * 3600.0 + 90.0);
    shown(&mut h, "07:00 to 22:00");
    shown(&mut h, "so far, until 10:01");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A shift that has ended gives way to the next of its hours once that begins: opened at
/// 06:54 for 07:00–19:00 the window shows yesterday's day shift, and from 07:00 today's.
#[test]
fn the_window_moves_on_to_the_next_shift_once_it_begins() {
    let dir = temp("next-shift");
    let mut h = live_demo_at(&dir, 6.9 * 3600.0);
    h.get_by_label("Shift handover…").click();
    shown(&mut h, "so far, until");
    for (field, at) in [("Shift from", "07:00"), ("until", "19:00")] {
        h.get_by_label(field).focus();
        h.run_steps(1);
        h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
        h.get_by_label(field).type_text(at);
        h.run_steps(1);
    }
    h.run_steps(2);
    h.get_by_label("Show handover").click();
    // Yesterday's, ended: nothing of it recorded, and not "so far".
    shown(&mut h, "Not recorded: 720 min");
    advance_demo(&mut h, 7.0 * 3600.0 + 150.0);
    shown(&mut h, "so far, until 07:0");
    let _ = std::fs::remove_dir_all(&dir);
}
