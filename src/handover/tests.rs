//! The handover of a night made of two day reports: the evening's and the morning's.

use super::*;
use crate::algo::counts::Level;
use crate::model::alerts::{FallAlert, Subject};
use crate::report::{MinuteRow, WearerDay};

/// 2026-03-01 00:00 UTC.
const D1: f64 = 1_772_323_200.0;
const D2: f64 = D1 + 86_400.0;

fn at(day: f64, hh: f64, mm: f64) -> f64 {
    day + hh * 3600.0 + mm * 60.0
}

/// A wearer's day heard over `heard` (Unix s), with steps at the given minutes.
fn wearer(id: u16, name: &str, day: f64, heard: (f64, f64), steps: &[(f64, u16)]) -> WearerDay {
    let by_minute = (0..1440)
        .map(|i| {
            let t = day + f64::from(i) * 60.0;
            (heard.0..heard.1).contains(&t).then(|| {
                let n = steps
                    .iter()
                    .find(|s| (s.0 - t).abs() < 1.0)
                    .map_or(0, |s| s.1);
                MinuteRow {
                    counts: if n > 0 { 900 } else { 10 },
                    steps: n,
                    level: if n > 0 {
                        Level::Walking
                    } else {
                        Level::Sitting
                    },
                }
            })
        })
        .collect();
    WearerDay {
        id,
        name: name.into(),
        steps: 0,
        distance_m: 0.0,
        minutes: [0; 3],
        active_min: 0,
        longest_inactive: None,
        alerts: 0,
        by_minute,
    }
}

fn stay(wearer: u16, room: &str, kind: &str, from_s: f64, to_s: f64) -> Stay {
    Stay {
        wearer,
        room: room.into(),
        kind: kind.into(),
        from_s,
        to_s,
    }
}

fn alert(kind: AlertKind, subject: Subject, raised_s: f64) -> Alert {
    Alert {
        kind,
        subject,
        raised_s,
        cleared_s: None,
        acked_s: None,
        acked_by: String::new(),
        detail: String::new(),
        fall: None,
    }
}

fn report(day: f64, covered: (f64, f64), wearers: Vec<WearerDay>, stays: Vec<Stay>) -> DayReport {
    DayReport {
        day_start_s: day,
        day_end_s: day + 86_400.0,
        zone: Zone::utc(),
        wearers,
        alerts: Vec::new(),
        covered_s: vec![covered],
        stays,
        has_rooms: true,
    }
}

const KIM: &str = "김영희";
const PARK: &str = "Mr <Park> & \"Sons\"";

