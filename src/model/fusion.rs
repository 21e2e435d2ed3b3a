//! Beacon-assisted drift correction: a particle filter per wearer that fuses the steps and
//! headings (dead reckoning) with the RSSI at which the beacons hear the wearer.
//!
//! **Motion** (at each STEP): every particle moves one stride along the compensated heading,
//! with its own heading bias (a compass residual the filter learns, ±[`BIAS_SD_DEG`]), its
//! own stride scale (±[`SCALE_SD`]) and per-step noise. A particle may also be *in place*: a
//! step that goes nowhere (walking or running in place, shuffling on the spot), rarely entered
//! and soon left, so an exercise session in a chair does not carry the estimate off the map,
//! yet out of the beacons' range the estimate still follows the steps. Steps lost on the
//! radio (a STEP's total runs ahead) are bridged by the unit's own on-board displacement,
//! which every STEP carries. Between steps the particles diffuse slowly
//! ([`DIFFUSION_M_PER_SQRT_S`]): a still wearer shifts about, and an estimate that cannot move
//! cannot be corrected.
//!
//! **Measurement** (at each beacon relay): the RSSI's likelihood under the site's log-distance
//! path-loss model, `rssi = P0 − 10·n·log10(d) + N(0, σ)`, from each particle's distance to
//! the beacon, given that it was heard at all (a far wearer is heard only on kind fades, so
//! RSSIs near the beacons' sensitivity are censored, not ranges), with a heavy tail (a
//! reflection or a body in the way does not throw the estimate away). A strong RSSI is
//! proximity (within a couple of metres of the beacon); weaker ones are ranges. A particle
//! outside the building's outline (the floor plan's extent) when a beacon hears the wearer
//! loses half its weight. Resampling is systematic, when the effective sample size falls under
//! half, and regularised (a jitter in proportion to the cloud's spread).
//!
//! **Radio calibration from the data** ([`RadioCalibration`]): RSSIs heard from wearers at
//! their known start positions fit P0, n and σ for the site; before there are enough, typical
//! indoor values.
//!
//! **Marks**: when a relay at proximity strength moves the estimate by [`FIX_MIN_M`] or more,
//! that pull is kept as a [`Fix`], drawn on the map.
//!
//! Deterministic: the filter's randomness is seeded from the wearer's id, so a replay or a
//! seek gives the very same corrected track. Measured in `docs/accuracy.md`
//! (`cargo run --release --example drift`).

use crate::rng::Rng;

/// How fast the estimate of a still wearer diffuses, m/√s.
pub const DIFFUSION_M_PER_SQRT_S: f64 = 0.03;
/// Diffusion is applied when at least this long has passed, s.
const DIFFUSE_EVERY_S: f64 = 5.0;

