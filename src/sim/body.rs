//! What the wearer unit's accelerometer feels: 3-axis acceleration in g for a placement and an
//! activity, as the SMB380 delivers it (±2 g, 10 bits: 3.9 mg steps, clipped).
//!
//! Axes of the unit: x forward, y left, z up (gravity reads +1 g on z when upright).
//!
//! Each step is drawn on its own: its length follows the cadence with a few per cent of
//! jitter, its strength varies from step to step, and left and right steps differ. The shapes
//! follow the paper's Fig. 9–11 and gait biomechanics:
//! * **chest**: one smooth, symmetric vertical bounce per step (±0.45 g walking), small
//!   forward and sideways sway;
//! * **waist**: walking, a heel-strike peak, a mid-stance plateau and a push-off hump of
//!   its own, stronger on the unit's (right) side than on the left (Fig. 10); running, the
//!   bounce with a second harmonic;
//! * **ankle**: a sharp impact of up to 2 g when its own foot lands, the forefoot's slap
//!   0.24 s later, a weaker impact when the other foot lands, and the swing of its own leg in
//!   between;
//! * **running**: faster (2.7 steps/s) and about three times stronger, clipped at ±2 g;
//! * **slow** and **shuffling** walks ([`Gait`]): an elderly resident's 0.5 m/s and a
//!   shuffle's 0.45 m/s, slower and much softer (a third and a sixth of the bounce).
//!
//! Sitting adds breathing, small fidgets and sensor noise; lying turns gravity onto x; a unit
//! taken off lies still on a table.

use crate::rng::Rng;

/// Where the unit is worn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Placement {
    /// On the chest (a neck strap or clip).
    Chest,
    /// On a belt at the right hip.
    Waist,
    /// Strapped above the right ankle.
    Ankle,
}

/// What the wearer is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Motion {
    /// Sitting (or standing) still, with breathing and small fidgets.
    Sitting,
    /// Lying down.
    Lying,
    /// Walking, in place or along a path.
    Walking,
    /// Running, in place or along a path.
    Running,
    /// The unit is off the body, lying still.
    NotWorn,
}

impl Motion {
    /// Steps per second.
    #[must_use]
    pub fn cadence_hz(self) -> f64 {
        match self {
            Self::Walking => 1.8,
            Self::Running => 2.7,
            _ => 0.0,
        }
    }

    /// Whether this motion takes steps.
    #[must_use]
    pub fn is_stepping(self) -> bool {
        matches!(self, Self::Walking | Self::Running)
    }
}

/// How a walker walks: the walking motion's pace and strength.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Gait {
    /// An adult's ordinary walk: 1.8 steps/s of about 0.65 m (1.2 m/s).
    #[default]
    Normal,
    /// An elderly resident's slow walk, about 0.5 m/s: 1.3 steps/s of about 0.4 m. The trunk's
    /// vertical acceleration falls steeply with speed (about with its square at these speeds),
    /// so the bounce is a third of the ordinary walk's (±0.15 g at the chest).
    Slow,
    /// A shuffle, feet barely lifted: 1.5 steps/s of about 0.3 m (0.45 m/s), a bounce a sixth
    /// of the ordinary (±0.08 g at the chest) and heel strikes as soft.
    Shuffle,
}

impl Gait {
    /// Steps per second.
    #[must_use]
    pub fn cadence_hz(self) -> f64 {
        match self {
            Self::Normal => Motion::Walking.cadence_hz(),
            Self::Slow => 1.3,
            Self::Shuffle => 1.5,
        }
    }

    /// A step's length, m.
    #[must_use]
    pub fn step_m(self) -> f64 {
        match self {
            Self::Normal => 0.65,
            Self::Slow => 0.4,
            Self::Shuffle => 0.3,
        }
    }

    /// The vertical bounce against the ordinary walk's.
    #[must_use]
    pub fn bounce(self) -> f64 {
        match self {
            Self::Normal => 1.0,
            Self::Slow => 0.35,
            Self::Shuffle => 0.18,
        }
    }
}

