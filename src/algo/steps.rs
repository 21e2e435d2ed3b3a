//! Step detection: the paper's method to the letter, and our default.
//!
//! **Paper** (eq. 2): Σa = (1/W)·Σ over the last W samples of (ax² + ay² + az²), in g²; a step
//! is counted each time Σa rises through the threshold Th (from below Th to Th or above). W and
//! Th are in samples and g², so the method's behaviour depends on the sample rate: W = 10 at
//! 50 Hz smooths over 0.2 s, at 100 Hz over 0.1 s. [`PaperDetector`].
//!
//! **Default** ([`StepDetector`]): the same physics — each step is one bounce of the body's
//! acceleration magnitude — made independent of the rate, the placement and the person:
//! 1. input is resampled to 50 Hz, so every window below is in seconds;
//! 2. the magnitude ‖a‖ is low-passed (2nd-order Butterworth, 3 Hz: walking and running
//!    cadences sit at 1.4–3.3 Hz, while the heel-strike/push-off double peaks that make the paper's
//!    method overcount at the waist and in a back pocket sit near 10 Hz);
//! 3. its slow mean (gravity and posture, time constant 1.5 s) is removed;
//! 4. a Schmitt trigger counts one step per bounce: it arms when the signal falls below
//!    −h/2 and fires when it then rises above +h, where h follows the recent amplitude
//!    (0.65 × the RMS over the last ~3 s, so a soft shuffle and a hard run both count once per bounce)
//!    but never drops below a floor set by the per-wearer *sensitivity*;
//! 5. a step is at least 0.25 s after the last (no one takes four steps a second walking);
//! 6. steps count only in walks: the first [`StepParams::min_bout`] (5) steps are held back
//!    until their rhythm confirms a walk (strides, i.e. two-step spans so that unequal left and
//!    right steps still qualify, within 1.4× of each other: a walk's strides vary by a few per
//!    cent, a little more as it gets going, while a phone being put in a purse or a pocket
//!    jerks at any time), and the unit's slow mean (gravity in its frame, 1.5 s) turned by at
//!    most 30° over them (a worn or carried unit keeps its orientation while walking: over 3 s
//!    of the shared walks it turned less than 13° 95 % of the time, while a phone being put in
//!    a purse or a pocket turned 45–115°; a walk's first steps taken while it still turned
//!    come back by item 7), then released
//!    together; a walk ends at a pause longer than 2.5× its own step interval or 2 s. Standing
//!    up, gesturing, putting the unit down or a bag swinging after the walk does not add steps;
//! 7. a walk's first steps are often softer and less even than the rest (gait initiation):
//!    once its rhythm is confirmed, the candidates the confirmation let go just before it are
//!    its steps too, back for as long as each is one step interval (within 20 %) or two (a
//!    soft step between, item 8) before the next; handling before the walk has no rhythm and
//!    stops the look back;
//! 8. within a walk, a gap of twice its step interval (within 15 %) between two steps is a
//!    step too soft to trigger (a swinging arm's backward swing, the far foot of an ankle
//!    unit): it is counted where the rhythm puts it, halfway (a third such gap in a row is
//!    the walk slowing down to half its cadence: nothing is added, and the rhythm follows);
//! 9. a walk's last steps are soft too (the body slows down, the last step brings the feet
//!    together), often below the trigger: after the last firm step, a bounce one step interval
//!    on (within 30 %) that stands out 0.5 h above the mean and above the trough before it is
//!    a step, and so is one a further interval on; they count when the walk ends there (a walk
//!    that goes on drops them: its next firm step says what happened, item 8).
//!
//! The constants of items 6, 7 and 9 were chosen by leave-one-out over the real walks in
//! `data/` (docs/accuracy.md): each walk scored with the setting chosen on the others.
//!
//! Sensitivity 1–10 (default 5) sets the floor of h: 1 counts only firm steps (0.12 g bounces),
//! 10 counts very gentle ones (0.02 g). A caregiver raises it for a wearer with a shuffling
//! gait whose steps are missed, and lowers it when sitting fidgets are counted.

