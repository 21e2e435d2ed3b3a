//! The recorder: appends every serial read to the session's log, flushing at least every
//! [`FLUSH_EVERY_S`] so that what arrived more than a second before a crash is on disk, and
//! starting a new file at UTC midnight or at [`DEFAULT_MAX_BYTES`].
//!
//! **The disk never decides what the station sees.** A write that fails (a full disk, a
//! folder made read-only, a drive pulled) does not stop the caller: the bytes not written
//! wait in memory, up to [`MAX_PENDING`], and are written to the same file when the disk
//! takes them again, tried after a back-off that doubles from one second to
//! [`MAX_RETRY_S`]. [`Recorder::problem`] says what is wrong meanwhile. A file whose very
//! first write failed is removed, so a full disk leaves no empty logs behind.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::{LogHeader, VERSION, write_record};
use crate::protocol::xbee::ApiMode;

/// Longest time written bytes wait in memory, s.
pub const FLUSH_EVERY_S: f64 = 0.5;
/// Size at which a new log file is started, bytes.
pub const DEFAULT_MAX_BYTES: u64 = 256 << 20;
/// Bytes kept in memory while the disk refuses them, at most (at a busy site's 20 kB/s,
/// about an hour); later ones are counted as lost.
pub const MAX_PENDING: usize = 64 << 20;
/// Longest wait between tries of a disk that refused, s.
pub const MAX_RETRY_S: f64 = 30.0;

/// A log file being written: the disk, or in tests a writer that fails at will.
pub trait LogFile: Write + Send {
    /// Makes what was written durable.
    fn sync(&mut self) -> std::io::Result<()>;
}

impl LogFile for std::fs::File {
    fn sync(&mut self) -> std::io::Result<()> {
        self.sync_data()
    }
}

/// Creates a new log file at a path.
pub type Opener = Arc<dyn Fn(&Path) -> std::io::Result<Box<dyn LogFile>> + Send + Sync>;

/// Log files on the disk, private to their owner, never over an existing one.
#[must_use]
pub fn disk() -> Opener {
    Arc::new(|p: &Path| {
        let f = crate::files::private_file()
            .create_new(true)
            .write(true)
            .open(p)?;
        let f: Box<dyn LogFile> = Box::new(f);
        Ok(f)
    })
}

/// Log files on the disk that refuse every write while `full` is set, as a disk that fills
/// up and frees again would (tests and soaks of the recorder under a full disk).
#[must_use]
pub fn filling(full: Arc<std::sync::atomic::AtomicBool>) -> Opener {
    struct Filling {
        file: std::fs::File,
        full: Arc<std::sync::atomic::AtomicBool>,
    }
    impl Write for Filling {
        fn write(&mut self, b: &[u8]) -> std::io::Result<usize> {
            if self.full.load(std::sync::atomic::Ordering::SeqCst) {
                return Err(std::io::ErrorKind::StorageFull.into());
            }
            self.file.write(b)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            self.file.flush()
        }
    }
    impl LogFile for Filling {
        fn sync(&mut self) -> std::io::Result<()> {
            self.file.sync_data()
        }
    }
    Arc::new(move |p: &Path| {
        let file = crate::files::private_file()
            .create_new(true)
            .write(true)
            .open(p)?;
        let f: Box<dyn LogFile> = Box::new(Filling {
            file,
            full: full.clone(),
        });
        Ok(f)
    })
}

/// The name of a log file begun at `start_us` (Unix µs), without its `.pnslog`:
/// `pns-YYYYMMDD-HHMMSS.mmm`. Names sort in time order: fixed-width UTC time to the
/// millisecond ("~" sorts after ".", for the rare second file in the same millisecond).
#[must_use]
pub fn file_stem(start_us: i64) -> String {
    let secs = start_us.div_euclid(1_000_000);
    let ms = start_us.rem_euclid(1_000_000) / 1000;
    let when = jiff::Timestamp::from_second(secs).unwrap_or(jiff::Timestamp::UNIX_EPOCH);
    format!("pns-{}.{ms:03}", when.strftime("%Y%m%d-%H%M%S"))
}

