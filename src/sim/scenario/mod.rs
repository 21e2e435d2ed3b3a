//! Scenarios in RON (`assets/scenarios/*.ron`): the site and its beacons, the wearers and
//! their day, the radio, the duration and the seed. Read raw, then validated into the same
//! types with every problem named.
//!
//! ```ron
//! Scenario(
//!     name: "square-walk",
//!     duration_s: 150.0,
//!     seed: 1,
//!     site: Site(rotation_deg: 0.0, beacons: [
//!         Beacon(id: 101, name: "Hall", address: 0x0013A20040A10101, east_m: 0.0, north_m: 0.0),
//!     ]),
//!     wearers: [Wearer(id: 1, name: "Mr Park", address: 0x0013A20040B20001,
//!         placement: waist, start: (0.0, 0.0),
//!         schedule: [Sit(s: 10.0), Walk(path: [(0.0, 10.0), (10.0, 10.0)], laps: 2)])],
//! )
//! ```

use serde::{Deserialize, Serialize};

use crate::algo::stride::DEFAULT_STRIDE_M;
use crate::protocol::pns::Config;
use crate::sim::body::Placement;

pub use crate::site::{Beacon, FloorPlan, Site};

mod checks;
pub mod days;
mod station;

pub use station::station_for;

/// A whole simulated network and its day.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// The file format's version ([`VERSION`]); a file of a newer one is refused by name.
    #[serde(default = "version_one")]
    pub version: u32,
    /// Short name, used for files.
    pub name: String,
    /// Simulated time, s.
    pub duration_s: f64,
    /// Seed of every random choice.
    #[serde(default)]
    pub seed: u64,
    /// Wall-clock start, Unix seconds (so logs and replays show real dates).
    #[serde(default = "default_start")]
    pub start_unix_s: i64,
    /// Accelerometer sample rate of every unit, Hz.
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    /// XBee API mode of the station node (1 or 2).
    #[serde(default = "default_api_mode")]
    pub api_mode: u8,
    /// The station node's own settings (its AT parameters).
    #[serde(default)]
    pub node: crate::sim::node::NodeSpec,
    /// The site.
    pub site: Site,
    /// The radio.
    #[serde(default)]
    pub radio: Radio,
    /// The wearers.
    pub wearers: Vec<Wearer>,
    /// Many days ([`days`]): each wearer's `schedule` is one day, repeated `count` times with
    /// day-to-day variation and scripted changes. Expanded into the plain schedules when the
    /// file is read ([`Self::from_ron`]) and kept here for what reads the plan; never written
    /// back (a scenario written out is its expanded plain schedule).
    #[serde(default, skip_serializing)]
    pub days: Option<days::Days>,
    /// What could not be used when the file was read, each in words (a survey file that
    /// is not there): the rest of the site is.
    #[serde(skip)]
    pub load_notes: Vec<String>,
}

/// The version of the scenario and site file format this program writes and reads.
pub const VERSION: u32 = 1;

fn version_one() -> u32 {
    1
}

fn default_start() -> i64 {
    // 2026-03-02 00:00:00 UTC, a Monday.
    1_772_409_600
}
fn default_rate() -> f64 {
    50.0
}
fn default_api_mode() -> u8 {
    2
}

/// The radio between wearers and beacons: log-distance path loss with shadowing, as real
/// 2.4 GHz indoors shows it. The defaults are measured on the real recordings of
/// `shared/data/ble_tracks/` (11,571 readings of twelve receivers, distances in 3-D; see
/// `docs/accuracy.md`): P0 −59.3 dBm, n 1.70, a residual spread of 5.35 dB of which a quarter
/// changes slowly (correlation 0.2–0.34 up to 3 s, under 0.05 past 8 s: a slow part with a
/// 5 s time constant), tails heavier than a Gaussian's (0.69 % of readings beyond 3σ, a
/// Gaussian has 0.27 %: 3 % of readings drawn 2.2× wider), receivers whose own offsets
/// spread by 3.1 dB, the weakest reading −102 dBm, and about one reading in eight missed.
/// The recordings are of one open room; a wearer outside the building (outside the floor
/// plan's extent) is heard through its outer walls, `outside_loss_db` weaker (brick and
/// concrete at 2.4 GHz take 10–25 dB a wall; the default, 25 dB, a wall and the rooms
/// behind it).

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Radio {
    /// Received power at 1 m, dBm.
    pub rssi_at_1m_dbm: f64,
    /// Path-loss exponent.
    pub exponent: f64,
    /// Standard deviation of the shadowing, all parts together, dB.
    pub shadowing_db: f64,
    /// Weakest signal a beacon receives, dBm.
    pub sensitivity_dbm: f64,
    /// Chance that a message a beacon could hear is lost anyway.
    pub loss: f64,
    /// Spread of the beacons' own offsets (antenna, mounting, the wall behind), dB; each
    /// beacon's is drawn once, zero-mean over the site.
    pub beacon_offset_db: f64,
    /// Share of the shadowing's variance that changes slowly (a body in the way, the
    /// multipath of where the wearer is), per wearer and beacon.
    pub slow_share: f64,
    /// Time constant of that slow part, s.
    pub slow_s: f64,
    /// Share of readings whose fast part is drawn [`TAIL_SCALE`] times wider (the tails).
    pub tail_share: f64,
    /// Extra loss to a wearer outside the building (the floor plan's extent), dB.
    pub outside_loss_db: f64,
}

