//! The GUI as a caregiver meets it: the site's local time, names in any script, any screen,
//! and no silent traps (driven by accessible labels, `egui_kittest`, no display).

use egui_kittest::kittest::Queryable as _;
use pns_station::app::Feed;

use crate::gui::{badge, clock, fresh_dir, harness, open_log_at, root};

/// A copy of a sample log with the scenario it was made from beside it as `LOG.site.ron`,
/// changed by `edit`.
pub(crate) fn log_with_site(
    tag: &str,
    sample: &str,
    scenario: &str,
    edit: impl Fn(String) -> String,
) -> std::path::PathBuf {
    let dir = fresh_dir(tag);
    let log = dir.join(sample);
    std::fs::copy(root().join("sample-logs").join(sample), &log).expect("copy");
    let text =
        std::fs::read_to_string(root().join("assets/scenarios").join(scenario)).expect("scenario");
    std::fs::write(pns_station::app::site_path(&log), edit(text)).expect("site");
    log
}

/// A site in Seoul: the clock, the day and the chart's hours are Seoul's, whatever the
/// machine's zone (the walk starts at 00:00 UTC, 09:00 in Seoul).
#[test]
fn a_site_in_seoul_shows_seoul_time() {
    let log = log_with_site("seoul-log", "square-walk.pnslog", "square-walk.ron", |t| {
        t.replace("timezone: \"UTC\"", "timezone: \"Asia/Seoul\"")
    });
    let mut h = harness("seoul");
    open_log_at(&mut h, &log);
    assert!(
        matches!(h.state().session().feed, Feed::Log(_)),
        "{}",
        h.state().session().feed.describe()
    );
    assert_eq!(clock(&h), "09:00:00");
    let zone = h.state().session().zone().clone();
    assert_eq!(zone.name(), "Asia/Seoul");
    let now = h.state().session().feed.now_unix_s();
    assert_eq!(zone.day_start(now) as i64, 1_772_409_600 - 9 * 3600);
    // The replay bar's time is Seoul's too.
    let values: Vec<String> = h
        .get_all_by_label("Time")
        .filter_map(|n| n.value())
        .collect();
    assert!(values.iter().any(|v| v.contains("09:00:00")), "{values:?}");
}

/// Names in Korean (and other scripts) are drawn from a font the program loaded from the
/// system, not as boxes (the test harness panics on a box); a letter no font here has is named
/// in the status line.
#[test]
fn korean_names_are_drawn_with_a_loaded_font_and_a_letter_no_font_has_is_named() {
    let names = "김영희 남서 모서리 王芳 さくら فاطمة Жанна Ελένη";
    assert_eq!(
        pns_station::fonts::missing(names),
        Vec::<char>::new(),
        "fonts found: {:?}",
        pns_station::fonts::fallbacks()
            .iter()
            .map(|f| &f.family)
            .collect::<Vec<_>>()
    );
    let log = log_with_site("korean-log", "square-walk.pnslog", "square-walk.ron", |t| {
        t.replace("\"Test walker\"", "\"김영희\"")
            .replace("\"SW corner\"", "\"남서 모서리\"")
    });
    let mut h = harness("korean");
    open_log_at(&mut h, &log);
    assert!(h.query_by_label("김영희").is_some(), "the wearer is listed");
    let font = egui::FontId::proportional(14.0);
    assert!(
        h.ctx
            .fonts_mut(|f| f.has_glyphs(&font, "김영희 남서 모서리")),
        "the GUI's fonts have the Korean letters"
    );
    // Without the loaded fonts, egui's own have none of them: the check above can fail.
    let bare = egui::Context::default();
    let mut out = bare.run_ui(egui::RawInput::default(), |_| {});
    out.textures_delta.clear();
    assert!(!bare.fonts_mut(|f| f.has_glyphs(&font, "김")));
    assert!(
        h.query_by_label_contains("No font on this computer")
            .is_none()
    );

    // A letter no font here has (Linear B) is named, with the name it is in.
    let log = log_with_site(
        "linear-b-log",
        "square-walk.pnslog",
        "square-walk.ron",
        |t| t.replace("\"Test walker\"", "\"𐀀𐀁 walker\""),
    );
    assert_eq!(pns_station::fonts::missing("𐀀𐀁 walker"), vec!['𐀀', '𐀁']);
    h.state_mut().view.log_field.clear();
    // The test harness panics on a letter no font has (the Korean part above ran so); here
    // the boxes are expected.
    h.ctx
        .set_missing_glyph_policy(egui::epaint::text::MissingGlyphPolicy::Tofu);
    open_log_at(&mut h, &log);
    let status = h
        .get_by_label_contains("No font on this computer")
        .value()
        .unwrap_or_default();
    assert!(status.contains("𐀀𐀁 walker"), "{status}");
}

