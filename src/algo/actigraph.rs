//! ActiGraph-compatible activity counts from raw acceleration, as the open `agcounts` method
//! (Neishabouri et al., "Quantification of acceleration as activity counts in ActiGraph
//! wearable", Scientific Reports 12, 2022) publishes them, step by step, so that a clinic's
//! cut points (Freedson, Troiano) apply:
//!
//! 1. to 30 Hz: a rate of 30, 60 or 90 Hz is decimated; the others (40, 50, 70, 80, 100 Hz) are
//!    upsampled by L, low-passed by the first-order filter the vendor's software uses
//!    (`a = π/(π+2L)`, `b = (π−2L)/(π+2L)`), and decimated by M; each value rounded to 1/1000 g;
//! 2. the published band-pass (eight zeros and poles at 30 Hz), started in its steady state
//!    for the first sample, scaled by `(3/4096)/(2.6/256)·237.5` (17.127…, as the vendor's software has it);
//! 3. each value's magnitude floored, under 4 taken as 0 and over 128 as 128;
//! 4. the mean of each three, floored (10 Hz), and the sum over each epoch.
//!
//! One axis at a time; ActiGraph's axis 1 is the device's vertical (the `y` column of its raw
//! exports), axis 2 its `x`, axis 3 its `z`.

/// The rates the method takes, Hz.
pub const RATES_HZ: [u32; 8] = [30, 40, 50, 60, 70, 80, 90, 100];

/// The band-pass filter's numerator (the method's published coefficients; the ninth, zero,
/// as the vendor's software keeps it).
const ZEROS: [f64; 9] = [
    -0.009_341_062_898_525,
    -0.025_470_289_659_360,
    -0.004_235_264_826_105,
    0.044_152_415_456_420,
    0.036_493_718_347_760,
    -0.011_893_961_934_740,
    -0.022_917_390_623_150,
    -0.006_788_163_862_310,
    0.0,
];

/// The band-pass filter's denominator.
const POLES: [f64; 9] = [
    1.0,
    -3.633_673_959_109_57,
    5.036_898_127_574_86,
    -3.096_122_478_196_66,
    0.506_205_076_338_83,
    0.324_217_015_666_82,
    -0.156_854_858_755_59,
    0.019_491_302_058_90,
    0.0,
];

/// From the filter's output to counts: the vendor's software's gain.
const GAIN: f64 = (3.0 / 4096.0) / (2.6 / 256.0) * 237.5;

/// Smallest and largest per-sample count.
const FLOOR_COUNT: f64 = 4.0;
const CAP_COUNT: f64 = 128.0;

/// Upsampling and downsampling factors to 30 Hz.
fn factors(rate_hz: u32) -> (usize, usize) {
    match rate_hz {
        40 => (3, 4),
        50 => (3, 5),
        60 => (1, 2),
        70 => (3, 7),
        80 => (3, 8),
        90 => (1, 3),
        100 => (3, 10),
        _ => (1, 1),
    }
}

/// One axis at `rate_hz` (one of [`RATES_HZ`]) to 30 Hz, rounded to 1/1000 g.
fn to_30_hz(samples: &[f64], rate_hz: u32) -> Vec<f64> {
    let (up, down) = factors(rate_hz);
    let direct = matches!(rate_hz, 30 | 60 | 90);
    let picked: Vec<f64> = if direct {
        samples.iter().step_by(down).copied().collect()
    } else {
        // Zeros between the samples, then y[k] = aL·(u[k] + u[k−1]) − b·y[k−1].
        let gain = up as f64;
        let pi = std::f64::consts::PI;
        let zero_coef = pi / (pi + 2.0 * gain);
        let pole_coef = (pi - 2.0 * gain) / (pi + 2.0 * gain);
        let len = samples.len() * up;
        let upsampled = |k: usize| {
            if k.is_multiple_of(up) {
                samples[k / up]
            } else {
                0.0
            }
        };
        let mut out = Vec::with_capacity(len / down + 1);
        let mut prev = 0.0;
        for k in 0..len {
            // Before the first sample, the last one (a zero between samples: up > 1 here).
            let before = if k == 0 {
                upsampled(len - 1)
            } else {
                upsampled(k - 1)
            };
            let filtered = zero_coef * gain * (upsampled(k) + before) - pole_coef * prev;
            prev = filtered;
            if k.is_multiple_of(down) {
                out.push(filtered);
            }
        }
        out
    };
    picked
        .into_iter()
        .map(|v| (v * 1000.0).round_ties_even() / 1000.0)
        .collect()
}

