//! Alerts over months: closed alerts leave the live list, a flapping condition is bounded, the
//! first silence after early ticks, an unplugged receiver.

use crate::alerts::{feed, near, status};
use pns_station::model::Station;
use pns_station::model::alerts::{AlertKind, Subject};
use pns_station::protocol::Decoder;
use pns_station::protocol::xbee::ApiMode;

/// A station that runs for months holds a day or two of alerts: at each local midnight the
/// alerts closed a day before leave the live list, the ongoing ones stay (and still clear),
/// and what is held does not grow with the days.
#[test]
fn closed_alerts_leave_the_live_list_a_day_after_they_closed_and_ongoing_ones_stay() {
    let mut st = Station::default();
    let day = 86_400.0;
    let t0 = 1_772_409_600.0;
    // Ongoing for the whole time: the receiver is away.
    st.alerts
        .site_condition(AlertKind::ReceiverLost, t0, Some("away".into()));
    let mut held = Vec::new();
    for d in 0..40 {
        let t = t0 + f64::from(d) * day;
        // A few each day, each closed within the hour.
        for k in 0..5 {
            let at = t + 3600.0 * f64::from(k);
            st.alerts.recording(at, Some("the disk is full".into()));
            st.alerts.recording(at + 600.0, None);
        }
        st.now_s = t + day - 1.0;
        st = st.next_day(|_| None);
        held.push(st.alerts.list.len());
    }
    // Each midnight: yesterday's five, today's five are not yet a day old, and the one
    // ongoing.
    assert!(held.iter().all(|n| *n <= 11), "{held:?}");
    assert_eq!(held[39], held[10], "flat: {held:?}");
    let ongoing = st
        .alerts
        .ongoing(Subject::Site, AlertKind::ReceiverLost)
        .expect("still ongoing");
    assert!((ongoing.raised_s - t0).abs() < 1e-6);
    // It still clears, where it is now.
    st.alerts
        .site_condition(AlertKind::ReceiverLost, t0 + 41.0 * day, None);
    let a = st
        .alerts
        .all()
        .find(|a| a.kind == AlertKind::ReceiverLost)
        .expect("kept");
    assert!(a.cleared_s.is_some());
    assert!(
        st.alerts
            .ongoing(Subject::Site, AlertKind::ReceiverLost)
            .is_none()
    );
}

/// A unit that flaps (its recording fails and recovers every few seconds all day) does not
/// grow the live list past its bound: the oldest closed alerts leave it early, the ongoing
/// ones stay wherever they are, and the newest are there.
#[test]
fn a_flapping_condition_does_not_grow_the_live_list_past_its_bound() {
    let mut st = Station::default();
    let t0 = 1_772_409_600.0;
    st.alerts
        .site_condition(AlertKind::ReceiverLost, t0, Some("away".into()));
    let cap = pns_station::limits::ALERTS_KEPT;
    let mut most = 0;
    for k in 0..(3 * cap) {
        let at = t0 + 10.0 * k as f64;
        st.alerts.recording(at, Some("the disk is full".into()));
        st.alerts.recording(at + 5.0, None);
        most = most.max(st.alerts.list.len());
    }
    assert!(most <= cap, "{most} alerts held, the bound is {cap}");
    assert!(st.alerts.list.len() > cap / 2, "{}", st.alerts.list.len());
    let newest = st
        .alerts
        .all()
        .map(|a| a.raised_s)
        .fold(f64::NEG_INFINITY, f64::max);
    assert!((newest - (t0 + 10.0 * (3 * cap - 1) as f64)).abs() < 1e-6);
    // The ongoing one is still found, and still clears.
    assert!(
        st.alerts
            .ongoing(Subject::Site, AlertKind::ReceiverLost)
            .is_some_and(|a| (a.raised_s - t0).abs() < 1e-6)
    );
    st.alerts.recording(t0 + 1e6, Some("again".into()));
    assert!(
        st.alerts
            .ongoing(Subject::Site, AlertKind::RecordingStopped)
            .is_some()
    );
    st.alerts
        .site_condition(AlertKind::ReceiverLost, t0 + 1e6, None);
    assert!(
        st.alerts
            .ongoing(Subject::Site, AlertKind::ReceiverLost)
            .is_none()
    );
}

/// A live station ticks before anything arrives (its window, or `serve`, steps from the
/// start): the first silence after that is still raised, by the clock alone, when due.
#[test]
fn a_station_ticked_before_anything_arrived_still_raises_the_first_silence() {
    let mut st = Station::default();
    let mut dec = Decoder::new(ApiMode::Escaped);
    let t0 = 1_772_438_400.0;
    // Nothing yet: ticks from the start.
    for k in 0..10 {
        st.tick(t0 - 10.0 + f64::from(k));
    }
    feed(&mut st, &mut dec, t0, 1, status(4000), Some(101));
    let silent_s = f64::from(st.wearers[&7].config.alerts.silent_s);
    assert!(silent_s > 0.0);
    // Then nothing more from it: only the clock moves, each second.
    let mut t = t0;
    while t < t0 + silent_s + 5.0 {
        t += 1.0;
        st.tick(t);
    }
    let a = st
        .alerts
        .ongoing(Subject::Wearer(7), AlertKind::WearerSilent)
        .expect("silent");
    near("silent", Some(a.raised_s), t0 + silent_s, 0.01);
}

/// While the receiver is away nobody can be heard: that is one alert, the receiver's, not one
/// for each wearer and beacon; once it is back, each silence is reckoned from then.
#[test]
fn an_unplugged_receiver_is_one_alert_and_silence_counts_from_its_return() {
    let mut st = Station::default();
    let mut dec = Decoder::new(ApiMode::Escaped);
    let t0 = 1_772_438_400.0;
    feed(&mut st, &mut dec, t0, 1, status(4000), Some(101));
    let silent_s = f64::from(st.wearers[&7].config.alerts.silent_s);
    st.alerts
        .site_condition(AlertKind::ReceiverLost, t0 + 10.0, Some("unplugged".into()));
    let away = 10.0 * silent_s;
    let mut t = t0 + 10.0;
    while t < t0 + away {
        t += 1.0;
        st.tick(t);
    }
    assert_eq!(st.alerts.list.len(), 1, "{:#?}", st.alerts.list);
    let back = t;
    st.alerts
        .site_condition(AlertKind::ReceiverLost, back, None);
    // Just back: not silent yet.
    st.tick(back + 1.0);
    assert!(
        st.alerts
            .ongoing(Subject::Wearer(7), AlertKind::WearerSilent)
            .is_none()
    );
    // Still nothing from the wearer, with the receiver back: silent, counted from its return.
    while t < back + silent_s + 5.0 {
        t += 1.0;
        st.tick(t);
    }
    let a = st
        .alerts
        .ongoing(Subject::Wearer(7), AlertKind::WearerSilent)
        .expect("silent");
    near("silent", Some(a.raised_s), back + silent_s, 0.01);
}
