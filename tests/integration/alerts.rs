//! Caregiver alerts on simulated days: every alert of a day with one of each event fires once,
//! at the right time, and clears when its condition ends; none fires on a normal day; replay,
//! seek and live agree; and the rules that need hand-made traffic (no beacon, configuration
//! refused) work over the real decoder.

use pns_station::cli::simulate::simulate_to_log;
use pns_station::model::Station;
use pns_station::model::alerts::{Alert, AlertKind, Hours, Subject, Zone};
use pns_station::protocol::Decoder;
use pns_station::protocol::pns::{Body, Config, ConfigAck, Header, Message, Packet, Relay, Status};
use pns_station::protocol::xbee::{ApiMode, Frame};
use pns_station::replay::Replay;
use pns_station::sim::network::Simulation;
use pns_station::sim::scenario::Scenario;
use pns_station::sim::scenario::station_for;

use crate::util::scenario;

pub(crate) fn replayed(sc: &Scenario) -> (Replay, pns_station::sim::truth::Truth) {
    let (log, truth) = simulate_to_log(sc.clone());
    let mut r = Replay::from_bytes(log, station_for(sc)).expect("log");
    r.run_to_end();
    (r, truth)
}

/// The first and one-past-last minute (Unix s) of each run of `motion` for `wearer` in the
/// truth.
pub(crate) fn runs(
    truth: &pns_station::sim::truth::Truth,
    wearer: u16,
    motion: &str,
) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    let t0 = truth.start_unix_s as f64;
    for (w, minute, m) in &truth.minute_motion {
        if *w != wearer || m != motion {
            continue;
        }
        let a = t0 + f64::from(*minute) * 60.0;
        match out.last_mut() {
            Some(last) if (last.1 - a).abs() < 1.0 => last.1 = a + 60.0,
            _ => out.push((a, a + 60.0)),
        }
    }
    out
}

pub(crate) fn only(alerts: &[Alert], subject: Subject, kind: AlertKind) -> &Alert {
    let of: Vec<&Alert> = alerts
        .iter()
        .filter(|a| a.subject == subject && a.kind == kind)
        .collect();
    assert_eq!(of.len(), 1, "{kind:?} about {subject:?}: {alerts:#?}");
    of[0]
}

pub(crate) fn near(what: &str, got: Option<f64>, want: f64, within_s: f64) {
    let got = got.unwrap_or_else(|| panic!("{what}: none, want {want}"));
    assert!(
        (got - want).abs() <= within_s,
        "{what}: {got} is {:.0} s from {want}",
        got - want
    );
}

