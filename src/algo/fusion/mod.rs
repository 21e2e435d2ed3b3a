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
//! which every STEP carries. A step through one of the site's walls keeps [`THROUGH_WALL`] of
//! the particle's weight; a step out of the building's outline [`OUTSIDE`], and staying out
//! fades over [`OUTSIDE_STAY_S`]. After the first step the particles diffuse slowly
//! ([`DIFFUSION_M_PER_SQRT_S`]): a still wearer shifts about, and an estimate that cannot move
//! cannot be corrected; before it the wearer is at their known start. A particle that
//! diffuses through a wall or out of the building is weighed as a step that did: a wearer
//! lying in bed by an outer wall does not drift into the garden on the radio's word.
//!
//! **Measurement** (at each beacon relay, [`radio`]): the RSSI's likelihood under the site's
//! log-distance model with the beacon's own offset and height, Student's t about it, given
//! that it was heard at all (near the sensitivity RSSIs are censored, not ranges). Readings of
//! one beacon close together are not independent: each counts for the share of the
//! correlation time since the beacon's previous one ([`CORRELATION_S`] walking,
//! [`STILL_CORRELATION_S`] still). Each beacon's offset is refined while the wearer walks.
//! Resampling is systematic, when the effective sample size falls under half, with a small
//! fixed jitter.
//!
//! **Radio calibration** ([`RadioCalibration`]): a site survey gives the model; without one,
//! RSSIs heard from wearers at their known start positions fit P0, n, σ and each beacon's
//! offset; before there are enough, values measured on real 2.4 GHz recordings.
//!
//! **Marks**: when a relay at proximity strength moves the estimate by [`FIX_MIN_M`] or more,
//! that pull is kept as a [`Fix`], drawn on the map.
//!
//! Pure: no clock, no station; the model feeds it (`model::fusion` runs it as a view over the
//! inputs the station logs).
//! Deterministic: the filter's randomness is seeded from the wearer's id, so a replay or a
//! seek gives the very same corrected track. Measured in `docs/accuracy.md`
//! (`cargo run --release --example drift`, `--example real_radio`).

mod diffuse;
pub mod radio;

pub use radio::{
    BeaconOffsets, BeaconRadio, NU, RadioCalibration, RadioGrid, RadioModel, UNCENSORED_SHARE,
    UNIT_HEIGHT_M, normal_cdf,
};

use crate::algo::track::Position;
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
/// How much weaker a beacon inside hears a unit out of the building's outline (the floor
/// plan's extent, `bounds`) than the indoor model says, dB: the outer wall is in the way. A brick wall takes about 10 dB at
/// 2.4 GHz and concrete or coated glass more, so this is the least to expect (a door left
/// open takes less; the likelihood's heavy tails carry that). Without it a wearer back in a
/// room by the outer wall reads the same as one just outside it, and an estimate left in the
/// garden after a walk there is kept there by the walls alone.
pub const OUTSIDE_WALL_DB: f64 = 10.0;
/// How far past the building's outline a beacon may stand and still be inside it, m: one
/// placed on the outer wall, or a little out as a plan is drawn.
const BEACON_ON_WALL_M: f64 = 0.5;
/// A still wearer's corrected track gets a point at least this often, s.
pub const POINT_EVERY_S: f64 = 60.0;
/// Readings closer together than this are of one message (its relays by the beacons that
/// heard it arrive within milliseconds of each other), s.
const TOGETHER_S: f64 = 0.1;
/// RSSI at or above this distance's expected value is proximity, m.
pub const PROXIMITY_M: f64 = 2.5;

/// Whether (east, north) is within the building's outline `bounds` (min east, min north, max
/// east, max north), or `margin_m` past it; everywhere when there is no outline.
fn within(bounds: Option<[f64; 4]>, east: f64, north: f64, margin_m: f64) -> bool {
    bounds.is_none_or(|[e0, n0, e1, n1]| {
        (e0 - margin_m..=e1 + margin_m).contains(&east)
            && (n0 - margin_m..=n1 + margin_m).contains(&north)
    })
}