/// One step's own parameters.
#[derive(Clone, Copy, Debug)]
struct StepShape {
    start_s: f64,
    duration_s: f64,
    /// Vertical bounce, g.
    strength: f64,
    /// Waist walking: the push-off hump; waist running: the second harmonic's weight; ankle
    /// walking: the forefoot slap, g.
    hump: f64,
    /// Whether the right foot (the unit's side) lands at this step's start.
    right: bool,
    /// Waist walking: the mean of [`waist_walk`] over the step, removed so that it averages 0.
    offset: f64,
    /// The part of the bounce's cycle the step covers: all of it in a walk; three quarters
    /// for the last step before standing still (its heel strike, then back to rest, without
    /// the next step's strike). Chest only.
    cycle: f64,
}

/// How a walk whose step times are given paces its steps ([`Body::set_pace`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pace {
    /// The length of the steps begun from now on, s.
    pub step_s: f64,
    /// The walker stands still after it.
    pub to_rest: bool,
}

/// Keypoints (phase, value) of a waist walking step.
///
/// The heel strike's peak, a mid-stance plateau, the push-off hump (of height `push`), then the
/// long low of the swing. Measured from 1 g and in units of the step's bounce; the mean is
/// removed afterwards ([`waist_mean`]), which lifts the plateau to about +0.06 bounce: above the
/// signal's mean, so a detector with hysteresis sees one step, yet low enough between the two
/// peaks that a fixed threshold on a 0.2 s average is often crossed twice (the paper's waist
/// overcount, Table 1).
fn waist_keys(push: f64) -> [(f64, f64); 7] {
    [
        (0.0, -0.6),
        (0.10, 1.0),
        (0.30, 0.0),
        (0.55, push),
        (0.75, -0.95),
        (0.9, -0.95),
        (1.0, -0.6),
    ]
}

/// A waist walking step's vertical shape at phase `u` (0..1), before its mean is removed.
fn waist_walk(u: f64, push: f64) -> f64 {
    let keys = waist_keys(push);
    for w in keys.windows(2) {
        let ((u0, v0), (u1, v1)) = (w[0], w[1]);
        if u <= u1 {
            let x = ((u - u0) / (u1 - u0)).clamp(0.0, 1.0);
            let c = 0.5 - 0.5 * (std::f64::consts::PI * x).cos();
            return v0 + (v1 - v0) * c;
        }
    }
    keys[keys.len() - 1].1
}

/// The mean of [`waist_walk`] over a step.
fn waist_mean(push: f64) -> f64 {
    const N: u32 = 200;
    (0..N)
        .map(|i| waist_walk((f64::from(i) + 0.5) / f64::from(N), push))
        .sum::<f64>()
        / f64::from(N)
}

/// The SMB380 at ±2 g: 10-bit two's complement, 256 LSB/g.
#[must_use]
pub fn quantise(a_g: f64) -> f64 {
    (a_g.clamp(-2.0, 2.0 - 1.0 / 256.0) * 256.0).round() / 256.0
}

/// The unit's high-g accelerometer (the fall detector's, as the ADXL345 of waist-worn fall
/// units: ±16 g, 13 bits, 3.9 mg steps).
#[must_use]
pub fn quantise_high_g(a_g: f64) -> f64 {
    (a_g.clamp(-16.0, 16.0 - 1.0 / 256.0) * 256.0).round() / 256.0
}

/// A body and its unit, sampled in time order.
#[derive(Clone, Debug)]
pub struct Body {
    placement: Placement,
    rng: Rng,
    motion: Motion,
    step: Option<StepShape>,
    right_next: bool,
    /// Steps begun (the truth).
    steps: u64,
    fidget: [f64; 3],
    fidget_until_s: f64,
    /// The length of the steps begun from now on, s, when a recorded walk sets the pace
    /// (else the motion's cadence with a few per cent of jitter).
    pace: Option<Pace>,
    /// How the walking motion walks.
    gait: Gait,
    /// A fall or near-miss under way: when it began, what it is, its two random draws.
    moving: Option<(f64, crate::sim::moves::Move, [f64; 2])>,
    /// Gravity on the unit's axes while lying (on the back unless a fall landed otherwise).
    lying_g: [f64; 3],
    /// The latest sample as the high-g accelerometer read it.
    high_g: [f64; 3],
}

