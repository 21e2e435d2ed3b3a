//! Building the days that are missing from a folder of days out of the logs: each local day
//! the logs hold (and that is over) whose file is not there, or cannot be read, is replayed as
//! the window replays it — the site beside the logs, the wearers' settings, the corrected
//! tracks — and its day report summarised ([`super::DayFile::of`]). Days already there are
//! kept as they are, so running it again changes nothing (idempotent), and the live station
//! runs the very same function at the end of each day.

use std::path::{Path, PathBuf};

use super::DayFile;
use crate::app::{Feed, Log, Session};

/// What a build did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Built {
    /// Day files written (missing, or unreadable before).
    pub written: Vec<PathBuf>,
    /// Days whose file was there and readable, kept.
    pub kept: Vec<String>,
    /// What could not be done, in words (a day file that could not be read, and was rebuilt;
    /// a day that could not be replayed).
    pub problems: Vec<String>,
    /// The site's thresholds for changes from a resident's normal, when it sets them.
    pub norms: Option<super::norms::Norms>,
}

/// What to build from.
#[derive(Clone, Debug)]
pub struct Sources<'a> {
    /// The logs: files, or folders of them.
    pub logs: &'a [PathBuf],
    /// The site and wearers (default: beside the logs).
    pub site: Option<&'a Path>,
    /// The wearers' settings file.
    pub settings: &'a Path,
}

/// Writes into `out` the day file of each local day of the logs that ends by `before_s`
/// (Unix s: a day still going on is not summarised) and is not there yet.
///
/// # Errors
/// The logs cannot be opened at all.
pub fn build_missing(src: &Sources<'_>, out: &Path, before_s: f64) -> anyhow::Result<Built> {
    let log = Log::open_many(src.logs, src.site)?;
    let zone = log.replay.station().zone().clone();
    let days = log.replay.days();
    let mut built = Built {
        norms: log.replay.station().norms,
        ..Built::default()
    };
    let mut todo = Vec::new();
    for &(first, _) in &days {
        let start = zone.day_start(first);
        if zone.next_day_start(start) > before_s {
            continue;
        }
        let date = zone.date(start);
        let path = out.join(DayFile::file_name(&date));
        if path.exists() {
            match DayFile::read(&path) {
                Ok(_) => {
                    built.kept.push(date);
                    continue;
                }
                Err(e) => built.problems.push(format!("{e}: built again")),
            }
        }
        if !todo
            .iter()
            .any(|(_, d): &(f64, f64)| d.total_cmp(&start).is_eq())
        {
            todo.push((first, start));
        }
    }
    if todo.is_empty() {
        return Ok(built);
    }
    drop(log);
    for (first, start) in todo {
        // Each day on a session of its own, the log shown at the day before the session
        // starts (as `report` does): its corrected tracks start on that day.
        let mut log = Log::open_many(src.logs, src.site)?;
        log.seek(first.max(start));
        let mut session = Session::new(Feed::Log(Box::new(log)), src.settings.to_path_buf());
        session.wait_for_tracks();
        let problem = match &session.feed {
            Feed::Log(l) => l.replay.problem().map(str::to_owned),
            _ => None,
        };
        if let Some(p) = problem {
            built.problems.push(format!("{}: {p}", zone.date(start)));
            continue;
        }
        let Some(report) = session.day_report() else {
            built
                .problems
                .push(format!("{}: nothing to summarise", zone.date(start)));
            continue;
        };
        match DayFile::of(&report).write(out) {
            Ok(p) => built.written.push(p),
            Err(e) => built
                .problems
                .push(format!("cannot write {}: {e}", out.display())),
        }
    }
    Ok(built)
}