/// Particles per wearer.
pub const PARTICLES: usize = 200;
/// Spread of a particle's heading bias, degrees (a compass's residual after compensation
/// and a unit worn a little turned: up to about ±10°).
pub const BIAS_SD_DEG: f64 = 8.0;
/// Spread of a particle's stride scale (a configured stride is seldom more than 10 % off).
pub const SCALE_SD: f64 = 0.07;
/// Per-step heading noise, degrees.
const STEP_HEADING_SD_DEG: f64 = 3.0;
/// Per-step length noise, fraction of the stride.
const STEP_LENGTH_SD: f64 = 0.1;
/// Per-step position noise, m (a step is not a straight stride: sway, a sidestep).
const STEP_POSITION_SD_M: f64 = 0.02;
/// Jitter at resampling: position (m), heading bias (degrees), stride scale. Fixed, not in
/// proportion to the cloud: a cloud spread by weak radio must not be spread further.
const JITTER_M: f64 = 0.1;
const JITTER_BIAS_DEG: f64 = 1.0;
const JITTER_SCALE: f64 = 0.02;
/// A beacon's offset is learnt while tracking as the mean residual at the estimate, over its
/// independent readings and as many more of none as its calibration rests on, at least this
/// many (a prior that holds to the survey or the starts' fit, or to none, until the beacon has
/// been heard at length).
const OFFSET_PRIOR: f64 = 100.0;
/// Offsets are learnt only while the estimate's spread is below this, m (an estimate that
/// is unsure would teach the beacons its own error).
const LEARN_SPREAD_M: f64 = 1.5;
/// Offsets are learnt from readings at most this long after a step, s.
const LEARN_AFTER_STEP_S: f64 = 3.0;
/// The most the on-line offset strays from the surveyed one, dB.
const OFFSET_MAX_DB: f64 = 6.0;
/// Per-step chances of starting and of stopping to step in place: rare to start, so that
/// without a beacon in range the estimate follows the steps (the cloud's mean is not split
/// between "walked on" and "stayed"), and the beacons single out the particles that stayed.
const ENTER_IN_PLACE: f64 = 0.005;
const LEAVE_IN_PLACE: f64 = 0.03;
/// How long one beacon's readings of a wearer take to amount to one independent reading, s,
/// when no survey says: the integrated autocorrelation time of the residuals of the real
/// 2.4 GHz recordings in `ble_tracks/` (3.2 s: correlation 0.34 within half a second, about
/// 0.2 up to 3 s, under 0.05 past 8 s; `pns-station radio-fit` measures it for a site).
pub const CORRELATION_S: f64 = 3.2;
/// How long a still wearer's readings of one beacon take to amount to one independent
/// reading, s. A still unit's multipath does not change with its own movement, only with the
/// people and doors around it: in the recordings' pauses the residuals' correlation stays
/// 0.4–0.55 over the 4 s they last (twice a walk's, and not falling); past that there is no
/// data, and half a minute is taken.
pub const STILL_CORRELATION_S: f64 = 30.0;
/// A wearer who has not stepped for this long is standing still, s (the slowest shuffle
/// still steps every four or five seconds).
pub const STILL_AFTER_S: f64 = 5.0;
/// Share of its weight a particle keeps when its step went through a wall (walls are soft:
/// a map is never exact, and a particle must be able to come back).
const THROUGH_WALL: f64 = 0.3;
/// A proximity pull at least this long is kept as a mark, m.
pub const FIX_MIN_M: f64 = 0.3;
/// Share of its weight a particle keeps when it steps out of the building (a wearer may go
/// into the garden, but seldom does).
const OUTSIDE: f64 = 0.5;
/// How long a wearer stays out of the building, typically, s (a walk in the garden): the
/// longer an estimate stays outside, the less likely it is.
const OUTSIDE_STAY_S: f64 = 1800.0;
/// A still wearer's corrected track gets a point at least this often, s.
pub const POINT_EVERY_S: f64 = 60.0;
/// RSSI at or above this distance's expected value is proximity, m.
pub const PROXIMITY_M: f64 = 2.5;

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
        self.p0_dbm - 5.0 * self.exponent * d2_m2.max(0.25).log10()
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
        -0.5 * (NU + 1.0) * (z * z / NU).ln_1p() - heard
    }
}

/// Degrees of freedom of the measurement's Student's t.
pub const NU: f64 = 4.0;

/// The unit's height above the floor when a site's survey does not say, m (worn at the waist).
pub const UNIT_HEIGHT_M: f64 = 1.0;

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
        let sol = super::survey::solve(normal)?;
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

/// Two independent standard normal deviates from one draw (the filter needs them in pairs,
/// and half the transcendental work).
fn normal_pair(rng: &mut Rng) -> (f64, f64) {
    // Marsaglia's polar method: a point in the unit disc, no sine or cosine.
    loop {
        let u = 2.0 * rng.f64() - 1.0;
        let v = 2.0 * rng.f64() - 1.0;
        let s = u * u + v * v;
        if s > 0.0 && s < 1.0 {
            let f = (-2.0 * s.ln() / s).sqrt();
            return (u * f, v * f);
        }
    }
}

/// Where a beacon pass pulled the estimate back.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fix {
    /// When, Unix s.
    pub t_s: f64,
    /// The beacon.
    pub beacon: u16,
    /// The estimate before, (east, north) m.
    pub from: (f64, f64),
    /// And after.
    pub to: (f64, f64),
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Particle {
    east: f64,
    north: f64,
    bias_deg: f64,
    scale: f64,
    in_place: bool,
    /// Weight; the weights sum to 1.
    w: f64,
}

