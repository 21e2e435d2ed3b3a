//! Dead reckoning (eqs. 3 and 4), step by step, in the frames of protocol.md §4: a step of
//! length K at compensated heading φ moves the wearer north by K·cos φ and east by K·sin φ.
//! The site map is drawn east right and north up after the site's rotation: a map whose up
//! points `rotation_deg` clockwise from magnetic north sees a heading φ as φ − rotation.

/// A position, metres.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Position {
    /// East, m.
    pub east_m: f64,
    /// North, m.
    pub north_m: f64,
}

impl Position {
    /// A position (east, north), m.
    #[must_use]
    pub const fn new(east_m: f64, north_m: f64) -> Self {
        Self { east_m, north_m }
    }

    /// The distance to `other`, m.
    #[must_use]
    pub fn distance(self, other: Self) -> f64 {
        (self.east_m - other.east_m).hypot(self.north_m - other.north_m)
    }
}

impl From<(f64, f64)> for Position {
    fn from((east_m, north_m): (f64, f64)) -> Self {
        Self { east_m, north_m }
    }
}

/// A dead-reckoning integrator.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeadReckoner {
    /// Current position, on the map.
    pub position: Position,
    /// Map rotation, degrees clockwise from magnetic north to the map's up.
    pub rotation_deg: f64,
}

impl DeadReckoner {
    /// Starts at `start` on a map rotated by `rotation_deg`.
    #[must_use]
    pub fn new(start: Position, rotation_deg: f64) -> Self {
        Self {
            position: start,
            rotation_deg,
        }
    }

    /// One step of `stride_m` at compensated magnetic heading `heading_deg`; returns the new
    /// position.
    pub fn step(&mut self, stride_m: f64, heading_deg: f64) -> Position {
        let (s, c) = (heading_deg - self.rotation_deg).to_radians().sin_cos();
        self.position.north_m += stride_m * c;
        self.position.east_m += stride_m * s;
        self.position
    }
}