/// Waist running: weight of the second harmonic, 0..1.
const WAIST_HUMP: f64 = 0.3;
/// Waist walking: height of the push-off hump (mean, standard deviation) in units of the
/// bounce, for right (the unit's side) and left steps.
const WAIST_PUSH_RIGHT: (f64, f64) = (0.6, 0.2);
const WAIST_PUSH_LEFT: (f64, f64) = (0.4, 0.15);
/// Ankle walking: the forefoot's slap after its own heel strike, s, and its height, g (mean,
/// standard deviation).
const ANKLE_SLAP_S: f64 = 0.24;
const ANKLE_SLAP_G: (f64, f64) = (0.4, 0.2);
/// Waist: bounce of right (the unit's side) and left steps relative to the chest's.
const WAIST_RIGHT: f64 = 1.15;
const WAIST_LEFT: f64 = 0.85;

/// Vertical bounce of a running step, g.
const RUN_BOUNCE_G: f64 = 1.5;

/// Vertical bounce of a walking step, g.
const WALK_BOUNCE_G: f64 = 0.44;

/// Sensor noise per axis, g (SMB380 at 25 Hz bandwidth is about 2 mg; mounting adds some).
const NOISE_G: f64 = 0.004;

impl Body {
    /// A body with a unit at `placement`, its randomness from `seed`.
    #[must_use]
    pub fn new(placement: Placement, seed: u64) -> Self {
        Self {
            placement,
            rng: Rng::new(seed),
            motion: Motion::Sitting,
            step: None,
            right_next: true,
            steps: 0,
            fidget: [0.0; 3],
            fidget_until_s: 0.0,
            pace: None,
            gait: Gait::Normal,
            moving: None,
            lying_g: [1.0, 0.0, 0.0],
            high_g: [0.0, 0.0, 1.0],
        }
    }

    /// Starts a fall or a near-miss at `t_s`: the samples follow it for its duration, then
    /// the body is in the motion it ends in (lying where it landed, seated, upright).
    pub fn start_move(&mut self, t_s: f64, m: crate::sim::moves::Move) {
        let var = [self.rng.f64(), self.rng.f64()];
        self.moving = Some((t_s, m, var));
        let (motion, lying) = m.ends();
        self.set_motion(motion);
        if motion == Motion::Lying {
            self.lying_g = lying;
        }
    }

    /// Whether a fall or near-miss is under way at `t_s`.
    #[must_use]
    pub fn in_move(&self, t_s: f64) -> bool {
        self.moving
            .is_some_and(|(t0, m, _)| t_s < t0 + m.duration_s())
    }

    /// The latest sample as the unit's high-g accelerometer read it (the fall detector's;
    /// the ±2 g one clips an impact).
    #[must_use]
    pub fn high_g(&self) -> [f64; 3] {
        self.high_g
    }

    /// Sets how the walking motion walks from the next step on.
    pub fn set_gait(&mut self, gait: Gait) {
        self.gait = gait;
    }

    /// Steps begun so far (ground truth).
    #[must_use]
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Changes what the wearer does from now on.
    pub fn set_motion(&mut self, motion: Motion) {
        if motion != self.motion {
            self.motion = motion;
            self.step = None;
            if motion != Motion::Lying {
                self.lying_g = [1.0, 0.0, 0.0];
            }
        }
    }

    /// Sets how the steps begun from now on are paced (`None`: the motion's own cadence): a
    /// walk whose step times are given, such as one along a recorded path.
    pub fn set_pace(&mut self, pace: Option<Pace>) {
        self.pace = pace.filter(|p| p.step_s.is_finite() && p.step_s > 0.0);
    }

    /// What the wearer does.
    #[must_use]
    pub fn motion(&self) -> Motion {
        self.motion
    }

