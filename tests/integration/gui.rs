//! The GUI driven by its accessible labels (`egui_kittest`, no display): open a sample log,
//! play and seek and see the clock and steps change; change a stride and see the distance
//! change; an invalid stride is refused; a serial port fed by the simulator shows a wearer.

use std::io::Write as _;
use std::path::PathBuf;

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use pns_station::app::Feed;
use pns_station::ui::{App, Persisted};

pub(crate) fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub(crate) fn harness(tag: &str) -> Harness<'static, App> {
    let dir = std::env::temp_dir().join(format!("pns-gui-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    harness_in(&dir)
}

pub(crate) fn open_log(h: &mut Harness<'static, App>, file: &str) {
    open_log_at(h, &root().join("sample-logs").join(file));
}

pub(crate) fn open_log_at(h: &mut Harness<'static, App>, path: &std::path::Path) {
    h.get_by_label("Log").click();
    h.run_steps(1);
    h.get_by_label("Log")
        .type_text(path.to_str().expect("utf-8"));
    h.run_steps(1);
    h.get_by_label("Open log").click();
    h.run_steps(3);
}

/// Waits (up to a minute) until the replay's corrected tracks have caught up; whether they did.
pub(crate) fn tracks_caught_up(h: &mut Harness<'static, App>) -> bool {
    for _ in 0..6000 {
        if h.state_mut().session().tracks_caught_up() {
            return true;
        }
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    h.state_mut().session().tracks_caught_up()
}

pub(crate) fn label_containing(h: &Harness<'static, App>, part: &str) -> String {
    h.get_by_label_contains(part).value().unwrap_or_default()
}

pub(crate) fn clock(h: &Harness<'static, App>) -> String {
    // The status line starts with the clock, HH:MM:SS.
    h.get_all_by_label_contains(":")
        .filter_map(|n| n.value())
        .find(|l| l.len() == 8 && l.as_bytes()[2] == b':' && l.as_bytes()[5] == b':')
        .unwrap_or_default()
}

#[test]
fn open_a_sample_log_play_and_seek() {
    let mut h = harness("log");
    open_log(&mut h, "square-walk.pnslog");
    assert!(
        matches!(h.state().session().feed, Feed::Log(_)),
        "{}",
        h.state().session().feed.describe()
    );
    let before = clock(&h);
    assert_eq!(before, "00:00:00");
    h.get_by_label("Test walker").click();
    // The panels settle around the new content over a few frames.
    h.run_steps(5);
    let steps0 = label_containing(&h, "steps ·");
    // Play for a few frames: the clock moves.
    h.get_by_label("Play").click();
    h.run_steps(1);
    let mut during = clock(&h);
    for _ in 0..600 {
        h.run_steps(1);
        during = clock(&h);
        if during != before {
            break;
        }
    }
    assert_ne!(during, before, "the clock moves while playing");
    if h.query_by_label("Pause").is_some() {
        h.get_by_label("Pause").click();
        h.run_steps(1);
    }
    // Seek a minute forward twice with the keyboard.
    h.key_press(egui::Key::ArrowRight);
    h.run_steps(2);
    h.key_press(egui::Key::ArrowRight);
    h.run_steps(2);
    let after = clock(&h);
    assert!(after > during, "{after} after {during}");
    let steps1 = label_containing(&h, "steps ·");
    assert_ne!(steps0, steps1, "steps change as the walk replays");
    assert!(steps1.starts_with("112 steps"), "{steps1}");
}

#[test]
fn a_new_stride_changes_the_distance_and_a_bad_one_is_refused() {
    let mut h = harness("stride");
    open_log(&mut h, "square-walk.pnslog");
    h.key_press(egui::Key::ArrowRight);
    h.run_steps(1);
    h.key_press(egui::Key::ArrowRight);
    h.run_steps(1);
    h.key_press(egui::Key::ArrowRight);
    h.run_steps(2);
    h.get_by_label("Test walker").click();
    h.run_steps(2);
    let before = label_containing(&h, "steps ·");
    assert!(before.contains(" 80 m today"), "{before}");
    // A stride out of range is refused, and nothing changes.
    h.get_by_label("Stride (m)").focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Stride (m)").type_text("2.5");
    h.run_steps(1);
    h.get_by_label("Apply").click();
    h.run_steps(2);
    assert!(
        label_containing(&h, "Refused").contains("Stride"),
        "refused with a reason"
    );
    assert_eq!(label_containing(&h, "steps ·"), before);
    assert!(!h.state().session().settings.path.exists(), "nothing saved");
    // A good one applies at once and is saved.
    h.get_by_label("Stride (m)").focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Stride (m)").type_text("0.800");
    // Typing clears the refusal beside the field: the buttons move up a line.
    h.run_steps(2);
    h.get_by_label("Apply").click();
    h.run_steps(3);
    let after = label_containing(&h, "steps ·");
    assert!(after.contains(" 90 m today"), "{after}");
    assert!(h.state().session().settings.path.exists(), "saved");
    let saved = std::fs::read_to_string(&h.state().session().settings.path).expect("settings");
    assert!(saved.contains("stride_m: 0.8"), "{saved}");
}

#[test]
fn a_serial_port_fed_by_the_simulator_shows_its_wearer() {
    let mut h = harness("serial");
    // Connected, then fed.
    let mut master = crate::gui_caregiver::connect_pty(&mut h);
    let scenario = pns_station::sim::scenario::Scenario::load(
        &root().join("assets/scenarios/square-walk.ron"),
    )
    .expect("scenario");
    let mut sim = pns_station::sim::network::Simulation::new(scenario);
    sim.run_until(30.0);
    master.write_all(&sim.take_wire()).expect("write");
    let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
    while h.query_by_label("Wearer 1").is_none() && std::time::Instant::now() < until {
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.run_steps(1);
    }
    assert!(h.query_by_label("Wearer 1").is_some(), "the wearer appears");
    assert!(
        h.state()
            .session()
            .feed
            .describe()
            .starts_with("Serial port")
    );
}

#[test]
fn a_calibration_walk_proposes_a_threshold() {
    let mut sc = pns_station::sim::scenario::Scenario::load(
        &root().join("assets/scenarios/square-walk.ron"),
    )
    .expect("scenario");
    sc.wearers[0].config.raw_stream = 1;
    sc.duration_s = 50.0;
    let (log, truth) = pns_station::cli::simulate::simulate_to_log(sc);
    let dir = std::env::temp_dir().join(format!("pns-gui-calibration-log-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("calibration.pnslog");
    std::fs::write(&path, log).expect("log");
    let mut h = harness("cal");
    open_log_at(&mut h, &path);
    for _ in 0..3 {
        h.key_press(egui::Key::ArrowRight);
        h.run_steps(1);
    }
    h.get_by_label("Test walker").click();
    h.run_steps(5);
    h.get_by_label("Steps walked").click();
    h.run_steps(1);
    h.get_by_label("Steps walked")
        .type_text(&truth.step_times.len().to_string());
    h.run_steps(3);
    let text = label_containing(&h, "Thresholds from");
    assert!(
        text.contains(&format!("count {} steps", truth.step_times.len())),
        "{text}"
    );
    assert!(h.query_by_label_contains("and send").is_some());
}

#[test]
fn a_live_source_can_be_looked_back_on_while_it_runs() {
    let sc = pns_station::sim::scenario::Scenario::load(
        &root().join("assets/scenarios/square-walk.ron"),
    )
    .expect("scenario");
    let start = sc.start_unix_s as f64;
    let mut h = harness("back");
    h.state_mut().session().set_feed(
        Feed::Demo(Box::new(pns_station::app::Demo::new(sc, 80.0))),
        None,
    );
    h.run_steps(2);
    h.get_by_label("Test walker").click();
    h.run_steps(5);
    let live = label_containing(&h, "steps ·");
    // Back to 30 s into the session, with the slider.
    h.get_by_role_and_label(egui::accesskit::Role::Slider, "Time")
        .set_value_accesskit(start + 30.0);
    h.run_steps(3);
    assert!(h.state().session().feed.back().is_some(), "looking back");
    let back = label_containing(&h, "steps ·");
    assert_ne!(back, live, "{back} vs {live}");
    assert!(h.state().session().feed.describe().contains("looking back"));
    // The demo keeps running meanwhile.
    if let Feed::Demo(d) = &mut h.state_mut().session().feed {
        d.advance(120.0);
    }
    h.get_by_label("Back to live").click();
    h.run_steps(3);
    assert!(h.state().session().feed.back().is_none());
    assert!(label_containing(&h, "steps ·").starts_with("112 steps"));
}

#[test]
fn floor_plan_whole_day_and_a_fitted_calibration() {
    let mut h = harness("plan");
    open_log(&mut h, "care-home-day.pnslog.gz");
    h.run_steps(2);
    assert!(
        matches!(&h.state().view.floor_texture, Some((_, Ok(_)))),
        "the care home's floor plan is drawn"
    );
    h.get_by_label("Mrs Kim").click();
    h.run_steps(5);
    h.get_by_label("Whole day").click();
    h.run_steps(2);
    assert!(h.state().view.persisted.activity_day);
    // A five-coefficient calibration from compass-fit's output.
    let dir = std::env::temp_dir().join(format!("pns-gui-fit-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let fit = dir.join("fit.json");
    std::fs::write(
        &fit,
        r#"{"coefficients":{"a":0.5,"b":11.0,"c":-2.0,"d":1.0,"e":0.0}}"#,
    )
    .expect("fit");
    // The calibration is a technical setting: under the Advanced fold.
    h.get_by_label("Advanced").click();
    h.run_steps(5);
    h.get_by_label("Calibration file").click();
    h.run_steps(1);
    h.get_by_label("Calibration file")
        .type_text(fit.to_str().expect("utf-8"));
    h.run_steps(1);
    h.get_by_label("Load").click();
    h.run_steps(2);
    h.get_by_label("Apply").click();
    h.run_steps(3);
    let c = &h.state().session().settings.wearers[&1];
    assert!(
        matches!(c.compensation, pns_station::algo::heading::Compensation::Fitted(d) if (d.b - 11.0).abs() < 1e-9),
        "{:?}",
        c.compensation
    );
}

#[test]
fn a_site_file_configures_the_serial_station() {
    let (st, note) =
        pns_station::config::site_station_from(&root().join("assets/scenarios/care-home-day.ron"));
    assert!(note.is_none());
    assert_eq!(st.beacons.len(), 5);
    assert_eq!(st.wearers[&2].config.name, "Mr Park");
    assert!(st.floor_plan.is_some());
    let (empty, no_file_note) =
        pns_station::config::site_station_from(std::path::Path::new("/nonexistent/site.ron"));
    assert!(empty.beacons.is_empty() && no_file_note.is_none());
    let dir = std::env::temp_dir().join(format!("pns-site-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let bad = dir.join("site.ron");
    std::fs::write(&bad, "Scenario(").expect("write");
    let (_, note) = pns_station::config::site_station_from(&bad);
    assert!(note.expect("a note").contains("site.ron"));
}

pub(crate) fn badge(h: &Harness<'static, App>) -> String {
    [
        "none waiting",
        "1 waiting",
        "2 waiting",
        "3 waiting",
        "4 waiting",
        "5 waiting",
    ]
    .iter()
    .map(|w| format!("Alerts: {w}"))
    .find(|l| h.query_by_label(l).is_some())
    .unwrap_or_default()
}

#[test]
fn alerts_show_in_a_badge_and_a_list_and_an_acknowledgement_is_saved_and_replayed() {
    let dir = std::env::temp_dir().join(format!("pns-alert-log-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let sc =
        pns_station::sim::scenario::Scenario::load(&root().join("assets/scenarios/alerts-day.ron"))
            .expect("scenario");
    let (log, _) = pns_station::cli::simulate::simulate_to_log(sc);
    let path = dir.join("alerts-day.pnslog");
    std::fs::write(&path, log).expect("write");

    let station_dir = fresh_dir("alerts-station");
    let mut h = harness_in(&station_dir);
    open_log_at(&mut h, &path);
    assert!(badge(&h).contains("none waiting"));
    // To the end of the day: five alerts wait.
    if let Feed::Log(l) = &mut h.state_mut().session().feed {
        l.seek(f64::INFINITY);
    }
    h.run_steps(3);
    assert!(badge(&h).contains("5 waiting"), "{}", badge(&h));
    h.get_by_label_contains("Alerts:").click();
    h.run_steps(4);
    assert!(h.state().view.show_alerts);
    // The list names the wearer and the kind; the newest first is the beacon.
    h.get_by_label("beacon East rooms");
    assert_eq!(
        h.get_all_by_label("Mrs Kim").count(),
        2,
        "in the list of wearers and of alerts"
    );
    h.get_by_label("nothing heard since 11:59");
    let before = h.get_all_by_label("Acknowledge").count();
    assert_eq!(before, 5);
    h.get_all_by_label("Acknowledge")
        .next()
        .expect("a button")
        .click();
    h.run_steps(3);
    assert_eq!(h.get_all_by_label("Acknowledge").count(), 4);
    assert!(badge(&h).contains("4 waiting"));
    assert!(
        h.state().session().alert_message.is_empty(),
        "{}",
        h.state().session().alert_message
    );
    // Saved in the station's own folder, not beside the log (which is not ours to write)...
    assert!(
        !dir.join("alerts.jsonl").exists(),
        "nothing written beside the log"
    );
    let journals: Vec<PathBuf> = std::fs::read_dir(station_dir.join("replays"))
        .expect("replay journals")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    assert_eq!(journals.len(), 1, "{journals:?}");
    let journal = pns_station::record::journal::read(&journals[0]);
    assert_eq!(journal.len(), 1, "{journal:?}");
    assert_eq!(
        journal[0].key.subject,
        pns_station::model::alerts::Subject::Beacon(105)
    );
    // ...and replayed: open the log again and go to the end.
    let mut h = harness_in(&station_dir);
    open_log_at(&mut h, &path);
    if let Feed::Log(l) = &mut h.state_mut().session().feed {
        l.seek(f64::INFINITY);
    }
    h.run_steps(3);
    assert!(badge(&h).contains("4 waiting"), "{}", badge(&h));
}

#[test]
fn export_day_report_writes_the_days_files() {
    let mut h = harness("export");
    open_log(&mut h, "square-walk.pnslog");
    if let Feed::Log(l) = &mut h.state_mut().session().feed {
        l.seek(f64::INFINITY);
    }
    h.run_steps(2);
    h.get_by_label("Export day report…").click();
    h.run_steps(6);
    h.get_by_label("Export").click();
    h.run_steps(2);
    let dir = h.state().session().report_dir.clone();
    assert!(
        h.state().session().report_message.contains("written to"),
        "{}",
        h.state().session().report_message
    );
    for f in ["wearers.csv", "minutes.csv", "alerts.csv"] {
        let text = std::fs::read_to_string(dir.join(format!("report-2026-03-02-{f}")))
            .unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(text.lines().count() > 1 || f == "alerts.csv", "{f}: {text}");
    }
    let wearers = std::fs::read_to_string(dir.join("report-2026-03-02-wearers.csv")).expect("csv");
    assert!(wearers.contains("Test walker,112,"), "{wearers}");
    image::open(dir.join("report-2026-03-02.png")).expect("a PNG");
}

/// A harness whose station files live in `dir` (left as the test made it).
/// A window on `app` whose core is stepped frame by frame, by the time its input says (no
/// thread of its own: the runs repeat).
pub(crate) fn driven(app: App) -> Harness<'static, App> {
    Harness::new_ui_state(
        |ui, app: &mut App| {
            app.step_core(ui);
            app.ui(ui);
        },
        app,
    )
}

pub(crate) fn harness_in(dir: &std::path::Path) -> Harness<'static, App> {
    let app = App::new(
        Persisted::default(),
        Feed::None("test".into()),
        dir.join("wearers.ron"),
    );
    let mut h = driven(app);
    h.set_size(egui::vec2(1400.0, 900.0));
    h.run_steps(2);
    h
}

pub(crate) fn fresh_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pns-gui-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    dir
}

/// Exports the day report through the window's dialog into `dir` (typed into its Folder).
pub(crate) fn export_into(h: &mut Harness<'static, App>, dir: &std::path::Path) {
    h.get_by_label("Export day report…").click();
    // A window shows a few frames after it is asked for (sized, then faded in).
    h.run_steps(6);
    h.get_by_label("Folder").focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Folder")
        .type_text(dir.to_str().expect("utf-8"));
    h.run_steps(2);
    h.get_by_label("Export").click();
    h.run_steps(2);
}

/// A window with nothing moving asks for its next frame only when the clock's second can
/// change (10 a second), not at once: the title, sent only when it changes, used to ask for a
/// frame at once every frame, and an idle window drew 60 frames a second.
#[test]
fn an_idle_window_does_not_draw_every_frame() {
    let dir = fresh_dir("idle");
    let log =
        pns_station::app::Log::open(&root().join("sample-logs/square-walk.pnslog")).expect("log");
    let mut app = App::new(
        Persisted::default(),
        Feed::Log(Box::new(log)),
        dir.join("wearers.ron"),
    );
    let ctx = egui::Context::default();
    let mut delays = Vec::new();
    for k in 0..20 {
        let input = egui::RawInput {
            screen_rect: Some(egui::Rect::from_min_size(
                egui::Pos2::ZERO,
                egui::vec2(1280.0, 800.0),
            )),
            time: Some(f64::from(k) * 0.1),
            ..egui::RawInput::default()
        };
        let mut out = ctx.run_ui(input, |ui| {
            app.step_core(ui);
            app.ui(ui);
        });
        out.textures_delta.clear();
        std::thread::sleep(std::time::Duration::from_millis(20));
        delays.push(out.viewport_output[&egui::ViewportId::ROOT].repaint_delay);
    }
    // Once the corrected tracks are done and the title is set, no frame is asked for at once.
    let settled = &delays[10..];
    assert!(
        settled
            .iter()
            .all(|d| *d >= std::time::Duration::from_millis(40)),
        "{delays:?}"
    );
}