#[test]
fn a_day_with_one_of_each_event_raises_each_alert_once_at_its_time() {
    let sc = scenario("alerts-day");
    let (r, truth) = replayed(&sc);
    let alerts = &r.station().alerts.list;
    assert_eq!(alerts.len(), 5, "{alerts:#?}");
    let t0 = sc.start_unix_s as f64;

    // Mrs Kim lies motionless: raised an hour into it, cleared when she gets up.
    let lying = runs(&truth, 1, "lying");
    assert_eq!(lying.len(), 1, "{lying:?}");
    let a = only(alerts, Subject::Wearer(1), AlertKind::Inactivity);
    near(
        "inactivity raised",
        Some(a.raised_s),
        lying[0].0 + 3600.0,
        90.0,
    );
    near("inactivity cleared", a.cleared_s, lying[0].1, 90.0);
    // Said as a caregiver reads it, the rule's measure after.
    assert!(
        a.detail.starts_with("no steps, hardly moving since ")
            && a.detail.ends_with(" (every minute under 35 counts/min)"),
        "{}",
        a.detail
    );

    // Mr Park's unit on the table: not worn after 90 minutes, and not "inactive".
    let off = runs(&truth, 2, "notworn");
    assert_eq!(off.len(), 1, "{off:?}");
    let a = only(alerts, Subject::Wearer(2), AlertKind::NotWorn);
    near("not worn raised", Some(a.raised_s), off[0].0 + 5400.0, 90.0);
    near("not worn cleared", a.cleared_s, off[0].1, 90.0);

    // Mrs Lee out of range: silent 120 s after the last message heard before she left, until
    // the first one after she is back.
    let heard: Vec<f64> = truth
        .messages
        .iter()
        .filter(|m| m.node == 3 && !m.relayed_by.is_empty())
        .map(|m| t0 + m.t_s)
        .collect();
    let (gap_from, gap_to) = heard
        .windows(2)
        .map(|w| (w[0], w[1]))
        .max_by(|a, b| (a.1 - a.0).total_cmp(&(b.1 - b.0)))
        .expect("messages");
    assert!(
        gap_to - gap_from > 600.0,
        "a long gap: {gap_from}..{gap_to}"
    );
    let a = only(alerts, Subject::Wearer(3), AlertKind::WearerSilent);
    near("silent raised", Some(a.raised_s), gap_from + 120.0, 1.0);
    near("silent cleared", a.cleared_s, gap_to, 1.0);
    // It says where to look first: the beacon that heard her last message loudest.
    let loudest = truth
        .messages
        .iter()
        .filter(|m| m.node == 3 && (t0 + m.t_s - gap_from).abs() < 1e-6)
        .flat_map(|m| m.relayed_by.iter().zip(&m.rssi_dbm))
        .max_by_key(|(_, rssi)| **rssi)
        .map(|(b, _)| *b)
        .expect("relayed");
    let name = &r.station().beacons[&loudest]
        .config
        .as_ref()
        .expect("configured")
        .name;
    assert_eq!(
        a.detail,
        format!(
            "nothing heard since {}, last near beacon {name}",
            r.station().alerts.zone.hm(gap_from)
        )
    );

    // Mr Choi's battery: 3550 mV draining 40 mV/h passes 3400 after 3 h 45 min; it stays low.
    let a = only(alerts, Subject::Wearer(4), AlertKind::LowBattery);
    // In volts, as the card says it: just under the threshold it passed.
    assert_eq!(
        a.detail,
        "3.39 V, low under 3.40 V: charge or change the battery"
    );
    near("low battery", Some(a.raised_s), t0 + 3.75 * 3600.0, 60.0);
    assert!(a.cleared_s.is_none());

    // The East rooms beacon fails at 12:00: silent three minutes after its last status.
    let a = only(alerts, Subject::Beacon(105), AlertKind::BeaconSilent);
    let last = r.station().beacons[&105].last_heard_s.expect("heard");
    assert!(last <= t0 + 14400.0 + 0.5, "{last}");
    near("beacon silent", Some(a.raised_s), last + 180.0, 0.01);
    assert!(a.cleared_s.is_none());
}

#[test]
fn a_normal_day_raises_no_alert() {
    let (r, _) = replayed(&scenario("quiet-day"));
    assert!(
        r.station().alerts.list.is_empty(),
        "{:#?}",
        r.station().alerts.list
    );
}

#[test]
fn seeking_and_playing_agree_on_the_alerts() {
    let sc = scenario("alerts-day");
    let (log, _) = simulate_to_log(sc.clone());
    let mut played = Replay::from_bytes(log.clone(), station_for(&sc)).expect("log");
    let mut sought = Replay::from_bytes(log, station_for(&sc)).expect("log");
    let t0 = sc.start_unix_s as f64;
    // 09:40: Mrs Kim's inactivity is ongoing, nothing else yet.
    let at = t0 + 100.0 * 60.0;
    sought.seek(t0 + 6.0 * 3600.0);
    sought.seek(at);
    played.advance_to(at);
    let ongoing = |r: &Replay| {
        r.station()
            .alerts
            .list
            .iter()
            .filter(|a| a.active())
            .map(|a| (a.kind, a.subject))
            .collect::<Vec<_>>()
    };
    assert_eq!(
        ongoing(&sought),
        vec![(AlertKind::Inactivity, Subject::Wearer(1))]
    );
    assert_eq!(ongoing(&sought), ongoing(&played));
    assert_eq!(sought.station().alerts.list, played.station().alerts.list);
    played.run_to_end();
    sought.seek(f64::INFINITY);
    assert_eq!(sought.station().alerts.list, played.station().alerts.list);
}

