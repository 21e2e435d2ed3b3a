//! One XBee API frame, typed: parsed from its frame data and written back (the frame types
//! of protocol.md §1, both directions).

use super::{
    ApiMode, DATA_CLUSTER, DATA_ENDPOINT, DIGI_PROFILE, FrameKind, Reject, be16, be64,
    encode_frame_data, frame_type,
};

/// One well-framed XBee API frame, its fields parsed, its RF data borrowed from the decoder.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Frame<'a> {
    /// 0x90 ZigBee Receive Packet.
    ZigbeeRx {
        /// 64-bit source address.
        src64: u64,
        /// 16-bit network address of the source.
        src16: u16,
        /// Receive options.
        options: u8,
        /// RF data: one PNS message.
        data: &'a [u8],
    },
    /// 0x80 RX Packet with 64-bit source (802.15.4).
    Rx64 {
        /// 64-bit source address.
        src64: u64,
        /// Received signal strength, dBm (negative).
        rssi_dbm: i16,
        /// Receive options.
        options: u8,
        /// RF data: one PNS message.
        data: &'a [u8],
    },
    /// 0x81 RX Packet with 16-bit source (802.15.4).
    Rx16 {
        /// 16-bit source address.
        src16: u16,
        /// Received signal strength, dBm (negative).
        rssi_dbm: i16,
        /// Receive options.
        options: u8,
        /// RF data: one PNS message.
        data: &'a [u8],
    },
    /// 0x8B ZigBee Transmit Status.
    TransmitStatus {
        /// Frame id of the transmit request this answers.
        frame_id: u8,
        /// 16-bit destination address.
        dst16: u16,
        /// Transmit retries.
        retries: u8,
        /// Delivery status, 0 = success.
        delivery: u8,
        /// Discovery status.
        discovery: u8,
    },
    /// 0x89 TX Status (802.15.4).
    TxStatus {
        /// Frame id of the request this answers.
        frame_id: u8,
        /// 0 = success.
        status: u8,
    },
    /// 0x8A Modem Status.
    ModemStatus {
        /// Status code.
        status: u8,
    },
    /// 0x91 Explicit Rx Indicator.
    ExplicitRx {
        /// 64-bit source address.
        src64: u64,
        /// 16-bit network address of the source.
        src16: u16,
        /// Source endpoint.
        src_endpoint: u8,
        /// Destination endpoint.
        dst_endpoint: u8,
        /// Cluster id.
        cluster: u16,
        /// Profile id.
        profile: u16,
        /// Receive options.
        options: u8,
        /// RF data.
        data: &'a [u8],
    },
    /// 0x88 AT Command Response.
    AtResponse {
        /// Frame id of the command this answers.
        frame_id: u8,
        /// The command, two ASCII letters.
        command: [u8; 2],
        /// 0 OK, 1 error, 2 invalid command, 3 invalid parameter.
        status: u8,
        /// The value, big-endian (empty for a set or an error).
        value: &'a [u8],
    },
    /// 0x08 AT Command (what the station writes to its own node; the simulated node reads it).
    AtCommand {
        /// Frame id, nonzero to get a 0x88 back.
        frame_id: u8,
        /// The command, two ASCII letters.
        command: [u8; 2],
        /// The parameter: none to query.
        parameter: &'a [u8],
    },
    /// 0x10 ZigBee Transmit Request (what the station writes; the simulated node reads it).
    TransmitRequest {
        /// Frame id, nonzero to get a 0x8B back.
        frame_id: u8,
        /// 64-bit destination address.
        dst64: u64,
        /// 16-bit destination address, 0xFFFE when unknown.
        dst16: u16,
        /// Broadcast radius, 0 = maximum.
        radius: u8,
        /// Transmit options.
        options: u8,
        /// RF data: one PNS message.
        data: &'a [u8],
    },
    /// Any other frame type: valid framing, skipped.
    Unhandled {
        /// The frame type byte.
        frame_type: u8,
        /// The fields after the type byte.
        fields: &'a [u8],
    },
}