/// The file of the current segment, once created.
struct Open {
    w: Box<dyn LogFile>,
    path: PathBuf,
    /// Bytes that reached it.
    written: u64,
}

/// Writes session logs into a folder.
pub struct Recorder {
    dir: PathBuf,
    mode: ApiMode,
    source: String,
    max_bytes: u64,
    opener: Opener,
    file: Option<Open>,
    /// The current segment: its UTC day and size so far (written and pending), once begun.
    segment: Option<(i64, u64)>,
    /// Start of the current segment, Unix µs.
    start_us: i64,
    last_flush_s: f64,
    /// Encoded bytes of the segment not yet written (its header first, for a new file).
    pending: Vec<u8>,
    problem: Option<String>,
    retry_at_s: f64,
    backoff_s: f64,
    /// Bytes not recorded because the disk refused them for longer than memory could hold.
    pub lost_bytes: u64,
    /// Files written, in order.
    pub files: Vec<PathBuf>,
}

impl Recorder {
    /// A recorder writing into `dir` (created if missing).
    pub fn new(dir: &Path, mode: ApiMode, source: &str) -> std::io::Result<Self> {
        Self::with_opener(dir, mode, source, disk())
    }

    /// A recorder whose files are created by `opener` (tests: a disk that fills up).
    pub fn with_opener(
        dir: &Path,
        mode: ApiMode,
        source: &str,
        opener: Opener,
    ) -> std::io::Result<Self> {
        crate::files::private_dir_all(dir)?;
        Ok(Self {
            dir: dir.to_owned(),
            mode,
            source: source.to_owned(),
            max_bytes: DEFAULT_MAX_BYTES,
            opener,
            file: None,
            segment: None,
            start_us: 0,
            last_flush_s: 0.0,
            pending: Vec::new(),
            problem: None,
            retry_at_s: f64::NEG_INFINITY,
            backoff_s: 1.0,
            lost_bytes: 0,
            files: Vec::new(),
        })
    }

    /// Starts a new file with the next bytes (the station node's API mode changed: a log
    /// holds one stream as one node wrote it).
    pub fn new_file(&mut self) {
        self.segment = None;
    }

    /// Sets the size at which a new file is started.
    pub fn set_max_bytes(&mut self, max: u64) {
        self.max_bytes = max.max(4096);
    }

    /// What keeps the log from being written, while it lasts ("disk full: 1.2 MB waiting,
    /// retrying in 4 s").
    #[must_use]
    pub fn problem(&self) -> Option<&str> {
        self.problem.as_deref()
    }

    /// Begins a segment at `now_unix_s`: its header waits with its first records.
    fn begin(&mut self, now_unix_s: f64) {
        self.start_us = (now_unix_s * 1e6).round() as i64;
        let header = LogHeader {
            version: VERSION,
            mode: self.mode,
            start_unix_us: self.start_us,
            source: self.source.clone(),
        };
        let head = header.to_bytes();
        let day = (now_unix_s.floor() as i64).div_euclid(86_400);
        self.segment = Some((day, head.len() as u64));
        self.pending.extend_from_slice(&head);
    }

    /// The path of a new file begun at `start_us`.
    fn new_path(&self) -> PathBuf {
        let stem = file_stem(self.start_us);
        let mut path = self.dir.join(format!("{stem}.pnslog"));
        let mut k = 1;
        while path.exists() {
            path = self.dir.join(format!("{stem}~{k}.pnslog"));
            k += 1;
        }
        path
    }

