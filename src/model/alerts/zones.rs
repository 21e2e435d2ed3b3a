//! Zone rules' alerts: worked out from each wearer's stays in each zone that has rules, so they
//! are the same however the stays were reached (live, a replay, a seek, the day report).
//!
//! A wearer's stays in one zone are a [`Presence`] over that zone alone (in it, or not), with
//! the doorway hysteresis of [`crate::algo::rooms`]: zones may overlap rooms and each other (an
//! exit door's zone inside the garden), so each is followed on its own. The rules:
//!
//! | rule | raised | cleared |
//! |---|---|---|
//! | entered | when a wearer came in, within the hours | when they leave |
//! | left | when a wearer went out, within the hours | when they come back |
//! | stayed over N min | N minutes into a stay (counted from the hours' start at the earliest) | when they leave |
//! | empty for N min | N minutes after the last wearer the rule applies to left (or since the first was heard) | when one comes |
//! | not moving for N min | N minutes into a stretch, within a stay, of no step and every minute under the wearer's inactivity level (35 counts/min): a possible collapse | a step or a livelier minute, or when they leave |
//!
//! **Worn and still, or taken off?** A worn unit feels breathing and small movements even on
//! someone slumped in a chair (about 25 counts/min lying, 50 sitting); one taken off and left
//! feels nothing (at most the wearer's not-worn level, 12): slight movement is no proof of
//! breathing, and the words say "probably". A "not moving" alert says which the
//! minutes were, and is raised either way: a unit taken off in a bathroom is no proof that
//! its wearer is well.
//!
//! A stay that was going on when the wearer was first heard was not *entered*; the last stay
//! goes on until the time shown (a wearer who fell silent in the bathroom is still there).

use super::{Alert, AlertKind, Subject, Zone};
use crate::algo::rooms::{Presence, Room, Told, ZoneRule, ZoneWhen, presence_of_told};

/// One wearer's stays in one zone: `Some(_)` in it, `None` out.
#[derive(Clone, Copy, Debug)]
pub struct InZone<'a> {
    /// The wearer.
    pub wearer: u16,
    /// The zone's index in the site's rooms.
    pub room: usize,
    /// The stays.
    pub presence: &'a Presence,
    /// The wearer's minutes and thresholds (a not-moving rule looks at them; `None`: it
    /// raises nothing).
    pub state: Option<&'a crate::model::WearerState>,
}

/// The indices of the rooms that have rules.
pub fn ruled(rooms: &[Room]) -> impl Iterator<Item = usize> + '_ {
    rooms
        .iter()
        .enumerate()
        .filter(|(_, r)| !r.rules.is_empty())
        .map(|(i, _)| i)
}

