//! Events on their way to the broker, kept on disk until the broker has them.
//!
//! One JSON event a line (`mqtt-outbox.jsonl` in the logs' folder), appended and flushed as
//! each event happens, so a station that is stopped while the broker is away delivers what
//! it held when it runs again. An event leaves when the broker has it: the station reads its
//! own events back from its subscription, which only a message the broker accepted reaches;
//! a line `{"confirmed":"<id>"}` then says so in the file. The file is rewritten (atomically)
//! with only what waits when it empties, and after every [`COMPACT_EVERY`] confirmations. It holds at most [`CAP`] events: past that the oldest go, and how many is
//! counted and said.

use std::collections::VecDeque;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The outbox file's name in the logs' folder.
pub const FILE_NAME: &str = "mqtt-outbox.jsonl";

/// Events held at most (about 3 MB: days of alerts, hours of a broker away at 20 wearers).
pub const CAP: usize = 10_000;

/// Confirmations between rewrites of the file.
pub const COMPACT_EVERY: usize = 256;

/// One event waiting.
#[derive(Clone, Debug, PartialEq)]
pub struct Waiting {
    /// Its id.
    pub id: String,
    /// The event's JSON.
    pub payload: Vec<u8>,
    /// When it was last sent in this connection.
    pub sent: Option<Instant>,
    /// When it was first sent (in any connection of this run).
    pub first_sent: Option<Instant>,
}

/// Events not yet confirmed, oldest first.
#[derive(Debug)]
pub struct Outbox {
    path: Option<PathBuf>,
    file: Option<std::fs::File>,
    waiting: VecDeque<Waiting>,
    cap: usize,
    /// Events dropped because the outbox was full.
    pub dropped: u64,
    /// Confirmed since the file was last rewritten.
    confirmed_since_rewrite: usize,
    /// Lines in the file (it is rewritten when they pass twice the cap).
    lines: usize,
    /// Why the file cannot be written (the events are still held in memory).
    pub problem: Option<String>,
}

impl Outbox {
    /// An outbox in memory only.
    #[must_use]
    pub fn in_memory(cap: usize) -> Self {
        Self {
            path: None,
            file: None,
            waiting: VecDeque::new(),
            cap: cap.max(1),
            dropped: 0,
            confirmed_since_rewrite: 0,
            lines: 0,
            problem: None,
        }
    }

