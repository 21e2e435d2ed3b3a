//! Falls, and the movements that look like them but are not, as the unit at the waist feels
//! them: the specific force on its axes (x forward, y left, z up; +1 g on z upright), before
//! the sensor's noise and range.
//!
//! Each movement is the physics of [`crate::algo::falls`] in reverse: a perturbation (a slip
//! throws the feet forward, a trip pitches the trunk), a drop (the trunk turns from where it
//! was towards where it lands while the body loses weight: the accelerometer reads less than
//! 1 g), an impact (a spike of several g along the landing's up, with a sideways part, then a
//! bounce), and where it ends: lying on the floor, or, for the near-misses, seated, on a bed,
//! or upright again. The numbers are from the fall biomechanics literature: a fall from
//! standing lasts 0.5–0.8 s from losing balance to the impact, the hip hits at 2–3 m/s, the
//! trunk peaks at 3–6 g; sitting down hard reaches 2–3 g with the trunk within 30° of
//! upright; lying down on a bed stays under 2 g. Each draw varies by a body's randomness
//! (impact ±25 %, timing ±15 %).

use serde::{Deserialize, Serialize};

use super::body::Motion;

/// A movement a scenario can schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Move {
    /// Falls forward from standing or walking, onto the front.
    FallForward,
    /// Falls backward, onto the back.
    FallBackward,
    /// Falls sideways, onto the left side.
    FallSideways,
    /// Slips (the feet go forward) and lands on the back.
    Slip,
    /// Trips (the trunk pitches forward) and lands on the front.
    Trip,
    /// Misses the chair while sitting down and lands on the back.
    FallSittingDown,
    /// Loses balance getting up from a chair and lands on the side.
    FallGettingUp,
    /// Slides forward out of a chair onto the floor.
    FallOutOfChair,
    /// Rolls out of bed onto the floor.
    FallOutOfBed,
    /// Faints standing and crumples to the floor.
    Faint,
    /// Sits down hard (not a fall).
    SitDownFast,
    /// Lies down fast on a bed (not a fall).
    LieDownFast,
    /// Jumps and lands upright (not a fall).
    Jump,
    /// Stumbles and recovers, walking on (not a fall).
    Stumble,
    /// Bends to pick something up from the floor and stands up again (not a fall).
    PickUp,
}

/// Upright, seated (leaning back a little), and lying on the back, front and left side.
const UP: [f64; 3] = [0.0, 0.0, 1.0];
const SEATED: [f64; 3] = [0.26, 0.0, 0.97];
const ON_BACK: [f64; 3] = [0.95, 0.05, 0.3];
const ON_FRONT: [f64; 3] = [-0.95, 0.1, 0.3];
const ON_LEFT: [f64; 3] = [0.15, -0.95, 0.25];
const ON_RIGHT: [f64; 3] = [0.2, 0.95, 0.2];

/// How one movement goes.
#[derive(Clone, Copy, Debug)]
struct Shape {
    /// Orientation (gravity on the unit's axes) before, and at the landing.
    from: [f64; 3],
    to: [f64; 3],
    /// The perturbation: how long, and the jolt it adds at its middle, g.
    pre_s: f64,
    jolt: [f64; 3],
    /// The drop: how long, and the least magnitude reached, g.
    drop_s: f64,
    floor_g: f64,
    /// The impact's peak magnitude, g.
    impact_g: f64,
    /// Turning back to `from` after the impact (a recovery), s; 0 stays at `to`.
    back_s: f64,
}

impl Move {
    /// Every movement.
    pub const ALL: [Self; 15] = [
        Self::FallForward,
        Self::FallBackward,
        Self::FallSideways,
        Self::Slip,
        Self::Trip,
        Self::FallSittingDown,
        Self::FallGettingUp,
        Self::FallOutOfChair,
        Self::FallOutOfBed,
        Self::Faint,
        Self::SitDownFast,
        Self::LieDownFast,
        Self::Jump,
        Self::Stumble,
        Self::PickUp,
    ];

    /// Whether it is a fall (the unit should report it).
    #[must_use]
    pub fn is_fall(self) -> bool {
        !matches!(
            self,
            Self::SitDownFast | Self::LieDownFast | Self::Jump | Self::Stumble | Self::PickUp
        )
    }

