//! Replay of session logs through the same decoder → model path as live: open and index,
//! then play, pause, change speed, seek, step. Time is passed in; nothing here reads a clock.
//!
//! A replay is of one log or of several (a month of the recorder's daily files), read as one
//! stream in time order, and held **a day at a time**, as the live station holds it: at each
//! local midnight of the site the model starts a new day ([`Station::next_day`]), so a month
//! costs what a day does. Opening reads every log once, as a stream, and keeps an index of
//! the local days: where each one's first record is. Showing a time loads its day: the day
//! before is run from the site's configuration (the alerts look back a day) and begins the
//! day, whose records are then read and kept, with a checkpoint (model and decoder) every
//! [`CHECKPOINT_S`] of it. Seeking restores the checkpoint at or before the target and replays
//! the records up to it. The model at time t is thus a function of t and the logs alone, the
//! same however t was reached (played through midnight, or sought), and a day deep in a long
//! log costs what two days cost.
//!
//! What is older than the day before is not carried into a day: each wearer starts it where
//! its track of the day before ended (a live station starts it where its drift correction
//! put it), and an alert still open from two days back is raised again when its condition
//! is first seen in the day before.

use std::path::Path;

use crate::model::Station;
use crate::protocol::Decoder;
use crate::record::LogHeader;

mod days;
mod playback;
pub mod stream;

use days::{DayClock, each_record, to_us, wall_us};

pub use playback::Playback;
use stream::LogFile;

/// Log time between checkpoints, s.
pub const CHECKPOINT_S: f64 = 1800.0;

/// Why a log cannot be replayed.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// It could not be read.
    #[error("cannot read {path}: {cause}")]
    Io {
        /// The file.
        path: String,
        /// Why (shown in the message, so not chained as a source).
        cause: std::io::Error,
    },
    /// It is not a log, or a newer one.
    #[error("{path}: {source}")]
    Format {
        /// The file.
        path: String,
        /// Why.
        source: crate::record::LogError,
    },
    /// No log was given.
    #[error("no log to replay")]
    Empty,
}

/// A record of the day loaded: its wall-clock time, its log, and its payload in the day's
/// bytes.
#[derive(Clone, Copy, Debug)]
struct RecordRef {
    wall_us: i64,
    file: usize,
    start: usize,
    len: usize,
}

#[derive(Clone)]
struct Checkpoint {
    /// Records before it have been applied.
    next_record: usize,
    station: Station,
    decoder: Decoder,
}

/// A local day of the logs, as the index keeps it.
struct Day {
    /// The log its first record is in, and where in its content.
    file: usize,
    offset: u64,
    /// Its records (they may run on into the next logs).
    records: usize,
    /// Wall-clock time of its first and last record, Unix µs.
    first_us: i64,
    last_us: i64,
}

/// Logs opened for replay.
pub struct Replay {
    files: Vec<LogFile>,
    /// The model as the site configures it, before any byte.
    initial: Station,
    /// The header of the first log.
    pub header: LogHeader,
    days: Vec<Day>,
    /// The day loaded, its records' payloads, its records and its checkpoints.
    day: usize,
    /// The day's payloads (a log held in memory: the log itself, nothing copied).
    bytes: std::sync::Arc<[u8]>,
    records: Vec<RecordRef>,
    checkpoints: Vec<Checkpoint>,
    /// Records of the day applied so far.
    next_record: usize,
    station: Station,
    decoder: Decoder,
    /// Bytes skipped because they were damaged, and whether a tail was torn.
    pub damage: (usize, bool),
    /// The model at the end of the day loaded (until taken).
    end: Option<Box<Station>>,
    /// Days loaded so far.
    loads: u64,
    /// Why the day loaded could not be read again, if it could not.
    problem: Option<String>,
    /// Each log's last record, Unix s (its start when it has none).
    file_ends_s: Vec<f64>,
}

impl Replay {
    /// Opens and indexes a log; `initial` is the station as configured before any byte.
    pub fn open(path: &Path, initial: Station) -> Result<Self, ReplayError> {
        Self::open_with(path, |_| initial)
    }

    /// Opens and indexes a log, reading it once as a stream (a FIFO, read once, is held in
    /// memory); `initial` gives the station as configured before any byte, from the log's
    /// header.
    pub fn open_with(
        path: &Path,
        initial: impl FnOnce(&LogHeader) -> Station,
    ) -> Result<Self, ReplayError> {
        Self::open_many(&[path.to_owned()], initial)
    }