impl<'a> Frame<'a> {
    /// Parses frame data (type byte first). `Err` when it is shorter than its type's fields.
    pub fn parse(frame_data: &'a [u8]) -> Result<Self, Reject> {
        use frame_type as t;
        let short = Reject::ShortForType;
        let (&ty, f) = frame_data.split_first().ok_or(short)?;
        let byte = |i: usize| f.get(i).copied().ok_or(short);
        Ok(match ty {
            t::ZIGBEE_RX => Frame::ZigbeeRx {
                src64: be64(f, 0).ok_or(short)?,
                src16: be16(f, 8).ok_or(short)?,
                options: byte(10)?,
                data: f.get(11..).ok_or(short)?,
            },
            t::RX64 => Frame::Rx64 {
                src64: be64(f, 0).ok_or(short)?,
                rssi_dbm: -i16::from(byte(8)?),
                options: byte(9)?,
                data: f.get(10..).ok_or(short)?,
            },
            t::RX16 => Frame::Rx16 {
                src16: be16(f, 0).ok_or(short)?,
                rssi_dbm: -i16::from(byte(2)?),
                options: byte(3)?,
                data: f.get(4..).ok_or(short)?,
            },
            t::TRANSMIT_STATUS => Frame::TransmitStatus {
                frame_id: byte(0)?,
                dst16: be16(f, 1).ok_or(short)?,
                retries: byte(3)?,
                delivery: byte(4)?,
                discovery: byte(5)?,
            },
            t::TX_STATUS => Frame::TxStatus {
                frame_id: byte(0)?,
                status: byte(1)?,
            },
            t::MODEM_STATUS => Frame::ModemStatus { status: byte(0)? },
            t::EXPLICIT_RX => Frame::ExplicitRx {
                src64: be64(f, 0).ok_or(short)?,
                src16: be16(f, 8).ok_or(short)?,
                src_endpoint: byte(10)?,
                dst_endpoint: byte(11)?,
                cluster: be16(f, 12).ok_or(short)?,
                profile: be16(f, 14).ok_or(short)?,
                options: byte(16)?,
                data: f.get(17..).ok_or(short)?,
            },
            t::AT_RESPONSE => Frame::AtResponse {
                frame_id: byte(0)?,
                command: [byte(1)?, byte(2)?],
                status: byte(3)?,
                value: f.get(4..).ok_or(short)?,
            },
            t::AT_COMMAND => Frame::AtCommand {
                frame_id: byte(0)?,
                command: [byte(1)?, byte(2)?],
                parameter: f.get(3..).ok_or(short)?,
            },
            t::TRANSMIT_REQUEST => Frame::TransmitRequest {
                frame_id: byte(0)?,
                dst64: be64(f, 1).ok_or(short)?,
                dst16: be16(f, 9).ok_or(short)?,
                radius: byte(11)?,
                options: byte(12)?,
                data: f.get(13..).ok_or(short)?,
            },
            other => Frame::Unhandled {
                frame_type: other,
                fields: f,
            },
        })
    }

    /// The frame type byte.
    #[must_use]
    pub fn frame_type(&self) -> u8 {
        use frame_type as t;
        match self {
            Frame::ZigbeeRx { .. } => t::ZIGBEE_RX,
            Frame::Rx64 { .. } => t::RX64,
            Frame::Rx16 { .. } => t::RX16,
            Frame::TransmitStatus { .. } => t::TRANSMIT_STATUS,
            Frame::TxStatus { .. } => t::TX_STATUS,
            Frame::ModemStatus { .. } => t::MODEM_STATUS,
            Frame::ExplicitRx { .. } => t::EXPLICIT_RX,
            Frame::AtResponse { .. } => t::AT_RESPONSE,
            Frame::AtCommand { .. } => t::AT_COMMAND,
            Frame::TransmitRequest { .. } => t::TRANSMIT_REQUEST,
            Frame::Unhandled { frame_type, .. } => *frame_type,
        }
    }

    /// The counting kind of this frame, as the station reads it.
    #[must_use]
    pub fn kind(&self) -> FrameKind {
        match self {
            Frame::ZigbeeRx { .. } => FrameKind::ZigbeeRx,
            Frame::Rx64 { .. } => FrameKind::Rx64,
            Frame::Rx16 { .. } => FrameKind::Rx16,
            Frame::TransmitStatus { .. } => FrameKind::TransmitStatus,
            Frame::TxStatus { .. } => FrameKind::TxStatus,
            Frame::ModemStatus { .. } => FrameKind::ModemStatus,
            Frame::ExplicitRx { .. } if self.is_data() => FrameKind::ExplicitRx,
            Frame::AtResponse { .. } => FrameKind::AtResponse,
            Frame::ExplicitRx { .. }
            | Frame::AtCommand { .. }
            | Frame::TransmitRequest { .. }
            | Frame::Unhandled { .. } => FrameKind::Unhandled,
        }
    }

    /// Whether a 0x91 is ordinary data: both endpoints Digi's data endpoint, its cluster and
    /// profile Digi's (any other frame: false).
    #[must_use]
    pub fn is_data(&self) -> bool {
        matches!(
            self,
            Frame::ExplicitRx {
                src_endpoint: DATA_ENDPOINT,
                dst_endpoint: DATA_ENDPOINT,
                cluster: DATA_CLUSTER,
                profile: DIGI_PROFILE,
                ..
            }
        )
    }