/// Feeds a wearer message framed as the station node would (heard directly when `beacon` is
/// `None`, else relayed by that beacon) through the real decoder.
pub(crate) fn feed(
    st: &mut Station,
    dec: &mut Decoder,
    t_s: f64,
    seq: u16,
    body: Body,
    beacon: Option<u16>,
) {
    let inner = Message {
        header: Header {
            node: 7,
            seq,
            time_ms: (t_s * 1000.0) as u32,
        },
        body,
    };
    feed_message(st, dec, t_s, inner, beacon);
}

/// Feeds one message of wearer 7 as [`feed`] does, its header as given.
pub(crate) fn feed_message(
    st: &mut Station,
    dec: &mut Decoder,
    t_s: f64,
    inner: Message,
    beacon: Option<u16>,
) {
    let seq = inner.header.seq;
    let rf = match beacon {
        None => inner.to_bytes(),
        Some(b) => Packet::Relay(Relay {
            header: Header {
                node: b,
                seq,
                time_ms: 0,
            },
            rssi_dbm: -60,
            inner,
        })
        .to_bytes(),
    };
    let mut wire = Vec::new();
    Frame::ZigbeeRx {
        src64: 0x0013_A200_0000_0007,
        src16: 0x1234,
        options: 1,
        data: &rf,
    }
    .encode(ApiMode::Escaped, &mut wire);
    dec.push(&wire);
    while let Some(ev) = dec.next_event() {
        st.apply(t_s, &ev);
    }
}

pub(crate) fn status(mv: u16) -> Body {
    Body::Status(Status {
        battery_mv: mv,
        flags: 0,
        config_crc: 0,
        fw_major: 1,
        fw_minor: 0,
        reserved: 0,
    })
}

#[test]
fn a_wearer_heard_only_by_the_station_node_is_heard_by_no_beacon() {
    let mut st = Station::default();
    let mut dec = Decoder::new(ApiMode::Escaped);
    let t0 = 1_772_438_400.0;
    feed(&mut st, &mut dec, t0, 1, status(4000), Some(101));
    // Then only straight to the node, every 30 s, for ten minutes.
    for i in 1..=20u16 {
        feed(
            &mut st,
            &mut dec,
            t0 + 30.0 * f64::from(i),
            1 + i,
            status(4000),
            None,
        );
    }
    let a = only(&st.alerts.list, Subject::Wearer(7), AlertKind::NoBeacon).clone();
    // The first message straight to the node 300 s after the last relayed one.
    near("no beacon", Some(a.raised_s), t0 + 300.0, 0.01);
    assert!(a.active());
    assert!(
        st.alerts
            .ongoing(Subject::Wearer(7), AlertKind::WearerSilent)
            .is_none(),
        "it is not silent"
    );
    feed(&mut st, &mut dec, t0 + 631.0, 40, status(4000), Some(102));
    let again = only(&st.alerts.list, Subject::Wearer(7), AlertKind::NoBeacon);
    near(
        "still the same alert",
        Some(again.raised_s),
        a.raised_s,
        0.0,
    );
    assert_eq!(again.cleared_s, Some(t0 + 631.0));
    // Beacon 101, which relayed the first message, has been silent since: said once, when
    // its silence became due.
    let beacon = only(
        &st.alerts.list,
        Subject::Beacon(101),
        AlertKind::BeaconSilent,
    );
    let after = f64::from(st.alerts.rules.beacon_silent_s);
    near("beacon silent", Some(beacon.raised_s), t0 + after, 0.01);
    assert_eq!(st.alerts.list.len(), 2, "{:#?}", st.alerts.list);
}

#[test]
fn a_refused_configuration_is_an_alert_until_one_is_applied() {
    let mut st = Station::default();
    let mut dec = Decoder::new(ApiMode::Escaped);
    let t0 = 1_772_438_400.0;
    let ack = |result| {
        Body::ConfigAck(ConfigAck {
            config_crc: 0xDEAD_BEEF,
            result,
        })
    };
    feed(&mut st, &mut dec, t0, 1, ack(1), Some(101));
    // The same refusal relayed by a second beacon, and a second refusal: still one alert.
    feed(&mut st, &mut dec, t0, 1, ack(1), Some(102));
    feed(&mut st, &mut dec, t0 + 5.0, 2, ack(1), Some(101));
    let a = only(
        &st.alerts.list,
        Subject::Wearer(7),
        AlertKind::ConfigRejected,
    );
    near("refused", Some(a.raised_s), t0, 0.0);
    assert!(a.active());
    feed(&mut st, &mut dec, t0 + 10.0, 3, ack(0), Some(101));
    assert_eq!(st.alerts.list[0].cleared_s, Some(t0 + 10.0));
}