/// What the source line said, each change once, for up to `secs` s or until `done` holds.
pub(crate) fn watch_source(
    h: &mut egui_kittest::Harness<'static, pns_station::ui::App>,
    secs: f64,
    done: impl Fn(&str) -> bool,
) -> Vec<String> {
    let mut seen: Vec<String> = Vec::new();
    let until = std::time::Instant::now() + std::time::Duration::from_secs_f64(secs);
    while std::time::Instant::now() < until {
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.run_steps(1);
        let now = h.state().session().feed.describe();
        if seen.last() != Some(&now) {
            seen.push(now.clone());
        }
        if done(&now) {
            break;
        }
    }
    seen
}

/// Runs frames until every corrected track reaches the time shown (at most two minutes).
pub(crate) fn wait_for_corrected_tracks(
    h: &mut egui_kittest::Harness<'static, pns_station::ui::App>,
) {
    let until = std::time::Instant::now() + std::time::Duration::from_mins(2);
    while h.state().session().tracks_progress().is_some() && std::time::Instant::now() < until {
        std::thread::sleep(std::time::Duration::from_millis(50));
        h.run_steps(1);
    }
}

/// Connects the harness to a fresh pseudo-terminal and waits until the link is open.
pub(crate) fn connect_pty(
    h: &mut egui_kittest::Harness<'static, pns_station::ui::App>,
) -> serialport::TTYPort {
    let (master, slave) = serialport::TTYPort::pair().expect("pty");
    let path = serialport::SerialPort::name(&slave).expect("name");
    h.get_by_label("Serial port").click();
    h.run_steps(1);
    h.get_by_label("Serial port").type_text(&path);
    h.run_steps(1);
    h.get_by_label("Connect").click();
    h.run_steps(2);
    let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
    while !h.state().session().feed.describe().contains("connected to")
        && std::time::Instant::now() < until
    {
        std::thread::sleep(std::time::Duration::from_millis(20));
        h.run_steps(1);
    }
    assert!(
        h.state().session().feed.describe().contains("connected to"),
        "{}",
        h.state().session().feed.describe()
    );
    drop(slave);
    master
}

/// A mistyped log path is named and the live port goes on; a good one asks before live
/// monitoring stops, and "keep watching" keeps it.
#[test]
fn a_bad_log_path_keeps_the_live_port_and_a_good_one_asks_first() {
    let mut h = harness("keep-live");
    let _master = connect_pty(&mut h);
    open_log_at(&mut h, std::path::Path::new("/nonexistent/typo.pnslog"));
    assert!(
        matches!(h.state().session().feed, Feed::Serial(_)),
        "{}",
        h.state().session().feed.describe()
    );
    let said = h
        .get_by_label_contains("Not opened")
        .value()
        .unwrap_or_default();
    assert!(
        said.contains("typo.pnslog") && said.contains("Serial port"),
        "{said}"
    );

    h.state_mut().view.log_field.clear();
    open_log_at(&mut h, &root().join("sample-logs/square-walk.pnslog"));
    assert!(h.query_by_label("Stop live monitoring?").is_some());
    assert!(matches!(h.state().session().feed, Feed::Serial(_)));
    h.get_by_label("Keep watching live").click();
    h.run_steps(2);
    assert!(matches!(h.state().session().feed, Feed::Serial(_)));
    assert!(h.query_by_label("Stop live monitoring?").is_none());

    // The demo asks too; yes shows it.
    h.get_by_label("Demo").click();
    h.run_steps(2);
    assert!(matches!(h.state().session().feed, Feed::Serial(_)));
    h.get_by_label_contains("Stop live and show").click();
    h.run_steps(2);
    assert!(
        matches!(h.state().session().feed, Feed::Demo(_)),
        "{}",
        h.state().session().feed.describe()
    );
}

/// The settings form is of the wearer selected in the source shown: after a change of
/// source, not the last source's wearer of the same number.
#[test]
fn the_settings_panel_follows_the_selected_wearer() {
    let mut h = harness("follow");
    open_log_at(&mut h, &root().join("sample-logs/care-home-day.pnslog.gz"));
    h.get_by_label("Mrs Kim").click();
    h.run_steps(3);
    assert_eq!(h.get_by_label("Name").value().as_deref(), Some("Mrs Kim"));
    h.get_by_label("Mr Park").click();
    h.run_steps(3);
    assert_eq!(h.get_by_label("Name").value().as_deref(), Some("Mr Park"));
    // Another site: its wearer 2 does not exist, so the form of Mr Park closes; its wearer 1
    // is not Mrs Kim.
    h.state_mut().view.log_field.clear();
    open_log_at(&mut h, &root().join("sample-logs/square-walk.pnslog"));
    h.run_steps(2);
    assert!(
        h.query_by_label("Name").is_none(),
        "no form of a wearer not here"
    );
    h.get_by_label("Test walker").click();
    h.run_steps(3);
    assert_eq!(
        h.get_by_label("Name").value().as_deref(),
        Some("Test walker")
    );
    h.state_mut().view.log_field.clear();
    open_log_at(&mut h, &root().join("sample-logs/care-home-day.pnslog.gz"));
    h.run_steps(2);
    assert_eq!(h.get_by_label("Name").value().as_deref(), Some("Mrs Kim"));
}

