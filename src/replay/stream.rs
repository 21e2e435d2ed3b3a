//! A log's records read as a stream, a window at a time: a month-long log (or a month of
//! daily logs) is read without holding it, and a day of it is read again from where the
//! index says it starts ([`Source::records_from`]).

use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::record::{LogHeader, RECORD_HEADER, Records, parse_header};

/// The longest record: its head and the longest payload.
const MAX_RECORD: usize = RECORD_HEADER + u16::MAX as usize;
/// Bytes read at a time (a window holds at least two of the longest records more).
const WINDOW: usize = 1 << 20;

/// One log of a replay: where its bytes are, and what its header says.
#[derive(Clone, Debug)]
pub struct LogFile {
    /// Where it is read from.
    pub source: Source,
    /// Its header.
    pub header: LogHeader,
    /// Where its first record starts in its content.
    pub records_at: u64,
}

/// Where a log's bytes are.
#[derive(Clone, Debug)]
pub enum Source {
    /// In memory (a live source's day, a FIFO read once, a test's log).
    Memory(Arc<[u8]>),
    /// A regular file, read again for each day shown (gunzipped from its start if gzip).
    File {
        /// The file.
        path: PathBuf,
        /// Whether it is gzip.
        gzip: bool,
    },
}

impl Source {
    /// The content from offset `at` on.
    fn reader_at(&self, at: u64) -> std::io::Result<Box<dyn Read + Send>> {
        match self {
            Source::Memory(b) => {
                let mut c = std::io::Cursor::new(b.clone());
                c.set_position(at);
                Ok(Box::new(c))
            }
            Source::File { path, gzip: false } => {
                let mut f = std::fs::File::open(path)?;
                std::io::Seek::seek(&mut f, std::io::SeekFrom::Start(at))?;
                Ok(Box::new(f))
            }
            Source::File { path, gzip: true } => {
                let f = std::fs::File::open(path)?;
                let mut d = flate2::read::MultiGzDecoder::new(std::io::BufReader::new(f));
                std::io::copy(&mut (&mut d).take(at), &mut std::io::sink())?;
                Ok(Box::new(d))
            }
        }
    }

    /// The records from content offset `at` on (a record's start, from the index).
    pub fn records_from(&self, at: u64) -> std::io::Result<RecordStream> {
        self.records_capped(at, None)
    }

    /// The same, reading no more than `cap` bytes of content in all.
    pub fn records_capped(&self, at: u64, cap: Option<u64>) -> std::io::Result<RecordStream> {
        let mut s = RecordStream::new(self.reader_at(at)?, at, cap);
        // A gzip cut short or damaged past some point yields what came before (as a torn
        // plain log does); a plain file that cannot be read on is a problem.
        s.gzip = matches!(self, Source::File { gzip: true, .. });
        Ok(s)
    }
}

/// Why a log cannot be opened.
#[derive(Debug)]
pub enum OpenError {
    /// It cannot be read.
    Io(std::io::Error),
    /// It is not a log, or a newer one.
    Format(crate::record::LogError),
}

impl From<std::io::Error> for OpenError {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e)
    }
}

/// Opens a log for streaming: a regular file stays on disk (and is read a window at a time);
/// anything else (a FIFO, a pipe) is read once into memory, within `cap` bytes. The log's
/// magic is checked first, so that what is not a log is refused at once.
pub fn open_log_file(path: &Path, cap: u64) -> Result<LogFile, OpenError> {
    let regular = std::fs::metadata(path)?.is_file();
    if !regular {
        let bytes = crate::files::read_maybe_gz_within(
            path,
            cap,
            Some((crate::record::MAGIC, "a pns-station log")),
        )?;
        return of_memory(bytes.into()).map_err(OpenError::Format);
    }
    let mut f = std::fs::File::open(path)?;
    let mut magic = [0u8; 2];
    let n = f.read(&mut magic)?;
    let source = Source::File {
        path: path.to_owned(),
        gzip: crate::files::is_gzip(&magic[..n]),
    };
    // The header: at most its fixed part and the longest source.
    let mut head = Vec::new();
    source
        .reader_at(0)?
        .take((22 + crate::record::MAX_SOURCE + 2) as u64)
        .read_to_end(&mut head)
        .or_else(|e| if head.is_empty() { Err(e) } else { Ok(0) })?;
    let (header, at) = parse_header(&head).map_err(OpenError::Format)?;
    Ok(LogFile {
        source,
        header,
        records_at: at as u64,
    })
}

/// A log held in memory.
pub fn of_memory(bytes: Arc<[u8]>) -> Result<LogFile, crate::record::LogError> {
    let (header, at) = parse_header(&bytes)?;
    Ok(LogFile {
        source: Source::Memory(bytes),
        header,
        records_at: at as u64,
    })
}

/// A record read from a stream: where it starts in the log's content, its time (µs since
/// the log's start) and where its payload is in the stream's window ([`RecordStream::bytes`]).
#[derive(Clone, Copy, Debug)]
pub struct At {
    /// Offset of the record in the log's content.
    pub offset: u64,
    /// Receive time, µs since the log's start.
    pub t_us: u64,
    start: usize,
    len: usize,
}

/// The records of a log's content, read a window at a time with the same rules as
/// [`Records`]: a damaged record is skipped by hunting for the next good one, a torn last
/// record ends the log cleanly.
pub struct RecordStream {
    input: Box<dyn Read + Send>,
    buf: Vec<u8>,
    /// Where parsing goes on in `buf`.
    pos: usize,
    /// Content offset of `buf[0]`.
    base: u64,
    eof: bool,
    /// Content bytes read so far, and the most allowed (`None`: no cap).
    read: u64,
    cap: Option<u64>,
    /// Bytes skipped because they were damaged.
    pub skipped_bytes: usize,
    /// Whether the content ended inside a record.
    pub torn_tail: bool,
    /// Why reading stopped early (an I/O error, the cap), if it did.
    pub problem: Option<std::io::Error>,
    /// A gzip stream: an error past its first bytes ends it quietly.
    gzip: bool,
}

