//! PNS messages (protocol.md §2 and §3): the RF data of every frame, typed, validated and
//! encoded.
//!
//! ```text
//! header, 10 bytes, big-endian:
//! | version=1 | type | node id (u16) | sequence (u16) | device time ms (u32) | body ...
//! ```
//!
//! A node's own message is a [`Message`]; a beacon passing one on wraps it in a [`Relay`].
//! [`Packet`] is either. Decoding applies every validity rule of §3 and says which one failed
//! with a [`MessageError`]; encoding writes exactly the bytes decoding reads.

use std::fmt;

/// The protocol version this program speaks.
pub const VERSION: u8 = 1;
/// Bytes in the header.
pub const HEADER_LEN: usize = 10;
/// The largest heading value, tenths of a degree (359.9°).
pub const HEADING_MAX: u16 = 3599;
/// `heading2` when the unit has one compass.
pub const NO_HEADING: u16 = 0xFFFF;
/// The most samples one RAW message carries.
pub const RAW_MAX_SAMPLES: usize = 8;
/// The fastest RAW sample rate, Hz.
pub const RAW_MAX_RATE_HZ: u16 = 200;
/// The shortest and longest inner message a RELAY may carry.
pub const RELAY_INNER_LEN: std::ops::RangeInclusive<usize> = 10..=72;

/// Message type bytes.
pub mod msg_type {
    /// One detected step.
    pub const STEP: u8 = 0x01;
    /// One minute of activity.
    pub const ACTIVITY: u8 = 0x02;
    /// Raw accelerometer samples (calibration walks).
    pub const RAW: u8 = 0x03;
    /// Wearer status.
    pub const STATUS: u8 = 0x04;
    /// A beacon relaying a wearer message.
    pub const RELAY: u8 = 0x10;
    /// Beacon status.
    pub const BEACON_STATUS: u8 = 0x11;
    /// Station-to-wearer configuration.
    pub const CONFIG: u8 = 0x20;
    /// Wearer's answer to a configuration.
    pub const CONFIG_ACK: u8 = 0x21;
    /// A fall the wearer's unit detected (sent at once, then repeated).
    pub const FALL: u8 = 0x05;
    /// Station-to-wearer: a FALL was received.
    pub const FALL_ACK: u8 = 0x22;
}

/// The largest FALL `tilt_ddeg`: 180.0°.
pub const FALL_TILT_MAX: u16 = 1800;
/// FALL flag: the wearer moved again after the impact.
pub const FALL_MOVED: u8 = 1 << 0;

/// Why a PNS message was rejected (§3). Cheap to copy and count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MessageError {
    /// Fewer than 10 bytes: no complete header.
    ShortHeader,
    /// Version other than 1.
    BadVersion,
    /// A message type this version does not define.
    UnknownType,
    /// The body length is not the one the type requires.
    BadLength,
    /// A heading above 3599 (0xFFFF is allowed in `heading2` only).
    BadHeading,
    /// RAW with n = 0 or n > 8.
    BadSampleCount,
    /// RAW with rate 0 or above 200 Hz.
    BadRate,
    /// RELAY whose m disagrees with the body or is outside 10..=72.
    BadRelayLength,
    /// RELAY whose inner message is itself a RELAY.
    NestedRelay,
    /// RELAY whose inner message is invalid.
    BadInner,
    /// FALL with `tilt_ddeg` above 1800 or a flag bit other than bit 0 set.
    BadFall,
}

impl MessageError {
    /// Every reason, in the order counters list them.
    pub const ALL: [Self; 11] = [
        Self::ShortHeader,
        Self::BadVersion,
        Self::UnknownType,
        Self::BadLength,
        Self::BadHeading,
        Self::BadSampleCount,
        Self::BadRate,
        Self::BadRelayLength,
        Self::NestedRelay,
        Self::BadInner,
        Self::BadFall,
    ];

    /// The name used in counters and JSON.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::ShortHeader => "short_header",
            Self::BadVersion => "bad_version",
            Self::UnknownType => "unknown_type",
            Self::BadLength => "bad_length",
            Self::BadHeading => "bad_heading",
            Self::BadSampleCount => "bad_sample_count",
            Self::BadRate => "bad_rate",
            Self::BadRelayLength => "bad_relay_length",
            Self::NestedRelay => "nested_relay",
            Self::BadInner => "bad_inner",
            Self::BadFall => "bad_fall",
        }
    }

    /// Position in [`Self::ALL`].
    #[must_use]
    pub fn index(self) -> usize {
        self as usize
    }
}

