//! Ground truth beside the simulated bytes: the true track, the true step times, what the
//! firmware counted, every wearer message and which beacons relayed it (none: the radio
//! dropped it), written as one JSON file (`LOG.truth.json`).

use serde::{Deserialize, Serialize};

use crate::sim::scenario::Scenario;

/// A point of a wearer's true track (at the start and at every step along a path).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TruthPoint {
    /// Scenario time, s.
    pub t_s: f64,
    /// Wearer node id.
    pub wearer: u16,
    /// True position east, m.
    pub east_m: f64,
    /// True position north, m.
    pub north_m: f64,
    /// True steps taken so far.
    pub steps: u64,
}

/// One wearer message as sent, and who relayed it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TruthMessage {
    /// Scenario time, s.
    pub t_s: f64,
    /// Wearer node id.
    pub node: u16,
    /// Sequence number.
    pub seq: u16,
    /// Message type name.
    pub kind: String,
    /// Beacons that heard and relayed it; empty: the radio dropped it.
    pub relayed_by: Vec<u16>,
    /// The RSSI each of them heard it at.
    pub rssi_dbm: Vec<i8>,
}

/// An ACTIVITY minute as the firmware sent it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TruthMinute {
    /// Wearer node id.
    pub wearer: u16,
    /// Device minute.
    pub minute: u32,
    /// Counts.
    pub counts: u32,
    /// Steps.
    pub steps: u16,
    /// What the wearer did (scenario minutes; empty here).
    pub motion: String,
}

/// Everything known about a simulated run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Truth {
    /// Scenario name.
    pub scenario: String,
    /// Scenario seed.
    pub seed: u64,
    /// Wall-clock start, Unix seconds.
    pub start_unix_s: i64,
    /// True tracks.
    pub track: Vec<TruthPoint>,
    /// True step times (wearer, s).
    pub step_times: Vec<(u16, f64)>,
    /// Wearer messages sent, in order (re-sends included).
    pub messages: Vec<TruthMessage>,
    /// ACTIVITY messages sent.
    pub minutes_sent: Vec<TruthMinute>,
    /// What each wearer did in each scenario minute (wearer, minute, motion).
    pub minute_motion: Vec<(u16, u32, String)>,
    /// Steps the firmware counted, per wearer, at the end.
    pub final_step_total: Vec<(u16, u32)>,
    /// BEACON_STATUS messages sent.
    pub beacon_messages: u64,
}

impl Truth {
    /// An empty truth for a scenario.
    #[must_use]
    pub fn new(s: &Scenario) -> Self {
        Self {
            scenario: s.name.clone(),
            seed: s.seed,
            start_unix_s: s.start_unix_s,
            ..Self::default()
        }
    }
}