impl Radio {
    /// The mean RSSI at `d_m` (at least 1 m), before the beacon's offset and the shadowing.
    #[must_use]
    pub fn mean_dbm(&self, d_m: f64) -> f64 {
        self.rssi_at_1m_dbm - 10.0 * self.exponent * d_m.max(1.0).log10()
    }
}

/// How much wider a tail reading's fast part is drawn.
pub const TAIL_SCALE: f64 = 2.2;

impl Default for Radio {
    fn default() -> Self {
        Self {
            rssi_at_1m_dbm: -59.3,
            exponent: 1.7,
            shadowing_db: 5.35,
            sensitivity_dbm: -100.0,
            loss: 0.12,
            beacon_offset_db: 3.1,
            slow_share: 0.25,
            slow_s: 5.0,
            tail_share: 0.03,
            outside_loss_db: 25.0,
        }
    }
}

/// One compass and its deviation δ(θ) = amplitude·sin(θ + phase) + second·sin(2θ).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Compass {
    /// First-harmonic amplitude, degrees (the paper: 12.5).
    pub amplitude_deg: f64,
    /// First-harmonic phase, degrees.
    pub phase_deg: f64,
    /// Second-harmonic amplitude, degrees.
    pub second_deg: f64,
    /// Reading noise, degrees (1 σ).
    pub noise_deg: f64,
}

impl Default for Compass {
    fn default() -> Self {
        Self {
            amplitude_deg: 12.5,
            phase_deg: 0.0,
            second_deg: 1.0,
            noise_deg: 0.5,
        }
    }
}

/// A wearer and their unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wearer {
    /// PNS node id.
    pub id: u16,
    /// Name.
    pub name: String,
    /// 64-bit XBee address.
    pub address: u64,
    /// Where the unit is worn.
    pub placement: Placement,
    /// True stride, m.
    #[serde(default = "default_stride")]
    pub stride_m: f64,
    /// One or two compasses (the second mounted turned by 180°).
    #[serde(default = "one_compass")]
    pub compasses: Vec<Compass>,
    /// Start position (east, north), m.
    #[serde(default)]
    pub start: (f64, f64),
    /// Battery at the start, mV.
    #[serde(default = "default_wearer_mv")]
    pub battery_mv: f64,
    /// Battery drain, mV per hour.
    #[serde(default = "default_drain")]
    pub drain_mv_per_h: f64,
    /// Device time at the start of the scenario, ms (to test wrap-around).
    #[serde(default)]
    pub boot_time_ms: u32,
    /// First sequence number (to test wrap-around).
    #[serde(default)]
    pub first_seq: u16,
    /// The configuration the unit starts with.
    #[serde(default = "default_config")]
    pub config: Config,
    /// The station's alert thresholds for this wearer (the station's defaults if absent).
    #[serde(default)]
    pub alerts: crate::model::alerts::AlertRules,
    /// Hours between charges of the unit: at each multiple of them from the start its battery
    /// is full again (`battery_mv`; the charge itself takes no time, as a unit charged while
    /// its wearer sleeps). None: never charged (a day's scenario). A scenario of many days
    /// charges every unit each day (24) unless its wearer says otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub charged_every_h: Option<f64>,
    /// The day, in order; after the last item the wearer sits.
    pub schedule: Vec<Activity>,
}

fn default_stride() -> f64 {
    DEFAULT_STRIDE_M
}
fn one_compass() -> Vec<Compass> {
    vec![Compass::default()]
}
fn default_wearer_mv() -> f64 {
    4000.0
}
fn default_drain() -> f64 {
    8.0
}
fn default_config() -> Config {
    Config::default()
}

/// One item of a wearer's day.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Activity {
    /// Sit still for `s` seconds.
    Sit {
        /// Seconds.
        s: f64,
    },
    /// Lie down for `s` seconds.
    Lie {
        /// Seconds.
        s: f64,
    },
    /// Walk in place for `s` seconds.
    WalkInPlace {
        /// Seconds.
        s: f64,
    },
    /// Run in place for `s` seconds.
    RunInPlace {
        /// Seconds.
        s: f64,
    },
    /// Walk through waypoints (east, north) in metres, `laps` times (default once).
    Walk {
        /// Waypoints.
        path: Vec<(f64, f64)>,
        /// Times round the path.
        #[serde(default = "one_lap")]
        laps: u32,
    },
    /// Take the unit off and leave it still for `s` seconds.
    TakeOff {
        /// Seconds.
        s: f64,
    },
    /// A fall or a near-miss (`Move(kind: fall_backward, s: 600.0)`), then `s` seconds in the
    /// state it ends in: lying where the fall landed, seated, or upright (the next item is
    /// the getting up).
    Move {
        /// Which movement.
        kind: crate::sim::moves::Move,
        /// Seconds after it.
        s: f64,
    },
}