/// Two independent standard normal deviates from one draw (the filter needs them in pairs,
/// and half the transcendental work).
fn normal_pair(rng: &mut Rng) -> (f64, f64) {
    // Marsaglia's polar method: a point in the unit disc, no sine or cosine.
    loop {
        let u = 2.0 * rng.f64() - 1.0;
        let v = 2.0 * rng.f64() - 1.0;
        let s = u * u + v * v;
        if s > 0.0 && s < 1.0 {
            let f = (-2.0 * radio::ln(s) / s).sqrt();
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
    /// The estimate before.
    pub from: Position,
    /// And after.
    pub to: Position,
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
    /// When each track point was first added, Unix s (a still wearer's last point is moved
    /// on in place, its time with it, for up to [`POINT_EVERY_S`]).
    pub track_added: Vec<f64>,
    /// The estimate's spread at each track point (the particles' RMS distance from it), m:
    /// how sure the filter was (a room is changed sooner on a sure estimate).
    pub track_spread: Vec<f32>,
    /// Beacon passes that pulled the estimate.
    pub fixes: Vec<Fix>,
    start: Position,
    last_was_step: bool,
    /// When the wearer last stepped, s (never: still at their known start).
    last_step_s: f64,
    /// When the track's last point was added, s.
    point_since_s: f64,
    /// The building's outline (min east, min north, max east, max north), m.
    pub bounds: Option<[f64; 4]>,
    /// The site's walls, if it has them: the particles of a still wearer diffuse, but not
    /// through a wall any more than a step goes through one.
    pub walls: Option<std::sync::Arc<crate::algo::walls::Walls>>,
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
    #[must_use]
    pub fn clone_core(&self) -> Self {
        Self {
            particles: self.particles.clone(),
            rng: self.rng.clone(),
            track: Vec::new(),
            track_added: Vec::new(),
            track_spread: Vec::new(),
            fixes: Vec::new(),
            start: self.start,
            last_was_step: self.last_was_step,
            last_step_s: self.last_step_s,
            point_since_s: self.point_since_s,
            bounds: self.bounds,
            walls: self.walls.clone(),
            diffused_s: self.diffused_s,
            last_heard: self.last_heard.clone(),
            offsets: self.offsets.clone(),
            offset_sums: self.offset_sums.clone(),
            scratch: Vec::new(),
        }
    }

    /// A filter starting at `start` (the wearer's configured start, known to about a metre).
    #[must_use]
    pub fn new(start: Position, seed: u64) -> Self {
        let mut rng = Rng::new(seed ^ 0x5EED_F00D);
        let Position {
            east_m: e,
            north_m: n,
        } = start;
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
            track_added: Vec::new(),
            track_spread: Vec::new(),
            fixes: Vec::new(),
            start,
            last_was_step: false,
            last_step_s: f64::NEG_INFINITY,
            point_since_s: f64::NEG_INFINITY,
            bounds: None,
            walls: None,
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
        let (at, spread) = self.estimate();
        self.push_point_at(t_s, from_step, at, spread);
    }

    /// [`Self::push_point`] with the estimate already computed.
    fn push_point_at(&mut self, t_s: f64, from_step: bool, (e, n): (f64, f64), spread: f64) {
        #[allow(clippy::cast_possible_truncation)]
        let spread = spread as f32;
        // (How old the last point is counts from when it was added, not last moved: a still
        // wearer's track gets a point a minute, so that it says where the estimate was.) A
        // walking wearer's reading is a point of its own: moved in place, the point would be
        // shown from when the walker was not yet there, and the rooms would see one position
        // a step; only the relays of one message, which arrive together, move it.
        let walking = t_s - self.last_step_s <= STILL_AFTER_S;
        match self.track.last_mut() {
            Some(last)
                if !from_step
                    && !self.last_was_step
                    && t_s - self.point_since_s < POINT_EVERY_S
                    && (!walking || t_s - last.0 < TOGETHER_S)
                    && (e - last.1).hypot(n - last.2) < 0.3 =>
            {
                *last = (t_s, e, n);
                if let Some(s) = self.track_spread.last_mut() {
                    *s = spread;
                }
            }
            _ => {
                self.track.push((t_s, e, n));
                self.track_added.push(t_s);
                self.track_spread.push(spread);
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
        walls: Option<&crate::algo::walls::Walls>,
    ) {
        let bounds = self.bounds;
        let inside = |e: f64, n: f64| within(bounds, e, n, 0.0);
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
            let from = Position::new(p.east, p.north);
            let (ne, nn) = normal_pair(rng);
            p.east += len * h.sin() + STEP_POSITION_SD_M * ne;
            p.north += len * h.cos() + STEP_POSITION_SD_M * nn;
            if let Some(w) = walls
                && w.blocked(from, Position::new(p.east, p.north))
            {
                p.w *= THROUGH_WALL;
                hit = true;
            }
            if inside(from.east_m, from.north_m) && !inside(p.east, p.north) {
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

    /// A beacon at `beacon_pos` heard the wearer at `rssi_dbm`.
    ///
    /// Readings of one beacon close together in time are not independent (the fading and a
    /// body in the way change over about the radio's correlation time while the wearer walks,
    /// [`STILL_CORRELATION_S`] while they stand still), so a reading counts for the share of
    /// that time since the beacon's previous one.
    pub fn observe(
        &mut self,
        t_s: f64,
        beacon: u16,
        beacon_pos: (f64, f64),
        rssi_dbm: f64,
        radio: &RadioModel,
        beacon_radio: BeaconRadio,
    ) {
        self.observe_mapped(t_s, beacon, beacon_pos, rssi_dbm, radio, beacon_radio, None);
    }

    /// [`Self::observe`] with the beacon's radio map, when the site's survey has one: at each
    /// particle, what the beacon reads there beyond the model is taken off the reading.
    #[allow(clippy::too_many_arguments)]
    pub fn observe_mapped(
        &mut self,
        t_s: f64,
        beacon: u16,
        beacon_pos: (f64, f64),
        rssi_dbm: f64,
        radio: &RadioModel,
        beacon_radio: BeaconRadio,
        map: Option<&RadioGrid>,
    ) {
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
        self.diffuse(t_s);
        let dz2 = beacon_radio.dz_m * beacon_radio.dz_m;
        let mut best = f64::NEG_INFINITY;
        self.scratch.clear();
        let bounds = self.bounds;
        let inside = |e: f64, n: f64| within(bounds, e, n, 0.0);
        // A beacon on the outline's line, or just past it (mounted on the wall), is inside.
        let beacon_inside = within(bounds, beacon_pos.0, beacon_pos.1, BEACON_ON_WALL_M);
        for p in &self.particles {
            let (de, dn) = (p.east - beacon_pos.0, p.north - beacon_pos.1);
            let mut here = map.map_or(rssi, |m| rssi - m.at(p.east, p.north));
            // The outer wall between the particle and the beacon.
            if inside(p.east, p.north) != beacon_inside {
                here += OUTSIDE_WALL_DB;
            }
            let ll = weight * radio.log_likelihood_d2(de * de + dn * dn + dz2, here);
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
        let expected = radio.expected_dbm((de * de + dn * dn + dz2).sqrt())
            + map.map_or(0.0, |m| m.at(after.0, after.1));
        // Only while walking: the geometry of a walk tells a beacon's offset from where the
        // wearer is; a still wearer's readings would confirm whatever the estimate says.
        let walking = t_s - self.last_step_s <= LEARN_AFTER_STEP_S;
        // Nor outside the building: what the outer wall takes is not known well enough to
        // learn a beacon's offset through it.
        if walking
            && inside(after.0, after.1)
            && spread < LEARN_SPREAD_M
            && rssi - radio.sensitivity_dbm > 2.0 * radio.sigma_db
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
                    from: before.into(),
                    to: after.into(),
                });
            }
        }
        self.push_point_at(t_s, false, after, spread);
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
    pub fn position(&self) -> Position {
        self.track
            .last()
            .map_or(self.start, |&(_, e, n)| Position::new(e, n))
    }

    /// The known start the filter began at, (east, north) m.
    #[must_use]
    pub fn start(&self) -> Position {
        self.start
    }
}
