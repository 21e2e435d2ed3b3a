//! Session logs: every byte read from the serial port with its receive time, so that replay
//! repeats a session exactly. The format is in `docs/log-format.md`.
//!
//! ```text
//! header:  "PNSLOG\r\n" | version u16 LE | api mode u8 | 0 u8 | start Unix µs i64 LE
//!          | source length u16 LE | source UTF-8
//! record:  0xB5 | t µs since start u64 LE | length u16 LE | CRC-32 u32 LE | bytes
//! ```
//! The CRC covers time, length and bytes. A reader stops cleanly at a torn last record and
//! skips a damaged one by hunting for the next record whose CRC is right.

pub mod journal;
pub mod writer;

use crate::protocol::pns::crc32_of;
use crate::protocol::xbee::ApiMode;

/// The magic at the start of every log.
pub const MAGIC: &[u8; 8] = b"PNSLOG\r\n";
/// The version this program writes.
pub const VERSION: u16 = 1;
/// The byte that starts every record.
pub const RECORD_MARK: u8 = 0xB5;
/// Bytes of a record before its payload.
pub const RECORD_HEADER: usize = 1 + 8 + 2 + 4;
/// The longest source description kept.
pub const MAX_SOURCE: usize = 1024;

/// What a log says about itself.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct LogHeader {
    /// Format version.
    pub version: u16,
    /// API mode of the bytes.
    pub mode: ApiMode,
    /// Wall-clock time of time 0, Unix microseconds.
    pub start_unix_us: i64,
    /// Where the bytes came from (a port, a simulation).
    pub source: String,
}

impl LogHeader {
    /// The header's bytes.
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let src = self.source.as_bytes();
        let src = src.get(..MAX_SOURCE).unwrap_or(src);
        let mut out = Vec::with_capacity(22 + src.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&self.version.to_le_bytes());
        out.extend_from_slice(&[self.mode.ap(), 0]);
        out.extend_from_slice(&self.start_unix_us.to_le_bytes());
        out.extend_from_slice(&(src.len() as u16).to_le_bytes());
        out.extend_from_slice(src);
        out
    }
}

/// Why a log cannot be read at all.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LogError {
    /// Not a pns-station log.
    #[error("not a pns-station log (no PNSLOG magic)")]
    NotALog,
    /// Written by a newer version of the program.
    #[error("log version {0} is newer than this program reads (1)")]
    TooNew(u16),
    /// The header itself is cut short or wrong.
    #[error("the log header is damaged")]
    BadHeader,
}

/// Parses a log header; returns it and the offset of the first record.
pub fn parse_header(b: &[u8]) -> Result<(LogHeader, usize), LogError> {
    if b.len() < MAGIC.len() || &b[..MAGIC.len()] != MAGIC {
        return Err(LogError::NotALog);
    }
    let fixed = b.get(8..22).ok_or(LogError::BadHeader)?;
    let version = u16::from_le_bytes([fixed[0], fixed[1]]);
    if version > VERSION {
        return Err(LogError::TooNew(version));
    }
    let mode = ApiMode::from_ap(fixed[2]).ok_or(LogError::BadHeader)?;
    let start_unix_us =
        i64::from_le_bytes(fixed[4..12].try_into().map_err(|_| LogError::BadHeader)?);
    // 1970 to 2100: a start past it is a damaged or hostile header (days would never end).
    if !(0..=crate::sim::scenario::LATEST_START_S * 1_000_000).contains(&start_unix_us) {
        return Err(LogError::BadHeader);
    }
    let n = usize::from(u16::from_le_bytes([fixed[12], fixed[13]]));
    let src = b.get(22..22 + n).ok_or(LogError::BadHeader)?;
    let source = String::from_utf8_lossy(src).into_owned();
    Ok((
        LogHeader {
            version,
            mode,
            start_unix_us,
            source,
        },
        22 + n,
    ))
}