/// A refused value is named in red beside its field, and the field is back to the last good
/// value; a refusal in a folded technical field opens the fold.
#[test]
fn a_refusal_is_beside_its_field_which_is_back_to_its_last_good_value() {
    let mut h = harness("refusal");
    open_log_at(&mut h, &root().join("sample-logs/square-walk.pnslog"));
    h.get_by_label("Test walker").click();
    h.run_steps(3);
    let good = h.get_by_label("Stride (m)").value().unwrap_or_default();
    h.get_by_label("Stride (m)").focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Stride (m)").type_text("2.5");
    h.run_steps(1);
    h.get_by_label("Apply").click();
    h.run_steps(2);
    assert_eq!(h.get_by_label("Stride (m)").value(), Some(good.clone()));
    let why = h
        .get_by_label_contains("Refused")
        .value()
        .unwrap_or_default();
    assert!(why.contains("Stride") && why.contains(&good), "{why}");
    assert!(h.query_by_label("Window (samples)").is_none(), "folded");
    h.get_by_label("Advanced").click();
    h.run_steps(2);
    h.get_by_label("Window (samples)").focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Window (samples)").type_text("x");
    h.run_steps(1);
    // Fold it again: the refusal opens it.
    h.get_by_label("Advanced").click();
    h.run_steps(1);
    h.get_by_label("Apply").click();
    h.run_steps(3);
    assert!(
        h.query_by_label("Window (samples)").is_some(),
        "opened by the refusal"
    );
    let why = h
        .get_by_label_contains("Refused")
        .value()
        .unwrap_or_default();
    assert!(why.contains("Window"), "{why}");
}

/// A port name that does not exist is refused at once and the replay shown stays; a port
/// that exists but never opens says why and stops after a short back-off it shows, instead of
/// "reconnecting…" for ever; the port list does not call a typed name "listed".
#[test]
fn a_port_that_does_not_exist_is_named_and_not_retried_for_ever() {
    let mut h = harness("no-port");
    open_log_at(&mut h, &root().join("sample-logs/square-walk.pnslog"));
    h.get_by_label("Serial port").click();
    h.run_steps(1);
    h.get_by_label("Serial port").type_text("/dev/ttyNOSUCH9");
    // The list is drawn before the field: it says so a frame later.
    h.run_steps(2);
    assert!(
        h.query_by_value("not listed").is_some(),
        "the port list says a typed name is not listed"
    );
    h.get_by_label("Connect").click();
    h.run_steps(2);
    assert!(
        matches!(h.state().session().feed, Feed::Log(_)),
        "{}",
        h.state().session().feed.describe()
    );
    let said = h
        .get_by_label_contains("Not connected")
        .value()
        .unwrap_or_default();
    assert!(
        said.contains("/dev/ttyNOSUCH9 does not exist") && said.contains("Replay of"),
        "{said}"
    );

    // A file that is not a serial port: tried, the back-off shown, then given up, in red.
    let not_a_port = fresh_dir("not-a-port").join("ttyFAKE");
    std::fs::write(&not_a_port, b"").expect("file");
    h.state_mut().view.persisted.port_path = not_a_port.display().to_string();
    h.run_steps(1);
    h.get_by_label("Connect").click();
    let seen = watch_source(&mut h, 10.0, |s| s.contains("stopped"));
    let last = seen.last().cloned().unwrap_or_default();
    assert!(
        last.contains("stopped") && last.contains("cannot open") && last.contains("ttyFAKE"),
        "{seen:#?}"
    );
    assert!(
        seen.iter().any(|s| s.contains("trying again in")),
        "the back-off is shown: {seen:#?}"
    );
    h.run_steps(2);
    assert!(
        h.query_by_label("■ Not watching").is_some(),
        "not shown as live"
    );
    assert!(
        h.query_by_label("Connect").is_some(),
        "Connect, not Reconnect"
    );
}

