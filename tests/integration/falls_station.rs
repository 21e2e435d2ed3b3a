//! Falls at the station: the simulated units' FALL taken in, raised at the impact's time,
//! "lying still for" kept up to date, raised again and escalated at the site's times while
//! nobody acknowledges it, a stored FALL of a wearer out of range raised with its true time,
//! near-misses raising nothing; over a real pseudo-terminal, the caregiver's acknowledgement
//! answered `FALL_ACK`, which stops the unit's repeats.

use std::time::{Duration, Instant};

use pns_station::model::alerts::{AlertKind, FallCause, Subject};
use pns_station::protocol::Decoder;
use pns_station::sim::network::Simulation;

use crate::util::scenario;

/// The falls scenario run into a station with no downlink (no `FALL_ACK` ever), to `to_s`.
fn station_after(to_s: f64) -> (pns_station::model::Station, Simulation) {
    let sc = scenario("falls");
    let start = sc.start_unix_s as f64;
    let mut st = pns_station::sim::scenario::station_for(&sc);
    let mut sim = Simulation::new(sc);
    let mut dec = Decoder::new(pns_station::protocol::xbee::ApiMode::Escaped);
    let mut t = 0.0;
    while t < to_s {
        t += 0.5;
        sim.run_until(t);
        let bytes = sim.take_wire();
        st.ingest(&mut dec, start + t, &bytes);
        st.tick(start + t);
    }
    (st, sim)
}

/// When the scenario's movement of `wearer` hit the floor (its start, plus the time to the
/// impact), Unix s.
fn impact_of(sim: &Simulation, wearer: u16, start: f64) -> f64 {
    let t = sim
        .truth()
        .moves
        .iter()
        .find(|m| m.0 == wearer)
        .expect("a move")
        .1;
    // The drop and perturbation before the impact: 0.55 s ±15 % for a backward fall, 0.6 s
    // for a forward one.
    start + t + 0.6
}

#[test]
fn a_fall_is_raised_at_its_impact_reminded_and_escalated_at_the_sites_times() {
    let start = scenario("falls").start_unix_s as f64;
    let (st, sim) = station_after(420.0);
    let falls: Vec<_> = st
        .alerts
        .all()
        .filter(|a| a.kind == AlertKind::Fall)
        .collect();
    // Mrs Lee and Mr Haddad fell; Mr Ortiz's near-misses raised nothing.
    let who: Vec<_> = falls.iter().map(|a| a.subject).collect();
    assert_eq!(
        who,
        vec![Subject::Wearer(1), Subject::Wearer(3)],
        "{falls:#?}"
    );
    let lee = falls[0];
    let hit = impact_of(&sim, 1, start);
    assert!(
        (lee.raised_s - hit).abs() < 1.5,
        "raised at the impact: {} vs {hit}",
        lee.raised_s
    );
    let f = lee.fall.as_ref().expect("fall facts");
    assert!(f.impact_g > 2.5 && f.tilt_deg > 60.0, "{f:?}");
    // Heard within seconds of the impact (the detector waits 3.5 s for the lying).
    assert!(f.heard_s - hit < 6.0, "{f:?}");
    // Nobody acknowledged it: raised again every 2 min, escalated after 5.
    let waited = start + 420.0 - f.heard_s;
    assert_eq!(f.reminders, (waited / 120.0).floor() as u32, "{f:?}");
    assert!(
        (f.escalated_s.expect("escalated") - (f.heard_s + 300.0)).abs() < 1e-6,
        "{f:?}"
    );
    assert!(lee.detail.starts_with("ESCALATED"), "{}", lee.detail);
    // The unit repeats for 120 s (and the beacons went off at 90 s); then nothing says she
    // got up, and the station counts on, saying when it last heard.
    assert!(
        lee.detail.contains("lying still for 6 min"),
        "{}",
        lee.detail
    );
    assert!(
        lee.detail.contains("last word from the unit at 00:01:"),
        "{}",
        lee.detail
    );
    assert!(
        lee.cleared_s.is_none(),
        "for all the station knows, she still lies"
    );
    assert!(lee.needs_attention(), "and nobody came");
    // Mr Haddad fell out of range: his unit's stored FALL arrived once the beacons were
    // back at 250 s, and the alert is at the time he fell, not when it was heard.
    let haddad = falls[1];
    let hit = impact_of(&sim, 3, start);
    let f = haddad.fall.as_ref().expect("fall facts");
    assert!(
        f.heard_s >= start + 250.0,
        "heard when the beacons came back: {f:?}"
    );
    assert!(
        (haddad.raised_s - hit).abs() < 2.0,
        "raised at its true time: {} vs {hit}",
        haddad.raised_s
    );
    assert!(
        haddad.detail.contains("moved again after 3 min"),
        "{}",
        haddad.detail
    );
}