impl fmt::Display for MessageError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::error::Error for MessageError {}

/// The 10-byte header every message starts with (the version byte is implied).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Header {
    /// The sending wearer or beacon; for downlink, the target wearer.
    pub node: u16,
    /// +1 for each message the node sends, wrapping at 65536.
    pub seq: u16,
    /// Milliseconds since the node booted, wrapping at 2^32.
    pub time_ms: u32,
}

/// STEP: one detected step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Step {
    /// Steps since boot, this one included.
    pub step_total: u32,
    /// Compass 1, tenths of a degree clockwise from magnetic north, uncompensated.
    pub heading1: u16,
    /// Compass 2 (turned 180°), same units; [`NO_HEADING`] with one compass.
    pub heading2: u16,
    /// The wearer's own dead-reckoned position north of its start, cm.
    pub north_cm: i32,
    /// Likewise east, cm.
    pub east_cm: i32,
}

/// ACTIVITY: one minute of counts (may arrive late, out of order or twice).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Activity {
    /// Device minute index: floor(device time at the minute's start / 60000).
    pub minute: u32,
    /// Counts/min of that minute.
    pub counts: u32,
    /// Steps detected in that minute.
    pub steps: u16,
}

/// RAW: up to eight accelerometer samples, for calibration walks.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Raw {
    /// Sample rate, 1..=200 Hz.
    pub rate_hz: u16,
    /// Compass 1 at the first sample.
    pub heading1: u16,
    /// Compass 2 at the first sample, or [`NO_HEADING`].
    pub heading2: u16,
    /// Samples used in `samples`, 1..=8.
    pub n: u8,
    /// (ax, ay, az) in milli-g; sample i was taken at device time + i·1000/rate ms.
    pub samples: [[i16; 3]; RAW_MAX_SAMPLES],
}

impl Raw {
    /// The samples carried.
    #[must_use]
    pub fn samples(&self) -> &[[i16; 3]] {
        self.samples
            .get(..usize::from(self.n))
            .unwrap_or(&self.samples)
    }
}

/// STATUS flag: a second compass is fitted.
pub const STATUS_DUAL_COMPASS: u8 = 1 << 0;
/// STATUS flag: raw streaming is on.
pub const STATUS_RAW_STREAMING: u8 = 1 << 1;
/// STATUS flag: stored activity was lost because the memory was full.
pub const STATUS_ACTIVITY_LOST: u8 = 1 << 2;
/// BEACON_STATUS flag: mains powered.
pub const BEACON_MAINS: u8 = 1 << 0;

/// STATUS: wearer health, every 30 s and at boot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Status {
    /// Battery voltage, mV.
    pub battery_mv: u16,
    /// `STATUS_*` bits.
    pub flags: u8,
    /// CRC-32 (zlib) of the CONFIG body in force.
    pub config_crc: u32,
    /// Firmware major version.
    pub fw_major: u8,
    /// Firmware minor version.
    pub fw_minor: u8,
    /// Reserved, 0.
    pub reserved: u8,
}

/// BEACON_STATUS: beacon health, every 60 s.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BeaconStatus {
    /// Battery voltage, mV.
    pub battery_mv: u16,
    /// `BEACON_*` bits.
    pub flags: u8,
    /// Reserved, 0.
    pub reserved: u8,
}

/// CONFIG: station-to-wearer settings. Decoding keeps any values; [`Config::check`] tells
/// whether a wearer would accept them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub struct Config {
    /// Stride, mm (300..=1500).
    pub stride_mm: u16,
    /// Step threshold on the moving average of ax²+ay²+az², milli-g² (1000..=4000).
    pub threshold_mg2: u16,
    /// Moving-average length, samples (1..=50).
    pub window: u8,
    /// 0 single compass, 1 dual.
    pub compass_mode: u8,
    /// A of φ = θ − A·sin θ, tenths of a degree (−300..=300).
    pub comp_a_ddeg: i16,
    /// 0 raw streaming off, 1 on.
    pub raw_stream: u8,
}

