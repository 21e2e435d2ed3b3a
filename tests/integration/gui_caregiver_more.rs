//! A caregiver's day in the window, continued.

use crate::gui::{harness, open_log_at, root};
use crate::gui_caregiver::{
    connect_pty, log_with_site, map_width, wait_for_corrected_tracks, watch_source,
};
use egui_kittest::kittest::Queryable as _;
use pns_station::app::Feed;

/// The wheel zooms the map about the pointer (it does not pan); a drag pans.
#[test]
fn the_wheel_zooms_the_map_and_a_drag_pans_it() {
    let mut h = harness("zoom");
    open_log_at(&mut h, &root().join("sample-logs/square-walk.pnslog"));
    h.run_steps(3);
    let before = h.state().view.map_bounds.expect("bounds");
    let width = map_width(&h);
    // The middle of the window is on the map.
    let middle = egui::pos2(600.0, 450.0);
    h.event(egui::Event::PointerMoved(middle));
    h.run_steps(1);
    h.event(egui::Event::MouseWheel {
        unit: egui::MouseWheelUnit::Line,
        delta: egui::vec2(0.0, 3.0),
        phase: egui::TouchPhase::Move,
        source: egui::MouseWheelSource::Unknown,
        modifiers: egui::Modifiers::NONE,
    });
    h.run_steps(30);
    let zoomed = map_width(&h);
    assert!(
        zoomed < width * 0.9,
        "wheel up zooms in: {width:.1} m → {zoomed:.1} m"
    );
    let after = h.state().view.map_bounds.expect("bounds");
    // About the pointer: the map's middle stays where it was (within a few metres).
    let centre = |b: [f64; 4]| (f64::midpoint(b[0], b[2]), f64::midpoint(b[1], b[3]));
    let (c0, c1) = (centre(before), centre(after));
    assert!((c0.0 - c1.0).abs() < width * 0.2 && (c0.1 - c1.1).abs() < width * 0.2);
    // A drag pans, the scale kept.
    h.drag_at(middle);
    h.run_steps(1);
    for k in 1..=10 {
        h.hover_at(middle + egui::vec2(20.0 * k as f32, 0.0));
        h.run_steps(1);
    }
    h.drop_at(middle + egui::vec2(200.0, 0.0));
    h.run_steps(2);
    let panned = h.state().view.map_bounds.expect("bounds");
    assert!(panned[0] < after[0] - 1.0, "{after:?} → {panned:?}");
    assert_eq!((map_width(&h) * 100.0) as i64, (zoomed * 100.0) as i64);
}

/// Right after a jump to 12:30 the corrected tracks are not there yet: the map says so (with
/// how far they are) and shows plain dead reckoning, until they are.
#[test]
fn the_map_says_while_corrected_tracks_are_computed() {
    let mut h = harness("computing");
    open_log_at(&mut h, &root().join("sample-logs/care-home-day.pnslog.gz"));
    let day = {
        let s = h.state().session();
        s.zone().day_start(s.feed.now_unix_s())
    };
    h.state_mut().session().seek(day + 12.5 * 3600.0);
    h.run_steps(2);
    let p = h.state().session().tracks_progress();
    assert!(p.is_some_and(|p| p < 1.0), "{p:?}");
    assert!(
        h.query_by_label_contains("Computing corrected tracks")
            .is_some()
    );
    wait_for_corrected_tracks(&mut h);
    h.run_steps(2);
    assert!(h.state().session().tracks_progress().is_none());
    assert!(
        h.query_by_label_contains("Computing corrected tracks")
            .is_none()
    );
}

