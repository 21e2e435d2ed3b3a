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
    /// Each beacon's own radio offset as simulated, dB (beacon id, offset).
    #[serde(default)]
    pub beacon_offsets_db: Vec<(u16, f64)>,
    /// Falls and near-misses as scheduled: wearer, scenario time the movement began, s, its
    /// name, and whether it is a fall.
    #[serde(default)]
    pub moves: Vec<(u16, f64, String, bool)>,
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

impl Truth {
    /// Reads a truth file (plain or gzip JSON).
    pub fn load(path: &std::path::Path) -> Result<Self, String> {
        let bytes = crate::files::read_maybe_gz(path)
            .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        let t: Self =
            serde_json::from_slice(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        if !(0..=crate::sim::scenario::LATEST_START_S).contains(&t.start_unix_s) {
            return Err(format!(
                "{}: start_unix_s {} is not between 1970 and 2100",
                path.display(),
                t.start_unix_s
            ));
        }
        if let Some(p) = t.track.iter().find(|p| !(-1e8..=1e8).contains(&p.t_s)) {
            return Err(format!(
                "{}: a track point at t_s {} is not within a few years of the start",
                path.display(),
                p.t_s
            ));
        }
        Ok(t)
    }

    /// The truth file beside a log (`LOG.truth.json`, or `NAME.truth.json.gz` beside
    /// `NAME.gz`), if there is one.
    #[must_use]
    pub fn beside(log: &std::path::Path) -> Option<Self> {
        let mut plain = log.as_os_str().to_owned();
        plain.push(".truth.json");
        let mut gz = log.with_extension("").into_os_string();
        gz.push(".truth.json.gz");
        [
            std::path::PathBuf::from(plain),
            std::path::PathBuf::from(gz),
        ]
        .into_iter()
        .find(|p| p.is_file())
        .and_then(|p| Self::load(&p).ok())
    }

    /// How often the room shown matches the room of the true position: once a minute, at
    /// the minute's middle, over every minute the wearer was `heard` (a closure of the
    /// sample's time, Unix s: heard in the two minutes before) — once a second for a walk
    /// shorter than an hour (a recorded walk lasts a minute or two); outside every room is a
    /// room of its own, and a sample before the first position counts as a miss. The room
    /// shown is the one the station showed then: of the `track` (Unix s, east, north, time
    /// order) up to that time, with the presence hysteresis (a room entered 3 s ago is not
    /// shown yet). Returns the fraction and the samples it rests on.
    #[must_use]
    pub fn room_accuracy(
        &self,
        wearer: u16,
        rooms: &[crate::algo::rooms::Room],
        track: &[(f64, f64, f64)],
        heard: impl Fn(f64) -> bool,
        until_unix_s: f64,
    ) -> Option<(f64, usize)> {
        let mut shown = crate::algo::rooms::Presence::default();
        let mut fed = 0;
        let t0 = self.start_unix_s as f64;
        let truth: Vec<&TruthPoint> = self.track.iter().filter(|p| p.wearer == wearer).collect();
        let first = truth.first()?;
        let last = truth.last()?;
        let short = last.t_s - first.t_s < 3600.0;
        let every = if short { 1.0 } else { 60.0 };
        let mut t = if short {
            (t0 + first.t_s).ceil()
        } else {
            ((t0 + first.t_s) / 60.0).floor() * 60.0 + 30.0
        };
        let (mut ti, mut hits, mut all) = (0usize, 0usize, 0usize);
        while t <= until_unix_s {
            while ti + 1 < truth.len() && t0 + truth[ti + 1].t_s <= t {
                ti += 1;
            }
            while let Some(&(tp, e, n)) = track.get(fed).filter(|p| p.0 <= t) {
                shown.push(rooms, tp, e, n);
                fed += 1;
            }
            if t0 + truth[ti].t_s <= t && heard(t) {
                let true_room =
                    crate::algo::rooms::room_at(rooms, truth[ti].east_m, truth[ti].north_m);
                all += 1;
                if shown.current().map(|v| v.room) == Some(true_room) {
                    hits += 1;
                }
            }
            t += every;
        }
        (all > 0).then(|| (hits as f64 / all as f64, all))
    }

    /// How far an estimated track (`(Unix s, east, north)`, in time order) is from this
    /// wearer's true track: sampled every [`ERROR_SAMPLE_S`] from the first true point to
    /// `until_unix_s`, each sample comparing the latest true point with the latest estimate at
    /// that time (before the first estimate, the estimate is the start `start`).
    #[must_use]
    pub fn position_errors(
        &self,
        wearer: u16,
        track: &[(f64, f64, f64)],
        start: (f64, f64),
        until_unix_s: f64,
    ) -> Option<PositionErrors> {
        let t0 = self.start_unix_s as f64;
        let truth: Vec<&TruthPoint> = self.track.iter().filter(|p| p.wearer == wearer).collect();
        let first = truth.first()?;
        let mut errors = Vec::new();
        let (mut ti, mut ei) = (0usize, 0usize);
        let mut t = t0 + first.t_s;
        while t <= until_unix_s {
            while ti + 1 < truth.len() && t0 + truth[ti + 1].t_s <= t {
                ti += 1;
            }
            while ei < track.len() && track[ei].0 <= t {
                ei += 1;
            }
            let (e, n) = ei
                .checked_sub(1)
                .map_or(start, |i| (track[i].1, track[i].2));
            errors.push((e - truth[ti].east_m).hypot(n - truth[ti].north_m));
            t += ERROR_SAMPLE_S;
        }
        let last = *errors.last()?;
        let walked = truth
            .windows(2)
            .map(|w| (w[1].east_m - w[0].east_m).hypot(w[1].north_m - w[0].north_m))
            .sum();
        errors.sort_by(f64::total_cmp);
        let pct = |p: f64| errors[((errors.len() - 1) as f64 * p).round() as usize];
        Some(PositionErrors {
            p50_m: pct(0.5),
            p75_m: pct(0.75),
            max_m: pct(1.0),
            final_m: last,
            walked_m: walked,
            samples: errors.len(),
        })
    }
}

/// How often [`Truth::position_errors`] samples the error, s.
pub const ERROR_SAMPLE_S: f64 = 1.0;

/// Position error statistics of a track against the truth, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PositionErrors {
    /// Median.
    pub p50_m: f64,
    /// 75th percentile.
    pub p75_m: f64,
    /// Largest.
    pub max_m: f64,
    /// At the end.
    pub final_m: f64,
    /// Distance truly walked (along paths; walking in place goes nowhere), m.
    pub walked_m: f64,
    /// Samples the percentiles rest on (one every [`ERROR_SAMPLE_S`]).
    pub samples: usize,
}