    /// The RF data of a receive frame (0x90, 0x80, 0x81, and 0x91 on the data endpoints),
    /// which carries one PNS message.
    #[must_use]
    pub fn rf_data(&self) -> Option<&'a [u8]> {
        match self {
            Frame::ZigbeeRx { data, .. } | Frame::Rx64 { data, .. } | Frame::Rx16 { data, .. } => {
                Some(data)
            }
            Frame::ExplicitRx { data, .. } if self.is_data() => Some(data),
            _ => None,
        }
    }

    /// Appends this frame's data (type byte first, unescaped, no delimiter) to `out`.
    pub fn write_frame_data(&self, out: &mut Vec<u8>) {
        out.push(self.frame_type());
        match *self {
            Frame::ZigbeeRx {
                src64,
                src16,
                options,
                data,
            } => {
                out.extend_from_slice(&src64.to_be_bytes());
                out.extend_from_slice(&src16.to_be_bytes());
                out.push(options);
                out.extend_from_slice(data);
            }
            Frame::Rx64 {
                src64,
                rssi_dbm,
                options,
                data,
            } => {
                out.extend_from_slice(&src64.to_be_bytes());
                out.push(rssi_byte(rssi_dbm));
                out.push(options);
                out.extend_from_slice(data);
            }
            Frame::Rx16 {
                src16,
                rssi_dbm,
                options,
                data,
            } => {
                out.extend_from_slice(&src16.to_be_bytes());
                out.push(rssi_byte(rssi_dbm));
                out.push(options);
                out.extend_from_slice(data);
            }
            Frame::TransmitStatus {
                frame_id,
                dst16,
                retries,
                delivery,
                discovery,
            } => {
                out.push(frame_id);
                out.extend_from_slice(&dst16.to_be_bytes());
                out.extend_from_slice(&[retries, delivery, discovery]);
            }
            Frame::TxStatus { frame_id, status } => out.extend_from_slice(&[frame_id, status]),
            Frame::ModemStatus { status } => out.push(status),
            Frame::ExplicitRx { .. } | Frame::AtResponse { .. } | Frame::AtCommand { .. } => {
                self.write_node_fields(out);
            }
            Frame::TransmitRequest {
                frame_id,
                dst64,
                dst16,
                radius,
                options,
                data,
            } => {
                out.push(frame_id);
                out.extend_from_slice(&dst64.to_be_bytes());
                out.extend_from_slice(&dst16.to_be_bytes());
                out.extend_from_slice(&[radius, options]);
                out.extend_from_slice(data);
            }
            Frame::Unhandled { fields, .. } => out.extend_from_slice(fields),
        }
    }

    /// The fields of the frames of a node's own settings and of explicit addressing (0x91,
    /// 0x88, 0x08), after the type byte.
    fn write_node_fields(&self, out: &mut Vec<u8>) {
        match *self {
            Frame::ExplicitRx {
                src64,
                src16,
                src_endpoint,
                dst_endpoint,
                cluster,
                profile,
                options,
                data,
            } => {
                out.extend_from_slice(&src64.to_be_bytes());
                out.extend_from_slice(&src16.to_be_bytes());
                out.extend_from_slice(&[src_endpoint, dst_endpoint]);
                out.extend_from_slice(&cluster.to_be_bytes());
                out.extend_from_slice(&profile.to_be_bytes());
                out.push(options);
                out.extend_from_slice(data);
            }
            Frame::AtResponse {
                frame_id,
                command,
                status,
                value,
            } => {
                out.push(frame_id);
                out.extend_from_slice(&command);
                out.push(status);
                out.extend_from_slice(value);
            }
            Frame::AtCommand {
                frame_id,
                command,
                parameter,
            } => {
                out.push(frame_id);
                out.extend_from_slice(&command);
                out.extend_from_slice(parameter);
            }
            _ => {}
        }
    }

    /// Appends this frame, delimited, escaped as `mode` says and with its checksum, to `out`.
    pub fn encode(&self, mode: ApiMode, out: &mut Vec<u8>) {
        let mut data = Vec::with_capacity(32);
        self.write_frame_data(&mut data);
        encode_frame_data(&data, mode, out);
    }
}

/// An RSSI in dBm as the 0x80/0x81 byte carries it (minus dBm, clamped to 0..=255).
fn rssi_byte(rssi_dbm: i16) -> u8 {
    (-rssi_dbm).clamp(0, 255) as u8
}