/// Every zone rule's alerts up to `now_s`, from the wearers' stays in the zones, in the order
/// raised.
#[must_use]
pub fn alerts(rooms: &[Room], stays: &[InZone<'_>], now_s: f64, zone: &Zone) -> Vec<Alert> {
    let mut out = Vec::new();
    for (r, room) in rooms.iter().enumerate() {
        for rule in &room.rules {
            let of_rule = || {
                stays
                    .iter()
                    .filter(move |s| s.room == r && rule.applies_to(s.wearer))
            };
            if let ZoneWhen::Empty { min } = rule.when {
                empty(&mut out, room, r, rule, min, of_rule(), now_s, zone);
            } else if let ZoneWhen::StillFor { min } = rule.when {
                for s in of_rule() {
                    not_moving(&mut out, room, rule, min, s, now_s, zone);
                }
            } else {
                for s in of_rule() {
                    wearer_alerts(&mut out, room, rule, s, now_s, zone);
                }
            }
        }
    }
    out.sort_by(|a, b| a.raised_s.total_cmp(&b.raised_s));
    // Two rules of one zone that both see a condition (one for a wearer at night, one for
    // everyone) raise one alert.
    let mut seen = std::collections::BTreeSet::new();
    out.retain(|a| seen.insert(a.key()));
    out
}

/// The same, from each wearer's track (time order, up to `now_s`): for a replay that has the
/// whole track at once.
#[must_use]
pub fn alerts_of_tracks<'a>(
    rooms: &[Room],
    tracks: impl IntoIterator<Item = (u16, &'a [(f64, f64, f64)])>,
    now_s: f64,
    zone: &Zone,
) -> Vec<Alert> {
    alerts_of_tracks_with(
        rooms,
        tracks.into_iter().map(|(id, t)| (id, t, &[][..])),
        now_s,
        zone,
        &std::collections::BTreeMap::new(),
        &Told::default(),
    )
}

/// [`alerts_of_tracks`] with each point's spread (m; empty: not known, as dead reckoning),
/// the wearers' states (their minutes, for a not-moving rule) and where the beacons could
/// tell (a wearer is not put into a zone on a silent beacon's account).
#[must_use]
pub fn alerts_of_tracks_with<'a>(
    rooms: &[Room],
    tracks: impl IntoIterator<Item = (u16, &'a [(f64, f64, f64)], &'a [f32])>,
    now_s: f64,
    zone: &Zone,
    states: &std::collections::BTreeMap<u16, crate::model::WearerState>,
    told: &Told,
) -> Vec<Alert> {
    let ruled: Vec<usize> = ruled(rooms).collect();
    if ruled.is_empty() {
        return Vec::new();
    }
    let mut held = Vec::new();
    for (wearer, track, spread) in tracks {
        let n = track.partition_point(|p| p.0 <= now_s);
        for &r in &ruled {
            held.push((
                wearer,
                r,
                presence_of_told(
                    std::slice::from_ref(&rooms[r]),
                    (&track[..n], &spread[..n.min(spread.len())]),
                    told,
                ),
            ));
        }
    }
    let stays: Vec<InZone<'_>> = held
        .iter()
        .map(|(wearer, room, presence)| InZone {
            wearer: *wearer,
            room: *room,
            presence,
            state: states.get(wearer),
        })
        .collect();
    alerts(rooms, &stays, now_s, zone)
}

/// Sets a station's zone alerts up to `now_s` from its wearers' corrected tracks (their dead
/// reckoning when the site has nothing to correct it with), as a one-off (a summary, a
/// report): the session follows the stays as it goes instead.
pub fn set_from_tracks(
    st: &mut crate::model::Station,
    fusion: &crate::model::fusion::FusionCache,
    now_s: f64,
) {
    let plain = !st.fusion_on();
    let told = st.told();
    let fresh = alerts_of_tracks_with(
        &st.rooms,
        st.wearers.iter().filter_map(|(&id, w)| {
            let (track, spread) = match fusion.get(id) {
                Some(f) => (f.track.as_slice(), f.track_spread.as_slice()),
                None if plain => (w.track.as_slice(), &[][..]),
                None => return None,
            };
            Some((id, track, spread))
        }),
        now_s,
        st.zone(),
        &st.wearers,
        &told,
    );
    st.alerts.set_zones(fresh);
}

/// A wearer's alerts under a not-moving rule: in each stay, each stretch of whole minutes
/// with no step and counts under their inactivity level (a minute not heard ends one: what
/// it held is not known), raised `min` minutes into it.
fn not_moving(
    out: &mut Vec<Alert>,
    room: &Room,
    rule: &ZoneRule,
    min: u32,
    s: &InZone<'_>,
    now_s: f64,
    zone: &Zone,
) {
    let Some(w) = s.state else { return };
    let rules = w.config.alerts;
    let quiet_under = rules.inactive_counts.max(rules.not_worn_counts + 1);
    let need = f64::from(min) * 60.0;
    let subject = Subject::InRoom {
        wearer: s.wearer,
        room: u16::try_from(s.room).unwrap_or(u16::MAX),
    };
    let visits = s.presence.visits();
    for (i, v) in visits.iter().enumerate() {
        if v.sure_room().flatten().is_none() {
            continue;
        }
        let end = visits.get(i + 1).map(|n| n.from_s);
        let until = end.unwrap_or(now_s);
        let first = (v.from_s / 60.0).floor() as i64;
        let last = (until / 60.0).floor() as i64;
        if first > last {
            continue;
        }
        // (start, minutes so far at most the not-worn level, last quiet minute).
        let mut run: Option<(f64, bool, i64)> = None;
        let close = |run: Option<(f64, bool, i64)>, stop: Option<f64>, out: &mut Vec<Alert>| {
            let Some((start, off, last_quiet)) = run else {
                return;
            };
            let known = ((last_quiet + 1) as f64 * 60.0).min(until);
            let Some(due) = rule.hours.due(start, need, known, zone) else {
                return;
            };
            let feel = if off {
                "the unit feels nothing at all: probably taken off and left there; go and see"
            } else {
                "the unit feels slight movement: probably worn; go and see"
            };
            out.push(Alert {
                kind: AlertKind::Collapse,
                subject,
                raised_s: due,
                cleared_s: stop,
                acked_s: None,
                acked_by: String::new(),
                detail: format!(
                    "not moving in {} since {}, over {min} min ({feel})",
                    room.name,
                    zone.hm(start)
                ),
                fall: None,
            });
        };
        let mut expect = first;
        for (&k, m) in w.minutes.range(first..=last) {
            let quiet = m.steps == 0 && m.counts < quiet_under;
            if k != expect || !quiet {
                // A minute not heard ends it where that minute began.
                let stop = expect.min(k) as f64 * 60.0;
                close(run.take(), Some(stop.max(v.from_s)), out);
            }
            expect = k + 1;
            if quiet {
                let r = run.get_or_insert((v.from_s.max(k as f64 * 60.0), true, k));
                r.1 &= m.counts <= rules.not_worn_counts;
                r.2 = k;
            }
        }
        // The stretch the stay ended in ends with it; one still going is ongoing.
        close(run.take(), end, out);
    }
}