/// A fall that was over (he moved again) and escalated, acknowledged at last, says who came
/// and no longer "nobody has acknowledged it" beside the acknowledgement.
#[test]
fn an_escalated_fall_acknowledged_once_over_no_longer_says_nobody_has() {
    let start = scenario("falls").start_unix_s as f64;
    let (mut st, _) = station_after(700.0);
    let haddad = |st: &pns_station::model::Station| {
        st.alerts
            .all()
            .find(|a| a.kind == AlertKind::Fall && a.subject == Subject::Wearer(3))
            .cloned()
            .expect("Mr Haddad's fall")
    };
    let before = haddad(&st);
    let f = before.fall.as_ref().expect("fall facts");
    assert!(
        before.cleared_s.is_some() && f.escalated_s.is_some(),
        "{before:?}"
    );
    assert!(before.detail.starts_with("ESCALATED"), "{}", before.detail);
    assert!(
        st.alerts
            .acknowledge_by(before.key(), start + 700.0, "Nurse Ada")
    );
    st.tick(start + 701.0);
    let after = haddad(&st);
    assert!(
        !after.detail.contains("nobody has acknowledged"),
        "{}",
        after.detail
    );
    assert!(after.detail.contains("moved again"), "{}", after.detail);
}

#[test]
fn a_fall_is_raised_within_two_seconds_and_a_caregivers_acknowledgement_stops_the_repeats() {
    use pns_station::app::Feed;
    use pns_station::sim::pty::PtyNode;
    let dir = crate::mqtt::mosquitto::fresh_dir("falls-pty");
    let station_dir = dir.join("station");
    std::fs::create_dir_all(&station_dir).expect("dir");
    std::fs::copy(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/falls.ron"),
        station_dir.join("site.ron"),
    )
    .expect("site");
    let mut app = pns_station::ui::App::new(
        pns_station::ui::Persisted::default(),
        Feed::None("test".into()),
        station_dir.join("wearers.ron"),
    );
    let mut sim = Simulation::new(scenario("falls"));
    sim.run_until(12.0);
    let _ = sim.take_wire();
    let mut node = PtyNode::open(sim).expect("pty");
    {
        let mut core = app.core.lock();
        let wake = core.waker().as_fn();
        let problem = core.session.connect_serial(
            &node.path(),
            115_200,
            pns_station::protocol::xbee::ApiMode::Escaped,
            wake,
        );
        assert!(problem.is_none(), "{problem:?}");
    }
    app.start_core(|| {}).expect("core");
    let fall_sent = |node: &PtyNode| {
        node.sim
            .truth()
            .messages
            .iter()
            .filter(|m| m.node == 1 && m.kind == "fall")
            .map(|m| m.t_s)
            .collect::<Vec<_>>()
    };
    // Real time, twice as fast, until Mrs Lee's unit sends its FALL.
    let started = Instant::now();
    let sim_at = |started: Instant| 12.0 + started.elapsed().as_secs_f64() * 2.0;
    while fall_sent(&node).is_empty() {
        node.step(sim_at(started)).expect("node");
        std::thread::sleep(Duration::from_millis(5));
        assert!(started.elapsed() < Duration::from_secs(30), "no fall sent");
    }
    let sent_at = Instant::now();
    let key = loop {
        node.step(sim_at(started)).expect("node");
        let found = app.core.lock().session.feed.live_station().and_then(|st| {
            st.alerts
                .all()
                .find(|a| a.kind == AlertKind::Fall)
                .map(pns_station::model::alerts::Alert::key)
        });
        if let Some(k) = found {
            break k;
        }
        assert!(
            sent_at.elapsed() < Duration::from_secs(2),
            "no fall alert within 2 s"
        );
        std::thread::sleep(Duration::from_millis(5));
    };
    // A caregiver comes, and says who and what.
    app.core
        .lock()
        .session
        .acknowledge_fall(key, "Nurse Ada", FallCause::Fall);
    let acked_sim_s = sim_at(started);
    // 30 more simulated seconds: no copy after the FALL_ACK reached the unit.
    while sim_at(started) < acked_sim_s + 30.0 {
        node.step(sim_at(started)).expect("node");
        std::thread::sleep(Duration::from_millis(5));
    }
    let copies = fall_sent(&node);
    assert!(
        copies.iter().all(|&t| t < acked_sim_s + 2.0),
        "repeats stopped at the FALL_ACK ({acked_sim_s:.1} s): {copies:?}"
    );
    assert_eq!(node.sim.unanswered_falls(1), 0, "the unit was answered");
    let journal =
        std::fs::read_to_string(station_dir.join("logs/alerts.jsonl")).unwrap_or_default();
    assert!(
        journal.contains("\"acknowledged\"") && journal.contains("by Nurse Ada: fall"),
        "{journal}"
    );
}

