//! The *Trends* window (issue 31): the days kept beside the logs shown, the residents listed
//! most changed first or by name, the chart's day in words against the usual range, and the
//! day chosen shown — in place of a replay, or beside a live source whose watch goes on.

use std::path::Path;

use egui_kittest::kittest::Queryable as _;
use pns_station::app::Feed;
use pns_station::history::{DayFile, DaySummary};

use crate::gui::{fresh_dir, harness_in, open_log_at, root};

fn resident(wearer: u16, name: &str, steps: u64) -> DaySummary {
    DaySummary {
        wearer,
        name: name.into(),
        heard_min: 1440,
        steps,
        distance_m: steps as f64 * 0.6,
        minutes: [1380, 60, 0],
        rooms: vec![("Room 1".into(), 1200.0), ("Lounge".into(), 240.0)],
        bathroom_visits: 4,
        night_bathroom_visits: 0,
        bathroom_min: 20.0,
        night_room_changes: 0,
        night_active_min: 0,
        up_s: None,
        bed_s: None,
        alerts: 0,
        falls: 0,
        acknowledged: 0,
        response_median_s: None,
        response_max_s: None,
    }
}

/// Twenty days ending on 2026-03-02 (the sample logs' day): Mrs Lee walks 3000 steps a day,
/// varying, and a third of that on the last three; Mr Ahn and Test walker as ever.
fn keep_days(dir: &Path) {
    let last = 1_772_409_600.0;
    for back in 0..20_u32 {
        let day_start_s = last - f64::from(back) * 86_400.0;
        let wiggle = u64::from((back * 37) % 11) * 30;
        let lee = if back < 3 {
            1000 + wiggle
        } else {
            3000 + wiggle
        };
        let date = pns_station::days::Zone::utc().date(day_start_s);
        DayFile {
            v: pns_station::history::VERSION,
            date,
            timezone: "UTC".into(),
            day_start_s,
            covered_min: 1440,
            residents: vec![
                resident(1, "Test walker", 2000 + wiggle),
                resident(2, "Mrs Lee", lee),
                resident(3, "Mr Ahn", 2500 + wiggle),
            ],
        }
        .write(dir)
        .expect("a day written");
    }
}

/// A folder `name` in `dir` with the square walk's log and site, and its days kept.
fn logs_kept(dir: &Path, name: &str) -> std::path::PathBuf {
    let logs = dir.join(name);
    std::fs::create_dir_all(&logs).expect("dir");
    for f in ["square-walk.pnslog", "square-walk.pnslog.site.ron"] {
        std::fs::copy(root().join("sample-logs").join(f), logs.join(f)).expect("copy");
    }
    keep_days(&logs.join("days"));
    logs
}

/// Where a resident's row of the *Trends* window is (the wearer list beside it names them
/// too).
fn top_of(h: &egui_kittest::Harness<'static, pns_station::ui::App>, name: &str) -> f32 {
    h.get_by_role_and_label(egui::accesskit::Role::Window, "Trends")
        .get_by_label(name)
        .rect()
        .top()
}

