//! The push decoder of XBee API frames and its counters (the policy: the module above).
use super::{ApiMode, ESCAPE, Frame, FrameKind, MAX_FRAME_DATA, Reject, START, be16, byte_sum};

/// Counters kept by a [`FrameDecoder`]: the bytes pushed in, and the frames accepted by
/// kind and rejected by reason ([`crate::protocol::counters::Counters`], read through it).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FrameStats {
    /// Bytes pushed in.
    pub bytes: u64,
    counts: crate::protocol::counters::Counters<FrameKind, Reject>,
}

impl std::ops::Deref for FrameStats {
    type Target = crate::protocol::counters::Counters<FrameKind, Reject>;
    fn deref(&self) -> &Self::Target {
        &self.counts
    }
}

impl FrameStats {
    /// Rejected candidates only (what the framing corpus counts).
    #[must_use]
    pub fn rejected_candidates(&self) -> u64 {
        Reject::ALL
            .iter()
            .filter(|r| r.is_framing())
            .map(|r| self.rejected(*r))
            .sum()
    }

    /// Adds `other` into `self`.
    pub fn add(&mut self, other: &Self) {
        self.bytes += other.bytes;
        self.counts.add(&other.counts);
    }
}

/// Where the decoder is inside the current candidate (mode 2 scans incrementally).
#[derive(Clone, Copy, Debug, Default)]
struct Scan {
    /// Wire index (into `buf`) of the next byte to read; 0 = no candidate under way.
    next: usize,
    /// Logical bytes needed in `scratch`: 2 for the length, then 2 + length + 1.
    need: usize,
}

/// A push decoder of XBee API frames: [`push`](Self::push) bytes as they arrive, then call
/// [`next_frame`](Self::next_frame) until it returns `None`.
///
/// ```
/// use pns_station::protocol::xbee::{ApiMode, Frame, FrameDecoder, encode_frame_data};
/// let mut wire = Vec::new();
/// encode_frame_data(&[0x8A, 0x06], ApiMode::Escaped, &mut wire);
/// let mut dec = FrameDecoder::new(ApiMode::Escaped);
/// dec.push(&wire);
/// assert_eq!(dec.next_frame(), Some(Ok(Frame::ModemStatus { status: 6 })));
/// assert_eq!(dec.next_frame(), None);
/// ```
#[derive(Clone, Debug)]
pub struct FrameDecoder {
    mode: ApiMode,
    /// Wire bytes not yet resolved, from `pos` on.
    buf: Vec<u8>,
    /// Start of the unresolved bytes in `buf` (a 0x7E while a candidate is under way).
    pos: usize,
    /// Mode 2: the candidate's logical (unescaped) bytes: length, frame data, checksum.
    scratch: Vec<u8>,
    scan: Scan,
    /// Set by [`finish`](Self::finish): incomplete candidates are rejected, not waited on.
    at_end: bool,
    stats: FrameStats,
}

enum Step {
    /// Need more bytes.
    Wait,
    /// A candidate was rejected; the hunt resumes at this wire index.
    Reject(Reject, usize),
    /// A good frame: data at `range` of `buf` (mode 1) or of `scratch` (mode 2); resume at `next`.
    Good {
        start: usize,
        end: usize,
        next: usize,
    },
}

impl FrameDecoder {
    /// A decoder for one API mode.
    #[must_use]
    pub fn new(mode: ApiMode) -> Self {
        Self {
            mode,
            buf: Vec::with_capacity(4096),
            pos: 0,
            scratch: Vec::with_capacity(MAX_FRAME_DATA + 3),
            scan: Scan::default(),
            at_end: false,
            stats: FrameStats::default(),
        }
    }

    /// The API mode this decoder reads.
    #[must_use]
    pub fn mode(&self) -> ApiMode {
        self.mode
    }

    /// The counters so far.
    #[must_use]
    pub fn stats(&self) -> &FrameStats {
        &self.stats
    }

    /// Wire bytes held back (an incomplete candidate, or pushed bytes not yet taken out).
    #[must_use]
    pub fn buffered(&self) -> usize {
        self.buf.len() - self.pos
    }

    /// Adds bytes from the wire. Take the frames out with [`next_frame`](Self::next_frame).
    pub fn push(&mut self, bytes: &[u8]) {
        self.stats.bytes += bytes.len() as u64;
        if self.pos > 0 {
            self.compact();
        }
        if self.buf.is_empty() {
            // Nothing pending: bytes before the first 0x7E can never matter.
            match memchr::memchr(START, bytes) {
                Some(p) => self.buf.extend_from_slice(&bytes[p..]),
                None => return,
            }
        } else {
            self.buf.extend_from_slice(bytes);
        }
        self.at_end = false;
    }