mod tail;

use super::Sample;
use super::resample::Resampler;
use tail::Tail;

/// The paper's step detector (eq. 2 and the crossing rule), on samples at a fixed rate.
#[derive(Clone, Debug)]
pub struct PaperDetector {
    window: usize,
    threshold_g2: f64,
    ring: Vec<f64>,
    at: usize,
    filled: usize,
    sum: f64,
    above: bool,
    /// Samples seen (for recomputing the sum now and then, against drift).
    seen: u64,
}

impl PaperDetector {
    /// The paper's W = 10 samples.
    pub const DEFAULT_WINDOW: usize = 10;
    /// The paper's Th = 1.3 g².
    pub const DEFAULT_THRESHOLD_G2: f64 = 1.3;

    /// A detector with window `window` samples (at least 1) and threshold `threshold_g2`.
    #[must_use]
    pub fn new(window: usize, threshold_g2: f64) -> Self {
        let window = window.max(1);
        Self {
            window,
            threshold_g2,
            ring: vec![0.0; window],
            at: 0,
            filled: 0,
            sum: 0.0,
            above: false,
            seen: 0,
        }
    }

    /// Σa after the last sample, g² (`None` until W samples have been seen).
    #[must_use]
    pub fn level_g2(&self) -> Option<f64> {
        (self.filled == self.window).then(|| self.sum / self.window as f64)
    }

    /// Feeds one sample (g); true when it completes a step.
    pub fn push(&mut self, a_g: [f64; 3]) -> bool {
        let v = super::norm2(a_g);
        let slot = &mut self.ring[self.at];
        self.sum += v - *slot;
        *slot = v;
        self.at = (self.at + 1) % self.window;
        self.filled = (self.filled + 1).min(self.window);
        self.seen += 1;
        if self.seen.is_multiple_of(4096) {
            self.sum = self.ring.iter().sum();
        }
        let Some(level) = self.level_g2() else {
            return false;
        };
        let now_above = level >= self.threshold_g2;
        let step = now_above && !self.above;
        self.above = now_above;
        step
    }
}

/// Runs the paper's detector over samples at a fixed rate; returns the indices of the samples
/// that completed a step.
#[must_use]
pub fn paper_steps(samples: &[[f64; 3]], window: usize, threshold_g2: f64) -> Vec<usize> {
    let mut d = PaperDetector::new(window, threshold_g2);
    samples
        .iter()
        .enumerate()
        .filter_map(|(i, a)| d.push(*a).then_some(i))
        .collect()
}

/// Settings of the default detector.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepParams {
    /// 1 (firm steps only) ..= 10 (gentle steps too); 5 by default.
    pub sensitivity: u8,
    /// Shortest time between two steps, s.
    pub min_interval_s: f64,
    /// Steps needed, each within [`Self::max_gap_s`] of the last, before a walk counts.
    pub min_bout: usize,
    /// Longest time between two steps of one walk, s.
    pub max_gap_s: f64,
}

impl Default for StepParams {
    fn default() -> Self {
        Self {
            sensitivity: 5,
            min_interval_s: 0.25,
            min_bout: 5,
            max_gap_s: 2.0,
        }
    }
}

/// The onset and last-step rules' settings (items 6, 7 and 9 above), each chosen by leaving
/// each shared walk out in turn (`cargo run --release --example steps_loo`); the default is
/// what ships. Not a user's setting: the examples that choose it set it.
#[doc(hidden)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepTuning {
    /// How much the strides of a starting walk may differ.
    pub regularity: f64,
    /// How far from the walk's step interval the gap before a candidate let go from the onset
    /// window may be, for it to be the walk's first step.
    pub onset_slack: f64,
    /// The soft last steps' level and window (shares of the trigger level and of the step
    /// interval), or none looked for.
    pub tail: Option<(f64, f64)>,
    /// How far the unit may turn (its slow mean's direction, degrees) over the steps that
    /// confirm a walk, or no limit.
    pub turn_deg: Option<f64>,
}

