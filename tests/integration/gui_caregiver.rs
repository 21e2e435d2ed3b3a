//! The GUI as a caregiver meets it: the site's local time, names in any script, any screen,
//! and no silent traps (driven by accessible labels, `egui_kittest`, no display).

use egui_kittest::kittest::Queryable as _;
use pns_station::app::Feed;

use crate::gui::{clock, fresh_dir, harness, open_log_at, root};

/// A copy of a sample log with the scenario it was made from beside it as `LOG.site.ron`,
/// changed by `edit`.
fn log_with_site(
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
        matches!(h.state().session.feed, Feed::Log(_)),
        "{}",
        h.state().session.feed.describe()
    );
    assert_eq!(clock(&h), "09:00:00");
    let zone = h.state().session.zone().clone();
    assert_eq!(zone.name(), "Asia/Seoul");
    let now = h.state().session.feed.now_unix_s();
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
