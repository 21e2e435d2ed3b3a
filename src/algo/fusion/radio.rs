//! The site's radio as the drift correction models it ([`RadioModel`]), and its calibration
//! from wearers at their known starts ([`RadioCalibration`]).

use super::CORRELATION_S;

/// The site's radio, as the filter models it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadioModel {
    /// RSSI at 1 m, dBm.
    pub p0_dbm: f64,
    /// Path-loss exponent.
    pub exponent: f64,
    /// Spread of an RSSI about the model, dB.
    pub sigma_db: f64,
    /// The weakest RSSI the beacons report (their sensitivity, learnt as the weakest seen):
    /// a wearer far away is heard only when the fading happens to be kind, so RSSIs near it
    /// are read as censored, not as ranges.
    pub sensitivity_dbm: f64,
    /// How long one beacon's readings take to amount to one independent reading, s.
    pub correlation_s: f64,
}

impl Default for RadioModel {
    /// Indoor 2.4 GHz as the real recordings of `ble_tracks/` show it (fitted in 3-D over
    /// their 11,571 readings: P0 −59.3 dBm, n 1.70, σ 5.35 dB, readings independent over
    /// 3.2 s), until a site's own fit or survey replaces it.
    fn default() -> Self {
        Self {
            p0_dbm: -59.3,
            exponent: 1.7,
            sigma_db: 5.35,
            sensitivity_dbm: -100.0,
            correlation_s: CORRELATION_S,
        }
    }
}

impl RadioModel {
    /// The RSSI expected at `d_m`.
    #[must_use]
    pub fn expected_dbm(&self, d_m: f64) -> f64 {
        self.expected_d2(d_m * d_m)
    }

    /// The RSSI expected at a squared distance.
    fn expected_d2(&self, d2_m2: f64) -> f64 {
        self.p0_dbm - 5.0 * self.exponent * std::f64::consts::LOG10_E * ln(d2_m2.max(0.25))
    }

    /// The log-likelihood of hearing `rssi_dbm` at a squared distance `d2_m2` (no square
    /// root on the hot path), up to a constant: Student's t with [`NU`] degrees of freedom
    /// about the model (real 2.4 GHz readings have tails far heavier than a Gaussian's: a
    /// body in the way, a reflection), given that it was heard at all (above the
    /// sensitivity: a far wearer is heard only on kind fades).
    #[must_use]
    pub fn log_likelihood_d2(&self, d2_m2: f64, rssi_dbm: f64) -> f64 {
        let mu = self.expected_d2(d2_m2);
        let z = (rssi_dbm - mu) / self.sigma_db;
        let margin = (mu - self.sensitivity_dbm) / self.sigma_db;
        // (Beyond 3σ of the sensitivity the term is under a thousandth: not worth its cost.)
        let heard = if margin > 3.0 {
            0.0
        } else {
            normal_cdf(margin).max(1e-3).ln()
        };
        -0.5 * (NU + 1.0) * ln(1.0 + z * z / NU) - heard
    }
}

/// Mantissa bits [`ln`] looks up.
const LN_BITS: u32 = 10;
/// ln(1 + i / 2¹⁰) for i in 0..=2¹⁰, built at compile time.
static LN_TABLE: [f64; (1 << LN_BITS) + 1] = ln_table();

const fn ln_table() -> [f64; (1 << LN_BITS) + 1] {
    let mut table = [0.0; (1 << LN_BITS) + 1];
    let mut i = 0;
    while i < table.len() {
        // ln m = 2 atanh((m − 1)/(m + 1)), |s| ≤ 1/3: forty terms are exact to the last bit.
        let m = 1.0 + i as f64 / (1 << LN_BITS) as f64;
        let s = (m - 1.0) / (m + 1.0);
        let (mut sum, mut power, mut k) = (0.0, s, 0);
        while k < 40 {
            sum += power / (2 * k + 1) as f64;
            power *= s * s;
            k += 1;
        }
        table[i] = 2.0 * sum;
        i += 1;
    }
    table
}

