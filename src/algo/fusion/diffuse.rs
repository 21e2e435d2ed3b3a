//! The filter's start from an unsure guess, and its diffusion between steps.

use super::{
    DIFFUSE_EVERY_S, DIFFUSION_M_PER_SQRT_S, Fusion, OUTSIDE, OUTSIDE_STAY_S, THROUGH_WALL,
    normal_pair, within,
};
use crate::algo::track::Position;

impl Fusion {
    /// A filter starting near `start`, known only to `spread_m` (a day's dead-reckoned end):
    /// the particles spread that wide, and free to diffuse from the first reading (the
    /// wearer is not held at a known start). A guess outside the building's outline
    /// (`bounds`: dead reckoning that ran away) says nothing: the particles then cover the
    /// building, where the beacons that hear the wearer are.
    #[must_use]
    pub fn unsure(start: Position, spread_m: f64, seed: u64, bounds: Option<[f64; 4]>) -> Self {
        let mut f = Self::new(start, seed);
        let inside = within(bounds, start.east_m, start.north_m, 0.0);
        for p in &mut f.particles {
            if let Some([e0, n0, e1, n1]) = bounds.filter(|_| !inside) {
                p.east = e0 + (e1 - e0) * f.rng.f64();
                p.north = n0 + (n1 - n0) * f.rng.f64();
            } else {
                let (ne, nn) = normal_pair(&mut f.rng);
                p.east = start.east_m + spread_m * ne;
                p.north = start.north_m + spread_m * nn;
            }
        }
        f.last_step_s = 0.0;
        f
    }

    /// Between steps a wearer still shifts about a little, and the estimate must stay open
    /// to being wrong: the particles diffuse with time (applied at most every
    /// [`DIFFUSE_EVERY_S`]: the same spread, a fraction of the work; not before the first
    /// step, when the wearer is still at their known start). A still wearer does not go
    /// through walls: a particle that diffused through one, or out of the building, is as
    /// unlikely as a step that did; and a wearer seldom stays out of the building for long:
    /// over the time diffused, a particle outside keeps exp(−dt / [`OUTSIDE_STAY_S`]).
    pub(super) fn diffuse(&mut self, t_s: f64) {
        let dt = (t_s - self.diffused_s).clamp(0.0, 600.0);
        if dt < DIFFUSE_EVERY_S || !self.last_step_s.is_finite() {
            return;
        }
        self.diffused_s = t_s;
        let sd = DIFFUSION_M_PER_SQRT_S * dt.sqrt();
        let stay = (-dt / OUTSIDE_STAY_S).exp();
        let bounds = self.bounds;
        let walls = self.walls.as_deref();
        let inside = |e: f64, n: f64| within(bounds, e, n, 0.0);
        for p in &mut self.particles {
            let (ne, nn) = normal_pair(&mut self.rng);
            let from = Position::new(p.east, p.north);
            p.east += sd * ne;
            p.north += sd * nn;
            if walls.is_some_and(|w| w.blocked(from, Position::new(p.east, p.north))) {
                p.w *= THROUGH_WALL;
            }
            if !inside(p.east, p.north) {
                p.w *= if inside(from.east_m, from.north_m) {
                    OUTSIDE
                } else {
                    stay
                };
            }
        }
    }
}
