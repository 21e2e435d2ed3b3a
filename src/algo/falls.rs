//! Falls from a body-worn accelerometer, as the unit runs it: fed one sample at a time at
//! the unit's own rate, it reports a fall once the seconds after an impact have shown where
//! the body ended up. A fall is the sequence the physics of falling gives (`docs/accuracy.md`,
//! "Falls"):
//!
//! 1. **the body drops**: the accelerometer reads less than 1 g while the trunk accelerates
//!    downwards; the velocity gained, `g·∫(1 − |a|) dt` over the second before the impact,
//!    is the descent's speed (a fall from standing reaches 2–3 m/s at the hip; sitting or
//!    lying down on purpose stays under about 1 m/s);
//! 2. **the impact**: the magnitude's peak, over [`Params::impact_g`];
//! 3. **the body's orientation changed**: the mean acceleration (gravity, for a body at rest)
//!    seconds after the impact points at least [`Params::tilt_deg`] away from before the
//!    fall (upright to lying is about 90°; sitting down leans the trunk 10–30°);
//! 4. **lying after**: the magnitude's spread over the seconds after is under
//!    [`Params::moving_g`] (a walk or a run goes on at several tenths of a g), and for at
//!    least [`Params::lie_s`] of them in one stretch it stays within [`Params::still_g`] of
//!    where it rests: someone who fell lies still a while before trying to get up; a hand
//!    or a wrist swinging on never rests that long.
//!
//! An impact strong enough ([`Params::hard_impact_g`]) stands for the drop: a slip or a trip
//! may hit the ground before the body has lost much weight. A jump lands hard but keeps its
//! orientation; picking something up turns the trunk but hits nothing; sitting down fast hits
//! but hardly turns.
//!
//! The parameters are from the physics above and published figures, not fitted to data: the
//! unit has no fall recordings to fit to, and the project keeps none.

use std::collections::VecDeque;

use super::{STANDARD_GRAVITY, Sample};

/// The detector's parameters (see the module's text for where each comes from).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// An impact: the magnitude's peak at least this, g (waist-worn detectors in the
    /// literature use 1.8–2.5 g with a posture check).
    pub impact_g: f64,
    /// An impact this strong stands for the drop, g (trunk thresholds without any other
    /// check are 2.8–3.5 g).
    pub hard_impact_g: f64,
    /// The drop: the descent's speed before the impact at least this, m/s.
    pub descent_mps: f64,
    /// The body turned at least this between before and after, degrees.
    pub tilt_deg: f64,
    /// After: the magnitude's standard deviation under this, g (not walking on).
    pub moving_g: f64,
    /// Before the fall: the window whose mean is the body's orientation, s before the
    /// impact (from, to).
    pub before_s: (f64, f64),
    /// After: the window whose mean is where the body ended, s after the impact.
    pub after_s: (f64, f64),
    /// Lying still: the magnitude within this of its resting value, g (for `still_s`).
    pub still_g: f64,
    /// Lying after: of the seconds from 1 s after the impact to the after-window's end, at
    /// least this long in one stretch lying still, s (someone who fell lies a while before
    /// trying to get up; an arm swinging on never rests that long).
    pub lie_s: f64,
}

impl Default for Params {
    fn default() -> Self {
        Self {
            impact_g: 2.0,
            hard_impact_g: 3.0,
            descent_mps: 1.0,
            tilt_deg: 45.0,
            moving_g: 0.3,
            before_s: (2.5, 1.0),
            after_s: (1.5, 3.5),
            still_g: 0.1,
            lie_s: 1.5,
        }
    }
}

/// A fall found.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Fall {
    /// The impact's time, s (the samples' clock).
    pub t_s: f64,
    /// The impact's peak magnitude, g.
    pub impact_g: f64,
    /// How far the body turned, degrees.
    pub tilt_deg: f64,
    /// The descent's speed before the impact, m/s.
    pub descent_mps: f64,
    /// Lying still since the impact for this long, s (as far as has been seen).
    pub still_s: f64,
    /// Where the body ended: the mean acceleration of the after-window, g (the unit watches
    /// for the wearer moving away from it).
    #[serde(skip)]
    pub lying_g: [f64; 3],
}

