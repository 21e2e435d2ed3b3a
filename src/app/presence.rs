//! Which room each wearer is in, for the time shown: from their corrected track (or plain
//! dead reckoning while it is computed), with the hysteresis of [`crate::algo::rooms`].
//! Worked out anew about once a second of real time (a day's track is a few thousand points
//! against a few rooms), and at once after a jump.

use std::collections::BTreeMap;

use super::Session;
use crate::algo::rooms::{Presence, presence_of};

/// How often the rooms are worked out again, real s.
const EVERY_S: f64 = 1.0;
/// A change of the time shown larger than this (a seek, a look back) is a jump, s.
const JUMP_S: f64 = 30.0;

/// The wearers' stays, as last worked out.
#[derive(Debug, Default)]
pub struct Rooms {
    by_wearer: BTreeMap<u16, Presence>,
    since_s: f64,
    /// The time shown they were worked out for, Unix s.
    shown_s: f64,
    /// The feed they were worked out on ([`Session::generation`]).
    generation: u64,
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
        let Some(st) = self.feed.station() else {
            return;
        };
        let mut fresh = BTreeMap::new();
        if !st.rooms.is_empty() {
            for (id, w) in &st.wearers {
                let corrected = self
                    .tracks
                    .get(*id)
                    .filter(|_| self.corrected_ready(*id))
                    .map(|c| c.track_until(now));
                let track = corrected.unwrap_or_else(|| {
                    let n = w.track.partition_point(|p| p.0 <= now);
                    &w.track[..n]
                });
                fresh.insert(*id, presence_of(&st.rooms, track));
            }
        }
        self.rooms = Rooms {
            by_wearer: fresh,
            since_s: 0.0,
            shown_s: now,
            generation: self.generation,
        };
    }

    /// A wearer's stays in the site's rooms up to the time shown (`None`: the site has no
    /// rooms, or no position yet).
    #[must_use]
    pub fn presence(&self, wearer: u16) -> Option<&Presence> {
        self.rooms
            .by_wearer
            .get(&wearer)
            .filter(|p| !p.visits().is_empty())
    }
}
