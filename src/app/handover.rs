//! A session's shift handover ([`crate::handover`]): of a replay, the shift that ends on the
//! day shown (last night, for a night shift); live, the latest shift begun by now. A shift
//! crosses midnight, so its evening and its morning are two local days: the day shown is the
//! session's own; another day the logs hold is replayed on a session of its own (the logs and
//! site the replay was opened from, the same settings, its corrected tracks), as
//! `pns-station report` replays a day; live, the station's own model holds the day before as
//! far as it looks back. The days kept beside the logs (`logs/days`) give each resident's
//! normal.

use std::path::{Path, PathBuf};

use super::{Feed, Log, Session};
use crate::handover::{Handover, Part, Shift};
use crate::model::alerts::Alert;

/// The day of the logs starting at local midnight `day_s`, replayed on its own session as the
/// window's replay shows it (the site beside the logs or `site`, the wearers' `settings`, the
/// acknowledgements, the corrected tracks): its report and the alerts known at its end.
/// `None` when the logs hold nothing of that day.
///
/// # Errors
/// The logs cannot be opened, or that day cannot be read again: in words.
pub fn day_part_of_logs(
    logs: &[PathBuf],
    site: Option<&Path>,
    settings: &Path,
    day_s: f64,
) -> Result<Option<Part>, String> {
    let mut log = Log::open_many(logs, site).map_err(|e| format!("{e:#}"))?;
    let zone = log.replay.station().zone().clone();
    let end = zone.next_day_start(day_s);
    let Some(&(at, _)) = log.replay.days().iter().find(|d| d.0 >= day_s && d.0 < end) else {
        return Ok(None);
    };
    // Shown before the session starts, so that its corrected tracks start on that day.
    log.seek(at.max(day_s));
    if let Some(p) = log.replay.problem() {
        return Err(format!("{}: {p}", zone.date(day_s)));
    }
    let mut session = Session::new(Feed::Log(Box::new(log)), settings.to_path_buf());
    session.wait_for_tracks();
    Ok(session.day_part())
}

/// [`day_part_of_logs`], with the recorder's other logs in the folder of the first log given
/// that hold some of the day: the recorder starts a daily log at UTC midnight, so a site off
/// UTC has part of each local day in the log before or after (a daily log opened alone: the
/// evening before a night, and the local day's first hours east of UTC). `None` when none of
/// them holds the day. When the logs together cannot be replayed (a neighbour unreadable),
/// the day is of the logs given alone.
///
/// # Errors
/// As [`day_part_of_logs`], of the logs given.
pub fn day_part_or_beside(
    logs: &[PathBuf],
    site: Option<&Path>,
    settings: &Path,
    zone: &crate::days::Zone,
    day_s: f64,
) -> Result<Option<Part>, String> {
    let neighbours = neighbours_of_day(logs, zone, day_s);
    if !neighbours.is_empty() {
        let mut all = logs.to_vec();
        all.extend(neighbours);
        all.sort_by_key(|p| p.file_name().map(std::ffi::OsStr::to_os_string));
        if let Ok(Some(p)) = day_part_of_logs(&all, site, settings, day_s) {
            return Ok(Some(p));
        }
    }
    day_part_of_logs(logs, site, settings, day_s)
}

/// The recorder's logs (named `pns-YYYYMMDD-HHMMSS…` as it names them: no other file of the
/// folder is taken for the station's) in the folder of the first of `logs` that may hold
/// some of the local day at `day_s`, but for those given (a log and its gzip are one).
fn neighbours_of_day(logs: &[PathBuf], zone: &crate::days::Zone, day_s: f64) -> Vec<PathBuf> {
    let Some(first) = logs.first().filter(|p| p.is_file()) else {
        return Vec::new();
    };
    let folder = match first.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let Ok(of_day) = super::past::logs_of_day(&folder, (day_s, zone.next_day_start(day_s))) else {
        return Vec::new();
    };
    // One file, however it is spelt: the plain log and its gzip beside it too.
    let plain = |p: &Path| {
        let p = std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
        let s = p.to_string_lossy();
        PathBuf::from(s.strip_suffix(".gz").unwrap_or(&s))
    };
    let given: Vec<PathBuf> = logs.iter().map(|l| plain(l)).collect();
    of_day
        .into_iter()
        .filter(|p| super::past::named_start(p).is_some() && !given.contains(&plain(p)))
        .collect()
}