/// Appends one record to `out`. Payloads over 65,535 bytes are split.
pub fn write_record(out: &mut Vec<u8>, t_us: u64, bytes: &[u8]) {
    for chunk in bytes.chunks(usize::from(u16::MAX)) {
        let len = (chunk.len() as u16).to_le_bytes();
        let t = t_us.to_le_bytes();
        let crc = crc32_of(&[&t, &len, chunk]);
        out.push(RECORD_MARK);
        out.extend_from_slice(&t);
        out.extend_from_slice(&len);
        out.extend_from_slice(&crc.to_le_bytes());
        out.extend_from_slice(chunk);
    }
}

/// One record read back.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Record<'a> {
    /// Receive time, µs since the log's start.
    pub t_us: u64,
    /// The bytes read from the port.
    pub bytes: &'a [u8],
    /// Offset of the record in the file.
    pub offset: usize,
}

/// Reads records from a log's bytes (after the header).
#[derive(Clone, Debug)]
pub struct Records<'a> {
    b: &'a [u8],
    at: usize,
    /// Bytes skipped over because they were damaged.
    pub skipped_bytes: usize,
    /// Whether the log ended inside a record (a torn tail, normal after a crash).
    pub torn_tail: bool,
}

impl<'a> Records<'a> {
    /// Records of `log` from offset `start`.
    #[must_use]
    pub fn new(log: &'a [u8], start: usize) -> Self {
        Self {
            b: log,
            at: start,
            skipped_bytes: 0,
            torn_tail: false,
        }
    }

    fn try_at(&self, at: usize) -> Result<Record<'a>, bool> {
        // Err(true): incomplete (may be a torn tail); Err(false): not a record here.
        let h = self.b.get(at..at + RECORD_HEADER).ok_or(true)?;
        if h[0] != RECORD_MARK {
            return Err(false);
        }
        let len = usize::from(u16::from_le_bytes([h[9], h[10]]));
        let crc = u32::from_le_bytes([h[11], h[12], h[13], h[14]]);
        let payload = self
            .b
            .get(at + RECORD_HEADER..at + RECORD_HEADER + len)
            .ok_or(true)?;
        if len == 0 || crc32_of(&[&h[1..11], payload]) != crc {
            return Err(false);
        }
        Ok(Record {
            t_us: u64::from_le_bytes(h[1..9].try_into().map_err(|_| false)?),
            bytes: payload,
            offset: at,
        })
    }
}

impl<'a> Iterator for Records<'a> {
    type Item = Record<'a>;

    fn next(&mut self) -> Option<Record<'a>> {
        let mut at = self.at;
        while at < self.b.len() {
            match self.try_at(at) {
                Ok(r) => {
                    self.skipped_bytes += at - self.at;
                    self.at = at + RECORD_HEADER + r.bytes.len();
                    return Some(r);
                }
                Err(incomplete) => {
                    if incomplete
                        && self.b.get(at) == Some(&RECORD_MARK)
                        && self.later_record(at).is_none()
                    {
                        // Nothing valid after it: the log was cut inside this record.
                        self.torn_tail = true;
                        self.skipped_bytes += self.b.len() - self.at;
                        self.at = self.b.len();
                        return None;
                    }
                    at += 1;
                }
            }
        }
        self.skipped_bytes += at.saturating_sub(self.at);
        self.at = self.b.len();
        None
    }
}

impl Records<'_> {
    fn later_record(&self, from: usize) -> Option<usize> {
        (from + 1..self.b.len()).find(|&k| self.b[k] == RECORD_MARK && self.try_at(k).is_ok())
    }
}

/// Writes a whole log atomically: to `path.tmp`, synced, then renamed over `path`.
pub fn write_atomically(path: &std::path::Path, bytes: &[u8]) -> std::io::Result<()> {
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("")
    ));
    crate::files::write_synced(&tmp, bytes)?;
    std::fs::rename(&tmp, path)
}