/// One wearer's filter.
#[derive(Clone, Debug)]
pub struct Fusion {
    particles: Vec<Particle>,
    rng: Rng,
    /// Corrected track: (Unix s, east, north), one point per step and per correction.
    pub track: Vec<(f64, f64, f64)>,
    /// Beacon passes that pulled the estimate.
    pub fixes: Vec<Fix>,
    start: (f64, f64),
    last_was_step: bool,
    /// When the wearer last stepped, s (never: still at their known start).
    last_step_s: f64,
    /// When the track's last point was added, s.
    point_since_s: f64,
    /// The building's outline (min east, min north, max east, max north), m.
    pub bounds: Option<[f64; 4]>,
    diffused_s: f64,
    /// When each beacon last heard the wearer, s.
    last_heard: std::collections::BTreeMap<u16, f64>,
    /// Each beacon's offset as learnt while tracking, beyond the survey's, dB.
    offsets: std::collections::BTreeMap<u16, f64>,
    /// Per beacon: the weighted sum of residuals behind it, and the weights.
    offset_sums: std::collections::BTreeMap<u16, (f64, f64)>,
    /// Per-particle log-likelihoods of the measurement at hand (kept to spare allocations).
    scratch: Vec<f64>,
}

impl Fusion {
    /// A copy without the track and marks (for a checkpoint).
    fn clone_core(&self) -> Self {
        Self {
            particles: self.particles.clone(),
            rng: self.rng.clone(),
            track: Vec::new(),
            fixes: Vec::new(),
            start: self.start,
            last_was_step: self.last_was_step,
            last_step_s: self.last_step_s,
            point_since_s: self.point_since_s,
            bounds: self.bounds,
            diffused_s: self.diffused_s,
            last_heard: self.last_heard.clone(),
            offsets: self.offsets.clone(),
            offset_sums: self.offset_sums.clone(),
            scratch: Vec::new(),
        }
    }

    /// A filter starting at `start` (the wearer's configured start, known to about a metre).
    #[must_use]
    pub fn new(start: (f64, f64), seed: u64) -> Self {
        let mut rng = Rng::new(seed ^ 0x5EED_F00D);
        let (e, n) = start;
        let particles = (0..PARTICLES)
            .map(|_| Particle {
                east: e + 0.7 * rng.normal(),
                north: n + 0.7 * rng.normal(),
                bias_deg: BIAS_SD_DEG * rng.normal(),
                scale: 1.0 + SCALE_SD * rng.normal(),
                in_place: false,
                w: 1.0 / PARTICLES as f64,
            })
            .collect();
        Self {
            particles,
            rng,
            track: Vec::new(),
            fixes: Vec::new(),
            start,
            last_was_step: false,
            last_step_s: f64::NEG_INFINITY,
            point_since_s: f64::NEG_INFINITY,
            bounds: None,
            diffused_s: f64::NEG_INFINITY,
            last_heard: std::collections::BTreeMap::new(),
            offsets: std::collections::BTreeMap::new(),
            offset_sums: std::collections::BTreeMap::new(),
            scratch: Vec::with_capacity(PARTICLES),
        }
    }

    /// The estimate: the weighted mean of the particles, and their spread (m).
    #[must_use]
    pub fn estimate(&self) -> ((f64, f64), f64) {
        let (mut e, mut n) = (0.0, 0.0);
        for p in &self.particles {
            e += p.w * p.east;
            n += p.w * p.north;
        }
        let mut var = 0.0;
        for p in &self.particles {
            var += p.w * ((p.east - e).powi(2) + (p.north - n).powi(2));
        }
        ((e, n), var.sqrt())
    }

    /// Adds the estimate to the track. A correction while the wearer stands still moves the
    /// last point instead of adding one, unless it moved the estimate or the last point is
    /// [`POINT_EVERY_S`] old (the track stays about one point per step).
    fn push_point(&mut self, t_s: f64, from_step: bool) {
        let (at, _) = self.estimate();
        self.push_point_at(t_s, from_step, at);
    }