/// The local days (their midnights) that `from`..`to` touches.
#[must_use]
pub fn days_of(zone: &crate::days::Zone, from_s: f64, to_s: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut d = zone.day_start(from_s);
    while d < to_s {
        out.push(d);
        d = zone.next_day_start(d);
    }
    out
}

/// The folder of days kept for logs given as `path` (a log, or a folder of them): `days`
/// beside the logs, where the station keeps them.
#[must_use]
pub fn days_dir_of(path: &Path) -> PathBuf {
    crate::station::days::days_dir(&super::past::folder_of(path))
}

/// Whether a day's part is recorded from the day's first minute to its last.
fn whole_day(p: &Part) -> bool {
    let r = &p.report;
    r.covered_s
        .first()
        .is_some_and(|c| c.0 <= r.day_start_s + 60.0)
        && r.covered_s
            .last()
            .is_some_and(|c| c.1 >= r.day_end_s - 60.0)
}

/// The day shown, `fetched` again with its neighbours' hours: the alerts as the session
/// knows them (acknowledged or answered while reviewing) over the replay's own, in the part
/// and in its report. One alert is of one kind and subject, raised within a minute in both (a
/// replay begun an hour earlier may time it a little differently).
fn with_shown_alerts(fetched: Part, shown: Part) -> Part {
    let same = |s: &Alert, a: &Alert| {
        s.kind == a.kind && s.subject == a.subject && (s.raised_s - a.raised_s).abs() < 60.0
    };
    let mut report = fetched.report;
    for (_, a) in &mut report.alerts {
        if let Some((_, s)) = shown.alerts.iter().find(|(_, s)| same(s, a)) {
            *a = s.clone();
        }
    }
    let mut alerts = shown.alerts;
    for (name, a) in fetched.alerts {
        if !alerts.iter().any(|(_, s)| same(s, &a)) {
            alerts.push((name, a));
        }
    }
    alerts.sort_by(|a, b| a.1.raised_s.total_cmp(&b.1.raised_s));
    Part { report, alerts }
}

/// A piece of a shift: a day's part at hand, or a day still to replay from the logs, or the
/// day shown, held in part, to replay with its neighbours (kept as it is if they add nothing).
enum Piece {
    Ready(Part),
    Fetch(f64),
    Again(f64, Box<Part>),
}

/// A handover being worked out: the parts at hand and the days of the logs still to replay
/// (seconds on a month of logs: [`Self::run`] it off the window's thread, where the watch
/// does not wait for it).
pub struct HandoverJob {
    shift: Shift,
    zone: crate::days::Zone,
    start: f64,
    pieces: Vec<Piece>,
    /// The logs and site to replay other days from, and the wearers' settings.
    logs: (Vec<PathBuf>, Option<PathBuf>, PathBuf),
    days_dir: PathBuf,
    norms: crate::history::norms::Norms,
    /// Live: the shift is told so far, until then.
    so_far: Option<f64>,
}

impl HandoverJob {
    /// Works the handover out and writes its page into `dir` when the source recorded any of
    /// the shift: the file written, or `None`.
    ///
    /// # Errors
    /// Another day could not be replayed, or the page not written: in words.
    pub fn write(self, dir: &Path) -> Result<Option<PathBuf>, String> {
        let h = self.run()?;
        if !h.recorded() {
            return Ok(None);
        }
        h.write(dir)
            .map(Some)
            .map_err(|e| format!("Handover not written into {}: {e}", dir.display()))
    }

