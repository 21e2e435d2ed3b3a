//! The one table of the ranges a wearer's settings may take: the settings form, the scenario
//! loader, the settings file and the CONFIG encoder all check against it (the decoder does
//! not: an out-of-range CONFIG on the wire still decodes, as `docs/protocol.md` says).

/// A setting's allowed values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    /// The setting, as the form labels it.
    pub name: &'static str,
    /// Its unit ("" for none).
    pub unit: &'static str,
    /// Least value allowed.
    pub min: f64,
    /// Greatest value allowed.
    pub max: f64,
    /// Whole numbers only.
    pub whole: bool,
}

/// Stride, m (protocol.md: 300–1500 mm).
pub const STRIDE_M: Range = Range {
    name: "Stride",
    unit: "m",
    min: 0.3,
    max: 1.5,
    whole: false,
};
/// Step threshold, g² (protocol.md: 1000–4000 mg²).
pub const THRESHOLD_G2: Range = Range {
    name: "Step threshold",
    unit: "g²",
    min: 1.0,
    max: 4.0,
    whole: false,
};
/// Moving-average window, samples.
pub const WINDOW: Range = Range {
    name: "Window",
    unit: "samples",
    min: 1.0,
    max: 50.0,
    whole: true,
};
/// The paper's compensation A, degrees (protocol.md: ±300 tenths of a degree).
pub const COMP_A_DEG: Range = Range {
    name: "Compensation A",
    unit: "°",
    min: -30.0,
    max: 30.0,
    whole: false,
};
/// An activity cut point, counts/min (walking above 0 and below running).
pub const CUT_POINT: Range = Range {
    name: "cut point",
    unit: "counts/min",
    min: 1.0,
    max: 100_000.0,
    whole: true,
};

impl Range {
    /// Whether `v` is allowed.
    #[must_use]
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite() && (self.min..=self.max).contains(&v) && (!self.whole || v.fract() == 0.0)
    }

    /// `v` if allowed, else why not ("Stride: 2 m is outside 0.3–1.5 m").
    pub fn check(&self, v: f64) -> Result<f64, String> {
        if self.contains(v) {
            return Ok(v);
        }
        let whole = if self.whole { "a whole number " } else { "" };
        Err(format!(
            "{}: {v} {} is not {whole}in {}",
            self.name,
            self.unit,
            self.span()
        ))
    }

    /// "0.3–1.5 m", for hints and messages.
    #[must_use]
    pub fn span(&self) -> String {
        format!("{}–{} {}", self.min, self.max, self.unit)
            .trim_end()
            .to_owned()
    }

    /// Whether `v`, in thousandths (or tenths, with `per` = 10) of the unit, is allowed: the
    /// wire's integer fields.
    #[must_use]
    pub fn contains_scaled(&self, v: i64, per: f64) -> bool {
        let lo = (self.min * per).round() as i64;
        let hi = (self.max * per).round() as i64;
        (lo..=hi).contains(&v)
    }
}
