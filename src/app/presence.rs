//! Which room each wearer is in, for the time shown: from their corrected track (or plain
//! dead reckoning while it is computed), with the hysteresis of [`crate::algo::rooms`].
//! Worked out about once a second of real time, and at once after a jump; followed point by
//! point while the time shown goes forward (a replay at 3600× moves an hour a second), and
//! anew when it goes back or the track is another.

use std::collections::BTreeMap;

use super::Session;
use crate::algo::rooms::Presence;
use crate::model::alerts::zones;

/// How often the rooms are worked out again, real s.
const EVERY_S: f64 = 1.0;
/// A change of the time shown larger than this (a seek, a look back) is a jump, s.
const JUMP_S: f64 = 30.0;

/// The wearers' stays, as last worked out.
#[derive(Debug, Default)]
pub struct Rooms {
    by_wearer: BTreeMap<u16, Followed>,
    since_s: f64,
    /// The time shown they were worked out for, Unix s.
    shown_s: f64,
    /// The feed they were worked out on ([`Session::generation`]).
    generation: u64,
}

/// One wearer's stays, followed along their track.
#[derive(Debug, Default)]
struct Followed {
    /// The stays along all points of the track but the last (which a still wearer's
    /// correction moves in place).
    settled: Presence,
    /// The points in `settled`.
    fed: usize,
    /// The track's first point and last settled one, and whether it is the corrected track:
    /// another is a new track (new settings redraw it).
    first: Option<(f64, f64, f64)>,
    last_settled: Option<(f64, f64, f64)>,
    corrected: bool,
    /// `settled` and the track's last point: what is shown.
    shown: Presence,
    /// The same in each zone that has rules, alone (zones may overlap rooms): (the zone's
    /// index, settled, shown).
    zones: Vec<(usize, Presence, Presence)>,
}

impl Followed {
    /// Follows `track` (time order; all but its last point as before, or a new one).
    fn follow(
        &mut self,
        rooms: &[crate::algo::rooms::Room],
        track: &[(f64, f64, f64)],
        spread: &[f32],
        corrected: bool,
        told: &crate::algo::rooms::Told,
    ) {
        let sure = |i: usize| {
            spread
                .get(i)
                .map_or(crate::algo::rooms::UNKNOWN_SPREAD_M, |s| f64::from(*s))
        };
        let first = track.first().copied();
        let same = first == self.first
            && corrected == self.corrected
            && track.len() > self.fed
            && self.fed.checked_sub(1).map(|i| track[i]) == self.last_settled;
        if !same {
            *self = Self {
                first,
                corrected,
                ..Self::default()
            };
        }
        let ruled: Vec<usize> = zones::ruled(rooms).collect();
        if self.zones.len() != ruled.len() || self.zones.iter().zip(&ruled).any(|(z, r)| z.0 != *r)
        {
            // Another site's zones: followed from the start.
            *self = Self {
                first,
                corrected,
                zones: ruled
                    .iter()
                    .map(|&r| (r, Presence::default(), Presence::default()))
                    .collect(),
                ..Self::default()
            };
        }
        let settled = track.len().saturating_sub(1);
        for (i, &(t, e, n)) in track.iter().enumerate().take(settled).skip(self.fed) {
            let heard = told.at(t, e, n, sure(i));
            self.settled.push_told(rooms, t, e, n, sure(i), heard);
            for (r, p, _) in &mut self.zones {
                p.push_told(std::slice::from_ref(&rooms[*r]), t, e, n, sure(i), heard);
            }
        }
        self.fed = settled;
        self.last_settled = settled.checked_sub(1).map(|i| track[i]);
        self.shown = self.settled.clone();
        for (_, settled, shown) in &mut self.zones {
            shown.clone_from(settled);
        }
        if let Some(&(t, e, n)) = track.last() {
            let s = sure(track.len() - 1);
            let heard = told.at(t, e, n, s);
            self.shown.push_told(rooms, t, e, n, s, heard);
            for (r, _, shown) in &mut self.zones {
                shown.push_told(std::slice::from_ref(&rooms[*r]), t, e, n, s, heard);
            }
        }
    }
}

