//! Jittery timestamps onto a fixed rate, by linear interpolation, streaming.
//!
//! Phone and unit clocks jitter; fixed-window methods (the paper's moving average of W samples)
//! assume a fixed rate. [`Resampler`] emits one sample every 1/rate s of the input's own time
//! axis. A gap longer than [`MAX_GAP_S`] is not bridged: output restarts after it.

use super::Sample;

/// The longest gap between input samples that is interpolated across.
pub const MAX_GAP_S: f64 = 0.5;

/// Streaming linear resampler.
#[derive(Clone, Copy, Debug)]
pub struct Resampler {
    period_s: f64,
    prev: Option<Sample>,
    /// Time of the next output sample.
    next_t: f64,
}

impl Resampler {
    /// A resampler to `rate_hz` (must be positive; non-positive rates give 1 Hz).
    #[must_use]
    pub fn new(rate_hz: f64) -> Self {
        let rate = if rate_hz > 0.0 { rate_hz } else { 1.0 };
        Self {
            period_s: 1.0 / rate,
            prev: None,
            next_t: 0.0,
        }
    }

    /// Feeds one input sample; calls `out` for each output sample now due. Samples whose time
    /// does not advance are ignored.
    pub fn push(&mut self, s: Sample, mut out: impl FnMut(Sample)) {
        let Some(p) = self.prev else {
            self.prev = Some(s);
            self.next_t = s.t_s;
            return;
        };
        let dt = s.t_s - p.t_s;
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        if dt > MAX_GAP_S {
            self.prev = Some(s);
            self.next_t = s.t_s;
            return;
        }
        while self.next_t <= s.t_s {
            let f = (self.next_t - p.t_s) / dt;
            let mut a = [0.0; 3];
            for (k, v) in a.iter_mut().enumerate() {
                *v = p.a_g[k] + f * (s.a_g[k] - p.a_g[k]);
            }
            out(Sample {
                t_s: self.next_t,
                a_g: a,
            });
            self.next_t += self.period_s;
        }
        self.prev = Some(s);
    }
}

/// Resamples a whole recording.
#[must_use]
pub fn resample(samples: &[Sample], rate_hz: f64) -> Vec<Sample> {
    let mut r = Resampler::new(rate_hz);
    let mut out = Vec::with_capacity(samples.len());
    for s in samples {
        r.push(*s, |o| out.push(o));
    }
    out
}

/// The median sampling rate of a recording, Hz (0 for fewer than two samples).
#[must_use]
pub fn median_rate_hz(samples: &[Sample]) -> f64 {
    let mut dts: Vec<f64> = samples
        .windows(2)
        .map(|w| w[1].t_s - w[0].t_s)
        .filter(|d| *d > 0.0)
        .collect();
    if dts.is_empty() {
        return 0.0;
    }
    let mid = dts.len() / 2;
    let (_, m, _) = dts.select_nth_unstable_by(mid, f64::total_cmp);
    1.0 / *m
}