    /// [`Self::push_point`] with the estimate already computed.
    fn push_point_at(&mut self, t_s: f64, from_step: bool, (e, n): (f64, f64)) {
        // (How old the last point is counts from when it was added, not last moved: a still
        // wearer's track gets a point a minute, so that it says where the estimate was.)
        match self.track.last_mut() {
            Some(last)
                if !from_step
                    && !self.last_was_step
                    && t_s - self.point_since_s < POINT_EVERY_S
                    && (e - last.1).hypot(n - last.2) < 0.3 =>
            {
                *last = (t_s, e, n);
            }
            _ => {
                self.track.push((t_s, e, n));
                self.point_since_s = t_s;
            }
        }
        self.last_was_step = from_step;
    }

    /// One step of `stride_m` at map heading `map_heading_deg` (clockwise from the map's up);
    /// a particle whose step goes through one of the site's `walls` keeps [`THROUGH_WALL`] of
    /// its weight, one that steps out of the building's outline `bounds` [`OUTSIDE`].
    pub fn step(
        &mut self,
        t_s: f64,
        stride_m: f64,
        map_heading_deg: f64,
        walls: Option<&super::survey::Walls>,
    ) {
        let bounds = self.bounds;
        let inside = |e: f64, n: f64| {
            bounds.is_none_or(|[e0, n0, e1, n1]| (e0..=e1).contains(&e) && (n0..=n1).contains(&n))
        };
        if !self.last_step_s.is_finite() {
            self.diffused_s = t_s; // the start was known until now
        }
        self.last_step_s = t_s;
        let rng = &mut self.rng;
        let mut hit = false;
        for p in &mut self.particles {
            let switch = if p.in_place {
                LEAVE_IN_PLACE
            } else {
                ENTER_IN_PLACE
            };
            if rng.chance(switch) {
                p.in_place = !p.in_place;
            }
            if p.in_place {
                continue;
            }
            let (nh, nl) = normal_pair(rng);
            let h = (map_heading_deg + p.bias_deg + STEP_HEADING_SD_DEG * nh).to_radians();
            let len = stride_m * p.scale * (1.0 + STEP_LENGTH_SD * nl).max(0.0);
            let from = (p.east, p.north);
            let (ne, nn) = normal_pair(rng);
            p.east += len * h.sin() + STEP_POSITION_SD_M * ne;
            p.north += len * h.cos() + STEP_POSITION_SD_M * nn;
            if let Some(w) = walls
                && w.blocked(from, (p.east, p.north))
            {
                p.w *= THROUGH_WALL;
                hit = true;
            }
            if inside(from.0, from.1) && !inside(p.east, p.north) {
                p.w *= OUTSIDE;
                hit = true;
            }
        }
        if hit {
            self.resample_if_needed();
        }
        self.push_point(t_s, true);
    }

    /// `steps` steps were lost on the radio (out of range): move by the unit's own
    /// displacement over them (`delta`, on the map), as each particle sees it through its
    /// heading bias and stride scale, with the uncertainty of that many steps.
    pub fn bridge(&mut self, delta: (f64, f64), steps: u32) {
        let rng = &mut self.rng;
        let k = f64::from(steps);
        for p in &mut self.particles {
            let (s, c) = p.bias_deg.to_radians().sin_cos();
            let (de, dn) = (delta.0 * c + delta.1 * s, delta.1 * c - delta.0 * s);
            let noise = 0.3 * k.sqrt() * STEP_LENGTH_SD;
            let (ne, nn) = normal_pair(rng);
            p.east += p.scale * de + noise * ne;
            p.north += p.scale * dn + noise * nn;
        }
    }