#[test]
fn the_trends_list_the_most_changed_first_and_show_a_day_as_its_replay() {
    let dir = fresh_dir("trends");
    let logs = logs_kept(&dir, "logs-here");
    let mut h = harness_in(&dir);
    open_log_at(&mut h, &logs);
    assert!(matches!(h.state().session().feed, Feed::Log(_)));
    // The replay raises the change the live station raised at the end of its day.
    {
        let s = h.state().session();
        let st = s.feed.station().expect("a station");
        let changed: Vec<&str> = st
            .alerts
            .all()
            .filter(|a| a.kind == pns_station::model::alerts::AlertKind::Changed)
            .map(|a| a.detail.as_str())
            .collect();
        assert_eq!(changed.len(), 1, "{changed:?}");
        assert!(
            changed[0].starts_with("2026-03-01 — fewer steps"),
            "{changed:?}"
        );
    }
    h.get_by_label("Trends").click();
    h.run_steps(3);
    h.get_by_label_contains("20 days kept in");
    // Mrs Lee's steps fell to a third: she is first, with the change in words.
    assert!(top_of(&h, "Mrs Lee") < top_of(&h, "Mr Ahn"));
    assert!(top_of(&h, "Mrs Lee") < top_of(&h, "Test walker"));
    h.get_by_label_contains("change · fewer steps: ");
    h.get_by_label("By name").click();
    h.run_steps(2);
    assert!(top_of(&h, "Mr Ahn") < top_of(&h, "Mrs Lee"));
    assert!(top_of(&h, "Mrs Lee") < top_of(&h, "Test walker"));
    // Her last day in words, against the range the earlier days taught.
    h.get_by_role_and_label(egui::accesskit::Role::Window, "Trends")
        .get_by_label("Mrs Lee")
        .click();
    h.run_steps(2);
    let words = h
        .get_by_label_contains("2026-03-02: ")
        .value()
        .unwrap_or_default();
    assert!(words.contains("usually 3"), "{words}");
    // A day the logs do not hold is said so; the day they hold is shown.
    h.get_by_label("◀").click();
    h.run_steps(1);
    h.get_by_label("Show this day").click();
    wait_for(&mut h, "The logs hold nothing of 2026-03-01");
    h.get_by_label("▶").click();
    h.run_steps(1);
    h.get_by_label("Show this day").click();
    h.run_steps(3);
    let s = h.state().session();
    let Feed::Log(l) = &s.feed else {
        panic!("a replay");
    };
    assert_eq!(l.replay.station().zone().date(l.playback.t_s), "2026-03-02");
}

/// A day chosen while a live source is shown opens beside it: the live watch goes on.
#[test]
fn a_day_shown_beside_the_live_demo_keeps_the_demo_watching() {
    let dir = fresh_dir("trends-live");
    logs_kept(&dir, "logs");
    let mut h = harness_in(&dir);
    h.get_by_label("Demo").click();
    h.run_steps(3);
    h.get_by_label("Trends").click();
    h.run_steps(3);
    h.get_by_label("Show this day (the watch goes on)").click();
    for _ in 0..400 {
        h.run_steps(1);
        if h.state().session().feed.back().is_some() {
            break;
        }
    }
    let s = h.state().session();
    assert!(matches!(s.feed, Feed::Demo(_)), "{}", s.feed.describe());
    let back = s.feed.back().expect("the day shown beside the demo");
    assert_eq!(
        back.replay.station().zone().date(back.playback.t_s),
        "2026-03-02"
    );
}