impl RecordStream {
    /// Records of `input`, whose first byte is at content offset `base`, reading at most
    /// `cap` bytes of content in all (more is a [`Self::problem`]).
    #[must_use]
    pub fn new(input: Box<dyn Read + Send>, base: u64, cap: Option<u64>) -> Self {
        Self {
            input,
            buf: Vec::new(),
            pos: 0,
            base,
            eof: false,
            read: base,
            cap,
            skipped_bytes: 0,
            torn_tail: false,
            problem: None,
            gzip: false,
        }
    }

    /// The payload of a record just read (valid until the next call to [`Self::next`]).
    #[must_use]
    pub fn bytes(&self, at: &At) -> &[u8] {
        &self.buf[at.start..at.start + at.len]
    }

    fn fill(&mut self) {
        self.buf.drain(..self.pos);
        self.base += self.pos as u64;
        self.pos = 0;
        while !self.eof && self.buf.len() < WINDOW {
            let old = self.buf.len();
            self.buf.resize(WINDOW, 0);
            match self.input.read(&mut self.buf[old..]) {
                Ok(0) => {
                    self.buf.truncate(old);
                    self.eof = true;
                }
                Ok(n) => {
                    self.buf.truncate(old + n);
                    self.read += n as u64;
                    if let Some(cap) = self.cap
                        && self.read > cap
                    {
                        self.problem = Some(std::io::Error::new(
                            std::io::ErrorKind::FileTooLarge,
                            format!(
                                "more than {} MB (the cap on any input; \
                                 PNS_STATION_MAX_INPUT_MB sets another)",
                                cap >> 20
                            ),
                        ));
                        self.eof = true;
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {
                    self.buf.truncate(old);
                }
                Err(e) => {
                    self.buf.truncate(old);
                    // A gzip cut short or damaged past some point: what came before.
                    if !self.gzip || self.read == self.base {
                        self.problem = Some(e);
                    }
                    self.eof = true;
                }
            }
        }
    }

    /// The next record.
    pub fn next_record(&mut self) -> Option<At> {
        loop {
            if !self.eof && self.buf.len() - self.pos < 2 * MAX_RECORD {
                self.fill();
            }
            let mut records = Records::new(&self.buf, self.pos);
            if self.eof {
                let r = records.next();
                self.skipped_bytes += records.skipped_bytes;
                self.torn_tail |= records.torn_tail;
                let r = r?;
                self.pos = r.offset + RECORD_HEADER + r.bytes.len();
                return Some(self.at(r.offset, r.t_us, r.bytes.len()));
            }
            // Before `limit` every verdict is final: a whole longest record fits after it.
            let limit = self.buf.len() - MAX_RECORD;
            match records.next() {
                Some(r) if r.offset < limit => {
                    self.skipped_bytes += r.offset - self.pos;
                    self.pos = r.offset + RECORD_HEADER + r.bytes.len();
                    return Some(self.at(r.offset, r.t_us, r.bytes.len()));
                }
                _ => {
                    self.skipped_bytes += limit.saturating_sub(self.pos);
                    self.pos = self.pos.max(limit);
                    self.fill();
                }
            }
        }
    }

    fn at(&self, offset: usize, t_us: u64, len: usize) -> At {
        At {
            offset: self.base + offset as u64,
            t_us,
            start: offset + RECORD_HEADER,
            len,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Every record of a log, as the whole-buffer reader reads it: (offset, time, bytes),
    /// the damaged bytes skipped, and whether the tail was torn.
    type Read = (Vec<(u64, u64, Vec<u8>)>, usize, bool);

    fn whole(log: &[u8], start: usize) -> Read {
        let mut it = Records::new(log, start);
        let got = it
            .by_ref()
            .map(|r| (r.offset as u64, r.t_us, r.bytes.to_vec()))
            .collect();
        (got, it.skipped_bytes, it.torn_tail)
    }

    fn streamed(log: &[u8], start: usize) -> Read {
        let file = of_memory(log.to_vec().into()).expect("header");
        let mut s = file.source.records_from(start as u64).expect("stream");
        let mut got = Vec::new();
        while let Some(r) = s.next_record() {
            got.push((r.offset, r.t_us, s.bytes(&r).to_vec()));
        }
        (got, s.skipped_bytes, s.torn_tail)
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(12))]
        /// Over window boundaries, with damage anywhere and a torn tail, the stream reads
        /// what the whole-buffer reader reads.
        #[test]
        fn the_stream_reads_what_the_whole_log_reads(
            sizes in proptest::collection::vec(1usize..3000, 600..1200),
            damage in proptest::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..40),
            cut in 0usize..40,
        ) {
            let header = LogHeader {
                version: crate::record::VERSION,
                mode: crate::protocol::xbee::ApiMode::default(),
                start_unix_us: 1_700_000_000_000_000,
                source: "test".into(),
            };
            let mut log = header.to_bytes();
            let start = log.len();
            for (i, n) in sizes.iter().enumerate() {
                let payload: Vec<u8> = (0..*n).map(|k| (k * 7 + i) as u8).collect();
                write_record(&mut log, i as u64 * 1000, &payload);
            }
            for (at, b) in &damage {
                let k = start + at.index(log.len() - start);
                log[k] = *b;
            }
            log.truncate(log.len() - cut);
            prop_assert_eq!(streamed(&log, start), whole(&log, start));
        }
    }

    use crate::record::write_record;
}
