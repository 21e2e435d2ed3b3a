//! XBee API framing (protocol.md §1): a push decoder for API mode 1 and 2, typed frames, and
//! the encoder.
//!
//! ```text
//! 0x7E | length (u16 BE) | frame data (length bytes: type + fields) | checksum (u8)
//! checksum = 0xFF - (sum of frame-data bytes & 0xFF)
//! mode 2: every byte after 0x7E that is 0x7E, 0x7D, 0x11 or 0x13 goes as 0x7D, byte ^ 0x20
//! ```
//!
//! The receive policy, exactly as the contract states it:
//! * hunt for a raw 0x7E, ignoring everything else;
//! * a candidate whose length is 0 or above [`MAX_FRAME_DATA`] is rejected as soon as the
//!   length is read; one whose checksum fails is rejected when its last byte arrives;
//! * in mode 2 a raw 0x7E inside a candidate (also right after a 0x7D) rejects it, and that
//!   0x7E starts the next candidate;
//! * after any rejection the hunt resumes at the byte right after the rejected candidate's own
//!   0x7E, so a good frame hidden behind a bad length is still found.
//!
//! At the end of a stream ([`FrameDecoder::finish`]) a candidate that is still incomplete is
//! rejected as [`Reject::Truncated`] and its bytes are searched again by the same rule. A live
//! stream never ends, so there the decoder simply waits for more bytes.
//!
//! Memory is bounded: between pushes the decoder keeps at most one candidate's bytes
//! ([`MAX_CANDIDATE_WIRE_BYTES`]) plus whatever the last push brought that has not been taken out
//! yet. Bytes that cannot start a frame are dropped at once.

use std::fmt;

/// The start delimiter.
pub const START: u8 = 0x7E;
/// The escape byte of API mode 2.
pub const ESCAPE: u8 = 0x7D;
/// XON, escaped in mode 2.
pub const XON: u8 = 0x11;
/// XOFF, escaped in mode 2.
pub const XOFF: u8 = 0x13;
/// The largest frame-data length accepted (protocol.md §1); longer candidates are rejected.
pub const MAX_FRAME_DATA: usize = 512;
/// The largest RF data of a unicast ZigBee frame without fragmentation.
pub const MAX_RF_DATA: usize = 84;
/// The most wire bytes one candidate can span: delimiter, then length, data and checksum, all
/// escaped in mode 2.
pub const MAX_CANDIDATE_WIRE_BYTES: usize = 1 + 2 * (2 + MAX_FRAME_DATA + 1);

/// The serial framing the station node is configured for (`AP` parameter).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
pub enum ApiMode {
    /// `AP=1`: bytes as they are.
    Unescaped,
    /// `AP=2`: special bytes escaped. The default.
    #[default]
    Escaped,
}

impl ApiMode {
    /// The mode for an `AP` value (1 or 2).
    #[must_use]
    pub fn from_ap(ap: u8) -> Option<Self> {
        match ap {
            1 => Some(Self::Unescaped),
            2 => Some(Self::Escaped),
            _ => None,
        }
    }

    /// The `AP` value of this mode.
    #[must_use]
    pub fn ap(self) -> u8 {
        match self {
            Self::Unescaped => 1,
            Self::Escaped => 2,
        }
    }
}

/// Why a candidate frame was rejected. Cheap to copy and count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Reject {
    /// The checksum over the frame data did not come to 0xFF.
    BadChecksum,
    /// The length field was 0.
    ZeroLength,
    /// The length field was above [`MAX_FRAME_DATA`].
    TooLong,
    /// Mode 2: a raw 0x7E arrived inside the candidate (it starts the next one).
    Interrupted,
    /// The stream ended inside the candidate.
    Truncated,
    /// Framing was good but the frame is shorter than its type's fixed fields.
    ShortForType,
}

impl Reject {
    /// Every reason, in the order counters list them.
    pub const ALL: [Self; 6] = [
        Self::BadChecksum,
        Self::ZeroLength,
        Self::TooLong,
        Self::Interrupted,
        Self::Truncated,
        Self::ShortForType,
    ];

    /// The name used in counters and JSON.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::BadChecksum => "bad_checksum",
            Self::ZeroLength => "zero_length",
            Self::TooLong => "too_long",
            Self::Interrupted => "interrupted",
            Self::Truncated => "truncated",
            Self::ShortForType => "short_for_type",
        }
    }

    /// Whether this is a framing rejection (a failed candidate) rather than a well-framed frame
    /// whose fields do not fit its type.
    #[must_use]
    pub fn is_framing(self) -> bool {
        !matches!(self, Self::ShortForType)
    }
}

impl fmt::Display for Reject {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::error::Error for Reject {}

/// The kinds of frame the station tells apart, for counting.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FrameKind {
    /// 0x90 ZigBee Receive Packet.
    ZigbeeRx,
    /// 0x80 RX Packet, 64-bit source.
    Rx64,
    /// 0x81 RX Packet, 16-bit source.
    Rx16,
    /// 0x8B ZigBee Transmit Status.
    TransmitStatus,
    /// 0x89 TX Status.
    TxStatus,
    /// 0x8A Modem Status.
    ModemStatus,
    /// 0x91 Explicit Rx Indicator on Digi's data endpoints (a coordinator with `AO` = 1).
    ExplicitRx,
    /// 0x88 AT Command Response (the station node answering the station).
    AtResponse,
    /// Any other type, 0x10 Transmit Request and 0x08 AT Command included (the station writes
    /// them, never reads them), and a 0x91 off the data endpoints.
    Unhandled,
}