/// The evening (recorded from 20:00) and the morning (the station off at 05:00) of a night:
/// 김영희 to the bathroom at 23:50 (a stay the day reports cut at midnight, a moment apart),
/// up again at 00:03, a fall at 02:00 acknowledged by Nurse Ada; Mr <Park> in his room all
/// night (a moment in the corridor as the morning's track starts); his unit silent at 23:50,
/// acknowledged at 00:10 (known only to the morning's station), his battery low at 04:00 and
/// nobody acknowledged it; a beacon silent 01:00–01:30.
fn night() -> Vec<Part> {
    let evening = report(
        D1,
        (at(D1, 20.0, 0.0), D2),
        vec![
            wearer(
                1,
                KIM,
                D1,
                (at(D1, 20.0, 0.0), D2),
                &[(at(D1, 23.0, 50.0), 10)],
            ),
            wearer(2, PARK, D1, (at(D1, 20.0, 0.0), D2), &[]),
        ],
        vec![
            stay(
                1,
                "Room 1",
                "bedroom",
                at(D1, 20.0, 0.0),
                at(D1, 23.0, 50.0),
            ),
            stay(1, "Bathroom", "bathroom", at(D1, 23.0, 50.0), D2 - 2.0),
            stay(2, "Room 2", "bedroom", at(D1, 20.0, 0.0), D2 - 1.0),
        ],
    );
    let silent = alert(
        AlertKind::WearerSilent,
        Subject::Wearer(2),
        at(D1, 23.0, 50.0),
    );
    let mut evening = Part::of_report(evening);
    evening.alerts.push((PARK.into(), silent.clone()));
    let mut morning = report(
        D2,
        (D2, at(D2, 5.0, 0.0)),
        vec![
            wearer(
                1,
                KIM,
                D2,
                (D2, at(D2, 5.0, 0.0)),
                &[(at(D2, 0.0, 3.0), 12)],
            ),
            wearer(2, PARK, D2, (D2, at(D2, 5.0, 0.0)), &[]),
        ],
        vec![
            stay(1, "Bathroom", "bathroom", D2 + 3.0, at(D2, 0.0, 4.0)),
            stay(1, "Room 1", "bedroom", at(D2, 0.0, 4.0), at(D2, 5.0, 0.0)),
            // The new day's track unsure for a moment: not a move.
            stay(2, "Corridor", "corridor", D2 + 2.0, at(D2, 0.0, 2.0)),
            stay(2, "Room 2", "bedroom", at(D2, 0.0, 2.0), at(D2, 5.0, 0.0)),
        ],
    );
    let fall = answered_fall(at(D2, 2.0, 0.0), at(D2, 2.0, 3.0));
    let mut battery = alert(AlertKind::LowBattery, Subject::Wearer(2), at(D2, 4.0, 0.0));
    battery.detail = "3.39 V, low under 3.40 V: charge or change the battery".into();
    let mut beacon = alert(
        AlertKind::BeaconSilent,
        Subject::Beacon(101),
        at(D2, 1.0, 0.0),
    );
    beacon.cleared_s = Some(at(D2, 1.0, 30.0));
    morning.alerts = vec![
        (KIM.into(), fall),
        (PARK.into(), battery),
        ("beacon Lounge".into(), beacon),
    ];
    let mut morning = Part::of_report(morning);
    let mut answered = silent;
    answered.cleared_s = Some(at(D2, 0.0, 5.0));
    answered.acked_s = Some(at(D2, 0.0, 10.0));
    morning.alerts.push((PARK.into(), answered));
    vec![evening, morning]
}

/// A fall at `t` in Room 1 that Nurse Ada acknowledged at `acked` as a near-miss.
fn answered_fall(t: f64, acked: f64) -> Alert {
    let mut fall = alert(AlertKind::Fall, Subject::Wearer(1), t);
    fall.acked_s = Some(acked);
    fall.fall = Some(FallAlert {
        serial: 1,
        fall_id: 1,
        impact_g: 3.1,
        tilt_deg: 80.0,
        heard_s: t,
        still_s: 60.0,
        moved_again_s: None,
        reminders: 0,
        escalated_s: None,
        by: "Nurse Ada".into(),
        cause: Some(FallCause::NearMiss),
        place: Some("in Room 1".into()),
        worded_acked: true,
    });
    fall
}

fn handover() -> Handover {
    let norms = crate::history::norms::Norms::default();
    Handover::of(&night(), Shift::NIGHT, &Zone::utc(), D1, &[], &norms)
}

