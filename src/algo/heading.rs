//! Compass heading: the paper's compensation (eqs. 5 and 6) and a five-coefficient deviation
//! curve fitted from a calibration swing.
//!
//! All angles are degrees clockwise from magnetic north, in [0, 360).
//!
//! * eq. (5), one compass: φ = θ − A·sin θ (the paper: A = 10.2° leaves ±5.2° of ±12.5°).
//! * eq. (6), two compasses mounted 180° apart: θ̂ = (θ1 + θ2)/2 ± 90°. We compute it as the
//!   circular mean of θ1 and θ2 − 180°, which is the same number wherever the paper's formula is
//!   right and stays right across 0°/360° (where the plain mean of 359° and 181° is not).
//! * Both together: eq. (6), then eq. (5) with the dual A (the paper: 5°, ±4.3° left).
//! * Beyond the paper: the classic compass-adjuster's deviation curve
//!   δ(θ) = A + B·sin θ + C·cos θ + D·sin 2θ + E·cos 2θ, fitted by least squares to pairs of
//!   (reading, true heading) from a calibration swing, corrected as φ = θ − δ(θ). B and C
//!   together carry any phase of the first harmonic, which is what the paper's single A·sin θ
//!   could not (its ±4.3° residual is that phase); D and E take the second harmonic.

/// Wraps an angle into [0, 360).
#[must_use]
pub fn wrap_deg(a: f64) -> f64 {
    let w = a.rem_euclid(360.0);
    if w >= 360.0 { 0.0 } else { w }
}

/// The signed difference a − b, in (−180, 180].
#[must_use]
pub fn diff_deg(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    if d > 180.0 { d - 360.0 } else { d }
}

/// Eq. (5): φ = θ − A·sin θ.
#[must_use]
pub fn compensate(theta_deg: f64, a_deg: f64) -> f64 {
    wrap_deg(theta_deg - a_deg * theta_deg.to_radians().sin())
}

/// Eq. (6) with correct wrap-around: the heading from two compasses, the second turned 180°.
#[must_use]
pub fn dual(theta1_deg: f64, theta2_deg: f64) -> f64 {
    let (s1, c1) = theta1_deg.to_radians().sin_cos();
    let (s2, c2) = (theta2_deg - 180.0).to_radians().sin_cos();
    let (s, c) = (s1 + s2, c1 + c2);
    if s.abs() < 1e-12 && c.abs() < 1e-12 {
        // The two disagree by exactly 180°: no information beyond compass 1.
        return wrap_deg(theta1_deg);
    }
    wrap_deg(s.atan2(c).to_degrees())
}

/// The paper's eq. (6) exactly as printed (for comparison; wrong near 0°/360°).
#[must_use]
pub fn dual_paper(theta1_deg: f64, theta2_deg: f64) -> f64 {
    let mean = f64::midpoint(theta1_deg, theta2_deg);
    wrap_deg(if theta1_deg >= theta2_deg {
        mean + 90.0
    } else {
        mean - 90.0
    })
}

/// The five deviation coefficients, degrees.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Deviation {
    /// Constant (index) error.
    pub a: f64,
    /// sin θ.
    pub b: f64,
    /// cos θ.
    pub c: f64,
    /// sin 2θ.
    pub d: f64,
    /// cos 2θ.
    pub e: f64,
}

impl Deviation {
    /// δ(θ), the error of a reading θ, degrees.
    #[must_use]
    pub fn at(&self, theta_deg: f64) -> f64 {
        let t = theta_deg.to_radians();
        self.a
            + self.b * t.sin()
            + self.c * t.cos()
            + self.d * (2.0 * t).sin()
            + self.e * (2.0 * t).cos()
    }

    /// The corrected heading θ − δ(θ).
    #[must_use]
    pub fn correct(&self, theta_deg: f64) -> f64 {
        wrap_deg(theta_deg - self.at(theta_deg))
    }

    /// The paper's eq. (5) model as a deviation curve: δ = A·sin θ.
    #[must_use]
    pub fn from_paper_a(a_deg: f64) -> Self {
        Self {
            b: a_deg,
            ..Self::default()
        }
    }
}