    /// Replays the days still to replay and works the handover out.
    ///
    /// # Errors
    /// Another day of the logs could not be replayed: in words.
    pub fn run(mut self) -> Result<Handover, String> {
        let (logs, site, settings) = &self.logs;
        let mut parts = Vec::new();
        for piece in std::mem::take(&mut self.pieces) {
            match piece {
                Piece::Ready(p) => parts.push(p),
                Piece::Again(d, shown) => {
                    let fetched =
                        day_part_or_beside(logs, site.as_deref(), settings, &self.zone, d);
                    let covered =
                        |p: &Part| p.report.covered_s.iter().map(|c| c.1 - c.0).sum::<f64>();
                    parts.push(match fetched {
                        Ok(Some(f)) if covered(&f) > covered(&shown) + 30.0 => {
                            with_shown_alerts(f, *shown)
                        }
                        _ => *shown,
                    });
                }
                Piece::Fetch(d) => {
                    parts.extend(day_part_or_beside(
                        logs,
                        site.as_deref(),
                        settings,
                        &self.zone,
                        d,
                    )?);
                }
            }
        }
        let (days, _) = crate::history::load_dir(&self.days_dir);
        let h = Handover::of(
            &parts,
            self.shift,
            &self.zone,
            self.start,
            &days,
            &self.norms,
        );
        Ok(match self.so_far {
            Some(now) => h.so_far(now),
            None => h,
        })
    }
}

impl Session {
    /// The handover of `shift` ([`crate::handover`]): of a replay, the one ending on the day
    /// shown; live, the latest begun by now.
    ///
    /// # Errors
    /// No source, or another day of the logs could not be replayed: in words.
    pub fn handover(&mut self, shift: Shift) -> Result<Handover, String> {
        self.handover_job(shift, None, false)?.run()
    }

    /// What [`Self::handover`] works out, taken from the session at once (quick); the slow
    /// part is [`HandoverJob::run`]. `shown`: the day shown's part when it is at hand
    /// already. `ended`: live, the latest shift that has ended by now (the one a day report
    /// goes with) rather than the one going on.
    ///
    /// # Errors
    /// No source: in words.
    pub fn handover_job(
        &mut self,
        shift: Shift,
        mut shown: Option<Part>,
        ended: bool,
    ) -> Result<HandoverJob, String> {
        let zone = self.zone().clone();
        let norms = self.norms();
        let settings = self.settings.path.clone();
        if matches!(self.feed, Feed::None(_)) {
            return Err("No source: open a log or connect the station.".into());
        }
        let replay = match &self.feed {
            Feed::Log(l) => {
                let (logs, site) = l.opened.clone();
                let logs = if logs.is_empty() {
                    vec![l.path.clone()]
                } else {
                    logs
                };
                Some((l.replay.day_shown().0, logs, site))
            }
            _ => None,
        };
        let mut pieces = Vec::new();
        if let Some((first, logs, site)) = replay {
            let shown_day = zone.day_start(first);
            let start = shift.start_day_ending_on(&zone, first);
            let (from, to) = shift.window(&zone, start);
            for d in days_of(&zone, from, to) {
                if (d - shown_day).abs() < 1.0 {
                    if shown.is_none() {
                        shown = self.day_part();
                    }
                    // Held whole, the day shown is at hand; else the rest of it may be in the
                    // log before or after (a site off UTC), replayed with it.
                    match shown.take() {
                        Some(p) if whole_day(&p) => pieces.push(Piece::Ready(p)),
                        Some(p) => pieces.push(Piece::Again(d, Box::new(p))),
                        None => pieces.push(Piece::Fetch(d)),
                    }
                } else {
                    pieces.push(Piece::Fetch(d));
                }
            }
            let days_dir = days_dir_of(&logs[0]);
            return Ok(HandoverJob {
                shift,
                zone,
                start,
                pieces,
                logs: (logs, site, settings),
                days_dir,
                norms,
                so_far: None,
            });
        }
        let now = self.feed.report_now_unix_s();
        let start = if ended {
            shift.start_day_ending_on(&zone, now)
        } else {
            shift.start_day_latest(&zone, now)
        };
        let (from, to) = shift.window(&zone, start);
        for d in days_of(&zone, from, to.min(now)) {
            pieces.extend(self.live_part(d).map(Piece::Ready));
        }
        drop(shown);
        Ok(HandoverJob {
            shift,
            zone,
            start,
            pieces,
            logs: (Vec::new(), None, settings),
            days_dir: self.logs_dir.join("days"),
            norms,
            so_far: Some(now),
        })
    }
}
