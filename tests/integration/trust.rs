//! Frames are who they say, and new: a forged frame from another 64-bit address, a relay
//! from a beacon the site does not list, old frames sent again later, and a step count no one
//! can walk each change no wearer's steps, position or alerts, and each is counted; a unit
//! that reboots mid-day is still believed.

use pns_station::model::Station;
use pns_station::model::alerts::{AlertKind, Subject};
use pns_station::model::trust::Refusal;
use pns_station::protocol::Decoder;
use pns_station::protocol::pns::{Body, Header, Message, Packet, Relay, Step};
use pns_station::protocol::xbee::{ApiMode, Frame};
use pns_station::sim::network::Simulation;
use pns_station::sim::scenario::station_for;

use crate::util::scenario;

const ATTACKER: u64 = 0x0013_A200_DEAD_BEEF;
const HOUR: f64 = 3600.0;

/// One API frame carrying `rf` from `src64`.
fn frame(mode: ApiMode, src64: u64, rf: &[u8]) -> Vec<u8> {
    let mut wire = Vec::new();
    Frame::ZigbeeRx {
        src64,
        src16: 0x2222,
        options: 1,
        data: rf,
    }
    .encode(mode, &mut wire);
    wire
}

fn step(node: u16, seq: u16, time_ms: u32, step_total: u32, east_cm: i32) -> Message {
    Message {
        header: Header { node, seq, time_ms },
        body: Body::Step(Step {
            step_total,
            heading1: 900,
            heading2: 0xFFFF,
            north_cm: 0,
            east_cm,
        }),
    }
}

/// The alerts-day run for `hours`, every second's bytes fed to the station with what
/// `extra` adds at that second (its time since the start, s, and the second's own bytes).
fn run(hours: f64, mut extra: impl FnMut(f64, &[u8], ApiMode) -> Vec<u8>) -> Station {
    let sc = scenario("alerts-day");
    let mode = ApiMode::from_ap(sc.api_mode).expect("mode");
    let start = sc.start_unix_s as f64;
    let mut st = station_for(&sc);
    let mut dec = Decoder::new(mode);
    let mut sim = Simulation::new(sc);
    let mut t = 0.0;
    while t < hours * HOUR && !sim.is_done() {
        t += 1.0;
        sim.run_until(t);
        let mut bytes = sim.take_wire();
        let injected = extra(t, &bytes, mode);
        bytes.extend_from_slice(&injected);
        st.ingest(&mut dec, start + t, &bytes);
    }
    st
}

/// What a caregiver is shown of each wearer and the alerts, but the site's alerts on what
/// was not believed and on unknown units.
type Shown = (
    Vec<(u16, u64, (i64, i64), Option<f64>)>,
    Vec<(AlertKind, Subject, i64)>,
);

fn shown(st: &Station) -> Shown {
    let wearers = st
        .wearers
        .iter()
        .map(|(id, w)| {
            let p = w.position();
            (
                *id,
                w.total_steps(),
                (
                    (p.east_m * 100.0).round() as i64,
                    (p.north_m * 100.0).round() as i64,
                ),
                w.last_seen_s,
            )
        })
        .collect();
    let alerts = st
        .alerts
        .list
        .iter()
        .filter(|a| !matches!(a.kind, AlertKind::Untrusted | AlertKind::UnknownUnits))
        .map(|a| (a.kind, a.subject, a.raised_s.round() as i64))
        .collect();
    (wearers, alerts)
}

fn untrusted_words(st: &Station) -> String {
    st.alerts
        .list
        .iter()
        .filter(|a| a.kind == AlertKind::Untrusted)
        .map(|a| a.detail.clone())
        .collect::<Vec<_>>()
        .join(" | ")
}

#[test]
fn forged_frames_from_other_addresses_and_unlisted_beacons_change_no_one() {
    let honest = run(3.0, |_, _, _| Vec::new());
    let forged = run(3.0, |t, _, mode| {
        if t != 2.0 * HOUR {
            return Vec::new();
        }
        let mut out = Vec::new();
        // Mrs Kim's id, heard directly, from the attacker's radio: +1 000 000 steps, 4 km.
        let kim = step(1, 60_000, 7_200_000, 1_000_000, 400_000);
        out.extend(frame(mode, ATTACKER, &kim.to_bytes()));
        // A relay in the Lounge beacon's name (101), from the attacker's radio.
        let relay = |beacon: u16, inner: Message| {
            Packet::Relay(Relay {
                header: Header {
                    node: beacon,
                    seq: 7,
                    time_ms: 7_200_000,
                },
                rssi_dbm: -40,
                inner,
            })
            .to_bytes()
        };
        let park = step(2, 60_001, 7_200_000, 1_000_000, -400_000);
        out.extend(frame(mode, ATTACKER, &relay(101, park)));
        // A beacon the site does not list, relaying for Mrs Lee.
        let lee = step(3, 60_002, 7_200_000, 1_000_000, 400_000);
        out.extend(frame(mode, 0x0013_A200_4000_0999, &relay(999, lee)));
        out
    });
    assert_eq!(shown(&honest), shown(&forged));
    assert_eq!(forged.refused.of(Refusal::WrongAddress), 2);
    assert_eq!(forged.refused.of(Refusal::UnlistedRelay), 1);
    // The unlisted beacon is among the unknown units too.
    assert!(
        forged
            .alerts
            .list
            .iter()
            .any(|a| a.kind == AlertKind::UnknownUnits)
    );
    let words = untrusted_words(&forged);
    assert!(
        words.contains("a unit is using Mrs Kim's id from another address"),
        "{words}"
    );
    assert!(words.contains(&format!("{ATTACKER:016X}")), "{words}");
    assert_eq!(honest.refused.total(), 0);
    assert!(untrusted_words(&honest).is_empty());
}