#[test]
fn a_night_of_two_day_reports_is_one_shift() {
    let h = handover();
    assert_eq!((h.from_s, h.to_s), (at(D1, 22.0, 0.0), at(D2, 7.0, 0.0)));
    assert_eq!(h.date, "2026-03-01");
    let kim = &h.residents[0];
    assert_eq!(kim.name, KIM);
    // The bathroom stay cut at midnight is one visit of 14 minutes.
    assert_eq!(kim.bathroom.len(), 1, "{kim:?}");
    assert!((kim.bathroom[0].0 - at(D1, 23.0, 50.0)).abs() < 1.0);
    assert!((kim.bathroom[0].1 - 14.0).abs() < 1e-6);
    assert_eq!(
        kim.first_room.as_ref().map(|r| r.0.as_str()),
        Some("Room 1")
    );
    let moves: Vec<&str> = kim.moves.iter().map(|m| m.0.as_str()).collect();
    assert_eq!(moves, ["Bathroom", "Room 1"]);
    // Up twice (twelve minutes apart), to the bathroom and back.
    assert_eq!(kim.ups.len(), 2, "{:?}", kim.ups);
    assert_eq!((kim.up_min, kim.steps), (2, 22));
    assert_eq!(kim.ups[0].rooms, ["Bathroom"]);
    assert_eq!(kim.falls.len(), 1);
    assert_eq!(kim.falls[0].by.as_deref(), Some("Nurse Ada"));
    // Heard 22:00–05:00.
    assert_eq!(kim.heard_min, 7 * 60);
    let park = &h.residents[1];
    assert!(park.moves.is_empty(), "{:?}", park.moves);
    assert_eq!(
        park.first_room.as_ref().map(|r| r.0.as_str()),
        Some("Room 2")
    );
    assert_eq!(park.alerts.len(), 2, "{:?}", park.alerts);
    let silent = &park.alerts[0];
    assert_eq!(
        silent.acked_s,
        Some(at(D2, 0.0, 10.0)),
        "the later station's word"
    );
    assert_eq!(silent.by, None);
    // The site: the beacon (back, but nobody acknowledged it) and the battery nobody
    // acknowledged, the two hours not recorded.
    let open: Vec<AlertKind> = h.site.open_at_end.iter().map(|a| a.kind).collect();
    assert_eq!(open, [AlertKind::BeaconSilent, AlertKind::LowBattery]);
    assert_eq!(h.site.beacons_silent.len(), 1);
    assert_eq!(h.site.not_recorded, [(at(D2, 5.0, 0.0), at(D2, 7.0, 0.0))]);
    assert_eq!(h.site.not_recorded_min(), 120);
    assert!(h.recorded());
}

#[test]
fn the_words_name_who_acknowledged_only_when_the_station_knows() {
    let h = handover();
    let text = h.text();
    assert!(
        text.contains(
            "fall at 02:00 in Room 1 — acknowledged by Nurse Ada at 02:03, after 3 min: near-miss"
        ),
        "{text}"
    );
    assert!(
        text.contains("silent at 23:50 — acknowledged at 00:10, after 20 min"),
        "{text}"
    );
    assert!(
        text.contains("low battery at 04:00 (3.39 V, low under 3.40 V: charge or change the battery) — NOT acknowledged"),
        "{text}"
    );
    assert!(
        text.contains("Bathroom visits: 1 — 23:50 (14 min)"),
        "{text}"
    );
    assert!(
        text.contains("Not recorded: 120 min (05:00–07:00)"),
        "{text}"
    );
    assert!(
        text.contains("beacon Lounge silent from 01:00 to 01:30"),
        "{text}"
    );
    assert!(text.contains("Alerts open at 07:00: 2"), "{text}");
    assert!(
        text.contains("beacon Lounge: beacon silent raised 01:00 (over at 01:30)"),
        "{text}"
    );
    assert!(
        text.contains(&format!(
            "{PARK}: low battery raised 04:00 (still going on)"
        )),
        "{text}"
    );
    assert!(
        text.contains("still learning (0 of 14 days kept)"),
        "{text}"
    );
    assert!(text.contains(PARK) && text.contains(KIM), "{text}");
    // The page: UTF-8, A4, the names as written (escaped), Korean marked as such.
    let page = html::page(&h);
    assert!(page.contains("<meta charset=\"utf-8\">") && page.contains("size: A4"));
    assert!(page.contains("Noto Sans CJK KR"));
    assert!(
        page.contains(&format!("<h2 lang=\"ko\">{KIM}</h2>")),
        "{page}"
    );
    assert!(!page.contains("<Park>") && page.contains("Mr &lt;Park&gt; &amp; &quot;Sons&quot;"));
    assert!(!page.contains("http://") && !page.contains("https://") && !page.contains("<script"));
    let seen = html::visible_text(&page);
    assert!(seen.contains(PARK), "{seen}");
    assert!(
        seen.contains("acknowledged by Nurse Ada at 02:03, after 3 min"),
        "{seen}"
    );
}