/// The natural logarithm to within 1.2e-7 (absolute) of [`f64::ln`], at a fraction of its
/// cost: the filter takes two for every particle at every reading, and the library's were
/// most of its time, while a log-likelihood needs no more than a few digits (its particles
/// weigh with a Monte Carlo error of several per cent). The exponent is read from the bits,
/// the mantissa's top bits index [`LN_TABLE`], and the rest interpolates linearly (the
/// error of that is h²/8 with h = 2⁻¹⁰). Zero, negative, subnormal, infinite and NaN
/// arguments go to [`f64::ln`].
#[must_use]
#[inline]
pub fn ln(x: f64) -> f64 {
    const FRAC: u32 = 52 - LN_BITS;
    if !(x.is_normal() && x > 0.0) {
        return x.ln();
    }
    let bits = x.to_bits();
    // (An 11-bit exponent: exact in i32 and in f64.)
    #[allow(clippy::cast_possible_truncation, clippy::cast_possible_wrap)]
    let e = ((bits >> 52) & 0x7ff) as i32 - 1023;
    #[allow(clippy::cast_possible_truncation)]
    let i = ((bits >> FRAC) & ((1 << LN_BITS) - 1)) as usize;
    #[allow(clippy::cast_precision_loss)]
    let frac = (bits & ((1 << FRAC) - 1)) as f64 * (1.0 / (1_u64 << FRAC) as f64);
    let (t0, t1) = (LN_TABLE[i], LN_TABLE[i + 1]);
    f64::from(e) * std::f64::consts::LN_2 + t0 + (t1 - t0) * frac
}

/// Degrees of freedom of the measurement's Student's t.
pub const NU: f64 = 4.0;

/// The unit's height above the floor when a site's survey does not say, m (worn at the waist).
pub const UNIT_HEIGHT_M: f64 = 1.0;

/// What one beacon reads beyond the site's model over the floor (a survey's radio map), dB:
/// cells of `cell_m`, row by row from the south-west, `origin` the centre of the first.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RadioGrid {
    /// East, north of cell (0, 0)'s centre, m.
    pub origin: (f64, f64),
    /// The cell's side, m.
    pub cell_m: f64,
    /// Cells east.
    pub cols: usize,
    /// Cells north.
    pub rows: usize,
    /// dB per cell, `cols × rows`.
    pub db: Vec<f32>,
}

impl RadioGrid {
    /// The map at (east, north), interpolated between the four nearest cells' centres; 0
    /// off the map (nothing was surveyed there).
    #[must_use]
    pub fn at(&self, east: f64, north: f64) -> f64 {
        let inv = 1.0 / self.cell_m;
        let x = (east - self.origin.0) * inv;
        let y = (north - self.origin.1) * inv;
        // (NaN and infinite coordinates fail here too.)
        let inside = |v: f64, n: usize| v >= 0.0 && v < n.saturating_sub(1) as f64;
        if !(inside(x, self.cols) && inside(y, self.rows)) {
            return 0.0;
        }
        let (ix, iy) = (x as usize, y as usize);
        let at = iy * self.cols + ix;
        let (Some(s), Some(n)) = (
            self.db.get(at..at + 2),
            self.db.get(at + self.cols..at + self.cols + 2),
        ) else {
            return 0.0;
        };
        let (fx, fy) = ((x - ix as f64) as f32, (y - iy as f64) as f32);
        let south = s[0] + (s[1] - s[0]) * fx;
        let north_ = n[0] + (n[1] - n[0]) * fx;
        f64::from(south + (north_ - south) * fy)
    }
}

/// What the site knows of one beacon's radio.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BeaconRadio {
    /// Its surveyed offset from the site's P0, dB.
    pub offset_db: f64,
    /// Its height above the unit's, m.
    pub dz_m: f64,
    /// How many independent readings its offset rests on (a survey's, the wearers' starts'):
    /// what the filter learns while tracking weighs against that many.
    pub evidence: f64,
}

/// The standard normal distribution function (Abramowitz and Stegun 7.1.26, |error| < 1.5e-7).
#[must_use]
pub fn normal_cdf(x: f64) -> f64 {
    let z = x.abs() / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.327_591_1 * z);
    let poly = t
        * (0.254_829_592
            + t * (-0.284_496_736
                + t * (1.421_413_741 + t * (-1.453_152_027 + t * 1.061_405_429))));
    let erf = 1.0 - poly * (-z * z).exp();
    if x >= 0.0 {
        0.5 * (1.0 + erf)
    } else {
        0.5 * (1.0 - erf)
    }
}