impl Default for Config {
    /// The paper's settings: 71.4 cm stride, 1.3 g², W = 10, one compass, A = 10.2°.
    fn default() -> Self {
        Self {
            stride_mm: 714,
            threshold_mg2: 1300,
            window: 10,
            compass_mode: 0,
            comp_a_ddeg: 102,
            raw_stream: 0,
        }
    }
}

/// A CONFIG field outside its valid range.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum ConfigError {
    /// Stride outside 300..=1500 mm.
    #[error("stride {0} mm is outside 300..=1500 mm")]
    Stride(u16),
    /// Threshold outside 1000..=4000 milli-g².
    #[error("step threshold {0} mg² is outside 1000..=4000 mg²")]
    Threshold(u16),
    /// Window outside 1..=50 samples.
    #[error("window {0} is outside 1..=50 samples")]
    Window(u8),
    /// Compass mode other than 0 or 1.
    #[error("compass mode {0} is neither 0 (single) nor 1 (dual)")]
    CompassMode(u8),
    /// Compensation outside −300..=300 tenths of a degree.
    #[error("compensation A {0} tenths of a degree is outside -300..=300")]
    CompA(i16),
    /// Raw streaming other than 0 or 1.
    #[error("raw streaming {0} is neither 0 (off) nor 1 (on)")]
    RawStream(u8),
}

impl Config {
    /// Body length on the wire.
    pub const LEN: usize = 9;

    /// The first field outside its valid range, if any (a wearer rejects such a CONFIG).
    pub fn check(&self) -> Result<(), ConfigError> {
        use crate::config::ranges;
        if !ranges::STRIDE_M.contains_scaled(i64::from(self.stride_mm), 1000.0) {
            return Err(ConfigError::Stride(self.stride_mm));
        }
        if !ranges::THRESHOLD_G2.contains_scaled(i64::from(self.threshold_mg2), 1000.0) {
            return Err(ConfigError::Threshold(self.threshold_mg2));
        }
        if !ranges::WINDOW.contains_scaled(i64::from(self.window), 1.0) {
            return Err(ConfigError::Window(self.window));
        }
        if self.compass_mode > 1 {
            return Err(ConfigError::CompassMode(self.compass_mode));
        }
        if !ranges::COMP_A_DEG.contains_scaled(i64::from(self.comp_a_ddeg), 10.0) {
            return Err(ConfigError::CompA(self.comp_a_ddeg));
        }
        if self.raw_stream > 1 {
            return Err(ConfigError::RawStream(self.raw_stream));
        }
        Ok(())
    }

    /// The 9-byte body as sent.
    #[must_use]
    pub fn body_bytes(&self) -> [u8; Self::LEN] {
        let mut b = [0u8; Self::LEN];
        b[0..2].copy_from_slice(&self.stride_mm.to_be_bytes());
        b[2..4].copy_from_slice(&self.threshold_mg2.to_be_bytes());
        b[4] = self.window;
        b[5] = self.compass_mode;
        b[6..8].copy_from_slice(&self.comp_a_ddeg.to_be_bytes());
        b[8] = self.raw_stream;
        b
    }

    /// CRC-32 (ISO-HDLC, zlib's) of the body: what STATUS and CONFIG_ACK report.
    #[must_use]
    pub fn crc(&self) -> u32 {
        crc32(&self.body_bytes())
    }
}

/// CONFIG_ACK: the wearer's answer to a CONFIG.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ConfigAck {
    /// CRC-32 of the CONFIG body the wearer now runs.
    pub config_crc: u32,
    /// 0 applied, 1 rejected as out of range.
    pub result: u8,
}

/// FALL: a fall the unit detected; repeats carry the same `fall_id` with `still_s` and
/// `flags` brought up to date.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fall {
    /// +1 for each fall the unit detects since boot, wrapping.
    pub fall_id: u16,
    /// Peak acceleration magnitude of the impact, milli-g.
    pub impact_mg: u16,
    /// Change of the unit's orientation across the fall, tenths of a degree, 0..=1800.
    pub tilt_ddeg: u16,
    /// Seconds the wearer has lain still since the impact when this copy was sent (255 = 255
    /// or more).
    pub still_s: u8,
    /// [`FALL_MOVED`], or 0.
    pub flags: u8,
}

