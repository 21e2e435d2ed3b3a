//! Zone rules on simulated nights: Mr Park walking out into the garden at night and Mrs Lee's
//! 40 minutes in her bathroom each raise one alert within 60 s of the true event and clear
//! when it ends; the quiet twin night raises none; the GUI's session, following the stays
//! as it plays, raises the very same alerts as the one-off replay, and keeps an
//! acknowledgement across a seek.

use pns_station::algo::rooms::Room;
use pns_station::cli::simulate::simulate_to_log;
use pns_station::model::alerts::{Alert, AlertKind, Subject, zones};
use pns_station::model::fusion::FusionCache;
use pns_station::replay::Replay;
use pns_station::sim::scenario::station_for;
use pns_station::sim::truth::Truth;

use crate::util::scenario;

/// A scenario replayed to its end, with its zone alerts worked out from the corrected tracks.
fn zone_alerts_of(name: &str) -> (Vec<Alert>, Vec<Room>, Truth, Vec<u8>) {
    let sc = scenario(name);
    let (log, truth) = simulate_to_log(sc.clone());
    let mut r = Replay::from_bytes(log.clone(), station_for(&sc)).expect("log");
    r.run_to_end();
    let fusion = FusionCache::of(r.station());
    let now = r.station().now_s;
    zones::set_from_tracks(r.station_mut(), &fusion, now);
    let st = r.station();
    (
        st.alerts.zone_alerts().to_vec(),
        (*st.rooms).clone(),
        truth,
        log,
    )
}

/// When a wearer's true position first went into, and then out of, a room (Unix s).
fn true_stay(truth: &Truth, wearer: u16, room: &Room) -> (f64, f64) {
    let t0 = truth.start_unix_s as f64;
    let mut inside = truth
        .track
        .iter()
        .filter(|p| p.wearer == wearer)
        .skip_while(|p| !room.contains(p.east_m, p.north_m));
    let enter = inside.next().expect("truly went in").t_s;
    let leave = inside
        .find(|p| !room.contains(p.east_m, p.north_m))
        .expect("truly came out")
        .t_s;
    (t0 + enter, t0 + leave)
}

fn index_of(rooms: &[Room], name: &str) -> u16 {
    u16::try_from(rooms.iter().position(|r| r.name == name).expect(name)).expect("index")
}

fn near(what: &str, got: f64, want: f64) {
    assert!(
        (got - want).abs() <= 60.0,
        "{what}: {got} is {:.0} s from the true {want}",
        got - want
    );
}

#[test]
fn a_night_exit_and_a_long_bathroom_stay_each_raise_one_alert_at_the_true_time() {
    let (alerts, rooms, truth, _) = zone_alerts_of("zones-night");
    assert_eq!(alerts.len(), 2, "{alerts:#?}");
    let garden = index_of(&rooms, "Garden");
    let bathroom = index_of(&rooms, "Bathroom 4");

    let exit = alerts
        .iter()
        .find(|a| a.kind == AlertKind::Entered)
        .expect("the night exit");
    assert_eq!(
        exit.subject,
        Subject::InRoom {
            wearer: 2,
            room: garden
        }
    );
    let (out, back) = true_stay(&truth, 2, &rooms[usize::from(garden)]);
    near("went out", exit.raised_s, out);
    near("came back", exit.cleared_s.expect("cleared"), back);
    assert!(exit.detail.contains("Garden"), "{}", exit.detail);

    let stay = alerts
        .iter()
        .find(|a| a.kind == AlertKind::StayedLong)
        .expect("the long stay");
    assert_eq!(
        stay.subject,
        Subject::InRoom {
            wearer: 3,
            room: bathroom
        }
    );
    let (came, left) = true_stay(&truth, 3, &rooms[usize::from(bathroom)]);
    assert!(left - came > 39.0 * 60.0, "{}", left - came);
    near("30 minutes in", stay.raised_s, came + 30.0 * 60.0);
    near("left", stay.cleared_s.expect("cleared"), left);
}

#[test]
fn the_quiet_night_raises_no_zone_alert() {
    let (alerts, _, _, _) = zone_alerts_of("zones-quiet-night");
    assert!(alerts.is_empty(), "{alerts:#?}");
}