impl Default for StepTuning {
    fn default() -> Self {
        Self {
            regularity: REGULARITY,
            onset_slack: ONSET_SLACK,
            tail: Some((tail::TAIL_LEVEL, tail::TAIL_WINDOW)),
            turn_deg: TURN_DEG,
        }
    }
}

impl StepParams {
    /// The floor of the trigger level for this sensitivity, g.
    #[must_use]
    pub fn floor_g(&self) -> f64 {
        let s = f64::from(self.sensitivity.clamp(1, 10));
        // Geometric from 0.12 g at 1 to 0.02 g at 10.
        0.12 * (0.02f64 / 0.12).powf((s - 1.0) / 9.0)
    }
}

/// Internal rate of the default detector, Hz.
pub const INTERNAL_RATE_HZ: f64 = 50.0;
/// Low-pass corner, Hz.
const LOWPASS_HZ: f64 = 3.0;
/// Time constant of the removed slow mean, s.
const MEAN_TAU_S: f64 = 1.5;
/// Time constant of the amplitude estimate, s.
const RMS_TAU_S: f64 = 3.0;
/// The trigger level as a fraction of the running RMS.
const RMS_FRACTION: f64 = 0.65;

/// A 2nd-order Butterworth low-pass (bilinear transform), direct form II transposed.
#[derive(Clone, Debug)]
struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    z: [f64; 2],
}

impl Biquad {
    fn lowpass(corner_hz: f64, rate_hz: f64) -> Self {
        let k = (std::f64::consts::PI * corner_hz / rate_hz).tan();
        let q = std::f64::consts::FRAC_1_SQRT_2;
        let norm = 1.0 / (1.0 + k / q + k * k);
        let b0 = k * k * norm;
        Self {
            b: [b0, 2.0 * b0, b0],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
            z: [0.0; 2],
        }
    }

    fn reset_to(&mut self, x: f64) {
        // Steady state for a constant input x.
        let y = x;
        self.z[0] = y - self.b[0] * x;
        self.z[1] = self.b[2] * x - self.a[1] * y;
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
    }

    fn push(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.z[0];
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
        self.z[1] = self.b[2] * x - self.a[1] * y;
        y
    }
}

/// The default step detector: feed raw samples with their own timestamps, at any rate.
#[derive(Clone, Debug)]
pub struct StepDetector {
    tuning: StepTuning,
    params: StepParams,
    resampler: Resampler,
    lowpass: Biquad,
    started: bool,
    mean: f64,
    ms: f64,
    armed: bool,
    last_candidate_s: f64,
    /// Candidate steps of a walk not yet confirmed.
    pending: Vec<f64>,
    /// The slow mean's direction at each pending candidate.
    pending_down: Vec<[f64; 3]>,
    /// The slow mean of the acceleration vector (gravity, in the unit's frame), g.
    down: [f64; 3],
    in_bout: bool,
    /// Mean step interval of the walk under way, s.
    mean_interval_s: Option<f64>,
    /// Gaps in a row taken as a missed step (at most [`MAX_FILLS_IN_ROW`]).
    fills_in_row: u8,
    /// Candidates let go from the front of the onset window since the last pause, oldest
    /// first (at most [`MAX_DROPPED`]): a walk's first steps, when its rhythm is confirmed late.
    dropped: Vec<f64>,
    /// The soft steps found after the walk's last firm one, counted if the walk ends there.
    tail: Tail,
    /// Confirmed steps not yet taken out.
    out: Vec<f64>,
}

impl StepDetector {
    /// A detector with the given settings.
    #[must_use]
    pub fn new(params: StepParams) -> Self {
        Self::tuned(params, StepTuning::default())
    }

