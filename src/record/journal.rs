//! The alert journal: every alert raised, cleared and acknowledged in a live session, one JSON
//! object per line, appended and flushed as it happens (a crash loses at most the line being
//! written; a torn last line is skipped on reading). It lives beside the session logs, as
//! `alerts.jsonl` in their folder, so a replay of any of them finds its acknowledgements.
//!
//! ```text
//! {"t_unix_s":1772443860.0,"event":"raised","kind":"inactivity","subject":{"wearer":1},"raised_ms":1772443860000,"detail":"no steps, hardly moving since 08:31 (every minute under 35 counts/min)"}
//! {"t_unix_s":1772444100.5,"event":"acknowledged","kind":"inactivity","subject":{"wearer":1},"raised_ms":1772443860000}
//! ```

use std::io::Write as _;
use std::path::{Path, PathBuf};

use crate::model::alerts::{Alert, AlertKey};

/// The journal's file name in a log folder.
pub const FILE_NAME: &str = "alerts.jsonl";

/// What happened to an alert.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JournalEvent {
    /// The condition began.
    Raised,
    /// The condition ended.
    Cleared,
    /// A caregiver acknowledged it.
    Acknowledged,
    /// Raised again: nobody has acknowledged it (falls).
    Reminded,
    /// Escalated: nobody acknowledged it in time (falls).
    Escalated,
}

/// One line of the journal.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct JournalEntry {
    /// When it happened, Unix s.
    pub t_unix_s: f64,
    /// What happened.
    pub event: JournalEvent,
    /// Which alert.
    #[serde(flatten)]
    pub key: AlertKey,
    /// The alert in words (raised, reminded, escalated; who and what, acknowledged).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub detail: String,
}

impl JournalEntry {
    /// The entry for `event` happening to `alert` at `t_unix_s`.
    #[must_use]
    pub fn of(alert: &Alert, event: JournalEvent, t_unix_s: f64) -> Self {
        Self {
            t_unix_s,
            event,
            key: alert.key(),
            detail: match event {
                JournalEvent::Raised | JournalEvent::Reminded | JournalEvent::Escalated => {
                    alert.detail.clone()
                }
                JournalEvent::Acknowledged => alert
                    .fall
                    .as_ref()
                    .and_then(|f| {
                        let cause = f.cause?.label();
                        Some(if f.by.is_empty() {
                            cause.to_owned()
                        } else {
                            format!("by {}: {cause}", f.by)
                        })
                    })
                    .or_else(|| {
                        let by = alert.acked_by.trim();
                        (!by.is_empty()).then(|| format!("by {by}"))
                    })
                    .unwrap_or_default(),
                JournalEvent::Cleared => String::new(),
            },
        }
    }
}

/// An open journal, appending.
#[derive(Debug)]
pub struct Journal {
    path: PathBuf,
    file: std::fs::File,
}

impl Journal {
    /// Opens (creating) the journal in folder `dir`.
    pub fn open_in(dir: &Path) -> std::io::Result<Self> {
        Self::open_file(&dir.join(FILE_NAME))
    }

    /// Opens (creating, with its folder) the journal file `path`.
    pub fn open_file(path: &Path) -> std::io::Result<Self> {
        if let Some(dir) = path.parent() {
            crate::files::private_dir_all(dir)?;
        }
        let path = path.to_owned();
        let file = crate::files::private_file()
            .create(true)
            .append(true)
            .open(&path)?;
        Ok(Self { path, file })
    }

    /// Its path.
    #[must_use]
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends one entry and flushes it to the file.
    pub fn append(&mut self, e: &JournalEntry) -> std::io::Result<()> {
        let mut line = serde_json::to_vec(e).map_err(std::io::Error::other)?;
        line.push(b'\n');
        // One write per line: with O_APPEND a line is never interleaved with another's.
        self.file.write_all(&line)?;
        self.file.flush()
    }
}

