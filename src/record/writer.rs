//! The recorder: appends every serial read to the session's log, flushing at least every
//! [`FLUSH_EVERY_S`] so that what arrived more than a second before a crash is on disk, and
//! starting a new file at UTC midnight or at [`DEFAULT_MAX_BYTES`].

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use super::{LogHeader, VERSION, write_record};
use crate::protocol::xbee::ApiMode;

/// Longest time written bytes wait in memory, s.
pub const FLUSH_EVERY_S: f64 = 0.5;
/// Size at which a new log file is started, bytes.
pub const DEFAULT_MAX_BYTES: u64 = 256 << 20;

/// Writes session logs into a folder.
pub struct Recorder {
    dir: PathBuf,
    mode: ApiMode,
    source: String,
    max_bytes: u64,
    file: Option<(BufWriter<File>, PathBuf, i64, u64)>,
    /// Start of the current file, Unix µs.
    start_us: i64,
    last_flush_s: f64,
    scratch: Vec<u8>,
    /// Files written, in order.
    pub files: Vec<PathBuf>,
}

impl Recorder {
    /// A recorder writing into `dir` (created if missing).
    pub fn new(dir: &Path, mode: ApiMode, source: &str) -> std::io::Result<Self> {
        crate::files::private_dir_all(dir)?;
        Ok(Self {
            dir: dir.to_owned(),
            mode,
            source: source.to_owned(),
            max_bytes: DEFAULT_MAX_BYTES,
            file: None,
            start_us: 0,
            last_flush_s: 0.0,
            scratch: Vec::new(),
            files: Vec::new(),
        })
    }

    /// Sets the size at which a new file is started.
    pub fn set_max_bytes(&mut self, max: u64) {
        self.max_bytes = max.max(4096);
    }

    fn open(&mut self, now_unix_s: f64) -> std::io::Result<()> {
        let secs = now_unix_s.floor() as i64;
        let ms = ((now_unix_s - now_unix_s.floor()) * 1000.0).floor() as u32;
        let when = chrono::DateTime::from_timestamp(secs, ms * 1_000_000).unwrap_or_default();
        // Names sort in time order: fixed-width UTC time to the millisecond ("~" sorts after
        // ".", for the rare second file in the same millisecond).
        let stem = format!("pns-{}", when.format("%Y%m%d-%H%M%S%.3f"));
        let mut path = self.dir.join(format!("{stem}.pnslog"));
        let mut k = 1;
        while path.exists() {
            path = self.dir.join(format!("{stem}~{k}.pnslog"));
            k += 1;
        }
        self.start_us = (now_unix_s * 1e6).round() as i64;
        let header = LogHeader {
            version: VERSION,
            mode: self.mode,
            start_unix_us: self.start_us,
            source: self.source.clone(),
        };
        let file = crate::files::private_file()
            .create_new(true)
            .write(true)
            .open(&path)?;
        let mut w = BufWriter::with_capacity(1 << 16, file);
        let head = header.to_bytes();
        w.write_all(&head)?;
        w.flush()?;
        let day = secs.div_euclid(86_400);
        self.files.push(path.clone());
        self.file = Some((w, path, day, head.len() as u64));
        self.last_flush_s = now_unix_s;
        Ok(())
    }

    /// Records bytes read at `now_unix_s`.
    pub fn write(&mut self, now_unix_s: f64, bytes: &[u8]) -> std::io::Result<()> {
        let day = (now_unix_s.floor() as i64).div_euclid(86_400);
        let rotate = match &self.file {
            None => true,
            Some((_, _, d, size)) => *d != day || *size >= self.max_bytes,
        };
        if rotate {
            if let Some((mut w, ..)) = self.file.take() {
                w.flush()?;
                w.get_ref().sync_data()?;
            }
            self.open(now_unix_s)?;
        }
        self.scratch.clear();
        let t_us = ((now_unix_s * 1e6).round() as i64 - self.start_us).max(0) as u64;
        write_record(&mut self.scratch, t_us, bytes);
        if let Some((w, _, _, size)) = &mut self.file {
            w.write_all(&self.scratch)?;
            *size += self.scratch.len() as u64;
        }
        self.tick(now_unix_s)
    }

    /// Flushes if bytes have waited [`FLUSH_EVERY_S`]; call now and then even without data.
    pub fn tick(&mut self, now_unix_s: f64) -> std::io::Result<()> {
        if now_unix_s - self.last_flush_s >= FLUSH_EVERY_S
            && let Some((w, ..)) = &mut self.file
        {
            w.flush()?;
            self.last_flush_s = now_unix_s;
        }
        Ok(())
    }

    /// The file being written.
    #[must_use]
    pub fn current(&self) -> Option<&Path> {
        self.file.as_ref().map(|(_, p, ..)| p.as_path())
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if let Some((w, ..)) = &mut self.file {
            let _ = w.flush();
            let _ = w.get_ref().sync_data();
        }
    }
}