    /// A detector with the given settings and rules' settings.
    #[doc(hidden)]
    #[must_use]
    pub fn tuned(params: StepParams, tuning: StepTuning) -> Self {
        Self {
            params,
            tuning,
            resampler: Resampler::new(INTERNAL_RATE_HZ),
            lowpass: Biquad::lowpass(LOWPASS_HZ, INTERNAL_RATE_HZ),
            started: false,
            mean: 0.0,
            ms: 0.0,
            armed: false,
            last_candidate_s: f64::NEG_INFINITY,
            pending: Vec::new(),
            pending_down: Vec::new(),
            down: [0.0; 3],
            in_bout: false,
            mean_interval_s: None,
            fills_in_row: 0,
            dropped: Vec::new(),
            tail: Tail::new(tuning.tail),
            out: Vec::new(),
        }
    }

    /// The settings in force.
    #[must_use]
    pub fn params(&self) -> StepParams {
        self.params
    }

    /// Feeds one raw sample; returns the times (s) of the steps confirmed by it (usually none,
    /// sometimes several when a walk is confirmed).
    pub fn push(&mut self, s: Sample) -> std::vec::Drain<'_, f64> {
        // A sample with a number missing (a damaged line, a sensor fault) is skipped: one NaN
        // in the filters would stop them for good.
        if !(s.t_s.is_finite() && s.a_g.iter().all(|a| a.is_finite())) {
            return self.out.drain(..);
        }
        let mut resampler = self.resampler;
        resampler.push(s, |r| self.step_internal(r));
        self.resampler = resampler;
        self.out.drain(..)
    }

    /// Ends the input (the recording stops): a walk under way ends here, with any soft last
    /// steps it had; returns the steps confirmed by that.
    pub fn finish(&mut self) -> std::vec::Drain<'_, f64> {
        self.end_walk();
        self.out.drain(..)
    }

    /// The walk under way ends: its soft last steps count, and the next needs confirming.
    fn end_walk(&mut self) {
        if self.in_bout {
            self.out.append(&mut self.tail.found);
        }
        self.tail.open = false;
        self.pending.clear();
        self.pending_down.clear();
        self.dropped.clear();
        self.in_bout = false;
        self.mean_interval_s = None;
    }

    /// The longest gap between two steps of the walk under way, s.
    fn pause_limit_s(&self) -> f64 {
        match self.mean_interval_s {
            Some(m) if self.in_bout => (PAUSE_FACTOR * m).min(self.params.max_gap_s),
            _ => self.params.max_gap_s,
        }
    }

    fn step_internal(&mut self, s: Sample) {
        let dt = 1.0 / INTERNAL_RATE_HZ;
        let m = super::norm2(s.a_g).sqrt();
        if !self.started {
            self.started = true;
            self.lowpass.reset_to(m);
            self.mean = m;
            self.down = s.a_g;
        }
        for (d, a) in self.down.iter_mut().zip(s.a_g) {
            *d += (a - *d) * (dt / MEAN_TAU_S);
        }
        let lp = self.lowpass.push(m);
        self.mean += (lp - self.mean) * (dt / MEAN_TAU_S);
        let d = lp - self.mean;
        self.ms += (d * d - self.ms) * (dt / RMS_TAU_S);
        let h = (RMS_FRACTION * self.ms.sqrt()).max(self.params.floor_g());
        if let Some(m) = self.mean_interval_s.filter(|_| self.in_bout) {
            self.tail.push(s.t_s, d, h, m);
            // The walk ends at a pause (once the search for its soft last steps is over).
            if !self.tail.open && s.t_s - self.last_candidate_s > self.pause_limit_s() {
                self.end_walk();
            }
        }
        if d < -0.5 * h {
            self.armed = true;
        } else if self.armed && d > h && s.t_s - self.last_candidate_s >= self.params.min_interval_s
        {
            self.armed = false;
            self.candidate(s.t_s);
        }
    }

    fn candidate(&mut self, t_s: f64) {
        let gap = t_s - self.last_candidate_s;
        self.last_candidate_s = t_s;
        // A walk goes on while steps keep their rhythm: a gap much longer than the walk's own
        // step interval (or than `max_gap_s`) ends it.
        if gap > self.pause_limit_s() {
            self.end_walk();
        }
        if self.in_bout {
            self.tail.restart(t_s);
            if let Some(m) = &mut self.mean_interval_s {
                // Two intervals where one was due: a step too soft to trigger (a swinging
                // arm's backward swing, the far foot of an ankle unit) between two that did.
                // Walking goes on in its rhythm, so the step is put where the rhythm has it.
                // More than twice in a row is the walk slowing down, not soft steps: then
                // nothing is added.
                let double = (gap / (2.0 * *m) - 1.0).abs() <= MISSED_SLACK;
                if double && self.fills_in_row < MAX_FILLS_IN_ROW {
                    self.out.push(t_s - gap / 2.0);
                    *m += 0.2 * (gap / 2.0 - *m);
                    self.fills_in_row += 1;
                } else if double {
                    // The rhythm follows the slower one as at any other step (a fifth of
                    // the way): past 15 % it is no longer twice the interval.
                    *m += 0.2 * (gap - *m);
                    self.fills_in_row = 0;
                } else {
                    *m += 0.2 * (gap - *m);
                    self.fills_in_row = 0;
                }
            }
            self.out.push(t_s);
            return;
        }
        self.pending.push(t_s);
        self.pending_down.push(self.down);
        let need = self.params.min_bout.max(1);
        if self.pending.len() > need {
            self.dropped.push(self.pending.remove(0));
            self.pending_down.remove(0);
            if self.dropped.len() > MAX_DROPPED {
                self.dropped.remove(0);
            }
        }
        if self.pending.len() == need
            && regular(&self.pending, self.tuning.regularity)
            && self
                .tuning
                .turn_deg
                .is_none_or(|l| turn_deg(&self.pending_down) <= l)
        {
            self.in_bout = true;
            let span = self.pending.last().copied().unwrap_or(t_s) - self.pending[0];
            let m = span / (need.max(2) - 1) as f64;
            self.mean_interval_s = Some(m);
            self.out.extend(self.onset(m));
            self.dropped.clear();
            self.out.append(&mut self.pending);
            self.pending_down.clear();
            self.tail.restart(t_s);
        }
    }

    /// The walk's first steps, before the confirmed ones: the candidates let go just before,
    /// back for as long as each is one step interval (within [`ONSET_SLACK`]) or two (within
    /// [`MISSED_SLACK`]: then with the soft step between) before the next; oldest first.
    fn onset(&self, step_s: f64) -> Vec<f64> {
        let mut first = self.pending.first().copied().unwrap_or(f64::INFINITY);
        let mut before = Vec::new();
        for &c in self.dropped.iter().rev() {
            let gap = first - c;
            if (gap / step_s - 1.0).abs() <= self.tuning.onset_slack {
                before.push(c);
            } else if (gap / (2.0 * step_s) - 1.0).abs() <= MISSED_SLACK {
                before.push(c + gap / 2.0);
                before.push(c);
            } else {
                break;
            }
            first = c;
        }
        before.reverse();
        before
    }
}