/// Plain words on the wearer cards: the battery as a level (volts on hover), the settings as
/// sent or not; no volts or jargon in the card's text.
#[test]
fn wearer_cards_speak_plainly() {
    assert_eq!(pns_station::ui::battery_level(4100, 3400).0, "full");
    assert_eq!(pns_station::ui::battery_level(3700, 3400).0, "ok");
    assert_eq!(pns_station::ui::battery_level(3300, 3400).0, "low");
    assert_eq!(pns_station::ui::battery_level(3100, 3400).0, "replace");
    let mut h = harness("cards");
    open_log_at(&mut h, &root().join("sample-logs/care-home-day.pnslog.gz"));
    h.state_mut().session().seek(f64::INFINITY);
    h.run_steps(3);
    let labels: Vec<String> = h
        .get_all_by_role(egui::accesskit::Role::Label)
        .filter_map(|n| n.value())
        .collect();
    assert!(
        labels.iter().any(|l| l.starts_with("battery ")),
        "{labels:?}"
    );
    // No settings sent: nothing said of them (it is the usual state, nothing to do).
    assert!(
        !labels.iter().any(|l| l.starts_with("settings: ")),
        "{labels:?}"
    );
    // A quiet minute is "resting": the counts cannot tell sitting from lying in bed.
    assert!(labels.iter().any(|l| l == "resting"), "{labels:?}");
    assert!(!labels.iter().any(|l| l == "sitting"), "{labels:?}");
    assert!(
        !labels
            .iter()
            .any(|l| l.contains(" V ·") || l.contains("unit's own") || l.contains("Live Live")),
        "{labels:?}"
    );
}

/// Home and End go to the day's start and end; a replay speed chosen is kept for the next
/// log; the speeds offered include 100×.
#[test]
fn home_end_and_a_remembered_speed() {
    let speeds = pns_station::replay::Playback::SPEEDS;
    assert_eq!(
        speeds.map(|s| s as i64),
        [1, 2, 5, 10, 30, 60, 100, 300, 1000, 3600, 10_000]
    );
    let mut h = harness("home-end");
    open_log_at(&mut h, &root().join("sample-logs/care-home-day.pnslog.gz"));
    let (t0, t1) = match &h.state().session().feed {
        Feed::Log(l) => l.replay.span_s(),
        _ => panic!("a log"),
    };
    h.key_press(egui::Key::End);
    h.run_steps(2);
    assert_eq!(h.state().session().feed.now_unix_s() as i64, t1 as i64);
    h.key_press(egui::Key::Home);
    h.run_steps(2);
    assert_eq!(h.state().session().feed.now_unix_s() as i64, t0 as i64);
    // Play at the end plays again from the start.
    h.key_press(egui::Key::End);
    h.run_steps(2);
    h.key_press(egui::Key::Space);
    h.run_steps(1);
    match &h.state().session().feed {
        Feed::Log(l) => {
            assert!(l.playback.playing);
            assert!(l.playback.t_s - t0 < 60.0, "{} s in", l.playback.t_s - t0);
        }
        _ => panic!("a log"),
    }
    h.key_press(egui::Key::Space);
    h.run_steps(1);
    h.get_by_label("Speed").click();
    h.run_steps(2);
    h.get_by_label("100×").click();
    h.run_steps(2);
    assert_eq!(h.state().view.persisted.replay_speed as i64, 100);
    // A log on a site in Seoul holds two local days (it starts at 09:00 there): End stops at
    // local midnight, not at the log's end; Home then goes back to the log's start.
    let seoul = log_with_site(
        "home-end-seoul",
        "care-home-day.pnslog.gz",
        "care-home-day.ron",
        |t| t.replace("timezone: \"UTC\"", "timezone: \"Asia/Seoul\""),
    );
    h.state_mut().view.log_field.clear();
    open_log_at(&mut h, &seoul);
    let zone = h.state().session().zone().clone();
    let t0 = h.state().session().feed.now_unix_s();
    h.key_press(egui::Key::End);
    h.run_steps(2);
    let end = h.state().session().feed.now_unix_s();
    assert_eq!(
        (end + 0.5) as i64,
        zone.next_day_start(zone.day_start(t0)) as i64,
        "End is the local day's end"
    );
    assert_eq!(zone.hm(end + 0.5), "00:00");
    h.key_press(egui::Key::Home);
    h.run_steps(2);
    assert_eq!(h.state().session().feed.now_unix_s() as i64, t0 as i64);
    h.state_mut().view.log_field.clear();
    open_log_at(&mut h, &root().join("sample-logs/square-walk.pnslog"));
    let speed = match &h.state().session().feed {
        Feed::Log(l) => l.playback.speed,
        _ => panic!("a log"),
    };
    assert_eq!(speed as i64, 100, "the next log plays at the speed chosen");
}

