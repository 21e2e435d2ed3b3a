//! The filter as a view over the inputs the station model logs: an append-only [`InputLog`]
//! per wearer, a runner per wearer with checkpoints to rewind to, and the [`FusionCache`] that
//! keeps every wearer's filter in step with the station.

pub use crate::algo::fusion::*;

/// What the filter is fed, as the station model logs it per wearer (the model itself only
/// appends: the filter runs as a view, [`FusionCache`], so decoding and replay stay as fast as
/// without it, and a seek rewinds the filter from its own checkpoints).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Input {
    /// A new STEP: its index in the wearer's steps.
    Step(u32),
    /// A beacon relayed a message of the wearer.
    Relay {
        /// When, Unix s.
        t_s: f64,
        /// The beacon's position, (east, north) m.
        pos: (f32, f32),
        /// RSSI, dBm.
        rssi_dbm: f32,
        /// The beacon.
        beacon: u16,
    },
    /// The site's radio model changed: its index in the station's radio history.
    Radio(u32),
}

/// An append-only log whose clones share all but the newest entries (the model is cloned at
/// every replay checkpoint).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct InputLog {
    chunks: Vec<std::sync::Arc<[Input]>>,
    tail: Vec<Input>,
}

const CHUNK: usize = 1024;

impl InputLog {
    /// Appends one input.
    pub fn push(&mut self, x: Input) {
        self.tail.push(x);
        if self.tail.len() == CHUNK {
            let full = std::mem::take(&mut self.tail);
            self.chunks.push(full.into());
        }
    }

    /// Inputs logged.
    #[must_use]
    pub fn len(&self) -> usize {
        self.chunks.len() * CHUNK + self.tail.len()
    }

    /// Whether nothing is logged.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Input `i`.
    #[must_use]
    pub fn get(&self, i: usize) -> Option<&Input> {
        match self.chunks.get(i / CHUNK) {
            Some(c) => c.get(i % CHUNK),
            None if i / CHUNK == self.chunks.len() => self.tail.get(i % CHUNK),
            None => None,
        }
    }
}

/// The filter of one wearer, run over its input log, with checkpoints to rewind to.
#[derive(Clone, Debug)]
struct Runner {
    config: crate::model::WearerConfig,
    /// The wearer's settings version the runner follows.
    config_version: u64,
    rotation_deg: f64,
    filter: Fusion,
    radio: RadioModel,
    /// The beacons' offsets fitted at the wearers' starts (dB, and the readings behind), in
    /// force.
    start_offsets: std::sync::Arc<BeaconOffsets>,
    next: usize,
    checkpoints: Vec<Checkpoint>,
    /// How unsure the start is, m (0: the configured start or a corrected position).
    start_spread_m: f64,
}

#[derive(Clone, Debug)]
struct Checkpoint {
    next: usize,
    /// The filter without its track and marks...
    filter: Fusion,
    radio: RadioModel,
    start_offsets: std::sync::Arc<BeaconOffsets>,
    /// ...which are kept as their lengths and the track's last point (later corrections may
    /// move that point).
    track_len: usize,
    track_last: Option<(f64, f64, f64)>,
    /// Its spread then.
    spread_last: Option<f32>,
    marks: usize,
}

/// How unsure a day's start is when it is where the day before's dead reckoning ended, m
/// (a replay of many days, which has no corrected track at the day's turn): a day's dead
/// reckoning drifts by metres to tens of metres, so the corrected track starts from a cloud
/// that wide and the beacons find the wearer.
pub const UNSURE_ORIGIN_M: f64 = 8.0;

/// Inputs between the runner's checkpoints.
const CHECKPOINT_EVERY: usize = 500;

impl Runner {
    /// A runner at the start of the log, with the station's first radio model (a survey's,
    /// or the typical one) in force.
    fn new(w: &crate::model::WearerState, version: u64, st: &crate::model::Station) -> Self {
        Self::at(&w.config, version, (w.origin(), w.origin_spread_m), st)
    }

    /// A runner from `origin` (the wearer's [`crate::model::WearerState::origin`]).
    fn at(
        config: &crate::model::WearerConfig,
        version: u64,
        (origin, spread_m): (crate::algo::track::Position, f64),
        st: &crate::model::Station,
    ) -> Self {
        let seed = u64::from(config.id);
        Self {
            config: config.clone(),
            config_version: version,
            rotation_deg: st.rotation_deg,
            filter: if spread_m > 0.0 {
                Fusion::unsure(origin, spread_m, seed, st.site_bounds)
            } else {
                Fusion::new(origin, seed)
            },
            start_spread_m: spread_m,
            radio: st.radio_history.first().map(|h| h.0).unwrap_or_default(),
            start_offsets: st
                .radio_history
                .first()
                .map(|h| h.1.clone())
                .unwrap_or_default(),
            next: 0,
            checkpoints: Vec::new(),
        }
    }