#[test]
fn the_day_report_lists_each_fall_with_who_came_how_fast_and_what_it_was() {
    let start = scenario("falls").start_unix_s as f64;
    let (mut st, _) = station_after(200.0);
    let key = st
        .alerts
        .all()
        .find(|a| a.kind == AlertKind::Fall)
        .map(pns_station::model::alerts::Alert::key)
        .expect("a fall");
    let heard = st
        .alerts
        .all()
        .find_map(|a| a.fall.as_ref())
        .expect("fall")
        .heard_s;
    assert!(
        st.alerts
            .fall_answered(key, " Nurse Ada ", FallCause::NearMiss)
    );
    assert!(st.alerts.acknowledge(key, heard + 95.0));
    let report = pns_station::report::DayReport::of(&st, start + 200.0);
    let csv = report.falls_csv();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let row = split_csv(lines.next().expect("Mrs Lee's fall"));
    let col = |name: &str| row[header.iter().position(|h| *h == name).expect(name)].as_str();
    assert_eq!(col("who"), "Mrs Lee");
    assert!(
        col("place").starts_with("near ") && col("place").ends_with(" m north"),
        "{csv}"
    );
    assert_eq!(col("response_s"), "95", "{csv}");
    assert_eq!(col("by"), "Nurse Ada");
    assert_eq!(col("cause"), "near-miss");
    assert!(
        col("since_fall_s").parse::<f64>().expect("s") > 95.0,
        "{csv}"
    );
    // Mr Haddad's fall is not heard yet at 200 s (his beacons are off until 250 s).
    assert!(lines.next().is_none(), "{csv}");
}