/// How far from twice the walk's step interval a gap may be to hold one step missed (a
/// walk's step intervals vary by about a tenth).
const MISSED_SLACK: f64 = 0.15;

/// Missed steps taken in a row at most: more is the walk slowing down (to half its cadence),
/// not soft steps (a soft backward swing may miss twice running, a slowed walk does not stop
/// being slow).
const MAX_FILLS_IN_ROW: u8 = 2;

/// How far from the walk's step interval the gap before a candidate let go from the onset
/// window may be, for it to be the walk's first step.
const ONSET_SLACK: f64 = 0.2;

/// Onset candidates kept for looking back (a walk's first steps are a few).
const MAX_DROPPED: usize = 16;

/// How much longer than the walk's mean step interval a gap may be before the walk ends.
const PAUSE_FACTOR: f64 = 2.5;
/// How much the strides of a starting walk may differ (a walk's strides differ by a few per
/// cent, its first ones by more; handling the unit before the walk has no stride at all).
const REGULARITY: f64 = 1.4;

/// How far a unit may turn over the steps that confirm a walk, degrees: walking keeps a worn
/// or carried unit's mean orientation (a swinging arm or purse swings about it), while
/// putting a phone in a purse or a pocket, or clipping a unit on, turns it over.
const TURN_DEG: Option<f64> = Some(30.0);