/// A fit's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    /// The fitted coefficients.
    pub deviation: Deviation,
    /// Largest |error| left after correction, degrees.
    pub residual_max_deg: f64,
    /// RMS error left after correction, degrees.
    pub residual_rms_deg: f64,
    /// Largest |error| of the readings before correction, degrees.
    pub raw_max_deg: f64,
}

/// Why a fit could not be made.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FitError {
    /// Fewer than five pairs.
    #[error("a fit needs at least 5 (reading, true) pairs, got {0}")]
    TooFew(usize),
    /// The readings do not go round the compass well enough to tell the terms apart.
    #[error(
        "the readings do not cover enough of the compass rose to fit five terms; swing through all headings"
    )]
    Degenerate,
}

/// Fits the deviation curve to `(reading, true)` pairs by least squares.
pub fn fit(pairs: &[(f64, f64)]) -> Result<Fit, FitError> {
    if pairs.len() < 5 {
        return Err(FitError::TooFew(pairs.len()));
    }
    let basis = |t: f64| {
        let r = t.to_radians();
        [1.0, r.sin(), r.cos(), (2.0 * r).sin(), (2.0 * r).cos()]
    };
    // Normal equations: (XᵀX) β = Xᵀy.
    let mut m = [[0.0f64; 6]; 5];
    for &(read, truth) in pairs {
        let x = basis(read);
        let y = diff_deg(read, truth);
        for i in 0..5 {
            for j in 0..5 {
                m[i][j] += x[i] * x[j];
            }
            m[i][5] += x[i] * y;
        }
    }
    let beta = solve5(m).ok_or(FitError::Degenerate)?;
    let deviation = Deviation {
        a: beta[0],
        b: beta[1],
        c: beta[2],
        d: beta[3],
        e: beta[4],
    };
    let (mut max, mut ss, mut raw_max) = (0.0f64, 0.0, 0.0f64);
    for &(read, truth) in pairs {
        let r = diff_deg(deviation.correct(read), truth);
        max = max.max(r.abs());
        ss += r * r;
        raw_max = raw_max.max(diff_deg(read, truth).abs());
    }
    Ok(Fit {
        deviation,
        residual_max_deg: max,
        residual_rms_deg: (ss / pairs.len() as f64).sqrt(),
        raw_max_deg: raw_max,
    })
}

/// Gaussian elimination with partial pivoting on an augmented 5×6 matrix.
#[allow(clippy::needless_range_loop)] // row and column indices are the algorithm's own words
fn solve5(mut m: [[f64; 6]; 5]) -> Option<[f64; 5]> {
    let scale = m
        .iter()
        .map(|r| r[..5].iter().fold(0.0f64, |a, v| a.max(v.abs())))
        .fold(0.0, f64::max);
    for col in 0..5 {
        let pivot = (col..5).max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))?;
        if m[pivot][col].abs() <= 1e-9 * scale.max(1.0) {
            return None;
        }
        m.swap(col, pivot);
        for row in 0..5 {
            if row != col {
                let f = m[row][col] / m[col][col];
                for k in col..6 {
                    m[row][k] -= f * m[col][k];
                }
            }
        }
    }
    let mut out = [0.0; 5];
    for (i, o) in out.iter_mut().enumerate() {
        *o = m[i][5] / m[i][i];
    }
    Some(out)
}

/// How a wearer's headings are turned into a compensated heading.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Compensation {
    /// Eq. (5) with this A, degrees.
    PaperA(f64),
    /// A fitted five-coefficient curve.
    Fitted(Deviation),
}

impl Default for Compensation {
    fn default() -> Self {
        Self::PaperA(10.2)
    }
}

/// Compass mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CompassMode {
    /// One compass.
    #[default]
    Single,
    /// Two compasses 180° apart, combined by eq. (6).
    Dual,
}

/// The compensated heading of one reading (`theta2` ignored in single mode, and used only when
/// present in dual mode).
#[must_use]
pub fn heading(
    theta1_deg: f64,
    theta2_deg: Option<f64>,
    mode: CompassMode,
    comp: Compensation,
) -> f64 {
    let raw = match (mode, theta2_deg) {
        (CompassMode::Dual, Some(t2)) => dual(theta1_deg, t2),
        _ => theta1_deg,
    };
    match comp {
        Compensation::PaperA(a) => compensate(raw, a),
        Compensation::Fitted(d) => d.correct(raw),
    }
}