/// The site's radio calibrated from the data itself: while a wearer has not yet taken a step
/// since the station started, they are at their configured start (in bed, in their chair), a
/// known distance from every beacon. Each (wearer, beacon) pair heard from there gives a mean
/// RSSI at a known distance; a pair counts only when the beacon heard nearly every message
/// (at least [`UNCENSORED_SHARE`]), so that a far beacon heard only on lucky fades does not
/// flatten the fit. A least-squares line through the pairs' means, weighted by their counts,
/// gives P0 and n; their pooled spread gives σ.
///
/// (Fitting to the filter's own estimates instead would confirm whatever model it started
/// with: the estimates were made with it.)
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RadioCalibration {
    pairs: std::collections::BTreeMap<(u16, u16), PairStats>,
    messages: std::collections::BTreeMap<u16, u64>,
    relays: u64,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct PairStats {
    d_m: f64,
    n: f64,
    sum: f64,
    sum_sq: f64,
}

/// A (wearer, beacon) pair is uncensored when the beacon relayed at least this share of the
/// wearer's messages (real receivers miss about one reading in eight even close by; near
/// their sensitivity the share falls away fast).
pub const UNCENSORED_SHARE: f64 = 0.75;
/// Relays a pair needs before it counts.
const PAIR_MIN: f64 = 30.0;

impl RadioCalibration {
    /// A new message from `wearer`, still at their start.
    pub fn message_at_start(&mut self, wearer: u16) {
        *self.messages.entry(wearer).or_default() += 1;
    }

    /// A relay of it by `beacon`, `d_m` away, at `rssi_dbm`. Returns a new fit every so often.
    pub fn relay_at_start(
        &mut self,
        wearer: u16,
        beacon: u16,
        d_m: f64,
        rssi_dbm: f64,
    ) -> Option<(RadioModel, BeaconOffsets)> {
        let p = self.pairs.entry((wearer, beacon)).or_default();
        p.d_m = d_m;
        p.n += 1.0;
        p.sum += rssi_dbm;
        p.sum_sq += rssi_dbm * rssi_dbm;
        self.relays += 1;
        if self.relays.is_multiple_of(200) {
            self.fit_with_offsets()
        } else {
            None
        }
    }

    /// Relays collected.
    #[must_use]
    pub fn samples(&self) -> u64 {
        self.relays
    }

    /// The fit, when at least three uncensored pairs span enough distance and it is physical
    /// (exponent 0.8–5: real 2.4 GHz indoors fits 1.2–1.8; P0 between −85 and −20 dBm).
    #[must_use]
    pub fn fit(&self) -> Option<RadioModel> {
        self.fit_with_offsets().map(|f| f.0)
    }

    /// The fit and each beacon's own offset from it (dB, zero-mean over the beacons fitted;
    /// with the readings it rests on, each taken as independent — a still wearer's unit sends
    /// a few messages a minute):
    /// a line per beacon through its pairs' mean RSSIs against log-distance, one slope for
    /// all, least squares weighted by the pairs' counts. σ is the readings' spread about it.
    #[must_use]
    pub fn fit_with_offsets(&self) -> Option<(RadioModel, BeaconOffsets)> {
        let good: Vec<(u16, &PairStats)> = self
            .pairs
            .iter()
            .filter(|((w, _), p)| {
                let sent = self.messages.get(w).copied().unwrap_or(0) as f64;
                p.n >= PAIR_MIN && sent > 0.0 && p.n / sent >= UNCENSORED_SHARE
            })
            .map(|((_, b), p)| (*b, p))
            .collect();
        if good.len() < 3 {
            return None;
        }
        let beacons: Vec<u16> = {
            let mut v: Vec<u16> = good.iter().map(|g| g.0).collect();
            v.dedup();
            v.sort_unstable();
            v.dedup();
            v
        };
        let nb = beacons.len();
        let idx = |b: u16| beacons.binary_search(&b).unwrap_or(0);
        // The slope needs distances that differ within some beacon's pairs.
        let (mut sw, mut sx, mut sxx) = (vec![0.0; nb], vec![0.0; nb], vec![0.0; nb]);
        for (b, p) in &good {
            let x = -10.0 * p.d_m.max(0.5).log10();
            let i = idx(*b);
            sw[i] += p.n;
            sx[i] += p.n * x;
            sxx[i] += p.n * x * x;
        }
        let spread: f64 =
            (0..nb).map(|i| sxx[i] - sx[i] * sx[i] / sw[i]).sum::<f64>() / sw.iter().sum::<f64>();
        if spread < 1.0 {
            return None; // all at one distance from each beacon: the slope is unknown
        }
        let unknowns = nb + 1;
        let mut normal = vec![vec![0.0; unknowns + 1]; unknowns];
        for (b, p) in &good {
            let (i, j) = (idx(*b), nb);
            let x = -10.0 * p.d_m.max(0.5).log10();
            let mean = p.sum / p.n;
            normal[i][i] += p.n;
            normal[i][j] += p.n * x;
            normal[j][i] += p.n * x;
            normal[j][j] += p.n * x * x;
            normal[i][unknowns] += p.n * mean;
            normal[j][unknowns] += p.n * x * mean;
        }
        let sol = crate::algo::solve::solve(normal)?;
        let exponent = sol[nb];
        let p0 = sol[..nb].iter().sum::<f64>() / nb as f64;
        let (mut sq, mut count) = (0.0, 0.0);
        for (b, p) in &good {
            let x = -10.0 * p.d_m.max(0.5).log10();
            let mean = p.sum / p.n;
            let r = mean - (sol[idx(*b)] + exponent * x);
            // Readings about the pair's mean, and the pair's mean about the line.
            sq += p.sum_sq - p.n * mean * mean + p.n * r * r;
            count += p.n;
        }
        let sigma = (sq / count.max(1.0)).max(0.0).sqrt();
        let offsets = beacons
            .iter()
            .enumerate()
            .map(|(i, b)| (*b, (sol[i] - p0, sw[i])))
            .collect();
        ((0.8..=5.0).contains(&exponent) && (-85.0..=-20.0).contains(&p0)).then_some((
            RadioModel {
                p0_dbm: p0,
                exponent,
                // Rounded RSSIs and a person moving in a chair: never tighter than 2 dB.
                sigma_db: sigma.clamp(2.0, 12.0),
                sensitivity_dbm: -100.0,
                correlation_s: CORRELATION_S,
            },
            offsets,
        ))
    }
}

/// Each beacon's offset from a fit at the wearers' starts: dB, and the readings behind it.
pub type BeaconOffsets = std::collections::BTreeMap<u16, (f64, f64)>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fast_logarithm_is_within_its_bound_of_the_librarys_everywhere() {
        let mut x = 1e-300_f64;
        let mut worst = 0.0_f64;
        while x < 1e300 {
            for k in [1.0, 1.000_001, 1.000_7, 1.414, 1.5, 1.999_999, 2.7] {
                let v = x * k;
                worst = worst.max((ln(v) - v.ln()).abs());
            }
            x *= 3.7;
        }
        for i in 0..100_000 {
            let v = 1.0 + f64::from(i) / 100_000.0;
            worst = worst.max((ln(v) - v.ln()).abs());
        }
        assert!(worst <= 1.2e-7, "worst error {worst}");
        assert!(ln(1.0) == 0.0 && (ln(2.0) - std::f64::consts::LN_2).abs() < 1e-15);
        for v in [0.0, -1.0, f64::INFINITY, f64::NAN, 1e-310] {
            let (got, want) = (ln(v), v.ln());
            assert!(
                got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan()),
                "ln({v}): {got} against {want}"
            );
        }
    }

    #[test]
    fn a_radio_grid_interpolates_between_cell_centres_and_is_zero_off_the_map() {
        // 3 × 2 cells of 0.5 m, the first centred at (1, 2).
        let g = RadioGrid {
            origin: (1.0, 2.0),
            cell_m: 0.5,
            cols: 3,
            rows: 2,
            db: vec![0.0, 2.0, 4.0, 10.0, 12.0, 14.0],
        };
        let near = |a: f64, b: f64| (a - b).abs() < 1e-6;
        assert!(near(g.at(1.0, 2.0), 0.0));
        assert!(near(g.at(1.25, 2.0), 1.0));
        assert!(near(g.at(1.5, 2.25), 7.0));
        // x 1.48 cells, y 0.98: south 2 + 2·0.48, north 12 + 2·0.48, then 0.98 of the way north.
        assert!(near(g.at(1.74, 2.49), 2.96 + 10.0 * 0.98));
        for (e, n) in [
            (0.9, 2.1),
            (1.2, 1.9),
            (2.1, 2.1),
            (1.2, 2.6),
            (f64::NAN, 2.0),
        ] {
            assert!(near(g.at(e, n), 0.0), "({e}, {n}): {}", g.at(e, n));
        }
    }
}