#[test]
fn the_simulated_unit_refusing_a_config_raises_the_alert() {
    let sc = scenario("square-walk");
    let mut sim = Simulation::new(sc.clone());
    let mut st = station_for(&sc);
    let mode = ApiMode::from_ap(sc.api_mode).expect("mode");
    let mut dec = Decoder::new(mode);
    let bad = Config {
        stride_mm: 100,
        ..Config::default()
    };
    let rf = Message {
        header: Header {
            node: 1,
            seq: 9,
            time_ms: 0,
        },
        body: Body::Config(bad),
    }
    .to_bytes();
    let mut frame = Vec::new();
    Frame::TransmitRequest {
        frame_id: 9,
        dst64: sc.wearers[0].address,
        dst16: 0xFFFE,
        radius: 0,
        options: 0,
        data: &rf,
    }
    .encode(mode, &mut frame);
    sim.run_until(5.0);
    sim.write_downlink(&frame);
    sim.run_until(15.0);
    dec.push(&sim.take_wire());
    while let Some(ev) = dec.next_event() {
        st.apply(sc.start_unix_s as f64 + 15.0, &ev);
    }
    let a = only(
        &st.alerts.list,
        Subject::Wearer(1),
        AlertKind::ConfigRejected,
    );
    assert!(a.active());
}

/// Alert hours are read on the site's clock: the same checks hold on a UTC day, a Seoul day
/// and the 23-hour Berlin day the clocks go forward (07:00 is 07:00 on the wall).
#[test]
fn hours_wrap_past_midnight_and_count_from_their_start_on_the_sites_clock() {
    for (zone, date) in [
        ("UTC", "2026-03-02"),
        ("Asia/Seoul", "2026-03-02"),
        ("Europe/Berlin", "2026-03-29"),
    ] {
        let zone = Zone::named(zone).expect("zone");
        let day = zone.parse_day(date).expect("date");
        let next = zone.next_day_start(day);
        let at = |day: f64, h: f64| zone.at_minute(day, (h * 60.0) as u32);
        let night = Hours {
            from_min: 22 * 60,
            to_min: 7 * 60,
        };
        assert!(night.contains(at(day, 23.0), &zone), "{zone:?}");
        assert!(night.contains(at(day, 3.0), &zone), "{zone:?}");
        assert!(!night.contains(at(day, 12.0), &zone), "{zone:?}");
        assert!(!night.contains(at(day, 7.0), &zone), "{zone:?}");
        // Inactive since 06:30 in the day hours: due at 08:00, not 07:30.
        let since = at(day, 6.5);
        assert_eq!(
            Hours::DAY.due(since, 3600.0, next, &zone),
            Some(at(day, 8.0)),
            "{zone:?}"
        );
        // Since 21:30: not enough day left; due at 08:00 the next day if it lasts.
        let since = at(day, 21.5);
        assert_eq!(Hours::DAY.due(since, 3600.0, next, &zone), None);
        assert_eq!(
            Hours::DAY.due(since, 3600.0, zone.next_day_start(next), &zone),
            Some(at(next, 8.0)),
            "{zone:?}"
        );
        assert_eq!(
            Hours::ALL_DAY.due(since, 3600.0, next, &zone),
            Some(since + 3600.0)
        );
    }
    assert_eq!(Hours::DAY.label(), "07:00–22:00");
}