/// A wearer's alerts under an entered, left or stayed-over rule.
fn wearer_alerts(
    out: &mut Vec<Alert>,
    room: &Room,
    rule: &ZoneRule,
    s: &InZone<'_>,
    now_s: f64,
    zone: &Zone,
) {
    let subject = Subject::InRoom {
        wearer: s.wearer,
        room: u16::try_from(s.room).unwrap_or(u16::MAX),
    };
    let visits = s.presence.visits();
    // Whether the last stay the beacons told was inside (an unknown stay, on a silent
    // beacon's account, neither enters nor leaves: the next told one does, if it differs).
    let mut was_inside = None;
    for (i, v) in visits.iter().enumerate() {
        // When the stay ended: the next one's start (`None`: it goes on).
        let end = visits.get(i + 1).map(|n| n.from_s);
        let Some(room_now) = v.sure_room() else {
            continue;
        };
        let inside = room_now.is_some();
        let changed = was_inside.replace(inside).is_some_and(|w| w != inside);
        // Entered or left within the hours, or before them and still so when they begin
        // (into the garden at 21:59 is still out there at 22:00).
        let within = || rule.hours.due(v.from_s, 0.0, end.unwrap_or(now_s), zone);
        let (kind, raised, detail) = match rule.when {
            ZoneWhen::Entered if inside && changed => {
                let Some(at) = within() else { continue };
                (
                    AlertKind::Entered,
                    at,
                    format!("went into {} at {}", room.name, zone.hm(v.from_s)),
                )
            }
            ZoneWhen::Left if !inside && changed => {
                let Some(at) = within() else { continue };
                (
                    AlertKind::Left,
                    at,
                    format!("went out of {} at {}", room.name, zone.hm(v.from_s)),
                )
            }
            ZoneWhen::StayedOver { min } if inside => {
                let until = end.unwrap_or(now_s);
                let Some(due) = rule.hours.due(v.from_s, f64::from(min) * 60.0, until, zone) else {
                    continue;
                };
                (
                    AlertKind::StayedLong,
                    due,
                    format!(
                        "in {} since {}, over {min} min",
                        room.name,
                        zone.hm(v.from_s)
                    ),
                )
            }
            _ => continue,
        };
        out.push(Alert {
            kind,
            subject,
            raised_s: raised,
            cleared_s: end,
            acked_s: None,
            acked_by: String::new(),
            detail,
            fall: None,
        });
    }
}

