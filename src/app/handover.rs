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

/// [`day_part_of_logs`], with the other logs of the folder the logs lie in that hold some of
/// the day: the recorder starts a daily log at UTC midnight, so a site off UTC has part of
/// each local day in the log before (a daily log opened alone: the evening before a night,
/// and the local day's first hours east of UTC). `None` when none of them holds the day.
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
    let folder = logs
        .first()
        .filter(|p| p.is_file())
        .map(|first| super::past::folder_of(first));
    let of_day = folder
        .as_ref()
        .and_then(|f| super::past::logs_of_day(f, (day_s, zone.next_day_start(day_s))).ok())
        .unwrap_or_default();
    if of_day.iter().any(|p| !logs.contains(p)) {
        // The folder's logs as the folder reads them (a log and its gzip are one), and any
        // given from elsewhere. Best effort: a neighbour that cannot be read leaves its hours
        // not recorded.
        let mut all = of_day;
        all.extend(
            logs.iter()
                .filter(|p| p.parent() != folder.as_deref())
                .cloned(),
        );
        all.sort();
        if let Ok(Some(p)) = day_part_of_logs(&all, site, settings, day_s) {
            return Ok(Some(p));
        }
    }
    day_part_of_logs(logs, site, settings, day_s)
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

/// Whether a day's part is recorded from the day's first minute.
fn from_midnight(p: &Part) -> bool {
    p.report
        .covered_s
        .first()
        .is_some_and(|c| c.0 <= p.report.day_start_s + 60.0)
}

/// A piece of a shift: a day's part at hand, or a day still to replay from the logs.
enum Piece {
    Ready(Part),
    Fetch(f64),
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
                    // Held from its midnight, the day shown is at hand; else the rest of it
                    // may be in the log before (a site off UTC), replayed with it.
                    match shown.take() {
                        Some(p) if from_midnight(&p) => pieces.push(Piece::Ready(p)),
                        _ => pieces.push(Piece::Fetch(d)),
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
