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
    /// order) up to that time, each point with its estimate's `spread` (m; none: unknown),
    /// through the presence at `level` ([`crate::algo::rooms::LEVEL`] as the station shows
    /// it; a room entered is shown once the presence is sure of it), where the beacons
    /// could tell (`told`: a room change on a silent beacon's account is an unknown stay,
    /// neither right nor a wrong room). With it, how late each true room change was shown and
    /// how often the room shown changed ([`RoomScore`]).
    #[must_use]
    pub fn room_score(
        &self,
        level: f64,
        wearer: u16,
        (rooms, told): (&[crate::algo::rooms::Room], &crate::algo::rooms::Told),
        (track, spread): crate::algo::rooms::SureTrack<'_>,
        heard: impl Fn(f64) -> bool,
        until_unix_s: f64,
    ) -> Option<RoomScore> {
        use crate::algo::rooms::{UNKNOWN_SPREAD_M, room_at};
        let mut shown = crate::algo::rooms::Presence::with_level(level);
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
        let (mut wrong, mut unknown) = (0usize, 0usize);
        let take_points = |shown: &mut crate::algo::rooms::Presence, fed: &mut usize, t: f64| {
            while let Some(&(tp, e, n)) = track.get(*fed).filter(|p| p.0 <= t) {
                let s = spread.get(*fed).map_or(UNKNOWN_SPREAD_M, |s| f64::from(*s));
                shown.push_told(rooms, tp, e, n, s, told.at(tp, e, n, s));
                *fed += 1;
            }
        };
        while t <= until_unix_s {
            while ti + 1 < truth.len() && t0 + truth[ti + 1].t_s <= t {
                ti += 1;
            }
            take_points(&mut shown, &mut fed, t);
            if t0 + truth[ti].t_s <= t && heard(t) {
                let true_room = room_at(rooms, truth[ti].east_m, truth[ti].north_m);
                all += 1;
                match shown.current().map(crate::algo::rooms::Visit::sure_room) {
                    Some(Some(r)) if r == true_room => hits += 1,
                    Some(None) => unknown += 1,
                    _ => {
                        wrong += 1;
                        if std::env::var_os("PNS_DEBUG_ROOMS").is_some() {
                            eprintln!(
                                "{wearer} {t} shown {:?} true {true_room:?}",
                                shown.current()
                            );
                        }
                    }
                }
            }
            t += every;
        }
        take_points(&mut shown, &mut fed, until_unix_s);
        if all == 0 {
            return None;
        }
        let (changes, delays, missed) =
            self.change_delays(wearer, rooms, shown.visits(), until_unix_s);
        let span_h = ((until_unix_s - (t0 + first.t_s)) / 3600.0).max(1e-9);
        Some(RoomScore {
            share: hits as f64 / all as f64,
            samples: all,
            wrong,
            unknown,
            delays_s: delays,
            missed_changes: missed,
            true_changes: changes,
            shown_changes: shown.visits().len().saturating_sub(1),
            hours: span_h,
        })
    }

    /// The true room changes of `wearer` up to `until_unix_s`, how long after each one the
    /// room shown (the stays `visits`) first became it before the next, s (0: shown already),
    /// and how many it never followed: the room shown at a time is that of the last stay
    /// shown by then.
    fn change_delays(
        &self,
        wearer: u16,
        rooms: &[crate::algo::rooms::Room],
        visits: &[crate::algo::rooms::Visit],
        until_unix_s: f64,
    ) -> (usize, Vec<f64>, usize) {
        use crate::algo::rooms::room_at;
        let t0 = self.start_unix_s as f64;
        let truth = self.track.iter().filter(|p| p.wearer == wearer);
        let changes: Vec<(f64, Option<usize>)> = truth
            .map(|p| (t0 + p.t_s, room_at(rooms, p.east_m, p.north_m)))
            .filter(|p| p.0 <= until_unix_s)
            .collect::<Vec<_>>()
            .windows(2)
            .filter(|w| w[0].1 != w[1].1)
            .map(|w| w[1])
            .collect();
        let room_shown_at = |t: f64| {
            let i = visits.partition_point(|v| v.shown_s <= t);
            // An unknown stay is no room: a change is followed once a told stay shows it.
            i.checked_sub(1).and_then(|i| visits[i].sure_room())
        };
        let mut delays = Vec::new();
        let mut missed = 0;
        for (k, &(tc, room)) in changes.iter().enumerate() {
            let next = changes.get(k + 1).map_or(until_unix_s, |c| c.0);
            let became = std::iter::once(tc)
                .chain(
                    visits
                        .iter()
                        .map(|v| v.shown_s)
                        .filter(|s| *s > tc && *s < next),
                )
                .find(|s| room_shown_at(*s) == Some(room));
            match became {
                Some(s) => delays.push(s - tc),
                None => missed += 1,
            }
        }
        (changes.len(), delays, missed)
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

/// How the room shown followed the true room ([`Truth::room_score`]).
#[derive(Clone, Debug, PartialEq)]
pub struct RoomScore {
    /// The share of samples whose room shown was the true room.
    pub share: f64,
    /// The samples.
    pub samples: usize,
    /// Samples shown in a room the wearer was not in (or none before the first position).
    pub wrong: usize,
    /// Samples shown as unknown (near a room), the beacon that would tell being silent.
    pub unknown: usize,
    /// For each true room change the room shown followed before the next: how long after
    /// it, s (0 when it was shown already).
    pub delays_s: Vec<f64>,
    /// True room changes the room shown never followed before the next.
    pub missed_changes: usize,
    /// True room changes (the true position crossing into another room) over `hours`.
    pub true_changes: usize,
    /// Changes of the room shown over `hours`.
    pub shown_changes: usize,
    /// The span scored, h.
    pub hours: f64,
}

impl RoomScore {
    /// The `q` quantile of the delays (misses counted as never: infinite), s.
    #[must_use]
    pub fn delay_quantile_s(&self, q: f64) -> Option<f64> {
        let mut d = self.delays_s.clone();
        d.extend(std::iter::repeat_n(f64::INFINITY, self.missed_changes));
        if d.is_empty() {
            return None;
        }
        d.sort_by(f64::total_cmp);
        Some(d[((d.len() - 1) as f64 * q).round() as usize])
    }
}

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