    /// The acceleration at time `t_s` (call with increasing times), quantised as the unit
    /// reads it. Returns it and whether a step began since the last call.
    pub fn sample(&mut self, t_s: f64) -> ([f64; 3], bool) {
        if let Some((t0, m, var)) = self.moving {
            if t_s < t0 + m.duration_s() {
                let a = m.accel(t_s - t0, var);
                return (self.read(a, NOISE_G), false);
            }
            self.moving = None;
        }
        let mut began = false;
        let mut a = match self.motion {
            Motion::NotWorn | Motion::Sitting => [0.0, 0.0, 1.0],
            Motion::Lying => self.lying_g,
            Motion::Walking | Motion::Running => {
                began = self.advance_step(t_s);
                self.gait(t_s)
            }
        };
        if matches!(self.motion, Motion::Sitting | Motion::Lying) {
            self.add_rest_motion(t_s, &mut a);
        }
        let noise = if self.motion == Motion::NotWorn {
            NOISE_G * 0.5
        } else {
            NOISE_G
        };
        (self.read(a, noise), began)
    }

    /// The true specific force `a` as both accelerometers read it, with `noise`; the ±2 g
    /// reading returned, the high-g one kept for [`Self::high_g`].
    fn read(&mut self, a: [f64; 3], noise: f64) -> [f64; 3] {
        let felt = a.map(|v| v + noise * self.rng.normal());
        self.high_g = felt.map(quantise_high_g);
        felt.map(quantise)
    }

    fn advance_step(&mut self, t_s: f64) -> bool {
        let due = self.step.is_none_or(|s| t_s >= s.start_s + s.duration_s);
        if !due {
            return false;
        }
        let start = self.step.map_or(t_s, |s| s.start_s + s.duration_s);
        let running = self.motion == Motion::Running;
        let (cadence, bounce) = if running {
            (self.motion.cadence_hz(), RUN_BOUNCE_G)
        } else {
            (self.gait.cadence_hz(), WALK_BOUNCE_G * self.gait.bounce())
        };
        let period = 1.0 / cadence;
        let right = self.right_next;
        let hump = match (self.motion, self.placement) {
            (Motion::Walking, Placement::Ankle) => {
                (ANKLE_SLAP_G.0 + ANKLE_SLAP_G.1 * self.rng.normal()).max(0.0)
            }
            (Motion::Walking, Placement::Waist) => {
                let (mean, sd) = if right {
                    WAIST_PUSH_RIGHT
                } else {
                    WAIST_PUSH_LEFT
                };
                mean + sd * self.rng.normal()
            }
            _ => WAIST_HUMP * (1.0 + 0.3 * self.rng.normal()).clamp(0.3, 1.7),
        };
        self.right_next = !right;
        self.step = Some(StepShape {
            start_s: start,
            duration_s: self.pace.map_or_else(
                || period * (1.0 + 0.03 * self.rng.normal()).clamp(0.85, 1.15),
                |p| p.step_s,
            ),
            strength: bounce * (1.0 + 0.08 * self.rng.normal()).clamp(0.7, 1.3),
            hump,
            right,
            offset: waist_mean(hump),
            cycle: match self.pace {
                Some(p) if p.to_rest && self.placement == Placement::Chest => 0.75,
                _ => 1.0,
            },
        });
        self.steps += 1;
        true
    }

    /// Acceleration during a step (before noise).
    fn gait(&self, t_s: f64) -> [f64; 3] {
        let Some(s) = self.step else {
            return [0.0, 0.0, 1.0];
        };
        let u = s.cycle * ((t_s - s.start_s) / s.duration_s).clamp(0.0, 1.0);
        let tau = std::f64::consts::TAU;
        let side = if s.right { 1.0 } else { -1.0 };
        let bounce = s.strength * (tau * u).cos();
        let sway = 0.35 * s.strength * side * (std::f64::consts::PI * u).sin();
        let surge = 0.3 * s.strength * (tau * u + 1.2).sin();
        match self.placement {
            Placement::Chest => [surge, 0.5 * sway, 1.0 + bounce],
            Placement::Waist => {
                // The unit sits on the right hip: right steps load it harder than left ones
                // (Fig. 10), and loading and push-off put a second hump on each bounce.
                let st = s.strength * if s.right { WAIST_RIGHT } else { WAIST_LEFT };
                let v = if self.motion == Motion::Walking {
                    st * (waist_walk(u, s.hump) - s.offset)
                } else {
                    let k = s.hump;
                    st * ((1.0 - k) * (tau * u).cos() + k * (2.0 * tau * u).cos())
                };
                [surge, sway, 1.0 + v]
            }
            Placement::Ankle => {
                let dt = (t_s - s.start_s) - 0.03;
                let own = if s.right { 1.0 } else { 0.3 };
                let sharp = if self.motion == Motion::Running {
                    2.2
                } else {
                    1.3
                };
                let impact = own
                    * sharp
                    * (s.strength / WALK_BOUNCE_G).min(1.6)
                    * (-dt * dt / (2.0 * 0.03 * 0.03)).exp();
                // The own leg swings forward during the other foot's step.
                let swing = if s.right {
                    0.0
                } else {
                    0.6 * s.strength / WALK_BOUNCE_G * (tau * u).sin().max(0.0)
                };
                // The forefoot slaps down after the heel.
                let slap = if s.right && self.motion == Motion::Walking {
                    let ds = dt - ANKLE_SLAP_S;
                    s.hump * (-ds * ds / (2.0 * 0.03 * 0.03)).exp()
                } else {
                    0.0
                };
                [
                    surge + swing,
                    0.3 * sway,
                    1.0 + 0.5 * bounce + impact + slap,
                ]
            }
        }
    }