    /// Back to the newest checkpoint at or before input `n`.
    fn rewind(&mut self, n: usize, st: &crate::model::Station) {
        let k = self.checkpoints.partition_point(|c| c.next <= n);
        if k == 0 {
            let start = (self.filter.start(), self.start_spread_m);
            *self = Self::at(&self.config, self.config_version, start, st);
            return;
        }
        self.checkpoints.truncate(k);
        let c = &self.checkpoints[k - 1];
        let (track, added, spread, fixes) = (
            std::mem::take(&mut self.filter.track),
            std::mem::take(&mut self.filter.track_added),
            std::mem::take(&mut self.filter.track_spread),
            std::mem::take(&mut self.filter.fixes),
        );
        self.filter = c.filter.clone();
        self.radio = c.radio;
        self.start_offsets = c.start_offsets.clone();
        self.next = c.next;
        // Keep what was drawn up to the checkpoint, as it was then.
        self.filter.track = track;
        self.filter.track.truncate(c.track_len);
        self.filter.track_added = added;
        self.filter.track_added.truncate(c.track_len);
        self.filter.track_spread = spread;
        self.filter.track_spread.truncate(c.track_len);
        if let (Some(p), Some(q)) = (self.filter.track.last_mut(), c.track_last) {
            *p = q;
        }
        if let (Some(p), Some(q)) = (self.filter.track_spread.last_mut(), c.spread_last) {
            *p = q;
        }
        self.filter.fixes = fixes;
        self.filter.fixes.truncate(c.marks);
    }

    /// Runs up to input `until` (at most the log's end).
    fn run(
        &mut self,
        w: &crate::model::WearerState,
        log: &InputLog,
        st: &crate::model::Station,
        until: usize,
    ) {
        self.filter.bounds = st.site_bounds;
        self.filter.walls.clone_from(&st.walls);
        while self.next < log.len().min(until) {
            if self.next.is_multiple_of(CHECKPOINT_EVERY) {
                self.checkpoints.push(Checkpoint {
                    next: self.next,
                    filter: self.filter.clone_core(),
                    radio: self.radio,
                    start_offsets: self.start_offsets.clone(),
                    track_len: self.filter.track.len(),
                    track_last: self.filter.track.last().copied(),
                    spread_last: self.filter.track_spread.last().copied(),
                    marks: self.filter.fixes.len(),
                });
            }
            match log.get(self.next) {
                Some(Input::Step(i)) => self.step(w, st, *i as usize),
                Some(Input::Relay {
                    t_s,
                    pos,
                    rssi_dbm,
                    beacon,
                }) => {
                    self.filter.observe_mapped(
                        *t_s,
                        *beacon,
                        (f64::from(pos.0), f64::from(pos.1)),
                        f64::from(*rssi_dbm),
                        &self.radio,
                        {
                            let mut b = st.beacon_radio.get(beacon).copied().unwrap_or_default();
                            if let Some((o, n)) = self.start_offsets.get(beacon) {
                                b.offset_db += o;
                                b.evidence += n;
                            }
                            b
                        },
                        st.beacon_maps.get(beacon).map(|m| &**m),
                    );
                }
                Some(Input::Radio(k)) => {
                    if let Some((r, o)) = st.radio_history.get(*k as usize) {
                        self.radio = *r;
                        self.start_offsets = o.clone();
                    }
                }
                None => {}
            }
            self.next += 1;
        }
    }

    fn step(&mut self, w: &crate::model::WearerState, st: &crate::model::Station, i: usize) {
        let Some(ev) = w.steps.get(i) else {
            return;
        };
        // The runner is reset whenever the wearer's settings change, so they are its own.
        let heading = w.heading_of(ev) - self.rotation_deg;
        if let Some(before) = i.checked_sub(1).and_then(|k| w.steps.get(k))
            && let Some((k, delta)) = missed_steps(before, ev, self.rotation_deg)
        {
            self.filter.bridge(delta, k);
        }
        self.filter
            .step(ev.t_s, self.config.stride_m, heading, st.walls.as_deref());
    }
}

/// Steps lost on the radio between two STEPs (the later one's total ran ahead by more than
/// one), and the unit's own displacement over them on the map, m.
#[must_use]
pub fn missed_steps(
    before: &crate::model::StepEvent,
    last: &crate::model::StepEvent,
    rotation_deg: f64,
) -> Option<(u32, (f64, f64))> {
    let missed = last.step_total.wrapping_sub(before.step_total);
    if !(2..=MAX_BRIDGED_STEPS).contains(&missed) {
        return None; // none missed, or a reboot
    }
    let de = last.onboard.0 - before.onboard.0;
    let dn = last.onboard.1 - before.onboard.1;
    let (sin, cos) = rotation_deg.to_radians().sin_cos();
    // The latest step itself is stepped on its own heading: bridge the others.
    let share = f64::from(missed - 1) / f64::from(missed);
    Some((
        missed - 1,
        (share * (de * cos - dn * sin), share * (dn * cos + de * sin)),
    ))
}

/// The most lost steps bridged by the unit's own displacement (more is a reboot or a day
/// out of range).
pub const MAX_BRIDGED_STEPS: u32 = 3000;