/// Acknowledgements made in a replay are facts of the review: a seek back does not make the
/// alerts wait again, and an acknowledged alert looks acknowledged.
#[test]
fn an_acknowledgement_survives_a_seek_back() {
    let dir = fresh_dir("ack-seek-log");
    let sc =
        pns_station::sim::scenario::Scenario::load(&root().join("assets/scenarios/alerts-day.ron"))
            .expect("scenario");
    let (log, _) = pns_station::cli::simulate::simulate_to_log(sc);
    let path = dir.join("alerts-day.pnslog");
    std::fs::write(&path, log).expect("write");
    let mut h = harness("ack-seek");
    open_log_at(&mut h, &path);
    h.state_mut().session().seek(f64::INFINITY);
    h.run_steps(3);
    assert!(badge(&h).contains("5 waiting"), "{}", badge(&h));
    h.get_by_label_contains("Alerts:").click();
    h.run_steps(3);
    h.get_by_label("Acknowledge all").click();
    h.run_steps(3);
    assert!(badge(&h).contains("none waiting"), "{}", badge(&h));
    h.get_by_label("Acknowledged 5 alerts.");
    // Again: what it says is of this press, not the last.
    h.get_by_label("Acknowledge all").click();
    h.run_steps(3);
    h.get_by_label("Nothing waits to be acknowledged.");
    assert!(h.query_by_label("Acknowledged 5 alerts.").is_none());
    assert_eq!(h.get_all_by_label_contains("✔ acknowledged").count(), 5);
    // Back to just after the fourth alert's time (an alert may be raised later than the time it
    // names, when what it says has lasted long enough): fewer alerts, all still acknowledged.
    let mut raised: Vec<f64> = h
        .state()
        .session()
        .feed
        .live_station()
        .expect("station")
        .alerts
        .list
        .iter()
        .map(|a| a.raised_s)
        .collect();
    assert_eq!(raised.len(), 5);
    raised.sort_by(f64::total_cmp);
    h.state_mut().session().seek(raised[3] + 1.0);
    h.run_steps(3);
    let shown = h
        .state()
        .session()
        .feed
        .live_station()
        .expect("station")
        .alerts
        .list
        .len();
    assert!((1..5).contains(&shown), "{shown} alerts back then");
    assert!(badge(&h).contains("none waiting"), "{}", badge(&h));
    assert_eq!(h.get_all_by_label_contains("✔ acknowledged").count(), shown);
    assert_eq!(h.query_all_by_label("Acknowledge").count(), 0);
}

/// The day report from a replay covers the whole day the log holds, wherever the playhead
/// is; the dialog takes a folder, lists the files and can open the folder.
#[test]
fn the_day_report_covers_the_whole_log_from_any_playhead() {
    let export = |h: &mut egui_kittest::Harness<'static, pns_station::ui::App>,
                  dir: &std::path::Path| {
        crate::gui::export_into(h, dir);
        std::fs::read_to_string(dir.join("report-2026-03-02-wearers.csv")).expect("wearers.csv")
    };
    let mut h = harness("report-any");
    open_log_at(&mut h, &root().join("sample-logs/square-walk.pnslog"));
    // The caregiver's settings count in the report (a checkpoint of the replay holds the
    // log's own), and stay on the screen after it.
    h.get_by_label("Test walker").click();
    h.run_steps(3);
    h.get_by_label("Name").focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Name").type_text("Mrs Han");
    h.run_steps(2);
    h.get_by_label("Apply").click();
    h.run_steps(3);
    h.get_by_label("Close").click();
    h.run_steps(2);
    // At the start (nothing applied yet) and at the end: the same report.
    let early = export(&mut h, &fresh_dir("report-early"));
    assert!(early.contains("Mrs Han,112,"), "{early}");
    assert!(
        h.query_all_by_label("Mrs Han").count() > 0,
        "the new name is still shown"
    );
    let start = match &h.state().session().feed {
        Feed::Log(l) => l.replay.span_s().0,
        _ => panic!("a log"),
    };
    assert_eq!(
        h.state().session().feed.now_unix_s() as i64,
        start as i64,
        "the replay is back where it was"
    );
    assert!(h.query_by_label_contains("report-2026-03-02.png").is_some());
    assert!(h.query_by_label("Open folder").is_some());
    h.get_by_label("Close").click();
    h.run_steps(2);
    h.state_mut().session().seek(f64::INFINITY);
    h.run_steps(2);
    let late_dir = fresh_dir("report-late");
    let late = export(&mut h, &late_dir);
    assert_eq!(early, late);
    // The replay is where it was.
    let (_, end) = match &h.state().session().feed {
        Feed::Log(l) => l.replay.span_s(),
        _ => panic!("a log"),
    };
    assert_eq!(h.state().session().feed.now_unix_s() as i64, end as i64);
    assert_eq!(
        h.state().view.persisted.report_dir,
        late_dir.display().to_string(),
        "the folder is remembered"
    );
}

pub(crate) fn map_width(h: &egui_kittest::Harness<'static, pns_station::ui::App>) -> f64 {
    let b = h.state().view.map_bounds.expect("the map was drawn");
    b[2] - b[0]
}