    /// Opens logs as one replay, in the time order of their first records (a month of daily
    /// logs, a day split over files); `initial` gives the station before any byte, from the
    /// first log's header. Each log is read once here, and again only for the days shown.
    pub fn open_many(
        paths: &[std::path::PathBuf],
        initial: impl FnOnce(&LogHeader) -> Station,
    ) -> Result<Self, ReplayError> {
        let cap = crate::files::max_input();
        let mut files = Vec::new();
        for path in paths {
            let io = |cause| ReplayError::Io {
                path: path.display().to_string(),
                cause,
            };
            let file = stream::open_log_file(path, cap).map_err(|e| match e {
                stream::OpenError::Io(cause) => io(cause),
                stream::OpenError::Format(source) => ReplayError::Format {
                    path: path.display().to_string(),
                    source,
                },
            })?;
            // Ordered by the wall-clock time of their first record (a log's header may
            // start before its first bytes arrived).
            let mut probe = file
                .source
                .records_capped(file.records_at, Some(cap))
                .map_err(io)?;
            let first = probe.next_record().map_or(0, |r| r.t_us);
            if let Some(cause) = probe.problem.take() {
                return Err(io(cause));
            }
            let key = file
                .header
                .start_unix_us
                .saturating_add(i64::try_from(first).unwrap_or(i64::MAX));
            files.push((key, path.display().to_string(), file));
        }
        files.sort_by_key(|f| f.0);
        let header = files.first().ok_or(ReplayError::Empty)?.2.header.clone();
        let station = initial(&header);
        let names: Vec<String> = files.iter().map(|f| f.1.clone()).collect();
        let files = files.into_iter().map(|f| f.2).collect();
        Self::index(files, station, Some(cap)).map_err(|(k, cause)| ReplayError::Io {
            path: names[k].clone(),
            cause,
        })
    }

    /// Indexes a log held in memory.
    pub fn from_bytes(bytes: Vec<u8>, initial: Station) -> Result<Self, crate::record::LogError> {
        let (header, at) = crate::record::parse_header(&bytes)?;
        let file = LogFile {
            records_at: at as u64,
            header,
            source: stream::Source::Memory(bytes.into()),
        };
        // Memory cannot fail to be read.
        Self::index(vec![file], initial, None).map_err(|_| crate::record::LogError::BadHeader)
    }

    /// Reads every log once, in order, and keeps where each local day starts (no model runs
    /// here: a day is modelled when it is shown). Fails on the first log that cannot be read
    /// (its index, and why).
    fn index(
        files: Vec<LogFile>,
        initial: Station,
        cap: Option<u64>,
    ) -> Result<Self, (usize, std::io::Error)> {
        let header = files[0].header.clone();
        let mut days: Vec<Day> = Vec::new();
        let mut damage = (0, false);
        let mut clock = DayClock::default();
        let mut file_ends_s = Vec::new();
        for (k, file) in files.iter().enumerate() {
            let mut records = file
                .source
                .records_capped(file.records_at, cap)
                .map_err(|e| (k, e))?;
            let mut last_us = file.header.start_unix_us;
            while let Some(r) = records.next_record() {
                let wall_us = wall_us(&file.header, r.t_us);
                last_us = last_us.max(wall_us);
                if clock.is_new_day(initial.zone(), wall_us) || days.is_empty() {
                    days.push(Day {
                        file: k,
                        offset: r.offset,
                        records: 0,
                        first_us: wall_us,
                        last_us: wall_us,
                    });
                }
                if let Some(d) = days.last_mut() {
                    d.records += 1;
                    d.last_us = d.last_us.max(wall_us);
                }
            }
            if let Some(e) = records.problem.take() {
                return Err((k, e));
            }
            damage.0 += records.skipped_bytes;
            damage.1 |= records.torn_tail;
            file_ends_s.push(last_us as f64 / 1e6);
        }
        let mut replay = Self {
            decoder: Decoder::new(header.mode),
            station: initial.clone(),
            initial,
            files,
            header,
            days,
            day: 0,
            bytes: std::sync::Arc::from(Vec::new()),
            records: Vec::new(),
            checkpoints: Vec::new(),
            next_record: 0,
            damage,
            end: None,
            loads: 0,
            problem: None,
            file_ends_s,
        };
        replay.load(0);
        Ok(replay)
    }