fn one_lap() -> u32 {
    1
}

/// What is wrong with a scenario.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error("cannot read {path}: {cause}")]
    Io {
        /// The file.
        path: String,
        /// Why (shown in the message, so not chained as a source).
        cause: std::io::Error,
    },
    /// The RON did not parse.
    #[error("{path}:{line}:{col}: {message}")]
    Syntax {
        /// The file.
        path: String,
        /// Line, 1-based.
        line: usize,
        /// Column, 1-based.
        col: usize,
        /// What the parser said.
        message: String,
    },
    /// A value is out of range or inconsistent.
    #[error("{path}: {message}")]
    Invalid {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// The latest start a scenario, a log or a truth file may give: 2100-01-01, Unix s (a time
/// past it is a corrupt or hostile file, and the loops that step through a day must end).
pub const LATEST_START_S: i64 = 4_102_444_800;

impl Scenario {
    /// Parses and validates RON text; `path` names it in errors.
    pub fn from_ron(text: &str, path: &str) -> Result<Self, ScenarioError> {
        if let Some((line, col, token)) = crate::ron_text::first_non_finite(text) {
            return Err(ScenarioError::Syntax {
                path: path.to_owned(),
                line,
                col,
                message: format!("{token} is not a finite number"),
            });
        }
        let s: Self = ron::from_str(text).map_err(|e| ScenarioError::Syntax {
            path: path.to_owned(),
            line: e.position.line,
            col: e.position.col,
            message: e.code.to_string(),
        })?;
        let invalid = |message| ScenarioError::Invalid {
            path: path.to_owned(),
            message,
        };
        // The template day first (its items named as written), then the days made of it.
        s.validate().map_err(invalid)?;
        let s = days::expand(&s).map_err(invalid)?;
        s.validate().map_err(invalid)?;
        Ok(s)
    }

    /// Reads and validates a scenario file.
    pub fn load(path: &std::path::Path) -> Result<Self, ScenarioError> {
        let text = crate::files::read_text_capped(
            path,
            crate::limits::SITE_FILE_MAX_BYTES,
            "a site or scenario file",
        )
        .map_err(|cause| ScenarioError::Io {
            path: path.display().to_string(),
            cause,
        })?;
        let mut s = Self::from_ron(&text, &path.display().to_string())?;
        if let Some(file) = &s.site.survey_file {
            let at = path
                .parent()
                .unwrap_or(std::path::Path::new("."))
                .join(file);
            // A survey that cannot be read leaves the site usable, without it.
            match crate::model::survey::RadioSurvey::load(&at) {
                Ok(survey) => s.site.survey = Some(survey),
                Err(message) => s.load_notes.push(format!(
                    "{}: survey_file: {message} (the site is used without its survey)",
                    path.display()
                )),
            }
        }
        Ok(s)
    }

    /// The same site with every wearer `times` times over (new ids and addresses), each copy's
    /// first night item `stagger_s` longer than the last: a bigger home for load tests.
    #[must_use]
    pub fn replicated(&self, times: u16, stagger_s: f64) -> Self {
        let mut s = self.clone();
        s.wearers.clear();
        for k in 0..times {
            for w in &self.wearers {
                let mut w = w.clone();
                w.id += 10 * k;
                w.address += u64::from(k) << 16;
                if let Some(Activity::Lie { s } | Activity::TakeOff { s }) = w.schedule.first_mut()
                {
                    *s += f64::from(k) * stagger_s;
                }
                s.wearers.push(w);
            }
        }
        s.name = format!("{}-x{times}", self.name);
        s
    }
}

impl Wearer {
    /// A wearer of a real site: a unit at the waist, the defaults for everything else.
    #[must_use]
    pub fn new(id: u16, name: &str, address: u64) -> Self {
        let mut config = default_config();
        config.stride_mm = (default_stride() * 1000.0).round() as u16;
        Self {
            id,
            name: name.to_owned(),
            address,
            placement: Placement::Waist,
            stride_m: default_stride(),
            compasses: one_compass(),
            start: (0.0, 0.0),
            battery_mv: default_wearer_mv(),
            drain_mv_per_h: default_drain(),
            boot_time_ms: 0,
            first_seq: 0,
            config,
            alerts: crate::model::alerts::AlertRules::default(),
            charged_every_h: None,
            schedule: Vec::new(),
        }
    }
}
