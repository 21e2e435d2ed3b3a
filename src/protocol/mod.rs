//! The wire contract (protocol.md): XBee API framing ([`xbee`]), PNS messages ([`pns`]), and
//! [`Decoder`], which turns serial bytes into [`Event`]s for the rest of the program. The JSON
//! lines of the `decode` command live in [`json`].
//!
//! Everything here is pure: bytes in, typed values out, nothing read from a clock or a file.

pub mod counters;
pub mod json;
pub mod pns;
pub mod xbee;

use pns::{MessageError, MessageKind, Packet};
use xbee::{ApiMode, Frame, FrameDecoder, FrameKind, FrameStats};

/// Link-layer facts about the frame a PNS message came in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LinkInfo {
    /// 0x90, 0x91, 0x80 or 0x81.
    pub kind: FrameKind,
    /// 64-bit source address, where the frame type carries it.
    pub src64: Option<u64>,
    /// 16-bit source address, where the frame type carries it.
    pub src16: Option<u16>,
    /// Link-layer RSSI in dBm (negative), where the frame type carries it.
    pub rssi_dbm: Option<i16>,
    /// Receive options byte.
    pub options: u8,
}

impl LinkInfo {
    /// Whether the frame's last hop was APS-encrypted (receive option 0x20): `None` for the
    /// 802.15.4 frames (0x80, 0x81), which cannot say.
    #[must_use]
    pub fn encrypted(&self) -> Option<bool> {
        matches!(self.kind, FrameKind::ZigbeeRx | FrameKind::ExplicitRx)
            .then_some(self.options & xbee::rx_options::ENCRYPTED != 0)
    }
}

/// A PNS message accepted from one receive frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Received {
    /// How it arrived.
    pub link: LinkInfo,
    /// What it says.
    pub packet: Packet,
}

/// What the station learns from the serial stream, one item at a time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Event {
    /// A valid PNS message.
    Received(Received),
    /// 0x8B: the fate of a downlink transmit request.
    TransmitStatus {
        /// The request's frame id.
        frame_id: u8,
        /// Delivery status, 0 = success.
        delivery: u8,
        /// Transmit retries.
        retries: u8,
    },
    /// 0x89: the fate of an 802.15.4 transmit request.
    TxStatus {
        /// The request's frame id.
        frame_id: u8,
        /// 0 = success.
        status: u8,
    },
    /// 0x8A: the station node's modem status (e.g. 0 hardware reset).
    ModemStatus(u8),
    /// 0x88: the station node answered an AT command.
    AtResponse(AtAnswer),
}

/// The most value bytes an [`AtAnswer`] keeps (the longest the station asks for is `NI`, at
/// most 20 characters; longer values are cut here).
pub const AT_VALUE_MAX: usize = 32;

/// An AT command response (0x88), its value held inline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AtAnswer {
    /// Frame id of the command it answers.
    pub frame_id: u8,
    /// The command, two ASCII letters.
    pub command: [u8; 2],
    /// 0 OK, 1 error, 2 invalid command, 3 invalid parameter.
    pub status: u8,
    value: [u8; AT_VALUE_MAX],
    len: u8,
}

impl AtAnswer {
    /// An answer; a value longer than [`AT_VALUE_MAX`] is cut.
    #[must_use]
    pub fn new(frame_id: u8, command: [u8; 2], status: u8, value: &[u8]) -> Self {
        let n = value.len().min(AT_VALUE_MAX);
        let mut v = [0; AT_VALUE_MAX];
        v[..n].copy_from_slice(&value[..n]);
        Self {
            frame_id,
            command,
            status,
            value: v,
            len: n as u8,
        }
    }

    /// The value, big-endian.
    #[must_use]
    pub fn value(&self) -> &[u8] {
        &self.value[..usize::from(self.len)]
    }

    /// The value as an unsigned number (up to 8 bytes, big-endian).
    #[must_use]
    pub fn number(&self) -> Option<u64> {
        let v = self.value();
        (!v.is_empty() && v.len() <= 8).then(|| v.iter().fold(0, |n, b| n << 8 | u64::from(*b)))
    }
}