    /// Loads day `k` and stands at its start: the model of the day before is run from the
    /// site's configuration (the alerts look back a day: a stretch that runs through midnight
    /// goes on being judged) and begins the day ([`Station::next_day`]); the day's records
    /// are read again, its checkpoints kept, and the model at its end kept
    /// ([`Self::take_end`]).
    fn load(&mut self, k: usize) {
        self.loads += 1;
        self.day = k;
        self.bytes = std::sync::Arc::from(Vec::new());
        self.records = Vec::new();
        self.checkpoints = Vec::new();
        self.next_record = 0;
        self.problem = None;
        self.station = self.initial.clone();
        self.decoder = Decoder::new(self.header.mode);
        let Some(day) = self.days.get(k) else {
            return;
        };
        let from = k
            .checked_sub(1)
            .and_then(|b| self.days.get(b))
            .unwrap_or(day);
        let before = if k == 0 { 0 } else { from.records };
        let wanted = before + day.records;
        let mut seen = 0;
        let mut moved = false;
        let (station, decoder) = (&mut self.station, &mut self.decoder);
        // One log in memory: its records are read where they are.
        let in_memory = match self.files.as_slice() {
            [f] => match &f.source {
                stream::Source::Memory(b) => Some(b.clone()),
                stream::Source::File { .. } => None,
            },
            _ => None,
        };
        let mut bytes: Vec<u8> = Vec::new();
        let records = &mut self.records;
        let read = each_record(
            &self.files,
            (from.file, from.offset),
            wanted,
            |file, at, mode, wall_us, payload| {
                if seen == 0 && (at, wall_us) != (from.offset, from.first_us) {
                    moved = true;
                }
                if seen < before {
                    if decoder.mode() != mode {
                        // A log of another API mode: its bytes start anew.
                        *decoder = Decoder::new(mode);
                    }
                    station.ingest(decoder, wall_us as f64 / 1e6, payload);
                } else {
                    if seen == before && k > 0 {
                        *station = std::mem::take(station).next_day(|_| None);
                    }
                    let start = if in_memory.is_some() {
                        usize::try_from(at).unwrap_or(usize::MAX) + crate::record::RECORD_HEADER
                    } else {
                        bytes.extend_from_slice(payload);
                        bytes.len() - payload.len()
                    };
                    records.push(RecordRef {
                        wall_us,
                        file,
                        start,
                        len: payload.len(),
                    });
                }
                seen += 1;
            },
        );
        self.bytes = in_memory.unwrap_or_else(|| bytes.into());
        self.problem = match read {
            Err(e) => Some(format!("cannot read the day again: {e}")),
            Ok(n) if n < wanted || moved => {
                Some("the logs changed since they were opened: open them again".into())
            }
            Ok(_) => None,
        };
        self.build_checkpoints();
    }

    fn build_checkpoints(&mut self) {
        let mut next_checkpoint_us = i64::MIN;
        let step_us = (CHECKPOINT_S * 1e6) as i64;
        for i in 0..self.records.len() {
            if self.records[i].wall_us >= next_checkpoint_us {
                self.checkpoints.push(self.checkpoint());
                next_checkpoint_us = self.records[i].wall_us.saturating_add(step_us);
            }
            self.apply_record(i);
        }
        if self.checkpoints.is_empty() {
            self.checkpoints.push(self.checkpoint());
        }
        // Back to the day's start, keeping its end.
        let first = self.checkpoints[0].clone();
        let end = std::mem::replace(&mut self.station, first.station.clone());
        self.end = Some(Box::new(end));
        self.restore(first);
    }

    fn checkpoint(&self) -> Checkpoint {
        Checkpoint {
            next_record: self.next_record,
            station: self.station.clone(),
            decoder: self.decoder.clone(),
        }
    }

    fn restore(&mut self, c: Checkpoint) {
        self.next_record = c.next_record;
        self.station = c.station;
        self.decoder = c.decoder;
    }

    fn apply_record(&mut self, i: usize) {
        let r = self.records[i];
        let mode = self.files[r.file].header.mode;
        if self.decoder.mode() != mode {
            // A log of another API mode: its bytes start anew.
            self.decoder = Decoder::new(mode);
        }
        if let Some(bytes) = self.bytes.get(r.start..r.start + r.len) {
            self.station
                .ingest(&mut self.decoder, r.wall_us as f64 / 1e6, bytes);
        }
        self.next_record = i + 1;
    }

    /// The model at the end of the day loaded, once per day loaded (the corrected tracks'
    /// worker starts from it rather than decoding the day again).
    pub fn take_end(&mut self) -> Option<Station> {
        self.end.take().map(|b| *b)
    }

    /// Counts the days loaded: when it changes, the day shown is another, and a view of the
    /// whole day (the corrected tracks) starts anew from [`Self::take_end`].
    #[must_use]
    pub fn loads(&self) -> u64 {
        self.loads
    }

    /// The local days the logs hold: each one's first and last record, Unix s.
    #[must_use]
    pub fn days(&self) -> Vec<(f64, f64)> {
        self.days
            .iter()
            .map(|d| (d.first_us as f64 / 1e6, d.last_us as f64 / 1e6))
            .collect()
    }