/// The corrected position of every wearer of a station, computed from the station's input
/// logs and kept up to date with [`Self::sync`]: forwards from where it got to, or back from
/// its checkpoints when the station was sought back. One cache follows one source.
#[derive(Clone, Debug, Default)]
pub struct FusionCache {
    runners: std::collections::BTreeMap<u16, Runner>,
    /// Where a budgeted sync goes on.
    turn: usize,
}

impl FusionCache {
    /// Brings every wearer's filter to the station's state.
    pub fn sync(&mut self, st: &crate::model::Station) {
        self.sync_within(st, None);
    }

    /// Like [`Self::sync`], but stops after about `budget` inputs (a worker that looks for
    /// news between slices); the next call goes on where this one stopped, starting with the
    /// wearer after the last one served, so every wearer catches up. Returns whether every
    /// wearer is up to date. (No clock: the caller sizes the slice.)
    pub fn sync_within(&mut self, st: &crate::model::Station, budget: Option<usize>) -> bool {
        self.sync_share(st, budget, &|_| true)
    }

    /// Like [`Self::sync_within`], for the wearers `ours` picks only (one of several caches
    /// that split the wearers between threads).
    pub fn sync_share(
        &mut self,
        st: &crate::model::Station,
        budget: Option<usize>,
        ours: &dyn Fn(u16) -> bool,
    ) -> bool {
        if !st.fusion_on() {
            self.runners.clear();
            return true;
        }
        let mut left = budget.unwrap_or(usize::MAX);
        let mut done = true;
        let ids: Vec<u16> = st.wearers.keys().copied().filter(|id| ours(*id)).collect();
        let n = ids.len();
        for k in 0..n {
            let id = ids[(self.turn + k) % n.max(1)];
            let Some(w) = st.wearers.get(&id) else {
                continue;
            };
            let log = &w.fusion_inputs;
            let r = self
                .runners
                .entry(id)
                .or_insert_with(|| Runner::new(w, w.config_version, st));
            if r.config_version != w.config_version
                || r.rotation_deg.to_bits() != st.rotation_deg.to_bits()
            {
                // New settings: the whole corrected track is recomputed, as the raw one is.
                *r = Runner::new(w, w.config_version, st);
            }
            if r.next > log.len() {
                r.rewind(log.len(), st);
            }
            let before = r.next;
            r.run(w, log, st, r.next.saturating_add(left));
            left -= (r.next - before).min(left);
            if r.next < log.len() {
                done = false;
                self.turn = (self.turn + k) % n.max(1);
                break;
            }
        }
        self.runners
            .retain(|id, _| ours(*id) && st.wearers.contains_key(id));
        done
    }

    /// Whether every wearer's filter has seen all of the station's inputs.
    #[must_use]
    pub fn caught_up(&self, st: &crate::model::Station) -> bool {
        !st.fusion_on()
            || st.wearers.iter().all(|(id, w)| {
                self.runners
                    .get(id)
                    .is_some_and(|r| r.next == w.fusion_inputs.len())
            })
    }

    /// How far each of the share's filters has got: the wearer, when the first input it has
    /// not run yet was received (Unix s; infinite when it has run them all: its track is
    /// complete before that time), and its inputs run and in all.
    #[must_use]
    pub fn progress(
        &self,
        st: &crate::model::Station,
        ours: &dyn Fn(u16) -> bool,
    ) -> Vec<(u16, f64, usize, usize)> {
        if !st.fusion_on() {
            return Vec::new();
        }
        st.wearers
            .iter()
            .filter(|(id, _)| ours(**id))
            .map(|(id, w)| {
                let len = w.fusion_inputs.len();
                let next = self.runners.get(id).map_or(0, |r| r.next).min(len);
                // A change of the radio model has no time: the next input's is its.
                let pending = (next..len)
                    .find_map(|i| match w.fusion_inputs.get(i) {
                        Some(Input::Step(k)) => w.steps.get(*k as usize).map(|s| s.t_s),
                        Some(Input::Relay { t_s, .. }) => Some(*t_s),
                        Some(Input::Radio(_)) | None => None,
                    })
                    .unwrap_or(f64::INFINITY);
                (*id, pending, next, len)
            })
            .collect()
    }

    /// Every wearer's filter, with the settings version it follows.
    pub fn filters(&self) -> impl Iterator<Item = (u16, u64, &Fusion)> {
        self.runners
            .iter()
            .map(|(id, r)| (*id, r.config_version, &r.filter))
    }

    /// A wearer's filter (its corrected track and marks), once synced.
    #[must_use]
    pub fn get(&self, wearer: u16) -> Option<&Fusion> {
        self.runners.get(&wearer).map(|r| &r.filter)
    }

    /// A fresh cache synced to `st` (for one-off uses: a summary, a report).
    #[must_use]
    pub fn of(st: &crate::model::Station) -> Self {
        let mut c = Self::default();
        c.sync(st);
        c
    }
}