/// The link facts and RF data of a receive frame that carries a PNS message (0x90, 0x80,
/// 0x81, and 0x91 on the data endpoints).
fn received<'a>(frame: &Frame<'a>) -> Option<(LinkInfo, &'a [u8])> {
    let (kind, src64, src16, rssi_dbm, options, data) = match *frame {
        Frame::ZigbeeRx {
            src64,
            src16,
            options,
            data,
        } => (
            FrameKind::ZigbeeRx,
            Some(src64),
            Some(src16),
            None,
            options,
            data,
        ),
        Frame::ExplicitRx {
            src64,
            src16,
            options,
            data,
            ..
        } if frame.is_data() => (
            FrameKind::ExplicitRx,
            Some(src64),
            Some(src16),
            None,
            options,
            data,
        ),
        Frame::Rx64 {
            src64,
            rssi_dbm,
            options,
            data,
        } => (
            FrameKind::Rx64,
            Some(src64),
            None,
            Some(rssi_dbm),
            options,
            data,
        ),
        Frame::Rx16 {
            src16,
            rssi_dbm,
            options,
            data,
        } => (
            FrameKind::Rx16,
            None,
            Some(src16),
            Some(rssi_dbm),
            options,
            data,
        ),
        _ => return None,
    };
    Some((
        LinkInfo {
            kind,
            src64,
            src16,
            rssi_dbm,
            options,
        },
        data,
    ))
}

/// Counters of accepted and rejected PNS messages.
pub type MessageStats = counters::Counters<MessageKind, MessageError>;

/// Serial bytes in, [`Event`]s out: framing, message validation and every counter. Rejections
/// are counted and skipped; they never stop the stream.
#[derive(Clone, Debug)]
pub struct Decoder {
    frames: FrameDecoder,
    messages: MessageStats,
}

impl Decoder {
    /// A decoder for one API mode.
    #[must_use]
    pub fn new(mode: ApiMode) -> Self {
        Self {
            frames: FrameDecoder::new(mode),
            messages: MessageStats::default(),
        }
    }

    /// Adds bytes from the wire.
    pub fn push(&mut self, bytes: &[u8]) {
        self.frames.push(bytes);
    }

    /// Adds bytes from the wire and hands each event they complete to `each`: the one
    /// decode loop of the program (the live link, the demo, a replay and a report all feed
    /// bytes through it).
    pub fn decode(&mut self, bytes: &[u8], mut each: impl FnMut(Event)) {
        self.frames.push(bytes);
        while let Some(ev) = self.next_event() {
            each(ev);
        }
    }

    /// Marks the end of the stream (see [`FrameDecoder::finish`]).
    pub fn finish(&mut self) {
        self.frames.finish();
    }

    /// Frame counters.
    #[must_use]
    pub fn frame_stats(&self) -> &FrameStats {
        self.frames.stats()
    }

    /// Message counters.
    #[must_use]
    pub fn message_stats(&self) -> &MessageStats {
        &self.messages
    }

    /// Wire bytes held back (see [`FrameDecoder::buffered`]).
    #[must_use]
    pub fn buffered(&self) -> usize {
        self.frames.buffered()
    }

    /// The API mode read.
    #[must_use]
    pub fn mode(&self) -> ApiMode {
        self.frames.mode()
    }

    /// The next event, or `None` when more bytes are needed.
    pub fn next_event(&mut self) -> Option<Event> {
        loop {
            let Ok(frame) = self.frames.next_frame()? else {
                continue;
            };
            let (link, data) = match frame {
                Frame::TransmitStatus {
                    frame_id,
                    delivery,
                    retries,
                    ..
                } => {
                    return Some(Event::TransmitStatus {
                        frame_id,
                        delivery,
                        retries,
                    });
                }
                Frame::TxStatus { frame_id, status } => {
                    return Some(Event::TxStatus { frame_id, status });
                }
                Frame::ModemStatus { status } => return Some(Event::ModemStatus(status)),
                Frame::AtResponse {
                    frame_id,
                    command,
                    status,
                    value,
                } => {
                    return Some(Event::AtResponse(AtAnswer::new(
                        frame_id, command, status, value,
                    )));
                }
                other => match received(&other) {
                    Some(r) => r,
                    None => continue,
                },
            };
            match Packet::decode(data) {
                Ok(packet) => {
                    self.messages.count_accepted(packet.kind());
                    return Some(Event::Received(Received { link, packet }));
                }
                Err(e) => self.messages.count_rejected(e),
            }
        }
    }
}