    /// The day loaded: its first and last record, Unix s.
    #[must_use]
    pub fn day_shown(&self) -> (f64, f64) {
        self.days.get(self.day).map_or_else(
            || self.span_s(),
            |d| (d.first_us as f64 / 1e6, d.last_us as f64 / 1e6),
        )
    }

    /// What the logs cover: each one from its start to its last record, Unix s (the hours
    /// between them were not recorded).
    #[must_use]
    pub fn covered(&self) -> Vec<(f64, f64)> {
        self.files
            .iter()
            .map(|f| f.header.start_unix_us as f64 / 1e6)
            .zip(self.file_ends_s.iter().copied())
            .collect()
    }

    /// Applies every record of the day loaded (its end: what a report of it shows).
    pub fn run_day(&mut self) {
        while self.next_record < self.records.len() {
            self.apply_record(self.next_record);
        }
    }

    /// Why the day shown could not be read again (a log changed or removed since it was
    /// opened), if it could not.
    #[must_use]
    pub fn problem(&self) -> Option<&str> {
        self.problem.as_deref()
    }

    /// The model as of the current position.
    #[must_use]
    pub fn station(&self) -> &Station {
        &self.station
    }

    /// The model, to change wearer settings (kept across seeks: checkpoints hold the settings
    /// of their time, so a seek re-applies the current ones).
    pub fn station_mut(&mut self) -> &mut Station {
        &mut self.station
    }

    /// The decoder's counters as of the current position.
    #[must_use]
    pub fn decoder(&self) -> &Decoder {
        &self.decoder
    }

    /// Wall-clock span of the logs, Unix seconds: the first log's start to the last record.
    #[must_use]
    pub fn span_s(&self) -> (f64, f64) {
        let t0 = self.header.start_unix_us as f64 / 1e6;
        let t1 = self.days.last().map_or(t0, |d| d.last_us as f64 / 1e6);
        (t0, t1.max(t0))
    }

    /// Wall-clock time of the current position (the last record applied), Unix seconds.
    #[must_use]
    pub fn position_s(&self) -> f64 {
        match self.next_record.checked_sub(1) {
            Some(i) => self.records[i].wall_us as f64 / 1e6,
            None => self
                .day
                .checked_sub(1)
                .and_then(|d| self.days.get(d))
                .map_or_else(|| self.span_s().0, |d| d.last_us as f64 / 1e6),
        }
    }

    /// Whether every record has been applied.
    #[must_use]
    pub fn at_end(&self) -> bool {
        self.day + 1 >= self.days.len() && self.next_record >= self.records.len()
    }

    /// Whether the day loaded is played out and the next one starts by `t_us`.
    fn next_day_by(&self, t_us: i64) -> bool {
        self.next_record >= self.records.len()
            && self
                .days
                .get(self.day + 1)
                .is_some_and(|d| d.first_us <= t_us)
    }

    /// Applies every record up to and including wall-clock time `t_s`.
    pub fn advance_to(&mut self, t_s: f64) {
        let until_us = to_us(t_s);
        loop {
            while let Some(r) = self.records.get(self.next_record) {
                if r.wall_us > until_us {
                    return;
                }
                self.apply_record(self.next_record);
            }
            if !self.next_day_by(until_us) {
                return;
            }
            self.load(self.day + 1);
        }
    }

    /// Applies the next record only (the "step" of the replay bar).
    pub fn step(&mut self) {
        if self.next_day_by(i64::MAX) {
            self.load(self.day + 1);
        }
        if self.next_record < self.records.len() {
            self.apply_record(self.next_record);
        }
    }

    /// Moves to wall-clock time `t_s`, forwards or backwards.
    pub fn seek(&mut self, t_s: f64) {
        let to = to_us(t_s);
        let k = self
            .days
            .partition_point(|d| d.first_us <= to)
            .saturating_sub(1);
        if k != self.day {
            self.load(k);
        }
        let target = self.records.partition_point(|r| r.wall_us <= to);
        if target < self.next_record || self.checkpoint_after(self.next_record, target) {
            let c = self
                .checkpoints
                .partition_point(|c| c.next_record <= target)
                .saturating_sub(1);
            if let Some(c) = self.checkpoints.get(c).cloned() {
                self.restore(c);
            }
        }
        while self.next_record < target {
            self.apply_record(self.next_record);
        }
    }

    fn checkpoint_after(&self, from: usize, to: usize) -> bool {
        self.checkpoints
            .iter()
            .any(|c| c.next_record > from && c.next_record <= to)
    }

    /// Plays to the end.
    pub fn run_to_end(&mut self) {
        let last = self.days.len().saturating_sub(1);
        if self.day != last {
            self.load(last);
        }
        while self.next_record < self.records.len() {
            self.apply_record(self.next_record);
        }
    }
}