    /// A beacon at `beacon_pos` heard the wearer at `rssi_dbm`. Returns the spread after, and
    /// the distance from the estimate to the beacon (for the radio fit).
    ///
    /// Readings of one beacon close together in time are not independent (the fading and a
    /// body in the way change over about [`CORRELATION_S`]), so a reading counts for the
    /// share of that time since the beacon's previous one: two readings a second weigh as
    /// one a second would.
    pub fn observe(
        &mut self,
        t_s: f64,
        beacon: u16,
        beacon_pos: (f64, f64),
        rssi_dbm: f64,
        radio: &RadioModel,
        beacon_radio: BeaconRadio,
    ) -> (f64, f64) {
        let learnt = self.offsets.get(&beacon).copied().unwrap_or(0.0);
        let rssi = rssi_dbm - beacon_radio.offset_db - learnt;
        let proximity = rssi >= radio.expected_dbm(PROXIMITY_M);
        let before = if proximity {
            self.estimate().0
        } else {
            (0.0, 0.0)
        };
        // Readings decorrelate as the wearer moves through the fading (the survey's
        // correlation time, measured on walks); a still wearer's stay alike far longer.
        let moved = t_s - self.last_step_s <= STILL_AFTER_S;
        let weight = match self.last_heard.insert(beacon, t_s) {
            Some(prev) if moved => ((t_s - prev) / radio.correlation_s.max(0.01)).clamp(0.0, 1.0),
            Some(prev) => ((t_s - prev) / STILL_CORRELATION_S).clamp(0.0, 1.0),
            None => 1.0,
        };
        // Between steps a wearer still shifts about a little, and the estimate must stay
        // open to being wrong: the particles diffuse with time.
        // (Applied at most every few seconds: the same spread, a fraction of the work.)
        let dt = (t_s - self.diffused_s).clamp(0.0, 600.0);
        // (Not before the first step: the wearer is still at their known start.)
        let sd = if dt >= DIFFUSE_EVERY_S && self.last_step_s.is_finite() {
            self.diffused_s = t_s;
            DIFFUSION_M_PER_SQRT_S * dt.sqrt()
        } else {
            0.0
        };
        let dz2 = beacon_radio.dz_m * beacon_radio.dz_m;
        let mut best = f64::NEG_INFINITY;
        self.scratch.clear();
        // A wearer seldom stays out of the building for long: over the time diffused, a
        // particle outside keeps exp(−dt / OUTSIDE_STAY_S) of its weight.
        let stay = (-dt / OUTSIDE_STAY_S).exp();
        let bounds = self.bounds;
        for p in &mut self.particles {
            if sd > 0.0 {
                let (ne, nn) = normal_pair(&mut self.rng);
                p.east += sd * ne;
                p.north += sd * nn;
                if let Some([e0, n0, e1, n1]) = bounds
                    && !((e0..=e1).contains(&p.east) && (n0..=n1).contains(&p.north))
                {
                    p.w *= stay;
                }
            }
            let (de, dn) = (p.east - beacon_pos.0, p.north - beacon_pos.1);
            let ll = weight * radio.log_likelihood_d2(de * de + dn * dn + dz2, rssi);
            best = best.max(ll);
            self.scratch.push(ll);
        }
        if best.is_finite() {
            for (p, ll) in self.particles.iter_mut().zip(&self.scratch) {
                p.w *= (ll - best).exp();
            }
        }
        self.resample_if_needed();
        let (after, spread) = self.estimate();
        // The beacon's offset, learnt from what it reads where the estimate is (the
        // dead-reckoned geometry pins the estimate better than any one reading), within
        // [`OFFSET_MAX_DB`] of the survey's.
        let (de, dn) = (after.0 - beacon_pos.0, after.1 - beacon_pos.1);
        let expected = radio.expected_dbm((de * de + dn * dn + dz2).sqrt());
        // Only while walking: the geometry of a walk tells a beacon's offset from where the
        // wearer is; a still wearer's readings would confirm whatever the estimate says.
        let walking = t_s - self.last_step_s <= LEARN_AFTER_STEP_S;
        if walking && spread < LEARN_SPREAD_M && rssi - radio.sensitivity_dbm > 2.0 * radio.sigma_db
        {
            // The mean residual beyond the survey's offset, over the independent readings so
            // far and [`OFFSET_PRIOR`] more of none (the survey's word weighs that much).
            let (sum, n) = self.offset_sums.entry(beacon).or_default();
            *sum += weight * (rssi + learnt - expected);
            *n += weight;
            let prior = OFFSET_PRIOR.max(beacon_radio.evidence);
            let o = (*sum / (*n + prior)).clamp(-OFFSET_MAX_DB, OFFSET_MAX_DB);
            self.offsets.insert(beacon, o);
        }
        if proximity {
            let pull = (after.0 - before.0).hypot(after.1 - before.1);
            if pull >= FIX_MIN_M {
                self.fixes.push(Fix {
                    t_s,
                    beacon,
                    from: before,
                    to: after,
                });
            }
        }
        self.push_point_at(t_s, false, after);
        (
            spread,
            (after.0 - beacon_pos.0).hypot(after.1 - beacon_pos.1),
        )
    }

