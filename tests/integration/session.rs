//! The application core without a window: a session opens a log, its corrected tracks are
//! computed on their own thread and come out the same as the filter run in line; a settings
//! change recomputes them; a demo's bytes reach the worker as they arrive.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use pns_station::app::{Feed, Session};
use pns_station::model::fusion::FusionCache;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn settings_in(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pns-session-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir.join("wearers.ron")
}

fn wait_for_tracks(s: &mut Session) {
    let until = Instant::now() + Duration::from_mins(1);
    while !s.tracks_caught_up() {
        assert!(Instant::now() < until, "the tracks never caught up");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Every wearer's corrected track on the worker, against the filter run in line on `st`.
fn assert_same_tracks(s: &Session, st: &pns_station::model::Station) {
    let inline = FusionCache::of(st);
    for id in st.wearers.keys() {
        let a = s.tracks.get(*id).expect("worker track");
        let b = inline.get(*id).expect("inline track");
        assert!(!b.track.is_empty(), "wearer {id} has a corrected track");
        assert_eq!(a.track, b.track, "wearer {id}");
        assert_eq!(a.fixes, b.fixes, "wearer {id}");
    }
}

#[test]
fn a_logs_corrected_tracks_come_from_the_worker_as_the_filter_gives_them() {
    let log = root().join("sample-logs/square-walk.pnslog");
    let mut s = Session::new(Feed::None("start".into()), settings_in("log"));
    s.open_log(&log);
    wait_for_tracks(&mut s);
    let mut end = pns_station::app::open_log(&log, None).expect("open");
    end.run_to_end();
    assert_same_tracks(&s, end.station());
    // A new stride: the worker recomputes that wearer's track.
    let mut c = end.station().wearers[&1].config.clone();
    c.stride_m = 0.8;
    s.apply_settings(c.clone());
    end.station_mut()
        .wearers
        .get_mut(&1)
        .expect("wearer")
        .set_config(c);
    wait_for_tracks(&mut s);
    assert_same_tracks(&s, end.station());
}

#[test]
fn a_demos_bytes_reach_the_worker_as_they_arrive() {
    let mut s = Session::new(Session::demo_feed(8.0 * 3600.0), settings_in("demo"));
    for _ in 0..20 {
        s.tick(1.0);
    }
    wait_for_tracks(&mut s);
    let Feed::Demo(d) = &s.feed else {
        panic!("a demo")
    };
    let st = d.station.clone();
    assert_same_tracks(&s, &st);
}

#[test]
fn the_track_drawn_for_an_earlier_time_is_the_track_as_it_stood_then() {
    let log = root().join("sample-logs/square-walk.pnslog");
    let mut s = Session::new(Feed::None("start".into()), settings_in("earlier"));
    s.open_log(&log);
    wait_for_tracks(&mut s);
    let mut then = pns_station::app::open_log(&log, None).expect("open");
    let (t0, t1) = then.span_s();
    for k in 1..=6 {
        let t = t0 + (t1 - t0) * f64::from(k) / 7.0;
        then.seek(t);
        let inline = FusionCache::of(then.station());
        for id in then.station().wearers.keys() {
            let was = &inline.get(*id).expect("inline").track;
            let drawn = s.tracks.get(*id).expect("worker").track_until(t);
            assert_eq!(drawn.len(), was.len(), "wearer {id} at {t}");
            // Every point but the newest is final then; the newest may have moved on since
            // (a still wearer's estimate).
            let n = was.len().saturating_sub(1);
            assert_eq!(drawn[..n], was[..n], "wearer {id} at {t}");
        }
    }
}

/// A live session holds one day at a time: at midnight (UTC) the model and the history
/// start anew where the wearers are, the corrected track goes on from its last point, and
/// the day before is in the logs only.
#[test]
fn a_live_day_ends_at_midnight_and_the_next_starts_where_the_wearers_are() {
    use pns_station::app::Demo;
    let text =
        std::fs::read_to_string(root().join("assets/scenarios/square-walk.ron")).expect("scenario");
    let mut scenario =
        pns_station::sim::scenario::Scenario::from_ron(&text, "square-walk.ron").expect("ron");
    let midnight = 20_000 * 86_400;
    scenario.start_unix_s = midnight - 45;
    let mut s = Session::new(
        Feed::Demo(Box::new(Demo::new(scenario, 0.0))),
        settings_in("midnight"),
    );
    let time = |s: &Session| match &s.feed {
        Feed::Demo(d) => d.now_unix_s(),
        _ => panic!("a demo"),
    };
    // Half a second before midnight, then the tracks caught up: the next step crosses it.
    while time(&s) < midnight as f64 - 0.5 {
        s.tick(0.5);
    }
    wait_for_tracks(&mut s);
    let before = s.tracks.positions()[&1];
    let steps_before = match &s.feed {
        Feed::Demo(d) => d.station.wearers[&1].steps.len(),
        _ => unreachable!(),
    };
    assert!(
        (20..100).contains(&steps_before),
        "midnight is mid-walk: {steps_before} steps before"
    );
    for _ in 0..80 {
        s.tick(1.0);
    }
    wait_for_tracks(&mut s);
    let Feed::Demo(d) = &s.feed else {
        unreachable!()
    };
    let w = &d.station.wearers[&1];
    assert_eq!(
        w.origin,
        Some(before),
        "the day starts at the corrected position"
    );
    assert!(!w.steps.is_empty(), "walked after midnight");
    assert!(
        w.steps.iter().all(|e| e.t_s >= midnight as f64),
        "the day before is not held"
    );
    assert!(d.history.start_unix_s() >= midnight as f64);
    // The minutes before midnight stay for the alerts to judge a stretch that runs through it.
    assert!(
        w.minutes
            .keys()
            .any(|m| (*m as f64) * 60.0 < midnight as f64),
        "the minutes of the evening"
    );
    // Looking back within the day replays from the day's start to the same model.
    let mut back = d.history.replay().expect("replay");
    back.run_to_end();
    // (The log keeps times to the microsecond.)
    let b = &back.station().wearers[&1];
    let totals = |w: &pns_station::model::WearerState| {
        w.steps.iter().map(|e| e.step_total).collect::<Vec<_>>()
    };
    assert_eq!(totals(b), totals(w));
    let places = |w: &pns_station::model::WearerState| {
        w.track.iter().map(|p| (p.1, p.2)).collect::<Vec<_>>()
    };
    assert_eq!(places(b), places(w));
    // The corrected track starts at the day's origin and is the filter's over the day.
    assert_eq!(s.tracks.get(1).expect("track").start, before);
    assert_same_tracks(&s, &d.station);
}

/// Looking back at the demo, the speed chosen is the look-back's: it plays an hour ago at
/// 60× while the live day goes on at its own pace (before, the speed beside Play sped up the
/// hidden live day and the look-back stayed at 1×).
#[test]
fn a_look_back_plays_at_the_speed_chosen_and_the_live_day_keeps_its_own() {
    let mut s = Session::new(Session::demo_feed(8.0 * 3600.0), settings_in("look-back"));
    s.tick(1.0);
    let live = s.feed.live_now_unix_s();
    s.look_back(live - 3600.0);
    s.set_speed(60.0);
    s.toggle_play();
    let from = s.feed.now_unix_s();
    for _ in 0..10 {
        s.tick(1.0);
    }
    let looked = s.feed.now_unix_s() - from;
    let lived = s.feed.live_now_unix_s() - live;
    assert!(
        (looked - 600.0).abs() < 2.0,
        "the look-back played {looked} s in 10 s"
    );
    assert!(
        (lived - 10.0).abs() < 1.5,
        "the live day ran {lived} s in 10 s"
    );
    // Looking back again keeps the pace chosen.
    s.look_back(live + 5.0);
    let Some(b) = s.feed.back() else {
        panic!("looking back")
    };
    assert!(
        (b.playback.speed - 60.0).abs() < 1e-9,
        "{}",
        b.playback.speed
    );
}

/// The demo's clock keeps real time at 1×, stepped as the station core steps it (every 50
/// ms): the simulation runs in whole samples, and each step counted from the sample it
/// stopped on gained a part of one (18 % fast).
#[test]
fn the_demo_keeps_real_time_step_by_step() {
    let mut s = Session::new(Session::demo_feed(8.0 * 3600.0), settings_in("demo-clock"));
    s.tick(0.05);
    let from = s.feed.now_unix_s();
    for _ in 0..200 {
        s.tick(0.05);
    }
    let ran = s.feed.now_unix_s() - from;
    assert!(
        (ran - 10.0).abs() < 0.05,
        "10 s stepped, the demo ran {ran} s"
    );
}

/// A look-back played fast reaches the moment it began (the end of its snapshot of the day):
/// it plays on through what came since, and is live again once it has caught up (it stayed
/// paused there, "looking back", while the live day went on).
#[test]
fn a_fast_look_back_plays_on_past_its_start_and_catches_up_with_live() {
    let mut s = Session::new(Session::demo_feed(8.0 * 3600.0), settings_in("catch-up"));
    s.tick(1.0);
    let began = s.feed.live_now_unix_s();
    s.look_back(began - 120.0);
    s.set_speed(60.0);
    s.toggle_play();
    s.tick(1.0);
    let Some(b) = s.feed.back() else {
        panic!("still looking back")
    };
    assert!(
        b.playback.playing && b.playback.t_s < began - 30.0,
        "{}",
        b.playback.t_s
    );
    for _ in 0..4 {
        s.tick(1.0);
    }
    assert!(s.feed.back().is_none(), "caught up, and live again");
}
