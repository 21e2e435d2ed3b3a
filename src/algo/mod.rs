//! The wearer's algorithms, as pure code: no I/O, no clock. Each is a small streaming state
//! machine fed one sample at a time, as the wearer unit runs it, with batch helpers beside it.
//!
//! * [`steps`]: the paper's step detector (eq. 2) and our default, rate-independent one;
//! * [`counts`]: activity counts/min (eq. 1) and the sitting/walking/running classifier;
//! * [`falls`]: a fall (a drop, an impact, a turn, no walking after) from the accelerometer;
//! * [`actigraph`]: ActiGraph-compatible counts per epoch (the open agcounts method);
//! * [`heading`]: compass compensation (eqs. 5 and 6) and the five-coefficient deviation fit;
//! * [`stride`]: stride length and the paper's age-and-sex suggestions;
//! * [`track`]: dead reckoning (eqs. 3 and 4) in the frames of protocol.md §4;
//! * [`resample`]: jittery timestamps onto a fixed rate;
//! * [`fusion`]: the beacon-assisted drift correction (a particle filter) and its radio model;
//! * [`walls`]: a site's walkable cells, which the drift correction keeps its steps to;
//! * [`rooms`]: a site's rooms, and which one a wearer is in (with hysteresis);
//! * [`solve`]: the small linear solver the radio fits use.

pub mod actigraph;
pub mod counts;
pub mod falls;
pub mod fusion;
pub mod heading;
pub mod resample;
pub mod rooms;
pub mod solve;
pub mod steps;
pub mod stride;
pub mod switches;
pub mod track;
pub mod walls;

/// Standard gravity, m/s², for converting m/s² recordings to g.
pub const STANDARD_GRAVITY: f64 = 9.806_65;

/// One accelerometer sample: time in seconds and acceleration (x, y, z) in g, gravity included.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Time, seconds, from any origin.
    pub t_s: f64,
    /// Acceleration, g.
    pub a_g: [f64; 3],
}

/// ax² + ay² + az², g².
#[must_use]
pub fn norm2(a: [f64; 3]) -> f64 {
    a[0] * a[0] + a[1] * a[1] + a[2] * a[2]
}

/// `a` scaled to length 1 (zero stays zero).
#[must_use]
pub fn unit(a: [f64; 3]) -> [f64; 3] {
    let n = norm2(a).sqrt();
    if n > 0.0 { a.map(|x| x / n) } else { a }
}