/// The window closed while the day opens: the day is shown all the same, and the window
/// gone once it is.
#[test]
fn a_day_asked_for_is_shown_though_the_trends_window_is_closed_meanwhile() {
    let dir = fresh_dir("trends-closed");
    logs_kept(&dir, "logs");
    let mut h = harness_in(&dir);
    h.get_by_label("Demo").click();
    h.run_steps(3);
    h.get_by_label("Trends").click();
    h.run_steps(3);
    h.get_by_label("Show this day (the watch goes on)").click();
    h.run_steps(1);
    let opening = h
        .state()
        .view
        .trends
        .as_ref()
        .is_some_and(|t| t.opening.is_some());
    h.get_by_role_and_label(egui::accesskit::Role::Window, "Trends")
        .get_by_label("Close window")
        .click();
    h.run_steps(3);
    assert!(
        h.query_by_label_contains("days kept in").is_none(),
        "the window is closed"
    );
    for _ in 0..400 {
        h.run_steps(1);
        if h.state().session().feed.back().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    {
        let s = h.state().session();
        let back = s
            .feed
            .back()
            .expect("the day shown though the window closed");
        assert_eq!(
            back.replay.station().zone().date(back.playback.t_s),
            "2026-03-02"
        );
    }
    // It was still opening when the window closed (else this shows nothing), and the
    // window, its work done, is gone.
    assert!(opening, "the day had opened before the window closed");
    h.run_steps(2);
    assert!(h.state().view.trends.is_none());
}

fn wait_for(h: &mut egui_kittest::Harness<'static, pns_station::ui::App>, text: &str) {
    for _ in 0..400 {
        h.run_steps(1);
        if h.query_by_label_contains(text).is_some() {
            return;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    panic!("never said {text:?}");
}

/// A site sets its own thresholds (`norms`): what it sets is used, the rest kept at their
/// defaults, and a misspelt one is refused by name and line.
#[test]
fn a_site_sets_its_own_thresholds_for_changes() {
    let dir = fresh_dir("trends-norms");
    let text = std::fs::read_to_string(root().join("sample-logs/square-walk.pnslog.site.ron"))
        .expect("site");
    let with = |norms: &str| {
        let path = dir.join("site.ron");
        std::fs::write(
            &path,
            text.replacen("site: (", &format!("site: (\n{norms}"), 1),
        )
        .expect("write");
        pns_station::sim::scenario::Scenario::load(&path)
    };
    let s = with("norms: Some((learn_days: 21, z_run: 2.0)),").expect("a site with norms");
    let st = pns_station::site::station_of(&s.site, "test", Vec::new(), &[]);
    let norms = st.norms.expect("the site's");
    assert_eq!(norms.learn_days, 21);
    assert!((norms.z_run - 2.0).abs() < 1e-9);
    assert_eq!(
        norms.window_days,
        pns_station::history::norms::Norms::default().window_days
    );
    let bad = with("norms: Some((learn: 21)),")
        .expect_err("refused")
        .to_string();
    assert!(bad.contains("learn") && bad.contains("site.ron"), "{bad}");
    // Thresholds that make no sense are refused, by name.
    for (norms, named) in [
        ("norms: Some((learn_days: 0)),", "learn_days"),
        (
            "norms: Some((learn_days: 30, window_days: 20)),",
            "window_days",
        ),
        ("norms: Some((z_run: -1.0)),", "z_run"),
        ("norms: Some((z_run_steps: 0.0)),", "z_run_steps"),
    ] {
        let e = with(norms).expect_err("refused").to_string();
        assert!(e.contains(named), "{norms}: {e}");
    }
}

/// The check on the simulated month: each scripted change seen within three days of
/// its start, and the month without them no more than one change a resident.
#[test]
fn the_simulated_months_changes_are_seen_within_three_days_and_its_steady_twin_is_quiet() {
    use pns_station::history::norms::{Norms, Rule, changes};
    let load = |name: &str| {
        let (days, problems) =
            pns_station::history::load_dir(&root().join("tests/data/days").join(name));
        assert!(problems.is_empty(), "{problems:?}");
        assert_eq!(days.len(), 30);
        days
    };
    let found = changes(&load("care-home-month"), &Norms::default());
    let first = |name: &str, rule: Rule| {
        found
            .iter()
            .find(|c| c.name == name && c.rule == rule)
            .map(|c| c.date.clone())
    };
    // Mr Park slows from day 15 (2026-03-16), Mr Choi is up at night from day 18 (03-19).
    let slow = first("Mr Park", Rule::FewerSteps).expect("the slowdown is seen");
    assert!(
        ("2026-03-16".."2026-03-20").contains(&slow.as_str()),
        "{slow}: {found:?}"
    );
    let nights = first("Mr Choi", Rule::MoreNightVisits).expect("the nights are seen");
    assert!(
        ("2026-03-19".."2026-03-23").contains(&nights.as_str()),
        "{nights}: {found:?}"
    );
    let steady = changes(&load("care-home-month-steady"), &Norms::default());
    for name in ["Mrs Kim", "Mr Park", "Mrs Lee", "Mr Choi"] {
        let of = steady.iter().filter(|c| c.name == name).count();
        assert!(
            of <= 1,
            "{name}: {of} changes on the steady month: {steady:?}"
        );
    }
    // The same month at the stricter threshold for steps sees the slowdown a day later: the
    // default is what makes three days.
    let strict = Norms {
        z_run_steps: 1.5,
        ..Norms::default()
    };
    let late = changes(&load("care-home-month"), &strict);
    let late = late
        .iter()
        .find(|c| c.name == "Mr Park" && c.rule == Rule::FewerSteps)
        .expect("seen later");
    assert!(late.date.as_str() > slow.as_str(), "{late:?}");
}