/// A zone's alerts under an empty-for rule: the spans when none of the wearers it applies to
/// was in it, from the first time one of them was heard.
#[allow(clippy::too_many_arguments)]
fn empty<'a>(
    out: &mut Vec<Alert>,
    room: &Room,
    r: usize,
    rule: &ZoneRule,
    min: u32,
    stays: impl Iterator<Item = &'a InZone<'a>>,
    now_s: f64,
    zone: &Zone,
) {
    let mut inside = Vec::new();
    let mut first = f64::INFINITY;
    for s in stays {
        let visits = s.presence.visits();
        if let Some(v) = visits.first() {
            first = first.min(v.from_s);
        }
        for (i, v) in visits.iter().enumerate() {
            if v.sure_room().flatten().is_some() {
                inside.push((v.from_s, visits.get(i + 1).map_or(now_s, |n| n.from_s)));
            }
        }
    }
    if !first.is_finite() {
        return;
    }
    inside.sort_by(|a, b| a.0.total_cmp(&b.0));
    // The spans nobody was in: (from, to, whether it goes on).
    let mut gaps = Vec::new();
    let mut from = first;
    for (a, b) in inside {
        if a > from {
            gaps.push((from, a, false));
        }
        from = from.max(b);
    }
    if from < now_s {
        gaps.push((from, now_s, true));
    }
    let need = f64::from(min) * 60.0;
    for (a, b, goes_on) in gaps {
        if let Some(due) = rule.hours.due(a, need, b, zone) {
            out.push(Alert {
                kind: AlertKind::NobodyIn,
                subject: Subject::Room(u16::try_from(r).unwrap_or(u16::MAX)),
                raised_s: due,
                cleared_s: (!goes_on).then_some(b),
                acked_s: None,
                acked_by: String::new(),
                detail: format!("nobody in {} since {}", room.name, zone.hm(a)),
                fall: None,
            });
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::rooms::RoomKind;
    use crate::days::Hours;

    fn zone_with(when: ZoneWhen, hours: Hours) -> Room {
        Room {
            name: "Bathroom".into(),
            kind: RoomKind::Bathroom,
            polygon: vec![(0.0, 0.0), (3.0, 0.0), (3.0, 3.0), (0.0, 3.0)],
            rules: vec![ZoneRule {
                when,
                hours,
                wearers: Vec::new(),
            }],
        }
    }

    /// A wearer outside (at x = 10) until `enter_s`, inside until `leave_s`, then out again,
    /// a point a second up to `until_s`.
    fn track(enter_s: f64, leave_s: f64, until_s: f64) -> Vec<(f64, f64, f64)> {
        (0..=until_s as u32)
            .map(f64::from)
            .map(|t| {
                let x = if (enter_s..leave_s).contains(&t) {
                    1.5
                } else {
                    10.0
                };
                (t, x, 1.5)
            })
            .collect()
    }

    fn utc() -> Zone {
        Zone::of_site(Some("UTC")).0
    }

    #[test]
    fn a_long_stay_is_raised_once_at_its_minute_and_cleared_on_leaving() {
        let rooms = [zone_with(ZoneWhen::StayedOver { min: 30 }, Hours::ALL_DAY)];
        let t = track(600.0, 600.0 + 40.0 * 60.0, 4000.0);
        let a = alerts_of_tracks(&rooms, [(7, t.as_slice())], 4000.0, &utc());
        assert_eq!(a.len(), 1, "{a:?}");
        assert_eq!(a[0].kind, AlertKind::StayedLong);
        assert_eq!(a[0].subject, Subject::InRoom { wearer: 7, room: 0 });
        // Entered at 600 s (held 5 s to count, but dated when they came in).
        assert!((a[0].raised_s - (600.0 + 1800.0)).abs() < 2.0, "{a:?}");
        assert!(
            (a[0].cleared_s.expect("cleared") - 3000.0).abs() < 7.0,
            "{a:?}"
        );
        // Before the 30th minute there is nothing; a 20-minute stay raises nothing.
        assert!(alerts_of_tracks(&rooms, [(7, t.as_slice())], 2300.0, &utc()).is_empty());
        let short = track(600.0, 600.0 + 20.0 * 60.0, 4000.0);
        assert!(alerts_of_tracks(&rooms, [(7, short.as_slice())], 4000.0, &utc()).is_empty());
    }

    #[test]
    fn a_stay_going_on_when_the_track_ends_still_counts_up_to_the_time_shown() {
        let rooms = [zone_with(ZoneWhen::StayedOver { min: 30 }, Hours::ALL_DAY)];
        // In from 600 s; the track stops at 1000 s (a fall: no more steps).
        let t = track(600.0, 1.0e9, 1000.0);
        let a = alerts_of_tracks(&rooms, [(7, t.as_slice())], 2500.0, &utc());
        assert_eq!(a.len(), 1, "{a:?}");
        assert!(a[0].active());
    }

    #[test]
    fn entering_counts_only_within_the_hours_and_not_for_a_stay_already_going_on() {
        // 00:00–01:00 only.
        let night = Hours {
            from_min: 0,
            to_min: 60,
        };
        let rooms = [zone_with(ZoneWhen::Entered, night)];
        let t = track(600.0, 900.0, 1200.0);
        let a = alerts_of_tracks(&rooms, [(1, t.as_slice())], 1200.0, &utc());
        assert_eq!(a.len(), 1, "{a:?}");
        assert_eq!(a[0].kind, AlertKind::Entered);
        assert!((a[0].raised_s - 600.0).abs() < 2.0);
        // The same an hour later: outside the hours.
        let late: Vec<_> = t.iter().map(|&(s, e, n)| (s + 3600.0, e, n)).collect();
        assert!(alerts_of_tracks(&rooms, [(1, late.as_slice())], 4800.0, &utc()).is_empty());
        // In at 23:50 and still in at 00:05: raised when the hours begin.
        let before: Vec<_> = track(600.0, 2000.0, 2200.0)
            .into_iter()
            .map(|(s, e, n)| (s + 86_400.0 - 1200.0, e, n))
            .collect();
        let a = alerts_of_tracks(&rooms, [(1, before.as_slice())], 87_400.0, &utc());
        assert_eq!(a.len(), 1, "{a:?}");
        assert!((a[0].raised_s - 86_400.0).abs() < 1e-6, "{a:?}");
        // Two rules seeing the same entry raise one alert.
        let mut twice = rooms[0].clone();
        twice.rules.push(twice.rules[0].clone());
        let a = alerts_of_tracks(&[twice], [(1, t.as_slice())], 1200.0, &utc());
        assert_eq!(a.len(), 1, "{a:?}");
        // Heard first inside: not an entry.
        let inside = track(0.0, 900.0, 1200.0);
        assert!(alerts_of_tracks(&rooms, [(1, inside.as_slice())], 1200.0, &utc()).is_empty());
        // Someone the rule does not name.
        let mut only_two = rooms[0].clone();
        only_two.rules[0].wearers = vec![2];
        let only = [only_two];
        assert!(alerts_of_tracks(&only, [(1, t.as_slice())], 1200.0, &utc()).is_empty());
    }

    #[test]
    fn leaving_is_raised_on_going_out_and_cleared_on_coming_back() {
        let rooms = [zone_with(ZoneWhen::Left, Hours::ALL_DAY)];
        let mut t = track(0.0, 600.0, 1200.0);
        t.extend((1201..1500).map(|s| (f64::from(s), 1.5, 1.5)));
        let a = alerts_of_tracks(&rooms, [(1, t.as_slice())], 1500.0, &utc());
        assert_eq!(a.len(), 1, "{a:?}");
        assert_eq!(a[0].kind, AlertKind::Left);
        assert!((a[0].raised_s - 600.0).abs() < 2.0);
        assert!((a[0].cleared_s.expect("back") - 1201.0).abs() < 2.0);
    }

    #[test]
    fn a_zone_nobody_is_in_for_long_is_raised_once_per_empty_span() {
        let rooms = [zone_with(ZoneWhen::Empty { min: 10 }, Hours::ALL_DAY)];
        // One in 0–300 s, another 2000–2100 s: empty 300–2000 (raised at 900) and from 2100.
        let a_track = track(0.0, 300.0, 3000.0);
        let b_track = track(2000.0, 2100.0, 3000.0);
        let a = alerts_of_tracks(
            &rooms,
            [(1, a_track.as_slice()), (2, b_track.as_slice())],
            3000.0,
            &utc(),
        );
        assert_eq!(a.len(), 2, "{a:?}");
        assert!(a.iter().all(|x| x.subject == Subject::Room(0)));
        assert!((a[0].raised_s - 900.0).abs() < 7.0, "{a:?}");
        assert!((a[0].cleared_s.expect("someone came") - 2000.0).abs() < 7.0);
        assert!((a[1].raised_s - 2700.0).abs() < 7.0, "{a:?}");
        assert!(a[1].active());
    }
}
