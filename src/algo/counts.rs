//! Activity counts per minute (eq. 1) and the activity level of a minute.
//!
//! The paper writes counts/min = ∫₆₀ₛ (|ax| + |ay| + |az|) dt − 1, "the −1 removing gravity",
//! without units, rate or scale. Taken literally, the −1 would leave posture in the counts
//! (a unit lying tilted reads |ax| + |ay| + |az| of up to √3 g at rest). Our exact reading:
//!
//! * **gravity is removed per axis**: each axis minus its own slow mean (first-order low-pass,
//!   time constant [`GRAVITY_TAU_S`] = 2 s), which is what the −1 intends for any posture;
//! * **the integral** of |ax − gx| + |ay − gy| + |az − gz| over the minute, in g·s, is summed
//!   sample by sample (Σ |…| · Δt), so the result does not depend on the sample rate;
//! * **the scale** is [`COUNTS_PER_G_S`] = 27 counts per g·s. With it a waist unit gives
//!   about 50 counts/min sitting at a computer (0.03 g of mean absolute dynamic acceleration
//!   over the three axes), 650 walking in place (0.4 g) and 2100 running in place (1.3 g), the
//!   paper's figures, which are also what people's waist accelerations are in those activities.
//!
//! Minutes are device minutes: minute k covers device time [60·k, 60·(k + 1)) s.
//!
//! Levels follow from those figures: the cut points are the geometric means of neighbouring
//! figures, 180 (between 50 and 650) and 1170 (between 650 and 2100) counts/min, per wearer
//! configurable.

/// Time constant of the per-axis gravity estimate, s.
pub const GRAVITY_TAU_S: f64 = 2.0;
/// Counts per g·s of integrated absolute dynamic acceleration.
pub const COUNTS_PER_G_S: f64 = 27.0;

/// Streaming counts: feed samples with their time; whole minutes come out.
#[derive(Clone, Debug, Default)]
pub struct CountsMeter {
    gravity: Option<[f64; 3]>,
    last_t_s: Option<f64>,
    minute: Option<u64>,
    integral_g_s: f64,
}

/// One finished minute.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MinuteCounts {
    /// Minute index from time 0.
    pub minute: u64,
    /// Counts in that minute.
    pub counts: u32,
}

impl CountsMeter {
    /// A meter starting at time 0.
    #[must_use]
    pub fn new() -> Self {
        Self::default()
    }

    /// Feeds one sample (time s, acceleration g). Returns the minute that ended before it, if
    /// one did (minutes with no samples at all are not reported).
    pub fn push(&mut self, t_s: f64, a_g: [f64; 3]) -> Option<MinuteCounts> {
        let minute = (t_s.max(0.0) / 60.0).floor() as u64;
        let mut done = None;
        if let Some(m) = self.minute
            && minute != m
        {
            done = Some(MinuteCounts {
                minute: m,
                counts: to_counts(self.integral_g_s),
            });
            self.integral_g_s = 0.0;
        }
        self.minute = Some(minute);
        let dt = match self.last_t_s {
            Some(p) if t_s > p => (t_s - p).min(1.0),
            _ => 0.0,
        };
        self.last_t_s = Some(t_s);
        let g = self.gravity.get_or_insert(a_g);
        let k = dt / (GRAVITY_TAU_S + dt);
        let mut sum = 0.0;
        for (gi, ai) in g.iter_mut().zip(a_g) {
            *gi += k * (ai - *gi);
            sum += (ai - *gi).abs();
        }
        self.integral_g_s += sum * dt;
        done
    }

    /// The minute under way, as counted so far.
    #[must_use]
    pub fn partial(&self) -> Option<MinuteCounts> {
        self.minute.map(|m| MinuteCounts {
            minute: m,
            counts: to_counts(self.integral_g_s),
        })
    }
}

fn to_counts(integral_g_s: f64) -> u32 {
    (integral_g_s * COUNTS_PER_G_S)
        .round()
        .clamp(0.0, f64::from(u32::MAX)) as u32
}

/// Counts of every minute of a recording (the last, partial minute included).
#[must_use]
pub fn minute_counts(samples: &[super::Sample]) -> Vec<MinuteCounts> {
    let mut m = CountsMeter::new();
    let mut out: Vec<MinuteCounts> = samples
        .iter()
        .filter_map(|s| m.push(s.t_s, s.a_g))
        .collect();
    out.extend(m.partial());
    out
}

/// How active a minute was.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Level {
    /// Sitting, lying, standing still.
    Sitting,
    /// Walking.
    Walking,
    /// Running.
    Running,
}

impl Level {
    /// All levels, least active first.
    pub const ALL: [Self; 3] = [Self::Sitting, Self::Walking, Self::Running];

    /// The name shown and written.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Sitting => "sitting",
            Self::Walking => "walking",
            Self::Running => "running",
        }
    }

    /// The word shown to a caregiver: a minute under the walking cut is someone sitting,
    /// lying or standing still, which the counts cannot tell apart ("resting"; files and
    /// messages keep [`Self::name`]).
    #[must_use]
    pub fn shown(self) -> &'static str {
        match self {
            Self::Sitting => "resting",
            other => other.name(),
        }
    }
}

/// Per-wearer cut points, counts/min.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CutPoints {
    /// At or above: walking.
    pub walking: u32,
    /// At or above: running.
    pub running: u32,
}

impl Default for CutPoints {
    fn default() -> Self {
        Self {
            walking: 180,
            running: 1170,
        }
    }
}

impl CutPoints {
    /// The level of a minute with `counts` counts.
    #[must_use]
    pub fn level(&self, counts: u32) -> Level {
        if counts >= self.running {
            Level::Running
        } else if counts >= self.walking {
            Level::Walking
        } else {
            Level::Sitting
        }
    }

    /// Whether the cut points are usable (walking below running, both positive).
    #[must_use]
    pub fn is_valid(&self) -> bool {
        0 < self.walking && self.walking < self.running
    }
}