/// Bytes that arrive late, in bursts (a busy port, a reconnect), are filed by the minute the
/// unit measured them in: every minute and every alert as if they had come at once.
#[test]
fn minutes_delivered_late_in_bursts_are_filed_where_they_were_measured() {
    let sc = scenario("alerts-day");
    let start = sc.start_unix_s as f64;
    let mut sim = Simulation::new(sc.clone());
    let (mut prompt, mut late) = (station_for(&sc), station_for(&sc));
    let (mut dp, mut dl) = (
        Decoder::new(ApiMode::Escaped),
        Decoder::new(ApiMode::Escaped),
    );
    let mut waiting = Vec::new();
    let mut t = 0.0;
    while !sim.is_done() {
        t += 1.0;
        sim.run_until(t);
        let b = sim.take_wire();
        prompt.ingest(&mut dp, start + t, &b);
        waiting.extend_from_slice(&b);
        // Every 97 s what waited arrives at once: up to 97 s late.
        if t % 97.0 == 0.0 {
            late.ingest(&mut dl, start + t, &std::mem::take(&mut waiting));
        }
    }
    late.ingest(&mut dl, start + t, &waiting);
    // (Until the first burst nothing shows how late it is: its minutes may sit a minute off.)
    let settled = ((start + 97.0) / 60.0).ceil() as i64 + 1;
    for (id, w) in &prompt.wearers {
        assert!(w.minutes.len() > 400, "wearer {id}: hours of minutes");
        let after = |m: &std::collections::BTreeMap<i64, pns_station::model::Minute>| {
            m.range(settled..)
                .map(|(k, v)| (*k, *v))
                .collect::<Vec<_>>()
        };
        let (a, b) = (after(&w.minutes), after(&late.wearers[id].minutes));
        let differ: Vec<_> = a.iter().zip(&b).filter(|(x, y)| x != y).take(3).collect();
        assert!(
            a.len() == b.len() && differ.is_empty(),
            "wearer {id}: {} vs {} minutes; {differ:?}",
            a.len(),
            b.len()
        );
    }
    let kinds = |st: &Station| {
        st.alerts
            .list
            .iter()
            .filter(|a| !matches!(a.kind, AlertKind::WearerSilent | AlertKind::BeaconSilent))
            .map(|a| (a.kind, a.subject))
            .collect::<Vec<_>>()
    };
    assert_eq!(kinds(&prompt), kinds(&late));
}

/// A unit that reboots minutes after its last boot moves its clock by less than any jump a
/// clock wrap makes: once its messages have all been "late" for longer than a burst lasts,
/// the station takes the new clock, and its minutes are filed where they were measured.
#[test]
fn a_unit_rebooted_soon_after_its_last_boot_has_its_minutes_filed_on_its_new_clock() {
    let mut st = Station::default();
    let mut dec = Decoder::new(ApiMode::Escaped);
    let t0 = 1_772_438_400.0;
    let mut seq = 0u16;
    let mut send = |st: &mut Station, t_s: f64, device_s: f64, body: Body| {
        seq = seq.wrapping_add(1);
        let header = Header {
            node: 7,
            seq,
            time_ms: (device_s * 1000.0) as u32,
        };
        feed_message(st, &mut dec, t_s, Message { header, body }, None);
    };
    let activity = |minute: u32| {
        Body::Activity(pns_station::protocol::pns::Activity {
            minute,
            counts: 100 + minute,
            steps: 0,
        })
    };
    // Boot at t0: a status every 10 s, a minute every 60 s, all prompt.
    let reboot = t0 + 8.0 * 60.0 + 30.0;
    for (boot, until) in [(t0, reboot), (reboot, reboot + 10.0 * 60.0)] {
        let mut d = 10.0;
        while boot + d < until {
            if d % 60.0 == 0.0 {
                send(&mut st, boot + d + 0.2, d, activity((d / 60.0) as u32 - 1));
            } else {
                send(&mut st, boot + d + 0.2, d, status(4000));
            }
            d += 10.0;
        }
    }
    let minutes = &st.wearers[&7].minutes;
    for k in 0..9u32 {
        let measured = reboot + f64::from(k) * 60.0 + 30.0;
        let key = (measured / 60.0).floor() as i64;
        assert_eq!(
            minutes.get(&key).map(|m| m.counts),
            Some(100 + k),
            "minute {k} after the reboot, filed at {key}: {minutes:?}"
        );
    }
}