/// The streaming detector.
#[derive(Clone, Debug)]
pub struct Detector {
    p: Params,
    buf: VecDeque<Sample>,
    /// An impact waiting for its after-window: its time and peak.
    pending: Option<(f64, f64)>,
    /// No new impact is looked at before this time (one fall is one report).
    quiet_until_s: f64,
}

impl Detector {
    /// A detector with these parameters.
    #[must_use]
    pub fn new(p: Params) -> Self {
        Self {
            p,
            buf: VecDeque::new(),
            pending: None,
            quiet_until_s: f64::NEG_INFINITY,
        }
    }

    /// Takes a sample; a fall once its after-window has passed.
    pub fn push(&mut self, s: Sample) -> Option<Fall> {
        let m = super::norm2(s.a_g).sqrt();
        if !m.is_finite() || !s.t_s.is_finite() {
            return None;
        }
        self.buf.push_back(s);
        let keep = self.p.before_s.0 + self.p.after_s.1 + 1.0;
        while self.buf.front().is_some_and(|f| s.t_s - f.t_s > keep) {
            self.buf.pop_front();
        }
        // The impact's peak: the largest magnitude, each within half a second of the
        // larger one before it, from the first sample over the threshold.
        match &mut self.pending {
            Some((t, peak)) if s.t_s - *t < 0.5 && m > *peak => {
                *t = s.t_s;
                *peak = m;
            }
            None if m >= self.p.impact_g && s.t_s >= self.quiet_until_s => {
                self.pending = Some((s.t_s, m));
            }
            _ => {}
        }
        let (t, peak) = self.pending?;
        if s.t_s < t + self.p.after_s.1 {
            return None;
        }
        self.pending = None;
        let fall = self.judge(t, peak)?;
        self.quiet_until_s = t + 10.0;
        Some(fall)
    }

    /// Whether the impact at `t` was a fall, from the samples around it.
    fn judge(&self, t: f64, peak: f64) -> Option<Fall> {
        let p = &self.p;
        let window = |from: f64, to: f64| {
            self.buf
                .iter()
                .filter(move |s| s.t_s >= from && s.t_s <= to)
        };
        let mean = |from: f64, to: f64| {
            let (mut sum, mut n) = ([0.0; 3], 0.0);
            for s in window(from, to) {
                for (acc, x) in sum.iter_mut().zip(s.a_g) {
                    *acc += x;
                }
                n += 1.0;
            }
            (n > 0.0).then(|| sum.map(|x| x / n))
        };
        let before = mean(t - p.before_s.0, t - p.before_s.1)?;
        let after = mean(t + p.after_s.0, t + p.after_s.1)?;
        let tilt = angle_deg(before, after);
        let mags: Vec<f64> = window(t + p.after_s.0, t + p.after_s.1)
            .map(|s| super::norm2(s.a_g).sqrt())
            .collect();
        let rest = mags.iter().sum::<f64>() / mags.len() as f64;
        let spread =
            (mags.iter().map(|m| (m - rest).powi(2)).sum::<f64>() / mags.len() as f64).sqrt();
        // The descent: the weight lost over the second before the impact.
        let mut descent = 0.0;
        let mut last: Option<f64> = None;
        for s in window(t - 1.0, t) {
            let m = super::norm2(s.a_g).sqrt();
            if let Some(lt) = last {
                descent += (1.0 - m).max(0.0) * (s.t_s - lt) * STANDARD_GRAVITY;
            }
            last = Some(s.t_s);
        }
        let dropped = descent >= p.descent_mps || peak >= p.hard_impact_g;
        // Lying: the longest stretch, from a second after the impact, whose magnitude
        // stays within `still_g` of where it rests.
        let mut lain = 0.0f64;
        let mut since: Option<f64> = None;
        for s in window(t + 1.0, t + p.after_s.1) {
            if (super::norm2(s.a_g).sqrt() - rest).abs() <= p.still_g {
                lain = lain.max(s.t_s - *since.get_or_insert(s.t_s));
            } else {
                since = None;
            }
        }
        let lying = lain >= p.lie_s;
        (dropped && tilt >= p.tilt_deg && spread < p.moving_g && lying).then(|| Fall {
            t_s: t,
            impact_g: peak,
            tilt_deg: tilt,
            descent_mps: descent,
            still_s: still_for(&self.buf, t, rest, p.still_g),
            lying_g: after,
        })
    }
}

