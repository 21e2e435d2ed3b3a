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
    /// 0x90, 0x80 or 0x81.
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
                Frame::ZigbeeRx {
                    src64,
                    src16,
                    options,
                    data,
                } => (
                    LinkInfo {
                        kind: FrameKind::ZigbeeRx,
                        src64: Some(src64),
                        src16: Some(src16),
                        rssi_dbm: None,
                        options,
                    },
                    data,
                ),
                Frame::Rx64 {
                    src64,
                    rssi_dbm,
                    options,
                    data,
                } => (
                    LinkInfo {
                        kind: FrameKind::Rx64,
                        src64: Some(src64),
                        src16: None,
                        rssi_dbm: Some(rssi_dbm),
                        options,
                    },
                    data,
                ),
                Frame::Rx16 {
                    src16,
                    rssi_dbm,
                    options,
                    data,
                } => (
                    LinkInfo {
                        kind: FrameKind::Rx16,
                        src64: None,
                        src16: Some(src16),
                        rssi_dbm: Some(rssi_dbm),
                        options,
                    },
                    data,
                ),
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
                Frame::TransmitRequest { .. } | Frame::Unhandled { .. } => continue,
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