/// Reads the journal of the folder holding `log`: every well-formed line (a torn or foreign
/// line is skipped). No journal is an empty one.
#[must_use]
pub fn read_beside(log: &Path) -> Vec<JournalEntry> {
    let dir = log.parent().unwrap_or_else(|| Path::new("."));
    read(&dir.join(FILE_NAME))
}

/// Reads a journal file (see [`read_beside`]).
#[must_use]
pub fn read(path: &Path) -> Vec<JournalEntry> {
    let Ok(text) = std::fs::read(path) else {
        return Vec::new();
    };
    text.split(|&b| b == b'\n')
        .filter_map(|line| serde_json::from_slice::<JournalEntry>(line).ok())
        .collect()
}

/// An `acknowledged` line's words read back: who ("by Nurse Ada", empty when not given)
/// and, for a fall, what it was (its line ends ": near-miss", or is "false alarm" alone; a
/// name may hold ": " too).
fn who_and_what(e: &JournalEntry) -> (&str, Option<crate::model::alerts::FallCause>) {
    use crate::model::alerts::{AlertKind, FallCause};
    let cause = |w: &str| FallCause::ALL.into_iter().find(|c| c.label() == w);
    let fall = e.key.kind == AlertKind::Fall;
    match e.detail.strip_prefix("by ") {
        Some(rest) => match rest.rsplit_once(": ") {
            Some((by, what)) if fall && cause(what).is_some() => (by, cause(what)),
            _ => (rest, None),
        },
        None => ("", cause(&e.detail).filter(|_| fall)),
    }
}

/// Who acknowledged each fall in a journal and what they found (its `acknowledged` line's
/// words, "by Nurse Ada: fall" or "false alarm"): when, which alert, who, what.
#[must_use]
pub fn fall_answers(
    entries: &[JournalEntry],
) -> Vec<(f64, AlertKey, String, crate::model::alerts::FallCause)> {
    entries
        .iter()
        .filter(|e| e.event == JournalEvent::Acknowledged)
        .filter_map(|e| {
            let (by, what) = who_and_what(e);
            Some((e.t_unix_s, e.key, by.to_owned(), what?))
        })
        .collect()
}

/// The acknowledgements in a journal: when, which alert, and who (their `acknowledged`
/// line's "by Nurse Ada", or a fall's "by Nurse Ada: fall"; empty when not given).
#[must_use]
pub fn acknowledgements(entries: &[JournalEntry]) -> Vec<(f64, AlertKey, String)> {
    entries
        .iter()
        .filter(|e| e.event == JournalEvent::Acknowledged)
        .map(|e| (e.t_unix_s, e.key, who_and_what(e).0.to_owned()))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::alerts::{AlertKind, FallCause};

    fn line(kind: AlertKind, detail: &str) -> JournalEntry {
        serde_json::from_value(serde_json::json!({
            "t_unix_s": 10.0, "event": "acknowledged", "kind": kind, "subject": {"wearer": 1},
            "raised_ms": 0, "detail": detail,
        }))
        .expect("entry")
    }

    #[test]
    fn who_acknowledged_is_read_back_whole() {
        let entries = [
            line(AlertKind::Inactivity, "by Sr: Ada"),
            line(AlertKind::Fall, "by Sr: Ada: near-miss"),
            line(AlertKind::Fall, "by Nurse Ben"),
            line(AlertKind::Fall, "false alarm"),
            line(AlertKind::Inactivity, ""),
        ];
        let by: Vec<String> = acknowledgements(&entries)
            .into_iter()
            .map(|a| a.2)
            .collect();
        assert_eq!(by, ["Sr: Ada", "Sr: Ada", "Nurse Ben", "", ""]);
        let falls = fall_answers(&entries);
        assert_eq!(falls.len(), 2);
        assert_eq!(
            (falls[0].2.as_str(), falls[0].3),
            ("Sr: Ada", FallCause::NearMiss)
        );
    }
}
