//! Stride length (eq. 3: distance = steps × stride) and the paper's suggestions by age and sex.

/// The paper's measured mean stride, m.
pub const DEFAULT_STRIDE_M: f64 = 0.714;

/// Sex, for the stride suggestion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Sex {
    /// Men: the paper's figures.
    Male,
    /// Women: 10–15 cm shorter at each age (we use the middle, 12.5 cm).
    Female,
}

/// The paper's typical stride for an age and sex, m: men 74.5 cm up to the mid-30s, 71.2 cm in
/// the 40s, 67.8 cm in the 50s, 63 cm in the 60s (and after); between the decades we
/// interpolate linearly, so a 37-year-old gets a value between 74.5 and 71.2. Women: 12.5 cm
/// less, the middle of the paper's 10–15 cm.
#[must_use]
pub fn suggested_stride_m(age_years: u32, sex: Sex) -> f64 {
    // (age, stride cm) anchors at the middle of each band.
    const ANCHORS: [(f64, f64); 4] = [(35.0, 74.5), (45.0, 71.2), (55.0, 67.8), (65.0, 63.0)];
    let age = f64::from(age_years);
    let cm = if age <= ANCHORS[0].0 {
        ANCHORS[0].1
    } else if age >= ANCHORS[3].0 {
        ANCHORS[3].1
    } else {
        let i = ANCHORS.windows(2).position(|w| age <= w[1].0).unwrap_or(2);
        let (a0, s0) = ANCHORS[i];
        let (a1, s1) = ANCHORS[i + 1];
        s0 + (s1 - s0) * (age - a0) / (a1 - a0)
    };
    let cm = match sex {
        Sex::Male => cm,
        Sex::Female => cm - 12.5,
    };
    cm / 100.0
}

/// Distance for a number of steps, m (eq. 3).
#[must_use]
pub fn distance_m(steps: u64, stride_m: f64) -> f64 {
    steps as f64 * stride_m
}