#[test]
fn the_fall_chime_plays_or_says_once_why_it_cannot_and_nothing_waits_on_it() {
    let mut s = pns_station::station::sound::Sound::default();
    let asked = Instant::now();
    s.play();
    s.play();
    s.play();
    assert!(
        asked.elapsed() < Duration::from_millis(500),
        "asking never waits"
    );
    if std::path::Path::new("/dev/snd").exists() {
        return; // a machine with sound hears it
    }
    let until = Instant::now() + Duration::from_secs(10);
    let why = loop {
        if let Some(w) = s.problem() {
            break w;
        }
        assert!(
            Instant::now() < until,
            "no word on the missing sound device"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(why.starts_with("No sound for falls"), "{why}");
    // Asked again: nothing new, nothing fails.
    s.play();
    assert_eq!(s.problem().as_deref(), Some(why.as_str()));
}

/// A CSV line's fields, quotes taken off.
fn split_csv(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    for c in line.chars() {
        match c {
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(String::new()),
            c => out.last_mut().expect("a field").push(c),
        }
    }
    out
}

#[test]
fn a_resident_not_moving_in_the_bathroom_is_a_possible_collapse_worn_or_taken_off() {
    use pns_station::algo::rooms::{Room, RoomKind, ZoneRule, ZoneWhen, presence_of};
    use pns_station::model::alerts::zones::{InZone, alerts};
    use pns_station::model::{Minute, WearerConfig, WearerState};
    let bathroom = Room {
        name: "Bathroom".into(),
        kind: RoomKind::Bathroom,
        polygon: vec![(0.0, 0.0), (3.0, 0.0), (3.0, 3.0), (0.0, 3.0)],
        rules: vec![ZoneRule {
            when: ZoneWhen::StillFor { min: 10 },
            hours: pns_station::days::Hours::ALL_DAY,
            wearers: Vec::new(),
        }],
    };
    let rooms = vec![bathroom];
    // Thirty minutes in the bathroom.
    let track: Vec<(f64, f64, f64)> = (0..=180).map(|i| (f64::from(i) * 10.0, 1.0, 1.0)).collect();
    let presence = presence_of(&rooms, &track);
    // Five lively minutes, then twenty still ones at `still` counts/min (`gap`: a minute not
    // heard), then moving again.
    let state = |id: u16, still: u32, gap: Option<i64>| {
        let mut w = WearerState::new(WearerConfig::unconfigured(id), 0.0);
        for k in 0..30i64 {
            if Some(k) == gap {
                continue;
            }
            let lively = !(5..25).contains(&k);
            w.minutes.insert(
                k,
                Minute {
                    counts: if lively { 400 } else { still },
                    steps: if lively { 20 } else { 0 },
                    device_index: k as u32,
                },
            );
        }
        w
    };
    let worn = state(1, 25, None);
    let off = state(2, 3, None);
    let broken = state(3, 25, Some(12));
    let stays: Vec<InZone<'_>> = [(1, &worn), (2, &off), (3, &broken)]
        .into_iter()
        .map(|(wearer, w)| InZone {
            wearer,
            room: 0,
            presence: &presence,
            state: Some(w),
        })
        .collect();
    let zone = pns_station::days::Zone::utc();
    let got: Vec<_> = alerts(&rooms, &stays, 1800.0, &zone)
        .into_iter()
        .filter(|a| a.kind == AlertKind::Collapse)
        .collect();
    let of = |id: u16| {
        got.iter()
            .filter(|a| a.subject.wearer() == Some(id))
            .collect::<Vec<_>>()
    };
    // Worn and still from 00:05: raised ten minutes in, over when they moved at 00:25.
    let a = of(1);
    assert_eq!(a.len(), 1, "{got:#?}");
    assert!((a[0].raised_s - 900.0).abs() < 1e-6, "{:?}", a[0]);
    assert_eq!(a[0].cleared_s, Some(1500.0));
    assert!(
        a[0].detail.contains("slight movement: probably worn"),
        "{}",
        a[0].detail
    );
    assert!(AlertKind::Collapse.urgent());
    // Taken off and left there: raised too, and said so.
    let a = of(2);
    assert_eq!(a.len(), 1, "{got:#?}");
    assert!(
        a[0].detail.contains("probably taken off"),
        "{}",
        a[0].detail
    );
    // A minute not heard ends the stretch: 00:13 to 00:25 is twelve minutes, raised at 00:23.
    let a = of(3);
    assert_eq!(a.len(), 1, "{got:#?}");
    assert!((a[0].raised_s - 1380.0).abs() < 1e-6, "{:?}", a[0]);
}

#[test]
fn falls_are_told_apart_across_a_reboot_heard_out_of_order_and_past_255_s() {
    use pns_station::protocol::pns::{Body, Fall, Header, Message};
    use pns_station::protocol::xbee::{ApiMode, Frame};
    let sc = scenario("falls");
    let start = sc.start_unix_s as f64;
    let mut st = pns_station::sim::scenario::station_for(&sc);
    let mut dec = Decoder::new(ApiMode::Escaped);
    let mut seq = 100u16;
    let mut send = |st: &mut pns_station::model::Station, t: f64, time_ms: u32, fall: Fall| {
        seq += 1;
        let rf = Message {
            header: Header {
                node: 1,
                seq,
                time_ms,
            },
            body: Body::Fall(fall),
        }
        .to_bytes();
        let mut wire = Vec::new();
        Frame::ZigbeeRx {
            src64: 0x0013_A200_40B2_0001,
            src16: 0x1234,
            options: 1,
            data: &rf,
        }
        .encode(ApiMode::Escaped, &mut wire);
        st.ingest(&mut dec, start + t, &wire);
        st.tick(start + t);
    };
    let fall = |fall_id, still_s, flags| Fall {
        fall_id,
        impact_mg: 3000,
        tilt_ddeg: 900,
        still_s,
        flags,
    };
    let falls = |st: &pns_station::model::Station| {
        st.alerts
            .all()
            .filter(|a| a.kind == AlertKind::Fall)
            .cloned()
            .collect::<Vec<_>>()
    };
    // Fall 1 of a unit booted 500 s before.
    send(&mut st, 1000.0, 500_000, fall(1, 3, 0));
    let a = &falls(&st)[0];
    assert!((a.raised_s - (start + 997.0)).abs() < 0.01, "{a:?}");
    // A caregiver comes at 1100 s: the lying is over then, its count stops there.
    assert!(st.alerts.acknowledge(a.key(), start + 1100.0));
    st.tick(start + 1101.0);
    let a = &falls(&st)[0];
    assert_eq!(a.cleared_s, Some(start + 1100.0), "{a:?}");
    assert!(
        a.detail
            .contains("had lain still for 1 min 43 s when acknowledged"),
        "{}",
        a.detail
    );
    // The unit rebooted (booted at 4980 s) and counts falls from 1 again: a new fall.
    send(&mut st, 5000.0, 20_000, fall(1, 4, 0));
    let all = falls(&st);
    assert_eq!(all.len(), 2, "a new fall, not the old one again: {all:#?}");
    assert!(all[1].needs_attention() && all[1].active());
    // Fall 3 at 5995 s ends fall 1's ongoing part; fall 2, kept in the unit and heard only
    // now, is older: listed, closed, and fall 3 stays ongoing.
    send(&mut st, 6000.0, 1_020_000, fall(3, 5, 0));
    send(&mut st, 6020.0, 1_040_000, fall(2, 200, 0));
    // A late copy of fall 1 saying they moved does not end fall 3.
    send(&mut st, 6030.0, 1_050_000, fall(1, 60, 1));
    let all = falls(&st);
    assert_eq!(all.len(), 4, "{all:#?}");
    let by_id = |id: u16| {
        all.iter()
            .rfind(|a| a.fall.as_ref().is_some_and(|f| f.fall_id == id))
            .expect("listed")
    };
    assert!(by_id(3).active(), "fall 3 is ongoing: {:?}", by_id(3));
    assert!(
        (by_id(2).raised_s - (start + 5820.0)).abs() < 0.01,
        "{:?}",
        by_id(2)
    );
    assert!(!by_id(2).active() && by_id(2).needs_attention());
    assert!(
        by_id(1).detail.contains("moved again after 1 min"),
        "{}",
        by_id(1).detail
    );
    // 255 is "255 s or more": the impact is only bounded.
    send(&mut st, 8000.0, 3_040_000, fall(4, 255, 0));
    let f4 = falls(&st).into_iter().last().expect("fall 4");
    assert!(f4.detail.contains("fell by "), "{}", f4.detail);
    assert!(
        f4.detail.contains("lying still for over 4 min 15 s"),
        "{}",
        f4.detail
    );
}

#[test]
fn the_journal_keeps_who_acknowledged_a_fall_and_what_it_was_for_the_replay() {
    use pns_station::record::journal::{JournalEntry, JournalEvent, fall_answers, read};
    let (mut st, _) = station_after(60.0);
    let key = st
        .alerts
        .all()
        .find(|a| a.kind == AlertKind::Fall)
        .map(pns_station::model::alerts::Alert::key)
        .expect("a fall");
    let at = key.raised_ms as f64 / 1000.0 + 30.0;
    assert!(
        st.alerts
            .fall_answered(key, "Dr Osei", FallCause::FalseAlarm)
    );
    assert!(st.alerts.acknowledge(key, at));
    let a = st.alerts.all().find(|a| a.key() == key).expect("alert");
    let entry = JournalEntry::of(a, JournalEvent::Acknowledged, at);
    assert_eq!(entry.detail, "by Dr Osei: false alarm");
    let dir = crate::mqtt::mosquitto::fresh_dir("falls-journal");
    let path = dir.join("alerts.jsonl");
    let mut j = pns_station::record::journal::Journal::open_file(&path).expect("journal");
    j.append(&entry).expect("append");
    drop(j);
    let back = fall_answers(&read(&path));
    assert_eq!(back.len(), 1);
    assert_eq!(back[0].1, key);
    assert_eq!(
        (back[0].2.as_str(), back[0].3),
        ("Dr Osei", FallCause::FalseAlarm)
    );
}
