//! Which of the corrected tracks' filter threads runs each wearer ([`super::tracks`]).

use std::collections::BTreeMap;

use crate::model::Station;

/// Which filter thread runs each wearer's filter, for one model (epoch): shared, so that the
/// threads never disagree, and kept for the model's life (a filter's state lives on its
/// thread). A new model's wearers are dealt out largest first (by their inputs) to the
/// thread with the least work (of equal work, the fewest wearers); a wearer first heard
/// later goes to the one with the least then. (By id alone, one thread of the 20-wearer day had 36 % of the work and the
/// other 26 %.)
#[derive(Default)]
pub(super) struct Owners {
    epoch: u64,
    by: BTreeMap<u16, u16>,
}

impl Owners {
    /// The owners for `epoch`'s model `st`, among `threads` threads, brought up to date.
    pub(super) fn of(&mut self, epoch: u64, st: &Station, threads: u16) -> &BTreeMap<u16, u16> {
        // (Epochs only grow: a thread still on the model before leaves it as it is.)
        if epoch > self.epoch {
            self.epoch = epoch;
            self.by.clear();
        }
        let work = |id: &u16| st.wearers.get(id).map_or(0, |w| w.fusion_inputs.len());
        let mut new: Vec<u16> = st
            .wearers
            .keys()
            .filter(|id| !self.by.contains_key(id))
            .copied()
            .collect();
        if new.is_empty() {
            return &self.by;
        }
        new.sort_by_key(|id| std::cmp::Reverse(work(id)));
        // Each thread's work, then its number of wearers (a live day starts with none of
        // them heard yet: they are dealt out in turn).
        let mut load = vec![(0usize, 0usize); usize::from(threads)];
        for (id, k) in &self.by {
            let l = &mut load[usize::from(*k)];
            *l = (l.0 + work(id), l.1 + 1);
        }
        for id in new {
            let k = (0..threads)
                .min_by_key(|k| load[usize::from(*k)])
                .unwrap_or(0);
            let l = &mut load[usize::from(k)];
            *l = (l.0 + work(&id), l.1 + 1);
            self.by.insert(id, k);
        }
        &self.by
    }
}

#[cfg(test)]
mod tests {
    use super::Owners;
    use crate::model::{Station, WearerConfig};

    /// Wearers with no work yet (a live day's start) are dealt out in turn, not all to one
    /// thread; a model with work is split by it.
    #[test]
    fn the_wearers_are_dealt_to_the_threads_evenly() {
        let wearers: Vec<WearerConfig> = (1..=6)
            .map(|id| WearerConfig {
                id,
                ..WearerConfig::default()
            })
            .collect();
        let st = Station::new(Vec::new(), wearers, 0.0);
        let mut o = Owners::default();
        let by = o.of(1, &st, 2).clone();
        for k in 0..2 {
            assert_eq!(by.values().filter(|v| **v == k).count(), 3, "{by:?}");
        }
        // The same table for the same model, whichever thread asks.
        assert_eq!(o.of(1, &st, 2), &by);
    }
}