    /// Records bytes read at `now_unix_s`. Never fails on the disk's account (see the
    /// module's words); the error is for callers that want one.
    pub fn write(&mut self, now_unix_s: f64, bytes: &[u8]) -> std::io::Result<()> {
        let day = (now_unix_s.floor() as i64).div_euclid(86_400);
        let rotate = match self.segment {
            None => true,
            Some((d, size)) => d != day || size >= self.max_bytes,
        };
        // A new file only once the last one's bytes are all out (unless the disk refuses).
        if rotate && !self.pending.is_empty() && self.problem.is_none() {
            self.flush_pending(now_unix_s);
        }
        if rotate && self.pending.is_empty() {
            if let Some(mut f) = self.file.take() {
                let _ = f.w.flush().and_then(|()| f.w.sync());
            }
            self.begin(now_unix_s);
        }
        let before = self.pending.len();
        let begun = self.file.is_none() && self.problem.is_none();
        let t_us = ((now_unix_s * 1e6).round() as i64 - self.start_us).max(0) as u64;
        write_record(&mut self.pending, t_us, bytes);
        let added = self.pending.len() - before;
        if self.pending.len() > MAX_PENDING {
            self.pending.truncate(before);
            self.lost_bytes += bytes.len() as u64;
        } else if let Some((_, size)) = &mut self.segment {
            *size += added as u64;
        }
        if begun {
            // A new file is on the disk at once, with its first bytes.
            self.flush_pending(now_unix_s);
        }
        self.tick(now_unix_s)
    }

    /// Writes what waits if [`FLUSH_EVERY_S`] has passed (or, after a refusal, when its
    /// back-off has); call now and then even without data.
    pub fn tick(&mut self, now_unix_s: f64) -> std::io::Result<()> {
        let due = if self.problem.is_some() {
            now_unix_s >= self.retry_at_s
        } else {
            now_unix_s - self.last_flush_s >= FLUSH_EVERY_S
        };
        if due && !self.pending.is_empty() {
            self.flush_pending(now_unix_s);
        }
        Ok(())
    }

    fn flush_pending(&mut self, now_unix_s: f64) {
        self.last_flush_s = now_unix_s;
        let result = self.write_out();
        match result {
            Ok(()) => {
                self.problem = None;
                self.backoff_s = 1.0;
            }
            Err(e) => {
                self.retry_at_s = now_unix_s + self.backoff_s;
                let what = match e.kind() {
                    std::io::ErrorKind::StorageFull => "the disk is full".to_owned(),
                    std::io::ErrorKind::ReadOnlyFilesystem => "the disk is read-only".to_owned(),
                    std::io::ErrorKind::PermissionDenied => {
                        format!("{} may not be written", self.dir.display())
                    }
                    _ => e.to_string(),
                };
                let lost = if self.lost_bytes > 0 {
                    format!(", {} bytes lost", self.lost_bytes)
                } else {
                    String::new()
                };
                self.problem = Some(format!(
                    "recording stopped: {what} ({} kB waiting{lost}; retrying in {:.0} s)",
                    self.pending.len().div_ceil(1000),
                    self.backoff_s
                ));
                self.backoff_s = (self.backoff_s * 2.0).min(MAX_RETRY_S);
            }
        }
    }

    /// Writes the pending bytes, creating the segment's file first if need be; keeps what
    /// could not be written. A file that never took a byte is removed again.
    fn write_out(&mut self) -> std::io::Result<()> {
        if self.file.is_none() {
            let path = self.new_path();
            let w = (self.opener)(&path)?;
            self.files.push(path.clone());
            self.file = Some(Open {
                w,
                path,
                written: 0,
            });
        }
        let Some(f) = &mut self.file else {
            return Ok(());
        };
        let mut done = 0;
        let result = loop {
            if done == self.pending.len() {
                break f.w.flush();
            }
            match f.w.write(&self.pending[done..]) {
                Ok(0) => break Err(std::io::ErrorKind::WriteZero.into()),
                Ok(n) => done += n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(e) => break Err(e),
            }
        };
        f.written += done as u64;
        self.pending.drain(..done);
        if result.is_err() && f.written == 0 {
            // Nothing of it is on the disk: no empty log is left behind.
            let path = f.path.clone();
            self.file = None;
            self.files.retain(|p| *p != path);
            let _ = std::fs::remove_file(&path);
        }
        result
    }

    /// The file being written.
    #[must_use]
    pub fn current(&self) -> Option<&Path> {
        self.file.as_ref().map(|f| f.path.as_path())
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if !self.pending.is_empty() {
            let _ = self.write_out();
        }
        if let Some(f) = &mut self.file {
            let _ = f.w.flush();
            let _ = f.w.sync();
        }
    }
}