/// Live, ← looks back a minute; looking back, Space plays and pauses it, + and − change its
/// pace and → steps on, to live again (the keys did nothing but on a log).
#[test]
fn the_keys_play_a_look_back_as_they_play_a_log() {
    let mut h = harness("look-back-keys");
    h.state_mut()
        .session()
        .set_feed(pns_station::app::Session::demo_feed(8.0 * 3600.0), None);
    h.run_steps(3);
    let back = |h: &egui_kittest::Harness<'static, pns_station::ui::App>| {
        h.state()
            .session()
            .feed
            .back()
            .map(|b| (b.playback.t_s, b.playback.playing, b.playback.speed))
    };
    let live = h.state().session().feed.live_now_unix_s();
    h.key_press(egui::Key::ArrowLeft);
    h.run_steps(2);
    let Some((t, playing, speed)) = back(&h) else {
        panic!("← looks back")
    };
    assert!((t - (live - 60.0)).abs() < 2.0, "{} s back", live - t);
    assert!(!playing);
    h.key_press(egui::Key::Space);
    h.run_steps(1);
    assert_eq!(back(&h).map(|b| b.1), Some(true), "Space plays");
    h.key_press(egui::Key::Plus);
    h.run_steps(1);
    assert!(back(&h).is_some_and(|b| b.2 > speed), "+ is faster");
    h.key_press(egui::Key::Space);
    h.run_steps(1);
    assert_eq!(back(&h).map(|b| b.1), Some(false), "Space pauses");
    h.key_press(egui::Key::ArrowLeft);
    h.run_steps(1);
    let Some((t2, ..)) = back(&h) else {
        panic!("still looking back")
    };
    assert!(
        (t - t2 - 60.0).abs() < 5.0,
        "← a minute further back: {t} → {t2}"
    );
    h.key_press(egui::Key::ArrowRight);
    h.run_steps(1);
    h.key_press(egui::Key::ArrowRight);
    h.run_steps(1);
    assert!(back(&h).is_none(), "→ steps on to live again");
}

/// The demo can be fast-forwarded (at 07:00 nothing happens for a while).
#[test]
fn the_demo_fast_forwards() {
    let mut h = harness("fast-forward");
    h.get_by_label("Demo").click();
    h.run_steps(3);
    let demo_time = |h: &egui_kittest::Harness<'static, pns_station::ui::App>| match &h
        .state()
        .session()
        .feed
    {
        Feed::Demo(d) => d.time_s(),
        _ => panic!("the demo"),
    };
    let before = demo_time(&h);
    h.run_steps(30);
    let real = demo_time(&h) - before;
    h.get_by_label("Fast-forward").click();
    h.run_steps(2);
    let before = demo_time(&h);
    h.run_steps(30);
    let fast = demo_time(&h) - before;
    assert!(
        fast > 30.0 * real,
        "real time {real:.2} s, fast-forward {fast:.2} s"
    );
    assert!(h.query_by_label("Live Live").is_none());
    assert!(h.query_by_label("● Live").is_some());

    // Looking back, the Speed beside Play is the look-back's: a pick paces it and leaves
    // the live day at its own, which is said beside it.
    let live = h.state().session().feed.live_now_unix_s();
    h.state_mut().session().look_back(live - 600.0);
    h.run_steps(2);
    assert!(h.query_by_label("(live runs at 60×)").is_some());
    h.get_by_label("Speed").click();
    h.run_steps(2);
    h.get_by_label("10×").click();
    h.run_steps(2);
    let session = h.state().session();
    let Some(back) = session.feed.back() else {
        panic!("looking back")
    };
    assert!(
        (back.playback.speed - 10.0).abs() < 1e-9,
        "{}",
        back.playback.speed
    );
    let Feed::Demo(d) = &session.feed else {
        panic!("the demo")
    };
    assert!(
        (d.speed - 60.0).abs() < 1e-9,
        "the live day at {}×",
        d.speed
    );
}

