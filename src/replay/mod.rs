//! Replay of a session log through the same decoder → model path as live: open and index,
//! then play, pause, change speed, seek, step. Time is passed in; nothing here reads a clock.
//!
//! Opening decodes the whole log once and keeps a checkpoint (model and decoder state) every
//! [`CHECKPOINT_S`] of log time. Seeking restores the checkpoint at or before the target and
//! replays the records up to it, so the model at time t is the same however t was reached.

use std::path::Path;

use crate::model::Station;
use crate::protocol::Decoder;
use crate::record::{LogHeader, Records, parse_header};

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
}

#[derive(Clone, Copy, Debug)]
struct RecordRef {
    t_us: u64,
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

/// A log opened for replay.
pub struct Replay {
    bytes: Vec<u8>,
    /// The log's header.
    pub header: LogHeader,
    records: Vec<RecordRef>,
    checkpoints: Vec<Checkpoint>,
    /// Records applied so far.
    next_record: usize,
    station: Station,
    decoder: Decoder,
    /// Bytes skipped because they were damaged, and whether the tail was torn.
    pub damage: (usize, bool),
    /// The model at the log's end, as the checkpoints' pass left it (until taken), when
    /// asked for ([`Self::open_keeping_end`]).
    end: Option<Box<Station>>,
    keep_end: bool,
}

impl Replay {
    /// Opens and indexes a log; `initial` is the station as configured before any byte.
    pub fn open(path: &Path, initial: Station) -> Result<Self, ReplayError> {
        Self::open_with(path, |_| initial)
    }

    /// Opens and indexes a log, reading it once (a FIFO can be read only once); `initial`
    /// gives the station as configured before any byte, from the log's header.
    pub fn open_with(
        path: &Path,
        initial: impl FnOnce(&LogHeader) -> Station,
    ) -> Result<Self, ReplayError> {
        Self::open_as(path, initial, false)
    }

    /// Like [`Self::open_with`], keeping the model at the log's end for [`Self::take_end`]
    /// (a view that runs a worker over the whole log).
    pub fn open_keeping_end(
        path: &Path,
        initial: impl FnOnce(&LogHeader) -> Station,
    ) -> Result<Self, ReplayError> {
        Self::open_as(path, initial, true)
    }

    fn open_as(
        path: &Path,
        initial: impl FnOnce(&LogHeader) -> Station,
        keep_end: bool,
    ) -> Result<Self, ReplayError> {
        let bytes = crate::files::read_maybe_gz_within(
            path,
            crate::files::max_input(),
            Some((crate::record::MAGIC, "a pns-station log")),
        )
        .map_err(|cause| ReplayError::Io {
            path: path.display().to_string(),
            cause,
        })?;
        let format = |source| ReplayError::Format {
            path: path.display().to_string(),
            source,
        };
        let (header, _) = parse_header(&bytes).map_err(format)?;
        Self::index(bytes, initial(&header), keep_end).map_err(format)
    }

    /// Indexes a log held in memory.
    pub fn from_bytes(bytes: Vec<u8>, initial: Station) -> Result<Self, crate::record::LogError> {
        Self::index(bytes, initial, false)
    }

    fn index(
        bytes: Vec<u8>,
        initial: Station,
        keep_end: bool,
    ) -> Result<Self, crate::record::LogError> {
        let (header, start) = parse_header(&bytes)?;
        let mut it = Records::new(&bytes, start);
        let records: Vec<RecordRef> = it
            .by_ref()
            .map(|r| RecordRef {
                t_us: r.t_us,
                start: r.offset + crate::record::RECORD_HEADER,
                len: r.bytes.len(),
            })
            .collect();
        let damage = (it.skipped_bytes, it.torn_tail);
        let decoder = Decoder::new(header.mode);
        let mut replay = Self {
            bytes,
            header,
            records,
            checkpoints: Vec::new(),
            next_record: 0,
            station: initial,
            decoder,
            damage,
            end: None,
            keep_end,
        };
        replay.build_checkpoints();
        Ok(replay)
    }