impl FrameKind {
    /// Every kind, in the order counters list them.
    pub const ALL: [Self; 9] = [
        Self::ZigbeeRx,
        Self::Rx64,
        Self::Rx16,
        Self::TransmitStatus,
        Self::TxStatus,
        Self::ModemStatus,
        Self::ExplicitRx,
        Self::AtResponse,
        Self::Unhandled,
    ];

    /// The name used in counters and in the `frame` key of the JSON output.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::ZigbeeRx => "zigbee_rx",
            Self::Rx64 => "rx64",
            Self::Rx16 => "rx16",
            Self::TransmitStatus => "transmit_status",
            Self::TxStatus => "tx_status",
            Self::ModemStatus => "modem_status",
            Self::ExplicitRx => "explicit_rx",
            Self::AtResponse => "at_response",
            Self::Unhandled => "unhandled",
        }
    }
}

/// Frame type bytes.
pub mod frame_type {
    /// ZigBee Transmit Request (station → node).
    pub const TRANSMIT_REQUEST: u8 = 0x10;
    /// RX Packet, 64-bit source (802.15.4).
    pub const RX64: u8 = 0x80;
    /// RX Packet, 16-bit source (802.15.4).
    pub const RX16: u8 = 0x81;
    /// TX Status (802.15.4).
    pub const TX_STATUS: u8 = 0x89;
    /// Modem Status.
    pub const MODEM_STATUS: u8 = 0x8A;
    /// ZigBee Transmit Status.
    pub const TRANSMIT_STATUS: u8 = 0x8B;
    /// ZigBee Receive Packet.
    pub const ZIGBEE_RX: u8 = 0x90;
    /// Explicit Rx Indicator (ZigBee, `AO` = 1 or 3).
    pub const EXPLICIT_RX: u8 = 0x91;
    /// AT Command (station → its own node).
    pub const AT_COMMAND: u8 = 0x08;
    /// AT Command Response.
    pub const AT_RESPONSE: u8 = 0x88;
}

/// Digi's data endpoint: a 0x91 between two of them, on [`DATA_CLUSTER`] and
/// [`DIGI_PROFILE`], is ordinary data, decoded like a 0x90.
pub const DATA_ENDPOINT: u8 = 0xE8;
/// The cluster of ordinary data.
pub const DATA_CLUSTER: u16 = 0x0011;
/// Digi's profile.
pub const DIGI_PROFILE: u16 = 0xC105;

/// Receive options bits (0x90, 0x91).
pub mod rx_options {
    /// The packet was acknowledged.
    pub const ACKNOWLEDGED: u8 = 0x01;
    /// A broadcast.
    pub const BROADCAST: u8 = 0x02;
    /// APS-encrypted on its last hop.
    pub const ENCRYPTED: u8 = 0x20;
    /// Sent from an end device.
    pub const FROM_END_DEVICE: u8 = 0x40;
}

pub(crate) fn be16(b: &[u8], at: usize) -> Option<u16> {
    let s = b.get(at..at + 2)?;
    Some(u16::from_be_bytes([s[0], s[1]]))
}

pub(crate) fn be64(b: &[u8], at: usize) -> Option<u64> {
    let s: [u8; 8] = b.get(at..at + 8)?.try_into().ok()?;
    Some(u64::from_be_bytes(s))
}

/// The checksum of a frame's data: 0xFF minus the low byte of its sum.
#[must_use]
pub fn checksum(frame_data: &[u8]) -> u8 {
    0xFF - byte_sum(frame_data)
}

/// The low byte of the sum of `bytes`, written so that it vectorises.
fn byte_sum(bytes: &[u8]) -> u8 {
    let mut acc = [0u8; 16];
    let mut chunks = bytes.chunks_exact(16);
    for c in &mut chunks {
        for (a, b) in acc.iter_mut().zip(c) {
            *a = a.wrapping_add(*b);
        }
    }
    let mut s = chunks
        .remainder()
        .iter()
        .fold(0u8, |s, b| s.wrapping_add(*b));
    for a in acc {
        s = s.wrapping_add(a);
    }
    s
}

fn needs_escape(b: u8) -> bool {
    matches!(b, START | ESCAPE | XON | XOFF)
}

/// Appends a complete frame around `frame_data` to `out`: delimiter, length, data, checksum,
/// escaped in mode 2. `frame_data` longer than 0xFFFF bytes is a caller bug; it is cut there.
pub fn encode_frame_data(frame_data: &[u8], mode: ApiMode, out: &mut Vec<u8>) {
    let data = frame_data
        .get(..usize::from(u16::MAX))
        .unwrap_or(frame_data);
    let len = (data.len() as u16).to_be_bytes();
    let cs = checksum(data);
    out.push(START);
    match mode {
        ApiMode::Unescaped => {
            out.extend_from_slice(&len);
            out.extend_from_slice(data);
            out.push(cs);
        }
        ApiMode::Escaped => {
            for &b in len.iter().chain(data).chain(std::iter::once(&cs)) {
                if needs_escape(b) {
                    out.extend_from_slice(&[ESCAPE, b ^ 0x20]);
                } else {
                    out.push(b);
                }
            }
        }
    }
}

mod decoder;
mod frame;

pub use decoder::{FrameDecoder, FrameStats};
pub use frame::Frame;