    fn resample_if_needed(&mut self) {
        let sum: f64 = self.particles.iter().map(|p| p.w).sum();
        if !(sum.is_finite() && sum > 0.0) {
            // Every particle ruled out (an RSSI no position explains): start the weights over.
            for p in &mut self.particles {
                p.w = 1.0 / PARTICLES as f64;
            }
            return;
        }
        let mut sq = 0.0;
        for p in &mut self.particles {
            p.w /= sum;
            sq += p.w * p.w;
        }
        if 1.0 / sq >= PARTICLES as f64 / 2.0 {
            return;
        }
        let n = self.particles.len();
        let step = 1.0 / n as f64;
        let mut u = self.rng.f64() * step;
        let mut cum = 0.0;
        let mut next = Vec::with_capacity(n);
        for p in &self.particles {
            cum += p.w;
            while u < cum && next.len() < n {
                next.push(Particle { w: step, ..*p });
                u += step;
            }
        }
        while next.len() < n {
            next.push(Particle {
                w: step,
                ..self.particles[n - 1]
            });
        }
        // Regularise: a jitter keeps the cloud from collapsing onto copies of a few
        // particles, which would then stay put whatever the beacons say.
        for p in &mut next {
            let (ne, nn) = normal_pair(&mut self.rng);
            let (nb, ns) = normal_pair(&mut self.rng);
            p.east += JITTER_M * ne;
            p.north += JITTER_M * nn;
            p.bias_deg += JITTER_BIAS_DEG * nb;
            p.scale += JITTER_SCALE * ns;
        }
        self.particles = next;
    }

    /// The latest corrected position.
    #[must_use]
    pub fn position(&self) -> (f64, f64) {
        self.track.last().map_or(self.start, |&(_, e, n)| (e, n))
    }
}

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
    config: super::WearerConfig,
    rotation_deg: f64,
    filter: Fusion,
    radio: RadioModel,
    /// The beacons' offsets fitted at the wearers' starts (dB, and the readings behind), in
    /// force.
    start_offsets: std::sync::Arc<std::collections::BTreeMap<u16, (f64, f64)>>,
    next: usize,
    checkpoints: Vec<Checkpoint>,
}

#[derive(Clone, Debug)]
struct Checkpoint {
    next: usize,
    /// The filter without its track and marks...
    filter: Fusion,
    radio: RadioModel,
    start_offsets: std::sync::Arc<std::collections::BTreeMap<u16, (f64, f64)>>,
    /// ...which are kept as their lengths and the track's last point (later corrections may
    /// move that point).
    track_len: usize,
    track_last: Option<(f64, f64, f64)>,
    marks: usize,
}

/// Inputs between the runner's checkpoints.
const CHECKPOINT_EVERY: usize = 500;

impl Runner {
    /// A runner at the start of the log, with the station's first radio model (a survey's,
    /// or the typical one) in force.
    fn new(config: &super::WearerConfig, st: &super::Station) -> Self {
        Self {
            config: config.clone(),
            rotation_deg: st.rotation_deg,
            filter: Fusion::new(config.start, u64::from(config.id)),
            radio: st.radio_history.first().copied().unwrap_or_default(),
            start_offsets: st.radio_offsets.first().cloned().unwrap_or_default(),
            next: 0,
            checkpoints: Vec::new(),
        }
    }

    /// Back to the newest checkpoint at or before input `n`.
    fn rewind(&mut self, n: usize, st: &super::Station) {
        let k = self.checkpoints.partition_point(|c| c.next <= n);
        if k == 0 {
            *self = Self::new(&self.config, st);
            return;
        }
        self.checkpoints.truncate(k);
        let c = &self.checkpoints[k - 1];
        let (track, fixes) = (
            std::mem::take(&mut self.filter.track),
            std::mem::take(&mut self.filter.fixes),
        );
        self.filter = c.filter.clone();
        self.radio = c.radio;
        self.start_offsets = c.start_offsets.clone();
        self.next = c.next;
        // Keep what was drawn up to the checkpoint, as it was then.
        self.filter.track = track;
        self.filter.track.truncate(c.track_len);
        if let (Some(p), Some(q)) = (self.filter.track.last_mut(), c.track_last) {
            *p = q;
        }
        self.filter.fixes = fixes;
        self.filter.fixes.truncate(c.marks);
    }