/// The widest angle between any two of these directions, degrees.
fn turn_deg(downs: &[[f64; 3]]) -> f64 {
    let mut widest = 0.0f64;
    for (k, a) in downs.iter().enumerate() {
        for b in &downs[k + 1..] {
            let dot: f64 = a.iter().zip(b).map(|(x, y)| x * y).sum();
            let norms = (super::norm2(*a) * super::norm2(*b)).sqrt();
            if norms > 0.0 {
                widest = widest.max((dot / norms).clamp(-1.0, 1.0).acos().to_degrees());
            }
        }
    }
    widest
}

/// Whether these step times are alike enough to be a walk: the strides (spans of two steps, so
/// that a foot or waist unit whose left and right steps differ is still regular) differ by at
/// most `regularity` ([`REGULARITY`]) times.
fn regular(times: &[f64], regularity: f64) -> bool {
    let mut lo = f64::INFINITY;
    let mut hi = 0.0f64;
    for w in times.windows(3) {
        let d = w[2] - w[0];
        lo = lo.min(d);
        hi = hi.max(d);
    }
    times.len() < 3 || hi <= regularity * lo
}

/// Runs the default detector over a whole recording; returns the step times, s.
#[must_use]
pub fn default_steps(samples: &[Sample], params: StepParams) -> Vec<f64> {
    tuned_steps(samples, params, StepTuning::default())
}

/// [`default_steps`] with other rules' settings (for choosing them).
#[doc(hidden)]
#[must_use]
pub fn tuned_steps(samples: &[Sample], params: StepParams, tuning: StepTuning) -> Vec<f64> {
    let mut d = StepDetector::tuned(params, tuning);
    let mut out = Vec::new();
    for s in samples {
        out.extend(d.push(*s));
    }
    out.extend(d.finish());
    out
}

/// The thresholds (g², in steps of 0.01 from 1.00 to 4.00) at which the paper's method counts
/// exactly `steps` steps in a calibration walk: the paper's upper and lower bounds (Fig. 9–11),
/// as the widest contiguous range. `None` when no threshold gives that count.
#[must_use]
pub fn threshold_range(samples: &[[f64; 3]], window: usize, steps: usize) -> Option<(f64, f64)> {
    // Σa once; then count upward crossings per threshold.
    let mut d = PaperDetector::new(window, 1.0);
    let levels: Vec<f64> = samples
        .iter()
        .filter_map(|a| {
            d.push(*a);
            d.level_g2()
        })
        .collect();
    let count = |th: f64| {
        let mut above = false;
        let mut n = 0usize;
        for &l in &levels {
            let now = l >= th;
            n += usize::from(now && !above);
            above = now;
        }
        n
    };
    let mut best: Option<(f64, f64)> = None;
    let mut run: Option<(f64, f64)> = None;
    for k in 100..=400u32 {
        let th = f64::from(k) / 100.0;
        if count(th) == steps {
            run = Some(run.map_or((th, th), |(lo, _)| (lo, th)));
            if let Some(r) = run
                && best.is_none_or(|b| r.1 - r.0 > b.1 - b.0)
            {
                best = Some(r);
            }
        } else {
            run = None;
        }
    }
    best
}

#[cfg(test)]
mod tests;