impl Fall {
    /// Whether the wearer moved again after the impact.
    #[must_use]
    pub fn moved_again(&self) -> bool {
        self.flags & FALL_MOVED != 0
    }
}

/// `FALL_ACK`: the station received this fall.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FallAck {
    /// The `fall_id` of the FALL received.
    pub fall_id: u16,
}

/// The body of a node's own message (every type but RELAY).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Body {
    /// 0x01.
    Step(Step),
    /// 0x02.
    Activity(Activity),
    /// 0x03.
    Raw(Raw),
    /// 0x04.
    Status(Status),
    /// 0x11.
    BeaconStatus(BeaconStatus),
    /// 0x20.
    Config(Config),
    /// 0x21.
    ConfigAck(ConfigAck),
    /// 0x05.
    Fall(Fall),
    /// 0x22.
    FallAck(FallAck),
}

impl Body {
    /// The message type byte.
    #[must_use]
    pub fn msg_type(&self) -> u8 {
        match self {
            Body::Step(_) => msg_type::STEP,
            Body::Activity(_) => msg_type::ACTIVITY,
            Body::Raw(_) => msg_type::RAW,
            Body::Status(_) => msg_type::STATUS,
            Body::BeaconStatus(_) => msg_type::BEACON_STATUS,
            Body::Config(_) => msg_type::CONFIG,
            Body::ConfigAck(_) => msg_type::CONFIG_ACK,
            Body::Fall(_) => msg_type::FALL,
            Body::FallAck(_) => msg_type::FALL_ACK,
        }
    }

    /// The kind, for counting and JSON.
    #[must_use]
    pub fn kind(&self) -> MessageKind {
        match self {
            Body::Step(_) => MessageKind::Step,
            Body::Activity(_) => MessageKind::Activity,
            Body::Raw(_) => MessageKind::Raw,
            Body::Status(_) => MessageKind::Status,
            Body::BeaconStatus(_) => MessageKind::BeaconStatus,
            Body::Config(_) => MessageKind::Config,
            Body::ConfigAck(_) => MessageKind::ConfigAck,
            Body::Fall(_) => MessageKind::Fall,
            Body::FallAck(_) => MessageKind::FallAck,
        }
    }
}

/// Message kinds, for counting and the `type` key of the JSON output.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MessageKind {
    /// STEP.
    Step,
    /// ACTIVITY.
    Activity,
    /// RAW.
    Raw,
    /// STATUS.
    Status,
    /// RELAY.
    Relay,
    /// BEACON_STATUS.
    BeaconStatus,
    /// CONFIG.
    Config,
    /// CONFIG_ACK.
    ConfigAck,
    /// FALL.
    Fall,
    /// `FALL_ACK`.
    FallAck,
}

impl MessageKind {
    /// Every kind, in the order counters list them.
    pub const ALL: [Self; 10] = [
        Self::Step,
        Self::Activity,
        Self::Raw,
        Self::Status,
        Self::Relay,
        Self::BeaconStatus,
        Self::Config,
        Self::ConfigAck,
        Self::Fall,
        Self::FallAck,
    ];

    /// The name used in counters and JSON.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Step => "step",
            Self::Activity => "activity",
            Self::Raw => "raw",
            Self::Status => "status",
            Self::Relay => "relay",
            Self::BeaconStatus => "beacon_status",
            Self::Config => "config",
            Self::ConfigAck => "config_ack",
            Self::Fall => "fall",
            Self::FallAck => "fall_ack",
        }
    }

    /// Position in [`Self::ALL`].
    #[must_use]
    pub fn index(self) -> usize {
        self as usize
    }
}

/// A node's own message: header and body.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Message {
    /// Who sent it, its sequence number and device time.
    pub header: Header,
    /// What it says.
    pub body: Body,
}

/// RELAY: a wearer message a beacon heard and passed on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Relay {
    /// The beacon's own header (its node id, sequence, time).
    pub header: Header,
    /// dBm at which the beacon heard the inner message.
    pub rssi_dbm: i8,
    /// The wearer's complete message.
    pub inner: Message,
}

/// One decoded RF data field.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Packet {
    /// A node speaking for itself.
    Message(Message),
    /// A beacon passing a wearer's message on.
    Relay(Relay),
}

mod codec;

pub use codec::{crc32, crc32_of};