    /// Marks the end of the stream: an incomplete candidate is then rejected as
    /// [`Reject::Truncated`] (and its bytes searched again) instead of waited on. Take the
    /// remaining frames out with [`next_frame`](Self::next_frame) afterwards.
    pub fn finish(&mut self) {
        self.at_end = true;
    }

    /// Drops the resolved bytes at the front of the buffer.
    fn compact(&mut self) {
        let pos = self.pos;
        self.buf.drain(..pos);
        if self.scan.next != 0 {
            self.scan.next -= pos;
        }
        self.pos = 0;
    }

    /// The next frame or rejection, or `None` when more bytes are needed.
    pub fn next_frame(&mut self) -> Option<Result<Frame<'_>, Reject>> {
        if self.scan.next == 0 {
            // Hunt for the next delimiter.
            let rest = self.buf.get(self.pos..).unwrap_or_default();
            let Some(k) = memchr::memchr(START, rest) else {
                self.buf.clear();
                self.pos = 0;
                return None;
            };
            self.pos += k;
        }
        let step = match self.mode {
            ApiMode::Unescaped => self.step_unescaped(),
            ApiMode::Escaped => self.step_escaped(),
        };
        match step {
            Step::Wait => None,
            Step::Reject(reason, resume) => {
                self.scan = Scan::default();
                self.pos = resume;
                self.stats.counts.count_rejected(reason);
                Some(Err(reason))
            }
            Step::Good { start, end, next } => {
                self.scan = Scan::default();
                self.pos = next;
                let src = match self.mode {
                    ApiMode::Unescaped => &self.buf,
                    ApiMode::Escaped => &self.scratch,
                };
                let data = src.get(start..end).unwrap_or_default();
                Some(match Frame::parse(data) {
                    Ok(frame) => {
                        self.stats.counts.count_accepted(frame.kind());
                        Ok(frame)
                    }
                    Err(reason) => {
                        self.stats.counts.count_rejected(reason);
                        Err(reason)
                    }
                })
            }
        }
    }

    /// Mode 1: the candidate at `pos` (a 0x7E).
    fn step_unescaped(&mut self) -> Step {
        let p = self.pos;
        let retry = p + 1;
        let incomplete = if self.at_end {
            Step::Reject(Reject::Truncated, retry)
        } else {
            Step::Wait
        };
        let Some(len) = be16(&self.buf, p + 1) else {
            return incomplete;
        };
        let len = usize::from(len);
        if len == 0 {
            return Step::Reject(Reject::ZeroLength, retry);
        }
        if len > MAX_FRAME_DATA {
            return Step::Reject(Reject::TooLong, retry);
        }
        let start = p + 3;
        let end = start + len;
        let Some(data) = self.buf.get(start..=end) else {
            return incomplete;
        };
        if byte_sum(data) == 0xFF {
            Step::Good {
                start,
                end,
                next: end + 1,
            }
        } else {
            Step::Reject(Reject::BadChecksum, retry)
        }
    }

    /// Mode 2: unescapes the candidate at `pos` into `scratch`, resuming where the last call
    /// stopped.
    fn step_escaped(&mut self) -> Step {
        let p = self.pos;
        let retry = p + 1;
        if self.scan.next == 0 {
            self.scan = Scan {
                next: p + 1,
                need: 2,
            };
            self.scratch.clear();
        }
        let mut j = self.scan.next;
        loop {
            while self.scratch.len() < self.scan.need {
                let want = self.scan.need - self.scratch.len();
                let avail = self.buf.get(j..).unwrap_or_default();
                if avail.is_empty() {
                    self.scan.next = j;
                    return if self.at_end {
                        Step::Reject(Reject::Truncated, retry)
                    } else {
                        Step::Wait
                    };
                }
                let run = &avail[..want.min(avail.len())];
                match memchr::memchr2(START, ESCAPE, run) {
                    None => {
                        self.scratch.extend_from_slice(run);
                        j += run.len();
                    }
                    Some(k) => {
                        self.scratch.extend_from_slice(&run[..k]);
                        j += k;
                        if run[k] == START {
                            return Step::Reject(Reject::Interrupted, j);
                        }
                        // An escape: its partner may not have arrived yet.
                        match self.buf.get(j + 1) {
                            None => {
                                self.scan.next = j;
                                return if self.at_end {
                                    Step::Reject(Reject::Truncated, retry)
                                } else {
                                    Step::Wait
                                };
                            }
                            Some(&START) => return Step::Reject(Reject::Interrupted, j + 1),
                            Some(&b) => {
                                self.scratch.push(b ^ 0x20);
                                j += 2;
                            }
                        }
                    }
                }
            }
            if self.scan.need == 2 {
                let len = usize::from(u16::from_be_bytes([self.scratch[0], self.scratch[1]]));
                if len == 0 {
                    return Step::Reject(Reject::ZeroLength, retry);
                }
                if len > MAX_FRAME_DATA {
                    return Step::Reject(Reject::TooLong, retry);
                }
                self.scan.need = 2 + len + 1;
                continue;
            }
            let data = self.scratch.get(2..).unwrap_or_default();
            return if byte_sum(data) == 0xFF {
                Step::Good {
                    start: 2,
                    end: self.scratch.len() - 1,
                    next: j,
                }
            } else {
                Step::Reject(Reject::BadChecksum, retry)
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::xbee::{checksum, encode_frame_data};

    fn frames(mode: ApiMode, wire: &[u8]) -> (Vec<Vec<u8>>, Vec<Reject>) {
        let mut dec = FrameDecoder::new(mode);
        dec.push(wire);
        dec.finish();
        let (mut good, mut bad) = (Vec::new(), Vec::new());
        while let Some(r) = dec.next_frame() {
            match r {
                Ok(f) => {
                    let mut d = Vec::new();
                    f.write_frame_data(&mut d);
                    good.push(d);
                }
                Err(e) => bad.push(e),
            }
        }
        (good, bad)
    }

    #[test]
    fn checksum_matches_digi_example() {
        // Digi's documented AT command frame: 7E 00 04 08 01 4E 49 5F.
        assert_eq!(checksum(&[0x08, 0x01, 0x4E, 0x49]), 0x5F);
    }

    #[test]
    fn escapes_in_mode_2() {
        let mut out = Vec::new();
        encode_frame_data(&[0x8A, 0x7E, 0x11], ApiMode::Escaped, &mut out);
        assert_eq!(
            out,
            vec![0x7E, 0x00, 0x03, 0x8A, 0x7D, 0x5E, 0x7D, 0x31, 0xE6]
        );
    }

    #[test]
    fn good_frame_behind_bad_length_is_found() {
        for mode in [ApiMode::Unescaped, ApiMode::Escaped] {
            let mut good = Vec::new();
            encode_frame_data(&[0x8A, 0x02], mode, &mut good);
            // A candidate that claims 100 bytes swallows the good frame; rescan finds it.
            let mut wire = vec![0x7E, 0x00, 0x64, 0x01];
            wire.extend_from_slice(&good);
            wire.extend(std::iter::repeat_n(0x00, 120));
            let (g, b) = frames(mode, &wire);
            assert_eq!(g, vec![vec![0x8A, 0x02]], "{mode:?}");
            assert_eq!(b.len(), 1, "{mode:?}: {b:?}");
        }
    }

    #[test]
    fn zero_and_huge_lengths_reject_at_once() {
        let (g, b) = frames(
            ApiMode::Unescaped,
            &[0x7E, 0x00, 0x00, 0xFF, 0x7E, 0xFF, 0xF0],
        );
        assert!(g.is_empty());
        assert_eq!(b, vec![Reject::ZeroLength, Reject::TooLong]);
    }

    #[test]
    fn raw_delimiter_interrupts_in_mode_2() {
        let mut wire = vec![0x7E, 0x00, 0x05, 0x90, 0x7D];
        encode_frame_data(&[0x8A, 0x00], ApiMode::Escaped, &mut wire);
        let (g, b) = frames(ApiMode::Escaped, &wire);
        assert_eq!(g, vec![vec![0x8A, 0x00]]);
        assert_eq!(b, vec![Reject::Interrupted]);
    }

    #[test]
    fn waits_for_more_then_truncates_at_end() {
        let mut dec = FrameDecoder::new(ApiMode::Unescaped);
        dec.push(&[0x7E, 0x00, 0x02, 0x8A]);
        assert_eq!(dec.next_frame(), None);
        assert_eq!(dec.buffered(), 4);
        dec.finish();
        assert_eq!(dec.next_frame(), Some(Err(Reject::Truncated)));
        assert_eq!(dec.next_frame(), None);
        assert_eq!(dec.buffered(), 0);
    }

    #[test]
    fn short_frame_for_its_type_is_counted() {
        let (g, b) = frames(ApiMode::Escaped, &{
            let mut w = Vec::new();
            encode_frame_data(&[0x90, 0x00, 0x13], ApiMode::Escaped, &mut w);
            w
        });
        assert!(g.is_empty());
        assert_eq!(b, vec![Reject::ShortForType]);
    }
}