/// How long the body has lain still after the impact at `t`, as far as `samples` go: from
/// the impact to the first sample after the landing's second whose magnitude leaves `rest`
/// (the after-window's mean) by more than `still_g`, else to the last sample.
fn still_for<'a>(
    samples: impl IntoIterator<Item = &'a Sample>,
    t: f64,
    rest: f64,
    still_g: f64,
) -> f64 {
    let mut end = t;
    for s in samples {
        end = s.t_s;
        if s.t_s > t + 1.0 && (super::norm2(s.a_g).sqrt() - rest).abs() > still_g {
            break;
        }
    }
    (end - t).max(0.0)
}

/// The angle between two vectors, degrees (0 when either is zero).
#[must_use]
pub fn angle_deg(a: [f64; 3], b: [f64; 3]) -> f64 {
    let dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let n = (super::norm2(a) * super::norm2(b)).sqrt();
    if n <= 0.0 {
        return 0.0;
    }
    (dot / n).clamp(-1.0, 1.0).acos().to_degrees()
}

/// Every fall in a recording; `still_s` runs on to when the body moved again (or the
/// recording's end).
#[must_use]
pub fn detect(samples: &[Sample], p: Params) -> Vec<Fall> {
    let mut d = Detector::new(p);
    let mut out: Vec<Fall> = samples.iter().filter_map(|s| d.push(*s)).collect();
    for f in &mut out {
        f.still_s = still_after(samples, f, p);
    }
    out
}

/// [`still_for`] over the whole recording, from the after-window's mean.
fn still_after(samples: &[Sample], f: &Fall, p: Params) -> f64 {
    let after: Vec<f64> = samples
        .iter()
        .filter(|s| s.t_s >= f.t_s + p.after_s.0 && s.t_s <= f.t_s + p.after_s.1)
        .map(|s| super::norm2(s.a_g).sqrt())
        .collect();
    if after.is_empty() {
        return 0.0;
    }
    let rest = after.iter().sum::<f64>() / after.len() as f64;
    still_for(samples, f.t_s, rest, p.still_g)
}

#[cfg(test)]
mod tests {
    use super::*;

    const HZ: f64 = 100.0;

    fn next_t(out: &[Sample]) -> f64 {
        out.iter()
            .rev()
            .find(|s| s.t_s.is_finite())
            .map_or(0.0, |s| s.t_s + 1.0 / HZ)
    }

    /// A body at rest with gravity along `g` for `secs`, from `t0`; a little noise.
    fn rest(out: &mut Vec<Sample>, g: [f64; 3], secs: f64) {
        let t0 = next_t(out);
        for i in 0..(secs * HZ) as usize {
            let wobble = 0.01 * ((i as f64) * 0.7).sin();
            out.push(Sample {
                t_s: t0 + i as f64 / HZ,
                a_g: [g[0] + wobble, g[1] - wobble, g[2] + wobble],
            });
        }
    }