#[test]
fn a_shift_the_source_missed_is_not_recorded() {
    let norms = crate::history::norms::Norms::default();
    let h = Handover::of(&night(), Shift::NIGHT, &Zone::utc(), D2, &[], &norms);
    assert!(!h.recorded());
    assert!(
        h.residents
            .iter()
            .all(|r| r.heard_min == 0 && r.falls.is_empty())
    );
    assert_eq!(h.site.not_recorded_min(), 9 * 60);
}

#[test]
fn a_shift_just_begun_has_heard_nobody_yet_and_does_not_say_so_in_red() {
    let norms = crate::history::norms::Norms::default();
    let missed = Handover::of(&night(), Shift::NIGHT, &Zone::utc(), D2, &[], &norms);
    let whole = missed.text();
    assert!(whole.contains("Not heard in the shift"), "{whole}");
    let begun = missed.clone().so_far(missed.from_s + 40.0);
    let text = begun.text();
    assert!(!text.contains("Not heard in the shift"), "{text}");
    assert!(
        text.contains("Nothing heard yet (the shift began at 22:00, told until 22:00)"),
        "{text}"
    );
    // Three minutes on, a unit not heard is one to look for.
    let later = missed.clone().so_far(missed.from_s + 200.0).text();
    assert!(later.contains("Not heard in the shift"), "{later}");
}

/// A fall the caregiver who came found to be a near-miss is not counted among the falls at
/// the top, but said beside them.
#[test]
fn a_near_miss_is_said_beside_the_falls_not_counted_among_them() {
    let text = handover().text();
    assert!(
        text.contains("Falls: none · near-misses: 1 — 김영희 at 02:00"),
        "{text}"
    );
}

/// The window opens on the shift being handed over: the night's until three hours after it
/// ends, then the day's, until three hours after that ends.
#[test]
fn the_shift_handed_over_is_the_one_going_on_three_hours_before() {
    let zone = Zone::utc();
    let day = 1_772_323_200.0; // 2026-03-01 00:00 UTC
    let day_shift = Shift::parse("07:00-22:00").expect("shift");
    assert_eq!(Shift::NIGHT.other(), day_shift);
    for (hh, want) in [
        (1.5, Shift::NIGHT),
        (6.9, Shift::NIGHT),
        (7.5, Shift::NIGHT),
        (9.9, Shift::NIGHT),
        (10.1, day_shift),
        (18.0, day_shift),
        (22.5, day_shift),
        (24.9, day_shift),
        (25.1, Shift::NIGHT),
    ] {
        assert_eq!(
            Shift::NIGHT.to_hand_over(&zone, day + hh * 3600.0),
            want,
            "at {hh} h"
        );
    }
}

/// Back in the room after under a minute elsewhere (no stay) is the same stay, not a move
/// to the room the resident was in.
#[test]
fn a_room_gone_back_to_after_under_a_minute_is_not_a_move() {
    let stays = [
        stay(1, "Room 1", "bedroom", at(D1, 22.0, 0.0), at(D1, 23.0, 0.0)),
        stay(1, "Lounge", "living", at(D1, 23.0, 0.0), at(D1, 23.0, 20.0)),
        // (30 s in the corridor between: no stay)
        stay(
            1,
            "Lounge",
            "living",
            at(D1, 23.0, 20.5),
            at(D1, 23.0, 50.0),
        ),
        stay(
            1,
            "Room 1",
            "bedroom",
            at(D1, 23.0, 50.0),
            at(D1, 23.0, 59.0),
        ),
    ];
    let long: Vec<&Stay> = stays.iter().collect();
    let moves = moves_of(&long, |_| true);
    let rooms: Vec<&str> = moves.iter().map(|m| m.0.as_str()).collect();
    assert_eq!(rooms, ["Lounge", "Room 1"]);
    assert!((moves[0].2 - 50.0).abs() < 1e-9, "{moves:?}");
}
