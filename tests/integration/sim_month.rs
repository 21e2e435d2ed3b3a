//! A simulated month (issue 31): a template day expanded into many with seeded variation, the
//! scripted changes where the file puts them and nowhere else, a bad `days` block refused by
//! name, and a run of days written one log a day, as the recorder writes a live site's, with
//! each day's truth beside it.

use std::path::{Path, PathBuf};

use pns_station::algo::rooms::{RoomKind, room_at};
use pns_station::sim::scenario::Scenario;
use pns_station::sim::scenario::days::{PlannedDay, by_day};
use pns_station::sim::truth::Truth;

use crate::util::scenario;

const PARK: u16 = 2;
const CHOI: u16 = 4;

/// Whether a point is in one of the site's bathrooms.
fn in_bathroom(s: &Scenario, p: (f64, f64)) -> bool {
    let rooms = &s.site.rooms;
    room_at(rooms, p.0, p.1).is_some_and(|i| rooms[i].kind == RoomKind::Bathroom)
}

/// A wearer's expanded schedule, day by day.
fn plan(s: &Scenario, id: u16) -> Vec<PlannedDay> {
    let w = s.wearers.iter().find(|w| w.id == id).expect("wearer");
    let days = s.days.as_ref().expect("days").count;
    by_day(w, &w.schedule, |p| in_bathroom(s, p), days)
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn median(v: &[f64]) -> f64 {
    let mut v = v.to_vec();
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn sd(v: &[f64]) -> f64 {
    let m = mean(v);
    (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt()
}

fn month_text() -> String {
    std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/care-home-month.ron"),
    )
    .expect("read")
}

#[test]
fn a_month_expands_the_same_from_its_seed_and_to_other_days_from_another() {
    let a = scenario("care-home-month");
    let b = scenario("care-home-month");
    assert!(
        (a.duration_s - 30.0 * 86_400.0).abs() < 1e-6,
        "{}",
        a.duration_s
    );
    assert!(a.wearers.iter().all(|w| w.charged_every_h == Some(24.0)));
    for (x, y) in a.wearers.iter().zip(&b.wearers) {
        assert_eq!(x.schedule, y.schedule, "{}", x.name);
        // The days fill the month: the last item ends at its end.
        let t = pns_station::sim::scenario::days::timeline(x, &x.schedule);
        let end = t.last().expect("items").end_s;
        assert!((end - a.duration_s).abs() < 1.0, "{}: {end}", x.name);
    }
    let text = month_text().replace("seed: 20260302", "seed: 7");
    let c = Scenario::from_ron(&text, "other seed").expect("loads");
    for (x, y) in a.wearers.iter().zip(&c.wearers) {
        assert_ne!(
            x.schedule, y.schedule,
            "{}: the same days from another seed",
            x.name
        );
    }
}

#[test]
fn wake_ups_bedtimes_and_steps_vary_from_day_to_day_as_a_residents_do() {
    let s = scenario("care-home-month-steady");
    for w in &s.wearers {
        let days = plan(&s, w.id);
        let wake: Vec<f64> = days
            .iter()
            .map(|d| d.wake_s.expect("a wake-up") / 60.0)
            .collect();
        let bed: Vec<f64> = days
            .iter()
            .map(|d| d.bed_s.expect("a bedtime") / 60.0)
            .collect();
        let steps: Vec<f64> = days.iter().map(|d| d.steps).collect();
        // The file asks for 20 and 25 min of spread: tens of minutes, neither none nor hours.
        assert!(
            (10.0..=35.0).contains(&sd(&wake)),
            "{}: wake sd {}",
            w.name,
            sd(&wake)
        );
        assert!(
            (10.0..=40.0).contains(&sd(&bed)),
            "{}: bed sd {}",
            w.name,
            sd(&bed)
        );
        let (lo, hi) = (
            steps.iter().copied().fold(f64::INFINITY, f64::min),
            steps.iter().copied().fold(0.0, f64::max),
        );
        assert!(hi > 1.1 * lo, "{}: steps {lo}..{hi}", w.name);
        // Around the template's own times (06:40 to 07:15 up, 20:00 to 21:00 to bed).
        assert!(
            (380.0..=455.0).contains(&mean(&wake)),
            "{}: {}",
            w.name,
            mean(&wake)
        );
        assert!(
            (1190.0..=1285.0).contains(&mean(&bed)),
            "{}: {}",
            w.name,
            mean(&bed)
        );
    }
}

#[test]
fn the_slowdown_falls_to_its_share_over_its_week_and_not_before() {
    let changed = scenario("care-home-month");
    let steady = scenario("care-home-month-steady");
    let park: Vec<f64> = plan(&changed, PARK).iter().map(|d| d.steps).collect();
    let usual: Vec<f64> = plan(&steady, PARK).iter().map(|d| d.steps).collect();
    // The same days until day 15 (index 14)...
    assert_eq!(park[..14], usual[..14]);
    let share: Vec<f64> = park.iter().zip(&usual).map(|(a, b)| a / b).collect();
    // ... then never more, falling over the week to 60 % and staying there.
    assert!(share[14..].iter().all(|s| *s <= 1.0), "{share:?}");
    let first_days = mean(&share[14..17]);
    let last_days = mean(&share[21..]);
    assert!((0.52..=0.68).contains(&last_days), "{share:?}");
    assert!(first_days > last_days + 0.1, "{share:?}");
    // The others' days are untouched by it (Mr Choi's change is at night, from day 18).
    for w in [1, 3] {
        let a: Vec<f64> = plan(&changed, w).iter().map(|d| d.steps).collect();
        let b: Vec<f64> = plan(&steady, w).iter().map(|d| d.steps).collect();
        assert_eq!(a, b, "wearer {w}");
    }
}

#[test]
fn the_night_visits_start_on_their_day_and_not_before() {
    let changed = plan(&scenario("care-home-month"), CHOI);
    let steady = plan(&scenario("care-home-month-steady"), CHOI);
    for (d, (c, s)) in changed.iter().zip(&steady).enumerate() {
        let day = d + 1;
        if day < 18 {
            assert_eq!(c, s, "day {day}");
            assert!(c.night_visits <= 1, "day {day}: {c:?}");
        } else {
            // Two or three of the change's, beside the odd usual one.
            assert!((2..=4).contains(&c.night_visits), "day {day}: {c:?}");
        }
        assert!(s.night_visits <= 1, "steady day {day}: {s:?}");
    }
}

#[test]
fn the_steady_month_keeps_each_residents_level() {
    let s = scenario("care-home-month-steady");
    for w in &s.wearers {
        let days = plan(&s, w.id);
        let steps: Vec<f64> = days.iter().map(|d| d.steps).collect();
        // Medians: a skipped exercise session is a day's event (Mrs Kim's is two thirds of her
        // steps), not a change of level.
        let (early, late) = (median(&steps[..15]), median(&steps[15..]));
        assert!(
            (late / early - 1.0).abs() < 0.1,
            "{}: {early} then {late}",
            w.name
        );
        let nights: Vec<u32> = days.iter().map(|d| d.night_visits).collect();
        let (a, b): (u32, u32) = (nights[..15].iter().sum(), nights[15..].iter().sum());
        assert!(b <= a + 4, "{}: night visits {a} then {b}", w.name);
        assert!(nights.iter().all(|n| *n <= 1), "{}: {nights:?}", w.name);
    }
}

/// A small site of two days: one resident, Mr Choi's room and way to the bathroom, who starts
/// getting up at night on day 2. Sampled at 10 Hz to keep it quick.
const TWO_DAYS: &str = r#"Scenario(
    name: "two-nights", duration_s: 86400.0, seed: 5, rate_hz: 10.0,
    days: Some(Days(
        count: 2,
        residents: [Resident(wearer: 4, bathroom: [(36.0, 13.0), (1.5, 13.0)])],
        changes: [NightVisits(wearer: 4, from_day: 2, per_night: (2, 3))],
    )),
    site: Site(timezone: "UTC", beacons: [
        Beacon(id: 101, name: "Lounge", address: 0x0013A20040A10065, east_m: 6.0, north_m: 5.0),
        Beacon(id: 103, name: "Corridor", address: 0x0013A20040A10067, east_m: 20.0, north_m: 12.0),
        Beacon(id: 105, name: "East rooms", address: 0x0013A20040A10069, east_m: 32.0, north_m: 19.0),
    ], rooms: [
        Room(name: "Bathroom", kind: bathroom, polygon: [(0.0, 11.0), (3.0, 11.0), (3.0, 15.0), (0.0, 15.0)]),
        Room(name: "Lounge", polygon: [(0.0, 0.0), (19.0, 0.0), (19.0, 11.0), (0.0, 11.0)]),
    ]),
    wearers: [Wearer(id: 4, name: "Mr Choi", address: 0x0013A20040B20004, placement: waist,
        stride_m: 0.58, start: (36.0, 18.0),
        schedule: [
            Lie(s: 25200.0),
            Walk(path: [(36.0, 13.0), (6.0, 13.0), (6.0, 10.0), (8.0, 3.0)]),
            Sit(s: 36000.0),
            Walk(path: [(6.0, 10.0), (6.0, 13.0), (36.0, 13.0), (36.0, 18.0)]),
            Lie(s: 36000.0),
        ])],
)"#;

/// Entries into the bathroom between midnight and 06:00 in a day's truth (its first point is
/// where the day before left the wearer, no entry).
fn night_entries(s: &Scenario, t: &Truth) -> usize {
    let inside: Vec<bool> = t
        .track
        .iter()
        .map(|p| in_bathroom(s, (p.east_m, p.north_m)))
        .collect();
    t.track
        .iter()
        .skip(1)
        .zip(inside.windows(2))
        .filter(|(p, w)| w[1] && !w[0] && p.t_s < 6.0 * 3600.0)
        .count()
}

fn run(args: &[&str]) -> (i32, String, String) {
    let _children = crate::util::children();
    let out = crate::util::station_command()
        .args(args)
        .output()
        .expect("run");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn days_are_written_one_log_a_day_with_their_truth_and_the_nights_show_in_it() {
    let dir = std::env::temp_dir().join(format!("pns-month-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let file = dir.join("two-nights.ron");
    std::fs::write(&file, TWO_DAYS).expect("write");
    let out = dir.join("logs");
    let args = [
        "simulate",
        "--scenario",
        file.to_str().expect("utf-8"),
        "--out-dir",
    ];
    let (code, stdout, stderr) = run(&[&args[..], &[out.to_str().expect("utf-8")]].concat());
    assert_eq!(code, 0, "{stderr}");
    let said: serde_json::Value = serde_json::from_str(stdout.trim()).expect("json");
    let logs: Vec<PathBuf> = [
        "pns-20260302-000000.000.pnslog",
        "pns-20260303-000000.000.pnslog",
    ]
    .iter()
    .map(|n| out.join(n))
    .collect();
    assert_eq!(said["logs"].as_array().map(Vec::len), Some(2), "{said}");
    let s = Scenario::from_ron(TWO_DAYS, "two-nights").expect("scenario");
    let planned = plan(&s, CHOI);
    for (d, log) in logs.iter().enumerate() {
        let bytes = std::fs::read(log).expect("a log a day, named as the recorder names it");
        let (header, _) = pns_station::record::parse_header(&bytes).expect("header");
        let midnight = 1_772_409_600 + 86_400 * d as i64;
        assert_eq!(header.start_unix_us, midnight * 1_000_000);
        assert!(pns_station::app::site_path(log).is_file());
        let t = Truth::beside(log).expect("its truth beside it");
        assert_eq!(t.start_unix_s, midnight);
        assert!(t.step_times.iter().all(|s| (0.0..86_400.0).contains(&s.1)));
        // The true steps are the plan's, and the wake-up when it said (the first step of the
        // day is the walk out of bed, or a night's visit).
        let steps = t.step_times.len() as f64;
        assert!(
            (steps - planned[d].steps).abs() <= 0.02 * planned[d].steps + 2.0,
            "{steps}"
        );
        let visits = night_entries(&s, &t);
        if d == 0 {
            assert_eq!(visits, 0, "day 1 has no night visits");
            let first = t.step_times.first().expect("steps").1;
            let wake = planned[0].wake_s.expect("wake");
            assert!(
                (first - wake).abs() < 5.0,
                "first step {first}, planned {wake}"
            );
        } else {
            assert!((2..=3).contains(&visits), "day 2: {visits} visits");
            assert_eq!(visits as u32, planned[1].night_visits);
        }
    }
    // The folder replays as the station's month of logs does.
    let (code, stdout, stderr) = run(&["replay", out.to_str().expect("utf-8"), "--summary"]);
    assert_eq!(code, 0, "{stderr}");
    let summary: serde_json::Value = serde_json::from_str(stdout.trim()).expect("json");
    assert_eq!(summary["wearers"][0]["name"], "Mr Choi", "{summary}");
    // Its days summarised, one file a day.
    let kept = dir.join("days");
    let (code, stdout, stderr) = run(&[
        "days",
        out.to_str().expect("utf-8"),
        "--out",
        kept.to_str().expect("utf-8"),
    ]);
    assert_eq!(code, 0, "{stderr}");
    let said: serde_json::Value = serde_json::from_str(stdout.trim()).expect("json");
    assert_eq!(said["written"].as_array().map(Vec::len), Some(2), "{said}");
    // A second run into the same folder is refused: a replay would mix the two.
    let (code, _, stderr) = run(&[&args[..], &[out.to_str().expect("utf-8")]].concat());
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("already holds 2 session logs"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A one-wearer month of text whose `days` block is `days` (and the rest as given).
fn with_days(days: &str) -> String {
    TWO_DAYS.replace(
        "Some(Days(
        count: 2,
        residents: [Resident(wearer: 4, bathroom: [(36.0, 13.0), (1.5, 13.0)])],
        changes: [NightVisits(wearer: 4, from_day: 2, per_night: (2, 3))],
    ))",
        days,
    )
}

#[test]
fn a_bad_days_block_is_refused_naming_what_is_wrong() {
    let way = "residents: [Resident(wearer: 4, bathroom: [(36.0, 13.0), (1.5, 13.0)])]";
    let cases = [
        ("Some(Days(count: 0))".to_owned(), "days: count 0 must be in 1..=92"),
        ("Some(Days(count: 93))".to_owned(), "days: count 93"),
        ("Some(Days(count: 3, vary: Vary(wake_min: -5.0)))".to_owned(), "days: vary: wake_min -5"),
        ("Some(Days(count: 3, vary: Vary(skip: 1.5)))".to_owned(), "skip 1.5 must be in 0..=1"),
        ("Some(Days(count: 3, colour: 1))".to_owned(), "colour"),
        (
            "Some(Days(count: 3, changes: [Slowdown(wearer: 4, form_day: 2, over_days: 1, to: 0.5)]))"
                .to_owned(),
            "form_day",
        ),
        (
            "Some(Days(count: 3, changes: [Slowdown(wearer: 9, from_day: 2, over_days: 1, to: 0.5)]))"
                .to_owned(),
            "Slowdown of wearer 9: no such wearer",
        ),
        (
            "Some(Days(count: 3, changes: [Slowdown(wearer: 4, from_day: 4, over_days: 1, to: 0.5)]))"
                .to_owned(),
            "from_day 4 must be one of the days, 1..=3",
        ),
        (
            "Some(Days(count: 3, changes: [Slowdown(wearer: 4, from_day: 2, over_days: 1, to: 0.5)]))"
                .to_owned(),
            // The template has no outings: its trips are the whole day.
            "the least share is 1.00",
        ),
        (
            format!("Some(Days(count: 3, {way}, changes: [NightVisits(wearer: 4, from_day: 2, per_night: (3, 2))]))"),
            "per_night (3, 2)",
        ),
        (
            "Some(Days(count: 3, changes: [NightVisits(wearer: 4, from_day: 2, per_night: (1, 2))]))"
                .to_owned(),
            "no way to the bathroom",
        ),
        (
            format!("Some(Days(count: 3, {way}, changes: [Fall(wearer: 4, day: 2, at: \"25:00\", kind: slip, lie_s: 60.0)]))"),
            "at \"25:00\"",
        ),
        (
            format!("Some(Days(count: 3, {way}, changes: [Fall(wearer: 4, day: 2, at: \"12:00\", kind: slip, lie_s: 60.0)]))"),
            "Fall of wearer 4 on day 2 at 12:00: the wearer is not lying in bed",
        ),
        (
            "Some(Days(count: 3, residents: [Resident(wearer: 4, bathroom: [])]))".to_owned(),
            "days: residents: wearer 4: bathroom needs one or more waypoints",
        ),
    ];
    for (days, want) in cases {
        let text = with_days(&days);
        let e = Scenario::from_ron(&text, "bad.ron")
            .expect_err(&days)
            .to_string();
        assert!(e.contains(want), "{days}\n  said: {e}\n  want: {want}");
    }
    // A file whose days would expand into gigabytes is refused before it is expanded.
    let walk = "Walk(path: [(36.0, 13.0), (36.0, 18.0)]), ";
    let huge = with_days("Some(Days(count: 92))").replace(
        "Lie(s: 25200.0),",
        &format!("Lie(s: 25200.0), {}", walk.repeat(10_000)),
    );
    let e = Scenario::from_ron(&huge, "bad.ron")
        .expect_err("huge")
        .to_string();
    assert!(e.contains("the days may hold at most 2000000"), "{e}");
    // A day that does not end where it began cannot repeat; nor a day longer than a day.
    let elsewhere = TWO_DAYS.replace(
        "(36.0, 13.0), (36.0, 18.0)]),\n            Lie",
        "(36.0, 13.0)]),\n            Lie",
    );
    let e = Scenario::from_ron(&elsewhere, "bad.ron")
        .expect_err("ends elsewhere")
        .to_string();
    assert!(e.contains("not where it begins"), "{e}");
    let long = TWO_DAYS.replace("Sit(s: 36000.0)", "Sit(s: 86000.0)");
    let e = Scenario::from_ron(&long, "bad.ron")
        .expect_err("too long")
        .to_string();
    assert!(e.contains("must fit in 24 h"), "{e}");
    let e = Scenario::from_ron(
        &TWO_DAYS.replace("duration_s: 86400.0", "duration_s: 3600.0"),
        "bad.ron",
    )
    .expect_err("duration")
    .to_string();
    assert!(e.contains("days: duration_s 3600 must be 86400"), "{e}");
}

/// The one-day scenarios have no `days` and are read as before.
#[test]
fn a_scenario_without_days_is_its_own_schedule() {
    let day = scenario("care-home-day");
    assert!(day.days.is_none());
    assert!(
        (day.duration_s - 86_400.0).abs() < 1e-6,
        "{}",
        day.duration_s
    );
    assert!(day.wearers.iter().all(|w| w.charged_every_h.is_none()));
    let path: &Path = Path::new(env!("CARGO_MANIFEST_DIR"));
    let text =
        std::fs::read_to_string(path.join("assets/scenarios/care-home-day.ron")).expect("read");
    let raw: Scenario = ron::from_str(&text).expect("plain RON");
    for (a, b) in day.wearers.iter().zip(&raw.wearers) {
        assert_eq!(a.schedule, b.schedule);
    }
}

/// A unit's clock wraps every 49.7 days (a month of a unit booted weeks before crosses it):
/// its fall watch goes on finding falls after the wrap as before it.
#[test]
fn a_units_fall_watch_goes_on_across_its_clock_wrapping() {
    use pns_station::protocol::pns::{Body as Message, Config};
    use pns_station::sim::body::{Body, Motion, Placement};
    use pns_station::sim::moves::Move;
    use pns_station::sim::unit::Unit;
    // The clock wraps 100 s in; a fall at 30 s, another at 200 s.
    let mut unit = Unit::new(1, u32::MAX - 100_000, 0, Config::default(), false);
    let mut body = Body::new(Placement::Waist, 3);
    let mut ids = std::collections::BTreeSet::new();
    let mut out = Vec::new();
    for i in 0..15_000u32 {
        let t = f64::from(i) * 0.02;
        match i {
            1500 | 10_000 => body.start_move(t, Move::FallSideways),
            6000 => body.set_motion(Motion::Sitting),
            _ => {}
        }
        let (a, _) = body.sample(t);
        unit.sample_with_high_g(t, a, body.high_g(), (0.0, None), 4000, &mut out);
        for m in out.drain(..) {
            if let Message::Fall(f) = m.body {
                ids.insert(f.fall_id);
            }
        }
    }
    assert_eq!(
        ids.into_iter().collect::<Vec<_>>(),
        [1, 2],
        "a fall after the wrap is found"
    );
}