    /// The outbox of file `path`, with what an earlier run left in it. Lines that are not
    /// events are named in the notes and left out.
    #[must_use]
    pub fn open(path: &Path, cap: usize) -> (Self, Vec<String>) {
        let mut notes = Vec::new();
        let mut out = Self::in_memory(cap);
        out.path = Some(path.to_owned());
        match std::fs::read(path) {
            Ok(text) => {
                // Line by line, as bytes: a torn or garbled line is that line alone.
                for (i, line) in text.split(|b| *b == b'\n').enumerate() {
                    if line.iter().all(u8::is_ascii_whitespace) {
                        continue;
                    }
                    let v: Option<serde_json::Value> = serde_json::from_slice(line).ok();
                    let confirmed = v
                        .as_ref()
                        .and_then(|v| v.get("confirmed"))
                        .and_then(serde_json::Value::as_str);
                    let id = v
                        .as_ref()
                        .and_then(|v| v.get("id"))
                        .and_then(serde_json::Value::as_str);
                    match (confirmed, id) {
                        (Some(c), _) => out.waiting.retain(|w| w.id != c),
                        (None, Some(id)) => out.hold(id.to_owned(), line.to_vec()),
                        (None, None) => notes.push(format!(
                            "{} line {}: not an event; left out",
                            path.display(),
                            i + 1
                        )),
                    }
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => {
                // Not read, so not rewritten: the file is left for someone to look at, and
                // this run's events go to a new one beside it.
                let aside = path.with_extension("jsonl.unreadable");
                let _ = std::fs::rename(path, &aside);
                notes.push(format!(
                    "{}: cannot be read ({e}); moved to {}",
                    path.display(),
                    aside.display()
                ));
                return (out, notes);
            }
        }
        // What was confirmed, torn or dropped goes from the file too.
        out.rewrite();
        (out, notes)
    }

    /// Adds an event (its id must be new: one already waiting is not added twice).
    pub fn push(&mut self, id: String, payload: Vec<u8>) {
        if self.waiting.iter().any(|w| w.id == id) {
            return;
        }
        // When full, the oldest goes from memory at once and from the file at the next
        // rewrite (a reader of the file keeps the newest `cap` too).
        self.hold(id, payload.clone());
        self.append_line(payload);
    }

    /// Appends a line saying what memory already holds (an event added, one confirmed); or,
    /// when the file has grown to twice the cap, writes it anew from memory instead.
    fn append_line(&mut self, mut line: Vec<u8>) {
        if self.lines >= 2 * self.cap {
            self.rewrite();
            return;
        }
        if self.path.is_some() {
            self.lines += 1;
            line.push(b'\n');
            let written = self
                .append_file()
                .and_then(|f| f.write_all(&line).and_then(|()| f.flush()));
            self.note(written);
        }
    }

    fn hold(&mut self, id: String, payload: Vec<u8>) {
        while self.waiting.len() >= self.cap {
            self.waiting.pop_front();
            self.dropped += 1;
        }
        self.waiting.push_back(Waiting {
            id,
            payload,
            sent: None,
            first_sent: None,
        });
    }

    /// The broker has event `id`: it leaves. Whether it was waiting.
    pub fn confirm(&mut self, id: &str) -> bool {
        let Some(i) = self.waiting.iter().position(|w| w.id == id) else {
            return false;
        };
        self.waiting.remove(i);
        self.confirmed_since_rewrite += 1;
        if self.waiting.is_empty() {
            // Nothing waits: the file is emptied where it is (cheaper than a rewrite, which
            // would follow almost every event).
            self.confirmed_since_rewrite = 0;
            self.lines = 0;
            if self.path.is_some() {
                let emptied = self.append_file().and_then(|f| f.set_len(0));
                self.note(emptied);
            }
        } else if self.confirmed_since_rewrite >= COMPACT_EVERY {
            self.rewrite();
        } else {
            self.append_line(
                serde_json::json!({ "confirmed": id })
                    .to_string()
                    .into_bytes(),
            );
        }
        true
    }

    /// The events to send now: those not sent in this connection, or sent longer ago than
    /// `resend_after_s` without being confirmed; at most `max_unconfirmed` sent and not yet
    /// confirmed at a time. Marks them sent at `now`.
    pub fn due(
        &mut self,
        now: Instant,
        resend_after_s: f64,
        max_unconfirmed: usize,
    ) -> Vec<(String, Vec<u8>)> {
        let mut out = Vec::new();
        for w in self.waiting.iter_mut().take(max_unconfirmed) {
            let due = w
                .sent
                .is_none_or(|s| now.duration_since(s).as_secs_f64() >= resend_after_s);
            if due {
                w.sent = Some(now);
                w.first_sent.get_or_insert(now);
                out.push((w.id.clone(), w.payload.clone()));
            }
        }
        out
    }

    /// A new connection: every waiting event is sent again.
    pub fn connection_lost(&mut self) {
        for w in &mut self.waiting {
            w.sent = None;
            // Its time going out counts from this connection (a long outage is not a broker
            // refusing it).
            w.first_sent = None;
        }
    }

    /// A sent event the client did not take: it is due again.
    pub fn unsend(&mut self, id: &str) {
        if let Some(w) = self.waiting.iter_mut().find(|w| w.id == id) {
            w.sent = None;
        }
    }

    /// How long the oldest event sent and not yet confirmed has been going out, s.
    #[must_use]
    pub fn unconfirmed_for_s(&self, now: Instant) -> Option<f64> {
        self.waiting
            .iter()
            .filter_map(|w| w.first_sent)
            .min()
            .map(|t| now.duration_since(t).as_secs_f64())
    }

    /// Events waiting.
    #[must_use]
    pub fn len(&self) -> usize {
        self.waiting.len()
    }

    /// No event waits.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.waiting.is_empty()
    }

    fn append_file(&mut self) -> std::io::Result<&mut std::fs::File> {
        if self.file.is_none() {
            let path = self.path.as_ref().ok_or(std::io::ErrorKind::NotFound)?;
            if let Some(dir) = path.parent() {
                crate::files::private_dir_all(dir)?;
            }
            self.file = Some(
                crate::files::private_file()
                    .create(true)
                    .append(true)
                    .open(path)?,
            );
        }
        self.file
            .as_mut()
            .ok_or_else(|| std::io::ErrorKind::NotFound.into())
    }

    /// Writes the file anew with what waits (atomically: a crash leaves the old or the new).
    fn rewrite(&mut self) {
        self.confirmed_since_rewrite = 0;
        self.lines = self.waiting.len();
        let Some(path) = self.path.clone() else {
            return;
        };
        self.file = None;
        let mut text = Vec::new();
        for w in &self.waiting {
            text.extend_from_slice(&w.payload);
            text.push(b'\n');
        }
        let r = path
            .parent()
            .map_or(Ok(()), crate::files::private_dir_all)
            .and_then(|()| crate::record::write_atomically(&path, &text));
        self.note(r);
    }

    fn note(&mut self, r: std::io::Result<()>) {
        self.problem = r.err().map(|e| {
            let path = self.path.as_deref().unwrap_or(Path::new("?"));
            format!(
                "events for the broker not saved in {}: {e} (held in memory)",
                path.display()
            )
        });
    }
}

/// The `"id"` of an event's JSON.
#[must_use]
pub fn event_id(json: &[u8]) -> Option<String> {
    let v: serde_json::Value = serde_json::from_slice(json).ok()?;
    v.get("id")?.as_str().map(str::to_owned)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ev(id: &str) -> (String, Vec<u8>) {
        (id.to_owned(), format!(r#"{{"id":"{id}"}}"#).into_bytes())
    }

    #[test]
    fn what_waits_survives_a_restart_and_leaves_when_confirmed() {
        let dir = std::env::temp_dir().join(format!("pns-outbox-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join(FILE_NAME);
        let (mut o, notes) = Outbox::open(&path, 10);
        assert!(notes.is_empty());
        for id in ["a", "b", "c"] {
            let (i, p) = ev(id);
            o.push(i, p);
        }
        o.push(ev("b").0, ev("b").1);
        assert_eq!(o.len(), 3);
        assert!(o.confirm("a"));
        assert!(!o.confirm("a"));
        drop(o);
        // A torn line at the end, as a crash leaves it.
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .expect("open");
        f.write_all(b"\xff\xfe not text\n{\"id\":\"d")
            .expect("write");
        let (mut o, notes) = Outbox::open(&path, 10);
        assert_eq!(notes.len(), 2, "a garbled line and a torn one: {notes:?}");
        assert!(notes[0].contains("line"), "{notes:?}");
        let now = Instant::now();
        let due: Vec<String> = o.due(now, 5.0, 8).into_iter().map(|(i, _)| i).collect();
        // "a" was confirmed: it stays gone.
        assert_eq!(due, ["b", "c"], "what waited");
        assert!(o.due(now, 5.0, 8).is_empty(), "sent, not yet due again");
        o.connection_lost();
        assert_eq!(o.due(now, 5.0, 8).len(), 2);
        assert!(o.confirm("b") && o.confirm("c"));
        assert!(o.is_empty());
        let (o, _) = Outbox::open(&path, 10);
        assert!(o.is_empty());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_full_outbox_drops_the_oldest_and_counts_them() {
        let mut o = Outbox::in_memory(3);
        for i in 0..5 {
            let (id, p) = ev(&i.to_string());
            o.push(id, p);
        }
        assert_eq!(o.len(), 3);
        assert_eq!(o.dropped, 2);
        // On disk too, the file stays within twice the cap and a reader keeps the newest.
        let dir = std::env::temp_dir().join(format!("pns-outbox-full-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let path = dir.join(FILE_NAME);
        let (mut f, _) = Outbox::open(&path, 3);
        for i in 0..50 {
            let (id, p) = ev(&i.to_string());
            f.push(id, p);
        }
        let lines = std::fs::read_to_string(&path)
            .expect("file")
            .lines()
            .count();
        assert!(lines <= 6, "{lines} lines");
        let (g, _) = Outbox::open(&path, 3);
        let kept: Vec<String> = g.waiting.iter().map(|w| w.id.clone()).collect();
        assert_eq!(kept, ["47", "48", "49"]);
        let _ = std::fs::remove_dir_all(&dir);
        let ids: Vec<String> = o
            .due(Instant::now(), 1.0, 2)
            .into_iter()
            .map(|(i, _)| i)
            .collect();
        assert_eq!(ids, ["2", "3"], "at most two unconfirmed");
    }
}