    /// A drop (the magnitude `floor_g` for `secs`, turning from `from` to `to`) and an
    /// impact of `peak_g` over 40 ms.
    fn drop_and_hit(
        out: &mut Vec<Sample>,
        from: [f64; 3],
        to: [f64; 3],
        floor_g: f64,
        secs: f64,
        peak_g: f64,
    ) {
        let t0 = next_t(out);
        let n = (secs * HZ) as usize;
        for i in 0..n {
            let f = i as f64 / n as f64;
            let v = [0, 1, 2].map(|k| from[k] * (1.0 - f) + to[k] * f);
            let m = super::super::norm2(v).sqrt().max(1e-9);
            out.push(Sample {
                t_s: t0 + i as f64 / HZ,
                a_g: v.map(|x| x / m * floor_g),
            });
        }
        for i in 0..4 {
            out.push(Sample {
                t_s: t0 + (n + i) as f64 / HZ,
                a_g: to.map(|x| x * peak_g),
            });
        }
    }

    const UP: [f64; 3] = [0.0, 0.0, 1.0];
    const LYING: [f64; 3] = [1.0, 0.0, 0.0];
    const SEATED: [f64; 3] = [0.34, 0.0, 0.94]; // 20° back

    fn falls_in(build: impl Fn(&mut Vec<Sample>)) -> Vec<Fall> {
        let mut v = Vec::new();
        rest(&mut v, UP, 5.0);
        build(&mut v);
        detect(&v, Params::default())
    }

    #[test]
    fn a_fall_from_standing_is_found_with_its_impact_tilt_and_stillness() {
        let f = falls_in(|v| {
            drop_and_hit(v, UP, LYING, 0.3, 0.5, 4.0);
            rest(v, LYING, 20.0);
        });
        assert_eq!(f.len(), 1, "{f:?}");
        assert!((f[0].t_s - 5.5).abs() < 0.1, "{f:?}");
        assert!((f[0].impact_g - 4.0).abs() < 1e-9);
        assert!(f[0].tilt_deg > 80.0, "{f:?}");
        assert!(f[0].descent_mps > 2.0, "{f:?}");
        assert!(f[0].still_s > 19.0, "{f:?}");
    }

    #[test]
    fn a_slip_with_little_drop_but_a_hard_impact_is_a_fall() {
        let f = falls_in(|v| {
            drop_and_hit(v, UP, LYING, 0.9, 0.4, 3.5);
            rest(v, LYING, 10.0);
        });
        assert_eq!(f.len(), 1, "{f:?}");
    }

    #[test]
    fn near_misses_are_not_falls() {
        // Sitting down fast: a hit, hardly a turn.
        assert!(
            falls_in(|v| {
                drop_and_hit(v, UP, SEATED, 0.4, 0.5, 2.8);
                rest(v, SEATED, 10.0);
            })
            .is_empty()
        );
        // A jump: weightless, a hard landing, upright after.
        assert!(
            falls_in(|v| {
                drop_and_hit(v, UP, UP, 0.05, 0.3, 4.5);
                rest(v, UP, 10.0);
            })
            .is_empty()
        );
        // Lying down on a bed: turned, but slowly and softly.
        assert!(
            falls_in(|v| {
                drop_and_hit(v, UP, LYING, 0.85, 0.8, 1.6);
                rest(v, LYING, 10.0);
            })
            .is_empty()
        );
        // Picking something up: bent over and back, no impact.
        assert!(
            falls_in(|v| {
                drop_and_hit(v, UP, LYING, 0.8, 0.6, 1.2);
                rest(v, LYING, 1.0);
                drop_and_hit(v, LYING, UP, 1.0, 0.6, 1.1);
                rest(v, UP, 5.0);
            })
            .is_empty()
        );
    }

    #[test]
    fn one_fall_is_one_report_and_bad_samples_are_skipped() {
        let f = falls_in(|v| {
            drop_and_hit(v, UP, LYING, 0.3, 0.5, 4.0);
            v.push(Sample {
                t_s: f64::NAN,
                a_g: [1.0, 0.0, 0.0],
            });
            // Bouncing on the floor.
            drop_and_hit(v, LYING, LYING, 0.8, 0.1, 2.5);
            rest(v, LYING, 10.0);
        });
        assert_eq!(f.len(), 1, "{f:?}");
    }
}