/// The band-pass filter's state for a constant input of 1 in its steady state (what
/// `scipy.signal.lfilter_zi` gives): `(I − Cᵀ)·z = b[1..] − a[1..]·b[0]`, C the companion
/// matrix of the poles.
fn steady_state() -> [f64; 8] {
    let n = 8;
    let mut m = vec![vec![0.0; n + 1]; n];
    for (i, row) in m.iter_mut().enumerate() {
        // I − Cᵀ: Cᵀ has −a[1..] down its first column and ones above the diagonal.
        row[i] += 1.0;
        row[0] += POLES[i + 1];
        if i + 1 < n {
            row[i + 1] -= 1.0;
        }
        row[n] = ZEROS[i + 1] - POLES[i + 1] * ZEROS[0];
    }
    let z = super::solve::solve(m).unwrap_or_else(|| vec![0.0; n]);
    let mut out = [0.0; 8];
    out.copy_from_slice(&z);
    out
}

/// The band-pass filter over `x` (transposed direct form II), started in the steady state
/// of its first value.
fn band_pass(x: &[f64]) -> Vec<f64> {
    let Some(&first) = x.first() else {
        return Vec::new();
    };
    let mut z = steady_state().map(|v| v * first);
    x.iter()
        .map(|&v| {
            let y = ZEROS[0] * v + z[0];
            for i in 0..7 {
                z[i] = ZEROS[i + 1] * v + z[i + 1] - POLES[i + 1] * y;
            }
            z[7] = ZEROS[8] * v - POLES[8] * y;
            y
        })
        .collect()
}

/// One axis's counts per epoch of `epoch_s` seconds (whole epochs only), from its
/// acceleration in g at `rate_hz`; `None` for a rate the method does not take.
#[must_use]
pub fn axis_counts(x: &[f64], rate_hz: u32, epoch_s: u32) -> Option<Vec<u32>> {
    if !RATES_HZ.contains(&rate_hz) || epoch_s == 0 {
        return None;
    }
    let trimmed: Vec<f64> = band_pass(&to_30_hz(x, rate_hz))
        .into_iter()
        .map(|v| {
            let c = (v * GAIN).abs();
            if c < FLOOR_COUNT {
                0.0
            } else {
                c.min(CAP_COUNT).floor()
            }
        })
        .collect();
    let tenth: Vec<f64> = trimmed
        .chunks_exact(3)
        .map(|c| (c.iter().sum::<f64>() / 3.0).floor())
        .collect();
    let block = epoch_s as usize * 10;
    Some(
        tenth
            .chunks_exact(block)
            .map(|c| c.iter().sum::<f64>() as u32)
            .collect(),
    )
}

/// The rate of [`RATES_HZ`] within 1 % of `rate_hz`, if any.
#[must_use]
pub fn supported_rate(rate_hz: f64) -> Option<u32> {
    RATES_HZ
        .into_iter()
        .find(|&r| (rate_hz - f64::from(r)).abs() <= 0.01 * f64::from(r))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_still_unit_counts_nothing_and_a_shaken_one_counts() {
        let still = vec![1.0; 30 * 60];
        assert_eq!(axis_counts(&still, 30, 60), Some(vec![0]));
        // 2 Hz, 0.5 g: squarely in the pass band.
        let shaken: Vec<f64> = (0..100 * 60)
            .map(|i| 0.5 * (2.0 * std::f64::consts::PI * 2.0 * f64::from(i) / 100.0).sin())
            .collect();
        let c = axis_counts(&shaken, 100, 60).expect("100 Hz");
        assert_eq!(c.len(), 1);
        assert!(c[0] > 1000, "{c:?}");
        // The same motion at 50 Hz counts about the same.
        let half: Vec<f64> = shaken.iter().step_by(2).copied().collect();
        let d = axis_counts(&half, 50, 60).expect("50 Hz")[0];
        assert!(
            (f64::from(d) / f64::from(c[0]) - 1.0).abs() < 0.1,
            "{d} vs {c:?}"
        );
        assert_eq!(axis_counts(&shaken, 64, 60), None);
    }

    #[test]
    fn the_steady_state_holds_the_filter_still_on_a_constant() {
        let y = band_pass(&[0.7; 50]);
        assert!(y.iter().all(|v| v.abs() < 1e-9), "{y:?}");
    }
}