    fn shape(self) -> Shape {
        let plain = |from, to, drop_s, floor_g, impact_g| Shape {
            from,
            to,
            pre_s: 0.0,
            jolt: [0.0; 3],
            drop_s,
            floor_g,
            impact_g,
            back_s: 0.0,
        };
        match self {
            Self::FallForward => plain(UP, ON_FRONT, 0.6, 0.35, 4.0),
            Self::FallBackward => plain(UP, ON_BACK, 0.55, 0.3, 4.5),
            Self::FallSideways => plain(UP, ON_LEFT, 0.55, 0.35, 3.8),
            Self::Slip => Shape {
                pre_s: 0.25,
                jolt: [0.7, 0.0, 0.2],
                ..plain(UP, ON_BACK, 0.45, 0.3, 5.0)
            },
            Self::Trip => Shape {
                pre_s: 0.2,
                jolt: [-0.6, 0.0, 0.3],
                ..plain(UP, ON_FRONT, 0.5, 0.4, 4.0)
            },
            Self::FallSittingDown => plain(UP, ON_BACK, 0.45, 0.4, 3.0),
            Self::FallGettingUp => Shape {
                pre_s: 0.4,
                jolt: [0.0, 0.0, 0.25],
                ..plain(SEATED, ON_RIGHT, 0.45, 0.45, 3.0)
            },
            Self::FallOutOfChair => plain(SEATED, ON_FRONT, 0.45, 0.45, 3.2),
            Self::FallOutOfBed => plain(ON_BACK, ON_RIGHT, 0.35, 0.1, 3.5),
            Self::Faint => Shape {
                pre_s: 0.6,
                jolt: [0.0, 0.0, -0.1],
                ..plain(UP, [0.6, -0.75, 0.3], 0.7, 0.5, 2.8)
            },
            Self::SitDownFast => plain(UP, SEATED, 0.45, 0.45, 2.6),
            Self::LieDownFast => plain(SEATED, ON_BACK, 0.7, 0.8, 1.7),
            Self::Jump => Shape {
                pre_s: 0.25,
                jolt: [0.0, 0.0, 0.8],
                ..plain(UP, UP, 0.3, 0.05, 4.5)
            },
            Self::Stumble => Shape {
                pre_s: 0.2,
                jolt: [-0.5, 0.1, 0.2],
                back_s: 0.6,
                ..plain(UP, [-0.45, 0.05, 0.89], 0.3, 0.6, 2.3)
            },
            Self::PickUp => Shape {
                back_s: 1.0,
                ..plain(UP, [-0.94, 0.0, 0.34], 1.0, 0.9, 1.2)
            },
        }
    }

    /// What the body does once the movement is over, and its orientation if lying.
    #[must_use]
    pub fn ends(self) -> (Motion, [f64; 3]) {
        match self {
            Self::Stumble => (Motion::Walking, UP),
            Self::Jump | Self::PickUp | Self::SitDownFast => (Motion::Sitting, UP),
            m => (Motion::Lying, crate::algo::unit(m.shape().to)),
        }
    }

    /// How long the movement lasts, to the end of its bounce or recovery, s.
    #[must_use]
    pub fn duration_s(self) -> f64 {
        let s = self.shape();
        s.pre_s + s.drop_s + IMPACT_S + BOUNCE_S + s.back_s
    }

    /// The specific force `u` s into the movement, g, varied by `var` (two numbers in
    /// 0..1 drawn once per movement).
    #[must_use]
    pub fn accel(self, u: f64, var: [f64; 2]) -> [f64; 3] {
        let mut s = self.shape();
        s.impact_g = 1.0 + (s.impact_g - 1.0) * (0.8 + 0.45 * var[0]);
        let k = 0.85 + 0.3 * var[1];
        s.pre_s *= k;
        s.drop_s *= k;
        let from = crate::algo::unit(s.from);
        let to = crate::algo::unit(s.to);
        let t_drop = s.pre_s;
        let t_hit = t_drop + s.drop_s;
        let t_bounce = t_hit + IMPACT_S;
        let t_back = t_bounce + BOUNCE_S;
        let scaled = |v: [f64; 3], m: f64| v.map(|x| x * m);
        if u < t_drop {
            let bump = (std::f64::consts::PI * u / s.pre_s.max(1e-9)).sin();
            return [0, 1, 2].map(|i| from[i] + s.jolt[i] * bump);
        }
        if u < t_hit {
            // Weight lost quickly, the trunk turning smoothly.
            let f = (u - t_drop) / s.drop_s;
            let weight = 1.0 - (1.0 - s.floor_g) * (std::f64::consts::PI * f).sin().powf(0.5);
            let turn = f * f * (3.0 - 2.0 * f);
            return scaled(crate::algo::unit(lerp(from, to, turn)), weight);
        }
        if u < t_bounce {
            // The impact: along the landing's up, a third as much across it.
            let f = (u - t_hit) / IMPACT_S;
            let spike = (std::f64::consts::PI * f).sin();
            let across = crate::algo::unit(cross(to, [0.3, 0.5, 0.8]));
            let up = 1.0 + (s.impact_g - 1.0) * spike;
            let side = 0.33 * (s.impact_g - 1.0) * spike;
            return [0, 1, 2].map(|i| to[i] * up + across[i] * side);
        }
        if u < t_back {
            let f = u - t_bounce;
            let ring = 0.4 * (-f / 0.08).exp() * (std::f64::consts::TAU * 6.0 * f).sin();
            return scaled(to, 1.0 + ring);
        }
        let f = ((u - t_back) / s.back_s.max(1e-9)).min(1.0);
        let turn = f * f * (3.0 - 2.0 * f);
        crate::algo::unit(lerp(to, from, turn))
    }
}

/// The impact's length, s (a hip on a floor: 50–100 ms).
const IMPACT_S: f64 = 0.08;
/// The bounce after it, s.
const BOUNCE_S: f64 = 0.4;

fn lerp(a: [f64; 3], b: [f64; 3], f: f64) -> [f64; 3] {
    [0, 1, 2].map(|i| a[i] * (1.0 - f) + b[i] * f)
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