/// At 1024×700, 1366×768, 1920×1080 and at 150 % on 1920×1080, with the settings and the
/// alerts open, the map keeps a usable share of the window, the side panels take turns when
/// there is no room for both, and *Fit site* shows every beacon.
#[test]
fn every_screen_keeps_the_map_usable_and_fits_the_site() {
    // The layout is in points: 1920×1080 pixels at 150 % is a window of 1280×720 points.
    for (w, h_px, scale) in [
        (1024.0, 700.0, 1.0),
        (1366.0, 768.0, 1.0),
        (1920.0, 1080.0, 1.0),
        (1920.0, 1080.0, 1.5),
    ] {
        let mut h = harness(&format!("screen-{w}-{scale}"));
        let size = egui::vec2(w / scale, h_px / scale);
        h.set_size(size);
        h.run_steps(2);
        open_log_at(&mut h, &root().join("sample-logs/care-home-day.pnslog.gz"));
        h.state_mut().session().seek(f64::INFINITY);
        h.run_steps(2);
        h.get_by_label("Mrs Kim").click();
        h.run_steps(3);
        h.get_by_label_contains("Alerts:").click();
        h.run_steps(4);
        let map = h.state().view.map_rect.expect("the map is drawn");
        let what = format!("{w}×{h_px} at {scale}: map {map:?} in {size:?}");
        assert!(map.width() >= 0.35 * size.x, "{what}");
        assert!(map.height() >= 0.3 * size.y, "{what}");
        let both = size.x >= pns_station::ui::WIDE_PT;
        // Both panels side by side, or one at a time with tabs (the one opened last in front).
        let shown = |h: &egui_kittest::Harness<'static, pns_station::ui::App>| {
            (
                h.query_by_label("Wearer settings").is_some(),
                h.query_by_label("Acknowledge all").is_some(),
            )
        };
        if both {
            assert_eq!(shown(&h), (true, true), "{what}");
        } else {
            assert_eq!(shown(&h), (false, true), "{what}");
            h.get_by_label("Settings").click();
            h.run_steps(3);
            assert_eq!(shown(&h), (true, false), "{what}");
        }
        // Fit site: every beacon inside the map.
        h.get_by_label("Fit site").click();
        h.run_steps(3);
        let b = h.state().view.map_bounds.expect("bounds");
        let session = h.state().session();
        let st = session.feed.station().expect("station");
        for beacon in st.beacons.values().filter_map(|b| b.config.as_ref()) {
            assert!(
                (b[0]..=b[2]).contains(&beacon.east_m) && (b[1]..=b[3]).contains(&beacon.north_m),
                "{what}: {} at ({}, {}) outside {b:?}",
                beacon.name,
                beacon.east_m,
                beacon.north_m
            );
        }
    }
}

/// A port that was open and went away (the adapter pulled) is tried for ever, however long
/// it stays away: only a port that never opened is given up.
#[test]
fn a_port_that_was_open_is_retried_past_the_give_up() {
    let mut h = harness("keeps-trying");
    let master = connect_pty(&mut h);
    drop(master);
    let seen = watch_source(&mut h, 5.0, |_| false);
    assert!(
        seen.iter()
            .any(|s| s.contains("reconnecting") || s.contains("trying again")),
        "{seen:#?}"
    );
    assert!(!seen.iter().any(|s| s.contains("stopped")), "{seen:#?}");
}

