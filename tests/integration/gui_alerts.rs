//! Alerts in the window: a fall waiting on the resident's card, acknowledged only by name,
//! and a new alert brought in front of whatever side panel a caregiver is reading.

use crate::gui::harness;
use egui_kittest::kittest::Queryable as _;
use pns_station::app::Feed;

/// The window on the live demo of the falls scenario, from its start.
fn falls_demo(h: &mut egui_kittest::Harness<'static, pns_station::ui::App>) {
    h.state_mut().session().set_feed(
        Feed::Demo(Box::new(pns_station::app::Demo::new(
            crate::util::scenario("falls"),
            0.0,
        ))),
        None,
    );
}

/// At 07:00 of the demo day, Mrs Kim's fall at 03:00 is over and nobody has acknowledged it:
/// her card says so, not only the alert list. Selecting her with the alerts in front (a
/// window too narrow for both panels) keeps them in front; her settings are a tab away.
#[test]
fn a_fall_waiting_shows_on_the_card_and_selecting_keeps_the_alerts_in_front() {
    let mut h = harness("waiting-card");
    h.state_mut()
        .session()
        .set_feed(pns_station::app::Session::demo_feed(7.0 * 3600.0), None);
    h.run_steps(3);
    h.get_by_label("FALL 03:00 not acknowledged");
    h.get_by_label_contains("Alerts:").click();
    h.run_steps(3);
    assert!(
        h.query_by_label("Acknowledging as").is_some(),
        "alerts shown"
    );
    // Her card's name (the alert list names her too).
    h.get_by_role_and_label(egui::accesskit::Role::Button, "Mrs Kim")
        .click();
    h.run_steps(3);
    assert_eq!(h.state().view.persisted.selected, Some(1));
    assert!(
        h.query_by_label("Acknowledging as").is_some(),
        "the alerts stay in front"
    );
    assert!(h.query_by_label("Wearer settings").is_none());
    h.get_by_label("Settings").click();
    h.run_steps(3);
    assert!(h.query_by_label("Wearer settings").is_some());
}

/// A fall in the alert list first: when, how long she has lain; acknowledged only by name,
/// as what it was.
#[test]
fn a_caregiver_sees_the_fall_first_and_acknowledges_it_as_what_it_was() {
    let dir = crate::mqtt::mosquitto::fresh_dir("falls-gui");
    let mut h = crate::gui::harness_in(&dir);
    falls_demo(&mut h);
    h.run_steps(2);
    // 40 s in: Mrs Lee has fallen.
    if let Feed::Demo(d) = &mut h.state_mut().session().feed {
        d.advance(40.0);
    }
    h.run_steps(4);
    // The new fall has opened the alert list by itself.
    assert!(h.state().view.show_alerts);
    // The card says when, and how long she has lain.
    h.get_by_label_contains("lying still for");
    h.get_by_label_contains("fell near");
    h.get_by_label_contains("north at 00:00:");
    // Not without a name: the handover must say who came.
    h.get_by_label_contains("to acknowledge it");
    h.get_by_label("Acknowledge: fall").click();
    h.run_steps(3);
    assert!(
        h.state()
            .session()
            .feed
            .live_station()
            .expect("station")
            .alerts
            .all()
            .any(|a| a.kind == pns_station::model::alerts::AlertKind::Fall && a.acked_s.is_none()),
        "acknowledged with no name"
    );
    // Nor all at once: the list says the fall still waits, and why.
    h.get_by_label("Acknowledge all").click();
    h.run_steps(3);
    h.get_by_label_contains("1 fall still waits: a fall is acknowledged on its own card");
    // Acknowledged by name, as a fall.
    h.get_by_label("Acknowledging as").click();
    h.run_steps(1);
    h.get_by_label("Acknowledging as").type_text("Nurse Ada");
    h.run_steps(2);
    h.get_by_label("Acknowledge: fall").click();
    h.run_steps(3);
    let (acked, by, cause) = {
        let session = h.state().session();
        let st = session.feed.live_station().expect("station");
        let a = st
            .alerts
            .all()
            .find(|a| a.kind == pns_station::model::alerts::AlertKind::Fall)
            .expect("the fall");
        let f = a.fall.as_ref().expect("fall");
        (a.acked_s.is_some(), f.by.clone(), f.cause)
    };
    assert!(acked);
    assert_eq!(
        (by.as_str(), cause),
        (
            "Nurse Ada",
            Some(pns_station::model::alerts::FallCause::Fall)
        )
    );
    assert_eq!(h.query_all_by_label("Acknowledge: fall").count(), 0);
    // The card says what she was found to be.
    h.get_by_label_contains("by Nurse Ada as a fall");
}

/// A caregiver reading one resident's settings (the side panels take turns in a narrow
/// window) does not miss another's alert: a new one brings the alert list in front, and
/// its tab says how many wait while it is behind.
#[test]
fn a_new_alert_comes_in_front_of_a_residents_settings() {
    let dir = crate::mqtt::mosquitto::fresh_dir("alert-front");
    let mut h = crate::gui::harness_in(&dir);
    h.set_size(egui::vec2(1024.0, 700.0));
    falls_demo(&mut h);
    h.run_steps(3);
    h.get_by_label_contains("Alerts:").click();
    h.run_steps(3);
    h.get_by_role_and_label(egui::accesskit::Role::Button, "Mrs Lee")
        .click();
    h.run_steps(3);
    assert!(
        h.query_by_label("Wearer settings").is_some(),
        "settings in front"
    );
    assert!(h.query_by_label("Acknowledging as").is_none());
    // 40 s in: Mrs Lee has fallen.
    if let Feed::Demo(d) = &mut h.state_mut().session().feed {
        d.advance(40.0);
    }
    h.run_steps(4);
    assert!(
        h.query_by_label("Acknowledging as").is_some(),
        "the new alert is in front"
    );
    assert!(h.query_by_label("Wearer settings").is_none());
    // Behind the settings again, the alerts' tab counts what waits.
    h.get_by_label("Settings").click();
    h.run_steps(3);
    h.get_by_label_contains("Alerts (1 waiting)");
    // Closed, a new alert opens the list again: Mr Haddad fell out of range at 100 s, and
    // his unit's stored FALL is heard when the beacons are back at 250 s.
    h.get_by_label_contains("Alerts:").click();
    h.run_steps(3);
    assert!(!h.state().view.show_alerts);
    if let Feed::Demo(d) = &mut h.state_mut().session().feed {
        d.advance(300.0);
    }
    h.run_steps(4);
    let waiting = h
        .state()
        .session()
        .feed
        .live_station()
        .map_or(0, |st| st.alerts.unacknowledged().count());
    assert!(waiting > 1, "{waiting} waiting");
    assert!(h.state().view.show_alerts, "a new alert, the list closed");
    assert!(h.query_by_label("Acknowledging as").is_some());
}