impl Session {
    /// Works the wearers' rooms out again when due (`dt_s` real seconds since the last call).
    pub(super) fn refresh_rooms(&mut self, dt_s: f64) {
        let now = self.feed.now_unix_s();
        let r = &mut self.rooms;
        r.since_s += dt_s;
        let due = r.since_s >= EVERY_S
            || r.generation != self.generation
            || (now - r.shown_s).abs() > JUMP_S;
        if !due {
            return;
        }
        // Another source, or back in time: followed anew.
        if r.generation != self.generation || now < r.shown_s {
            r.by_wearer.clear();
        }
        r.since_s = 0.0;
        r.shown_s = now;
        r.generation = self.generation;
        let Some(st) = self.feed.station() else {
            return;
        };
        if st.rooms.is_empty() {
            r.by_wearer.clear();
            return;
        }
        r.by_wearer.retain(|id, _| st.wearers.contains_key(id));
        let told = st.told();
        for (id, w) in &st.wearers {
            let corrected = self
                .tracks
                .get(*id)
                .filter(|_| self.corrected_ready(*id))
                .map(|c| c.until_sure(now));
            let (track, spread) = corrected.unwrap_or_else(|| {
                let n = w.track.partition_point(|p| p.0 <= now);
                (&w.track[..n], &[][..])
            });
            self.rooms.by_wearer.entry(*id).or_default().follow(
                &st.rooms,
                track,
                spread,
                corrected.is_some(),
                &told,
            );
        }
        let fresh = self.zone_alerts(now);
        if let Some(st) = self.feed.station_mut() {
            st.alerts.set_zones(fresh);
        }
        if let super::Feed::Log(l) = &mut self.feed {
            l.apply_acks();
        }
    }

    /// The zone rules' alerts up to `now_s`, from the wearers' stays: only of wearers whose
    /// corrected track is there (plain dead reckoning drifts into zones nobody entered), and a
    /// zone's "nobody in" only when every wearer's is.
    fn zone_alerts(&self, now_s: f64) -> Vec<crate::model::alerts::Alert> {
        use crate::model::alerts::Subject;
        let Some(st) = self.feed.station() else {
            return Vec::new();
        };
        // Without beacons to correct it, dead reckoning is all there is.
        let plain = !st.fusion_on();
        let ready = |f: &Followed| (f.corrected || plain) && !f.zones.is_empty();
        let stays: Vec<zones::InZone<'_>> = self
            .rooms
            .by_wearer
            .iter()
            .filter(|(_, f)| ready(f))
            .flat_map(|(&wearer, f)| {
                f.zones
                    .iter()
                    .map(move |(room, _, presence)| zones::InZone {
                        wearer,
                        room: *room,
                        presence,
                        state: st.wearers.get(&wearer),
                    })
            })
            .collect();
        let everyone = self.rooms.by_wearer.values().all(ready);
        let mut out = if stays.is_empty() {
            Vec::new()
        } else {
            zones::alerts(&st.rooms, &stays, now_s, st.zone())
        };
        out.retain(|a| everyone || !matches!(a.subject, Subject::Room(_)));
        // What is not worked out now (a wearer whose corrected track lags behind the time
        // shown for a moment) keeps what it was, up to the time shown: no alert comes and
        // goes while a track catches up.
        let now_ready = |w: u16| self.rooms.by_wearer.get(&w).is_some_and(ready);
        let kept = st.alerts.zone_alerts().iter().filter(|a| {
            let not_now = match a.subject {
                Subject::InRoom { wearer, .. } => !now_ready(wearer),
                Subject::Room(_) => !everyone,
                _ => false,
            };
            not_now && a.raised_s <= now_s
        });
        for a in kept {
            let mut a = a.clone();
            if a.cleared_s.is_some_and(|c| c > now_s) {
                a.cleared_s = None;
            }
            out.push(a);
        }
        out.sort_by(|a, b| a.raised_s.total_cmp(&b.raised_s));
        out
    }

    /// A wearer's stays in the site's rooms up to the time shown (`None`: the site has no
    /// rooms, or no position yet).
    #[must_use]
    pub fn presence(&self, wearer: u16) -> Option<&Presence> {
        self.rooms
            .by_wearer
            .get(&wearer)
            .map(|f| &f.shown)
            .filter(|p| !p.visits().is_empty())
    }
}