/// The care-home day at 12:30, at 1024×700 and 1920×1080, Mrs Kim selected (her beacons'
/// labels carry a second line): no label covers another or a resident's dot or a beacon's
/// square, every resident is named, those in one room share a list, every label is inside
/// the map, and at the large size every room is named.
#[test]
fn the_map_labels_overlap_nothing_on_small_and_large_screens() {
    for (w, h_px) in [(1024.0, 700.0), (1920.0, 1080.0)] {
        let mut h = harness(&format!("labels-{w}"));
        h.set_size(egui::vec2(w, h_px));
        h.run_steps(2);
        open_log_at(&mut h, &root().join("sample-logs/care-home-day.pnslog.gz"));
        h.get_by_label("Go to").click();
        h.run_steps(1);
        h.get_by_label("Go to").type_text("12:30");
        h.run_steps(1);
        h.key_press(egui::Key::Enter);
        h.run_steps(3);
        wait_for_corrected_tracks(&mut h);
        h.get_by_label("Mrs Kim").click();
        h.get_by_label("Fit site").click();
        h.run_steps(4);
        let what = format!("{w}×{h_px}");
        let drawn = h.state().view.map_labels.clone();
        let map = h.state().view.map_rect.expect("the map is drawn");
        let labels = &drawn.labels;
        assert!(!labels.is_empty(), "{what}: no labels");
        let overlap = |a: &egui::Rect, b: &egui::Rect| a.intersect(*b).is_positive();
        for (i, a) in labels.iter().enumerate() {
            assert!(
                map.contains_rect(a.rect),
                "{what}: {:?} at {:?} outside the map {map:?}",
                a.text,
                a.rect
            );
            for m in &drawn.marks {
                assert!(!overlap(&a.rect, m), "{what}: {:?} covers a mark", a.text);
            }
            for b in &labels[i + 1..] {
                assert!(
                    !overlap(&a.rect, &b.rect),
                    "{what}: {:?} and {:?} overlap",
                    a.text,
                    b.text
                );
            }
        }
        let session = h.state().session();
        let st = session.feed.station().expect("station");
        let residents: Vec<&str> = labels
            .iter()
            .filter(|l| !l.room)
            .map(|l| l.text.as_str())
            .collect();
        for (id, wearer) in &st.wearers {
            let name = wearer.config.name.as_str();
            let with: Vec<&&str> = residents
                .iter()
                .filter(|t| t.lines().any(|l| l == name))
                .collect();
            if drawn.off_map.iter().any(|n| n == name) {
                // Named at the map's edge, with an arrow towards them.
                assert!(with.is_empty(), "{what}: {name} is off the map but named");
                let edge = residents
                    .iter()
                    .filter(|t| t.ends_with(&format!(" {name}")));
                assert_eq!(
                    edge.count(),
                    1,
                    "{what}: {name} not at the edge: {residents:?}"
                );
                continue;
            }
            assert_eq!(with.len(), 1, "{what}: {name} named {} times", with.len());
            // Those in the same room (as the cards say) are on the same list.
            let room = |id: u16| {
                session
                    .presence(id)
                    .and_then(|p| p.current())
                    .and_then(|v| v.room)
            };
            for (other, o) in &st.wearers {
                if other != id && room(*other).is_some() && room(*other) == room(*id) {
                    assert!(
                        with[0].lines().any(|l| l == o.config.name),
                        "{what}: {name} and {} share a room, not a label",
                        o.config.name
                    );
                }
            }
        }
        assert!(
            drawn.off_map.len() < st.wearers.len(),
            "{what}: nobody on the map"
        );
        let rooms = labels.iter().filter(|l| l.room).count();
        // The rooms whose middle is on the map.
        let b = h.state().view.map_bounds.expect("bounds");
        let in_view = st
            .rooms
            .iter()
            .filter(|r| {
                let (e, n) = r.middle();
                (b[0]..=b[2]).contains(&e) && (b[1]..=b[3]).contains(&n)
            })
            .count();
        if w > 1500.0 {
            assert_eq!(rooms, in_view, "{what}: {labels:?}");
        } else {
            assert!(
                2 * rooms >= in_view,
                "{what}: {rooms} room names of {in_view}"
            );
        }
    }
}

/// The caregiver's screen speaks in their words: no frame counters, radio fit, baud, API mode,
/// encryption or raw bytes on it; all of those are in the Station node panel.
#[test]
fn engineering_terms_are_in_the_installers_panel_not_on_the_main_screen() {
    let mut h = harness("words");
    h.set_size(egui::vec2(1366.0, 768.0));
    open_log_at(&mut h, &root().join("sample-logs/care-home-day.pnslog.gz"));
    h.run_steps(3);
    let terms = [
        "Frames ok",
        "frames ok",
        "Radio:",
        "Baud",
        "API 2",
        "encrypted",
        "raw",
        "messages lost",
    ];
    let shown = |h: &egui_kittest::Harness<'static, pns_station::ui::App>, t: &str| {
        h.query_by_label_contains(t).is_some()
    };
    for t in terms {
        assert!(!shown(&h, t), "{t:?} on the main screen");
    }
    h.get_all_by_label("Station node")
        .next()
        .expect("the button")
        .click();
    h.run_steps(3);
    for t in [
        "Frames ok",
        "Radio:",
        "Baud",
        "API mode",
        "Encryption",
        "Messages lost",
    ] {
        assert!(shown(&h, t), "{t:?} not in the Station node panel");
    }
}
