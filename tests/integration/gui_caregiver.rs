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