    /// Breathing, posture shifts and fidgets while sitting or lying.
    fn add_rest_motion(&mut self, t_s: f64, a: &mut [f64; 3]) {
        let breath = 0.006 * (std::f64::consts::TAU * 0.25 * t_s).sin();
        a[0] += breath;
        if t_s >= self.fidget_until_s {
            // A new small movement every few seconds: a hand, a shift on the chair.
            let scale = if self.motion == Motion::Lying {
                0.012
            } else {
                0.03
            };
            // A random direction, a strength within ±20 % of the scale.
            let d = [self.rng.normal(), self.rng.normal(), self.rng.normal()];
            let norm = crate::algo::norm2(d).sqrt().max(1e-9);
            let k = scale * (0.8 + 0.4 * self.rng.f64()) / norm;
            self.fidget = [k * d[0], k * d[1], k * d[2]];
            self.fidget_until_s = t_s + 0.5 + 3.0 * self.rng.f64();
        }
        let wobble = (std::f64::consts::TAU * 1.3 * t_s).sin();
        for (v, f) in a.iter_mut().zip(self.fidget) {
            *v += f * wobble;
        }
    }
}

impl Body {
    /// Samples `seconds` of this body at `rate_hz`, from `from_s`, into `out`; returns the time
    /// after the last sample.
    pub fn record(
        &mut self,
        from_s: f64,
        seconds: f64,
        rate_hz: f64,
        out: &mut Vec<crate::algo::Sample>,
    ) -> f64 {
        let n = (seconds * rate_hz).round() as usize;
        for i in 0..n {
            let t = from_s + i as f64 / rate_hz;
            out.push(crate::algo::Sample {
                t_s: t,
                a_g: self.sample(t).0,
            });
        }
        from_s + n as f64 / rate_hz
    }
}

/// A counted walk as the unit samples it (the paper's test walks): 3 s still, `steps` steps,
/// 0.4 s to finish the last, 3 s still.
#[must_use]
pub fn counted_walk(
    placement: Placement,
    seed: u64,
    steps: u64,
    rate_hz: f64,
) -> Vec<crate::algo::Sample> {
    counted_walk_with(placement, seed, steps, rate_hz, Gait::Normal)
}

/// [`counted_walk`] in a gait.
#[must_use]
pub fn counted_walk_with(
    placement: Placement,
    seed: u64,
    steps: u64,
    rate_hz: f64,
    gait: Gait,
) -> Vec<crate::algo::Sample> {
    let mut body = Body::new(placement, seed);
    body.set_gait(gait);
    let mut s = Vec::new();
    let mut t = body.record(0.0, 3.0, rate_hz, &mut s);
    body.set_motion(Motion::Walking);
    while body.steps() < steps {
        t = body.record(t, 0.02, rate_hz, &mut s);
    }
    t = body.record(t, 0.4, rate_hz, &mut s);
    body.set_motion(Motion::Sitting);
    body.record(t, 3.0, rate_hz, &mut s);
    s
}