    fn build_checkpoints(&mut self) {
        let mut next_checkpoint_us = 0u64;
        let step_us = (CHECKPOINT_S * 1e6) as u64;
        for i in 0..self.records.len() {
            if self.records[i].t_us >= next_checkpoint_us {
                self.checkpoints.push(self.checkpoint());
                next_checkpoint_us = self.records[i].t_us + step_us;
            }
            self.apply_record(i);
        }
        // Back to the start, keeping the end when asked for.
        if let Some(first) = self.checkpoints.first().cloned() {
            let end = std::mem::replace(&mut self.station, first.station.clone());
            if self.keep_end {
                self.end = Some(Box::new(end));
            }
            self.restore(first);
        }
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

    /// Wall-clock time of log time `t_us`, Unix seconds.
    fn wall_s(&self, t_us: u64) -> f64 {
        self.header.start_unix_us as f64 / 1e6 + t_us as f64 / 1e6
    }

    fn apply_record(&mut self, i: usize) {
        let r = self.records[i];
        let t = self.wall_s(r.t_us);
        if let Some(bytes) = self.bytes.get(r.start..r.start + r.len) {
            self.station.ingest(&mut self.decoder, t, bytes);
        }
        self.next_record = i + 1;
    }

    /// The model at the log's end, once (the corrected tracks' worker starts from it rather
    /// than decoding the log again).
    pub fn take_end(&mut self) -> Option<Station> {
        self.end.take().map(|b| *b)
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

    /// Wall-clock span of the log, Unix seconds.
    #[must_use]
    pub fn span_s(&self) -> (f64, f64) {
        let last = self.records.last().map_or(0, |r| r.t_us);
        (self.wall_s(0), self.wall_s(last))
    }

    /// Wall-clock time of the current position (the last record applied), Unix seconds.
    #[must_use]
    pub fn position_s(&self) -> f64 {
        self.next_record
            .checked_sub(1)
            .and_then(|i| self.records.get(i))
            .map_or_else(|| self.span_s().0, |r| self.wall_s(r.t_us))
    }

    /// Whether every record has been applied.
    #[must_use]
    pub fn at_end(&self) -> bool {
        self.next_record >= self.records.len()
    }

    /// Applies every record up to and including wall-clock time `t_s`.
    pub fn advance_to(&mut self, t_s: f64) {
        while let Some(r) = self.records.get(self.next_record) {
            if self.wall_s(r.t_us) > t_s {
                break;
            }
            self.apply_record(self.next_record);
        }
    }

    /// Applies the next record only (the "step" of the replay bar).
    pub fn step(&mut self) {
        if !self.at_end() {
            self.apply_record(self.next_record);
        }
    }

    /// Moves to wall-clock time `t_s`, forwards or backwards.
    pub fn seek(&mut self, t_s: f64) {
        let target = self.records.partition_point(|r| self.wall_s(r.t_us) <= t_s);
        if target < self.next_record || self.checkpoint_after(self.next_record, target) {
            let k = self
                .checkpoints
                .partition_point(|c| c.next_record <= target)
                .saturating_sub(1);
            if let Some(c) = self.checkpoints.get(k).cloned() {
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
        while !self.at_end() {
            self.apply_record(self.next_record);
        }
    }
}

/// A replay clock: play, pause, speed, the position it has reached. Pure: pass the real
/// elapsed time in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Playback {
    /// Playing (else paused).
    pub playing: bool,
    /// Log seconds per real second, 1 ..= 10 000.
    pub speed: f64,
    /// Current log time, Unix seconds.
    pub t_s: f64,
}

impl Playback {
    /// The allowed speeds: real time to a day in under ten seconds, in steps a caregiver
    /// can tell apart.
    pub const SPEEDS: [f64; 11] = [
        1.0, 2.0, 5.0, 10.0, 30.0, 60.0, 100.0, 300.0, 1000.0, 3600.0, 10_000.0,
    ];

    /// Paused at `t_s`, 1×.
    #[must_use]
    pub fn new(t_s: f64) -> Self {
        Self {
            playing: false,
            speed: 1.0,
            t_s,
        }
    }

    /// Advances by `real_dt_s` real seconds; returns the new log time.
    pub fn tick(&mut self, real_dt_s: f64) -> f64 {
        if self.playing {
            self.t_s += real_dt_s.max(0.0) * self.speed;
        }
        self.t_s
    }

    /// One speed step up or down.
    pub fn faster(&mut self, up: bool) {
        let i = Self::SPEEDS
            .iter()
            .position(|s| *s >= self.speed)
            .unwrap_or(Self::SPEEDS.len() - 1);
        let j = if up {
            (i + 1).min(Self::SPEEDS.len() - 1)
        } else {
            i.saturating_sub(1)
        };
        self.speed = Self::SPEEDS[j];
    }
}