    /// Runs up to input `until` (at most the log's end).
    fn run(&mut self, w: &super::WearerState, log: &InputLog, st: &super::Station, until: usize) {
        self.filter.bounds = st.site_bounds;
        while self.next < log.len().min(until) {
            if self.next.is_multiple_of(CHECKPOINT_EVERY) {
                self.checkpoints.push(Checkpoint {
                    next: self.next,
                    filter: self.filter.clone_core(),
                    radio: self.radio,
                    start_offsets: self.start_offsets.clone(),
                    track_len: self.filter.track.len(),
                    track_last: self.filter.track.last().copied(),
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
                    self.filter.observe(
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
                    );
                }
                Some(Input::Radio(k)) => {
                    if let Some(r) = st.radio_history.get(*k as usize) {
                        self.radio = *r;
                    }
                    if let Some(o) = st.radio_offsets.get(*k as usize) {
                        self.start_offsets = o.clone();
                    }
                }
                None => {}
            }
            self.next += 1;
        }
    }

    fn step(&mut self, w: &super::WearerState, st: &super::Station, i: usize) {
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
    before: &super::StepEvent,
    last: &super::StepEvent,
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

/// Inputs run between looks at the clock in a budgeted sync.
const SLICE: usize = 200;

impl FusionCache {
    /// Brings every wearer's filter to the station's state.
    pub fn sync(&mut self, st: &super::Station) {
        self.sync_within(st, None);
    }

    /// Like [`Self::sync`], but stops once `budget` is spent (a GUI frame replaying at
    /// thousands of times real time); the next call goes on where this one stopped, starting
    /// with the wearer after the last one served, so every wearer catches up. Returns whether
    /// every wearer is up to date.
    pub fn sync_within(
        &mut self,
        st: &super::Station,
        budget: Option<std::time::Duration>,
    ) -> bool {
        if !st.fusion_on() {
            self.runners.clear();
            return true;
        }
        let started = std::time::Instant::now();
        let mut done = true;
        let ids: Vec<u16> = st.wearers.keys().copied().collect();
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
                .or_insert_with(|| Runner::new(&w.config, st));
            if r.config != w.config || r.rotation_deg.to_bits() != st.rotation_deg.to_bits() {
                // New settings: the whole corrected track is recomputed, as the raw one is.
                *r = Runner::new(&w.config, st);
            }
            if r.next > log.len() {
                r.rewind(log.len(), st);
            }
            match budget {
                None => r.run(w, log, st, usize::MAX),
                Some(b) => {
                    while r.next < log.len() {
                        if started.elapsed() >= b {
                            done = false;
                            self.turn = (self.turn + k) % n.max(1);
                            break;
                        }
                        r.run(w, log, st, r.next + SLICE);
                    }
                }
            }
            if !done {
                break;
            }
        }
        self.runners.retain(|id, _| st.wearers.contains_key(id));
        done
    }

    /// Whether every wearer's filter has seen all of the station's inputs.
    #[must_use]
    pub fn caught_up(&self, st: &super::Station) -> bool {
        !st.fusion_on()
            || st.wearers.iter().all(|(id, w)| {
                self.runners
                    .get(id)
                    .is_some_and(|r| r.next == w.fusion_inputs.len())
            })
    }

    /// A wearer's filter (its corrected track and marks), once synced.
    #[must_use]
    pub fn get(&self, wearer: u16) -> Option<&Fusion> {
        self.runners.get(&wearer).map(|r| &r.filter)
    }

    /// A fresh cache synced to `st` (for one-off uses: a summary, a report).
    #[must_use]
    pub fn of(st: &super::Station) -> Self {
        let mut c = Self::default();
        c.sync(st);
        c
    }
}
