//! A past day shown from the trends ([`crate::history::trend`]): where a session's days are
//! kept and its logs are, the logs that hold a day, and showing one — beside a live source,
//! whose watch goes on (*Live* comes back), or in place of a replay.

use std::path::{Path, PathBuf};

use super::{Feed, Log, Session};

/// The log folder of a session: a live one's own, or the replay's (the folder given, or the
/// one holding the log given).
#[must_use]
pub fn logs_folder(session: &Session) -> PathBuf {
    match &session.feed {
        Feed::Log(l) => folder_of(&l.path),
        _ => session.logs_dir.clone(),
    }
}

/// The folder of logs given as `path`: the folder itself, or the one holding the log.
#[must_use]
pub fn folder_of(path: &Path) -> PathBuf {
    if path.is_dir() {
        path.to_path_buf()
    } else {
        // A bare file name's folder is ".", not "" (which no folder is).
        path.parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf)
    }
}

/// The folder of days kept beside a session's logs.
#[must_use]
pub fn days_folder(session: &Session) -> PathBuf {
    crate::station::days::days_dir(&logs_folder(session))
}

/// When a log named as the recorder names them ("pns-20260302-060000.000…") began, Unix s.
pub(crate) fn named_start(path: &Path) -> Option<f64> {
    let name = path.file_name()?.to_str()?;
    let stamp = name.strip_prefix("pns-")?.get(..15)?;
    let t = jiff::civil::DateTime::strptime("%Y%m%d-%H%M%S", stamp).ok()?;
    let t = jiff::tz::TimeZone::UTC.to_timestamp(t).ok()?;
    Some(t.as_second() as f64)
}

/// The logs of `folder` that may hold the local day `[start_s, end_s)`: those begun within
/// it, and those begun up to a day and a half before (the recorder starts a file at least
/// every UTC day; a site's day is some hours off). A log not named as the recorder names
/// them is kept: its records say.
///
/// # Errors
/// The folder holds no logs.
pub fn logs_of_day(folder: &Path, (start_s, end_s): (f64, f64)) -> anyhow::Result<Vec<PathBuf>> {
    let all = crate::app::open::logs_in(&[folder.to_path_buf()])?;
    let found: Vec<PathBuf> = all
        .into_iter()
        .filter(|p| named_start(p).is_none_or(|t| t >= start_s - 36.0 * 3600.0 && t < end_s))
        .collect();
    anyhow::ensure!(
        !found.is_empty(),
        "{} holds no log of that day",
        folder.display()
    );
    Ok(found)
}

impl Session {
    /// The thresholds for changes from a resident's normal: the site's, else the defaults.
    #[must_use]
    pub fn norms(&self) -> crate::history::norms::Norms {
        self.feed
            .station()
            .and_then(|st| st.norms)
            .unwrap_or_default()
    }

    /// Shows the replay's own day starting at `day_start_s`, if its logs hold it: `false`
    /// when they do not (or no replay is shown).
    pub fn show_day_held(&mut self, day_start_s: f64) -> bool {
        let Feed::Log(l) = &self.feed else {
            return false;
        };
        let zone = l.replay.station().zone().clone();
        let first = l
            .replay
            .days()
            .into_iter()
            .find(|d| zone.day_start(d.0).total_cmp(&day_start_s).is_eq())
            .map(|d| d.0);
        match first {
            Some(t) => {
                self.seek(t.max(day_start_s));
                true
            }
            None => false,
        }
    }

    /// Shows `log` (a past day's, opened off the window's thread) at `t`: beside a live
    /// source, whose watch goes on (*Live* comes back to it); in place of a replay.
    pub fn show_past(&mut self, mut log: Log, t: f64) {
        log.seek(t);
        if let Some((_, back)) = self.feed.history_and_back() {
            *back = Some(Box::new(log));
            self.reapply_settings();
            return;
        }
        log.journal_in(&self.replays_dir);
        let what = format!("the logs of {}", log.replay.station().zone().date(t));
        self.set_feed(Feed::Log(Box::new(log)), None);
        self.source_message = format!("Showing {what}");
        self.seek(t);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_bare_file_names_folder_is_the_current_one() {
        assert_eq!(folder_of(Path::new("x.pnslog")), PathBuf::from("."));
        assert_eq!(folder_of(Path::new("logs/x.pnslog")), PathBuf::from("logs"));
    }
}
