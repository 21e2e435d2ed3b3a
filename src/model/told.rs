//! When each beacon was silent, and so where the beacons could tell one room from the next
//! ([`crate::algo::rooms::Told`]): a silence is [`SILENT_AFTER_S`] without a word from the
//! beacon, and lasts until it is heard again.
//!
//! Silences are reckoned as they would be live, from what had arrived by then: a beacon that
//! fails is silent for presence from [`SILENT_AFTER_S`] after its last word, live and in a
//! replay alike, and a station that cannot hear anything (its receiver unplugged) has every
//! beacon silent, as it should: nothing then tells a room.

use super::{BeaconState, Station};
use crate::algo::rooms::{SILENT_AFTER_S, Told};
use crate::limits::BEACON_SILENCES_KEPT;

impl BeaconState {
    /// The beacon was heard at `t_s`; `first_s` is when the station heard its first event
    /// (a beacon never heard is silent from then on).
    pub fn heard(&mut self, t_s: f64, first_s: Option<f64>) {
        if let Some(since) = self.last_heard_s.or(first_s)
            && t_s - since > SILENT_AFTER_S
        {
            if self.silences.len() >= BEACON_SILENCES_KEPT {
                self.silences.remove(0);
            }
            self.silences.push((since + SILENT_AFTER_S, t_s));
        }
        self.last_heard_s = Some(self.last_heard_s.map_or(t_s, |l| l.max(t_s)));
    }

    /// Its silences up to `now_s`, the one going on included (ending at infinity).
    #[must_use]
    pub fn silences_until(&self, now_s: f64, first_s: Option<f64>) -> Vec<(f64, f64)> {
        let mut out = self.silences.clone();
        if let Some(since) = self.last_heard_s.or(first_s)
            && now_s - since > SILENT_AFTER_S
        {
            out.push((since + SILENT_AFTER_S, f64::INFINITY));
        }
        out
    }
}

impl Station {
    /// Where the site's placed beacons could tell rooms apart, up to now.
    #[must_use]
    pub fn told(&self) -> Told {
        let first = self.alerts.first_event_s();
        Told::new(
            self.beacons
                .values()
                .filter_map(|b| {
                    let c = b.config.as_ref()?;
                    Some(((c.east_m, c.north_m), b.silences_until(self.now_s, first)))
                })
                .collect(),
        )
    }
}