/// The GUI follows the stays as the replay plays: at the night's end it holds the same zone
/// alerts as the one-off replay; one acknowledged stays acknowledged after a seek back and
/// forth, and the wearer's card names it while it goes on.
#[test]
fn the_session_raises_the_same_zone_alerts_and_keeps_an_acknowledgement() {
    let (want, _, _, log) = zone_alerts_of("zones-night");
    let dir = crate::gui::fresh_dir("zones-gui");
    let path = dir.join("zones-night.pnslog");
    std::fs::write(&path, &log).expect("log");
    let site = std::fs::read_to_string(crate::gui::root().join("assets/scenarios/zones-night.ron"))
        .expect("scenario");
    std::fs::write(pns_station::app::site_path(&path), site).expect("site");

    let mut h = crate::gui::harness_in(&dir);
    crate::gui::open_log_at(&mut h, &path);
    let start = 1_772_409_600.0;
    // In the bathroom, 35 minutes in: the long stay is raised and goes on.
    h.state_mut().session().seek(start + 11_400.0 + 35.0 * 60.0);
    crate::gui_caregiver::wait_for_corrected_tracks(&mut h);
    h.run_steps(4);
    let zone_alerts = |h: &egui_kittest::Harness<'static, pns_station::ui::App>| {
        h.state()
            .session()
            .feed
            .station()
            .map(|st| st.alerts.zone_alerts().to_vec())
            .unwrap_or_default()
    };
    let now = zone_alerts(&h);
    assert_eq!(now.len(), 2, "{now:#?}");
    let stay = now
        .iter()
        .find(|a| a.kind == AlertKind::StayedLong)
        .expect("long stay");
    assert!(stay.active(), "{stay:?}");
    assert!(
        egui_kittest::kittest::Queryable::query_by_label_contains(&h, "long stay").is_some(),
        "the card or list names the long stay"
    );
    let key = stay.key();
    {
        let mut s = h.state_mut().session();
        "Nurse Ben".clone_into(&mut s.acknowledger);
        s.acknowledge(key);
    }

    // At the end: the same alerts, keys and times, as the replay worked out at once.
    h.state_mut().session().seek(start + 18_000.0);
    crate::gui_caregiver::wait_for_corrected_tracks(&mut h);
    h.run_steps(4);
    let end = zone_alerts(&h);
    let keys = |l: &[Alert]| l.iter().map(|a| (a.key(), a.cleared_s)).collect::<Vec<_>>();
    assert_eq!(keys(&end), keys(&want));
    let acked = end.iter().find(|a| a.key() == key).expect("still there");
    assert!(acked.acked_s.is_some(), "{acked:?}");
    // Who, kept through the zone alerts worked out again.
    assert_eq!(acked.acked_by, "Nurse Ben", "{acked:?}");

    // Back before the night exit: no zone alert yet.
    h.state_mut().session().seek(start + 9_000.0);
    crate::gui_caregiver::wait_for_corrected_tracks(&mut h);
    h.run_steps(4);
    assert!(zone_alerts(&h).is_empty(), "{:#?}", zone_alerts(&h));
}

/// A live feed journals its zone alerts as it does the others: the night exit raised once
/// (however many times the stays are worked out again), cleared when Mr Park is back, and an
/// acknowledgement; the journal's lines name the wearer and the zone.
#[test]
fn a_live_feed_journals_each_zone_alert_once() {
    let dir = crate::gui::fresh_dir("zones-journal");
    let mut h = crate::gui::harness_in(&dir);
    let demo = pns_station::app::Demo::new(scenario("zones-night"), 2.0 * 3600.0 + 35.0 * 60.0);
    h.state_mut().session().set_feed(
        pns_station::app::Feed::Demo(Box::new(demo)),
        Some(dir.clone()),
    );
    if let pns_station::app::Feed::Demo(d) = &mut h.state_mut().session().feed {
        d.speed = 60.0;
    }
    let journal = dir.join("alerts.jsonl");
    let read = || std::fs::read_to_string(&journal).unwrap_or_default();
    // 02:35 to past 02:52, when he is back from the garden: a simulated second a frame.
    let mut steps = 0;
    while !read().contains("\"cleared\",\"kind\":\"entered\"") && steps < 3000 {
        h.run_steps(1);
        steps += 1;
    }
    let text = read();
    let of = |event: &str| {
        text.lines()
            .filter(|l| l.contains(&format!("\"event\":\"{event}\",\"kind\":\"entered\"")))
            .count()
    };
    assert_eq!(of("raised"), 1, "{text}");
    assert_eq!(of("cleared"), 1, "{text}");
    assert!(
        text.contains("\"subject\":{\"in_room\":{\"wearer\":2,\"room\":"),
        "{text}"
    );
    let key = h
        .state()
        .session()
        .feed
        .station()
        .and_then(|st| st.alerts.zone_alerts().first().map(Alert::key))
        .expect("the exit");
    h.state_mut().session().acknowledge(key);
    h.run_steps(30);
    let text = read();
    assert!(
        text.contains("\"event\":\"acknowledged\",\"kind\":\"entered\""),
        "{text}"
    );
    assert_eq!(
        text.lines()
            .filter(|l| l.contains("\"event\":\"raised\",\"kind\":\"entered\""))
            .count(),
        1,
        "{text}"
    );
}