#[test]
fn old_frames_sent_again_later_change_no_one() {
    // An hour recorded from 1 h, sent again from 5 h; ten minutes from 3 h sent again at
    // 3 h 15.
    let mut hour = Vec::new();
    let mut ten = Vec::new();
    let honest = run(6.5, |_, _, _| Vec::new());
    let replayed = run(6.5, |t, bytes, _| {
        if (HOUR..2.0 * HOUR).contains(&(t - 1.0)) {
            hour.push(bytes.to_vec());
        }
        if (3.0 * HOUR..3.0 * HOUR + 600.0).contains(&(t - 1.0)) {
            ten.push(bytes.to_vec());
        }
        let k = (t - 1.0 - 5.0 * HOUR) as usize;
        let j = (t - 1.0 - (3.0 * HOUR + 900.0)) as usize;
        let mut out = Vec::new();
        if t - 1.0 >= 5.0 * HOUR && k < hour.len() {
            out.extend_from_slice(&hour[k]);
        }
        if t - 1.0 >= 3.0 * HOUR + 900.0 && j < ten.len() {
            out.extend_from_slice(&ten[j]);
        }
        out
    });
    assert_eq!(hour.len(), 3600);
    assert_eq!(shown(&honest), shown(&replayed));
    let n = replayed.refused.of(Refusal::Replayed);
    assert!(n > 1000, "only {n} replayed messages refused");
    assert_eq!(replayed.refused.total(), n);
    assert!(untrusted_words(&replayed).contains("sent again"));
}

/// Prompt direct messages of node 7, from no site (no addresses to check).
struct Unit {
    st: Station,
    dec: Decoder,
}

impl Unit {
    fn send(&mut self, t_s: f64, m: &Message) {
        let wire = frame(ApiMode::Escaped, 0x0013_A200_0000_0007, &m.to_bytes());
        self.st.ingest(&mut self.dec, t_s, &wire);
    }
}

#[test]
fn a_unit_that_reboots_mid_day_is_believed_and_its_old_steps_sent_again_are_not() {
    let mut u = Unit {
        st: Station::default(),
        dec: Decoder::new(ApiMode::Escaped),
    };
    let t0 = 1_772_438_400.0;
    let mut sent = Vec::new();
    // Three hours up: a step every 30 s.
    for k in 1..=360u32 {
        let m = step(7, k as u16, k * 30_000, k, (k * 70) as i32);
        u.send(t0 + f64::from(k) * 30.0 + 0.3, &m);
        sent.push(m);
    }
    assert_eq!(u.st.wearers[&7].total_steps(), 360);
    // It reboots: sequence numbers and device time start again, a minute later.
    let boot = t0 + 360.0 * 30.0 + 60.0;
    for k in 1..=100u32 {
        let m = step(7, k as u16, k * 20_000, k, (k * 70) as i32);
        u.send(boot + f64::from(k) * 20.0 + 0.3, &m);
    }
    assert_eq!(u.st.wearers[&7].total_steps(), 460);
    assert_eq!(u.st.refused.total(), 0, "{:?}", u.st.refused);
    // Now an hour of the old boot (from its 30th minute) is sent again, at its own pace:
    // every message refused (their boot would be after the reboot but before the unit's
    // last message).
    let now = boot + 100.0 * 20.0 + 5.0;
    for (i, m) in sent.iter().skip(60).take(120).enumerate() {
        u.send(now + 30.0 * i as f64, m);
    }
    // And its last half hour, whose boot would be long before the reboot.
    for (i, m) in sent.iter().skip(300).enumerate() {
        u.send(now + 3600.0 + 30.0 * i as f64, m);
    }
    assert_eq!(u.st.wearers[&7].total_steps(), 460);
    assert_eq!(u.st.refused.of(Refusal::Replayed), 180);
    // And the unit goes on, on its own clock.
    let later = now + 3600.0 + 30.0 * 60.0;
    let m = step(7, 101, ((later - boot) * 1000.0) as u32, 101, 101 * 70);
    u.send(later + 0.3, &m);
    assert_eq!(u.st.wearers[&7].total_steps(), 461);
}

#[test]
fn a_step_count_no_one_can_walk_is_refused() {
    let mut u = Unit {
        st: Station::default(),
        dec: Decoder::new(ApiMode::Escaped),
    };
    let t0 = 1_772_438_400.0;
    for k in 1..=20u32 {
        u.send(
            t0 + f64::from(k),
            &step(7, k as u16, k * 1000, k, (k * 70) as i32),
        );
    }
    // One second later: 5000 steps more.
    u.send(t0 + 21.0, &step(7, 21, 21_000, 5_020, 21 * 70));
    // A step on, but 4 km away.
    u.send(t0 + 22.0, &step(7, 22, 22_000, 21, 400_000));
    assert_eq!(u.st.wearers[&7].total_steps(), 20);
    assert_eq!(u.st.refused.of(Refusal::Implausible), 2);
    // A minute's walk lost on the way is not refused: 100 steps in 60 s.
    u.send(t0 + 82.0, &step(7, 23, 82_000, 120, 120 * 70));
    assert_eq!(u.st.wearers[&7].total_steps(), 120);
}
