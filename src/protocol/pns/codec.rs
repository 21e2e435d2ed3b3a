//! Reading and writing PNS messages: the bytes of each message kind, the relay envelope and
//! CRC-32.
use super::{
    Activity, BeaconStatus, Body, Config, ConfigAck, FALL_MOVED, FALL_TILT_MAX, Fall, FallAck,
    HEADER_LEN, HEADING_MAX, Header, Message, MessageError, MessageKind, NO_HEADING, Packet,
    RAW_MAX_RATE_HZ, RAW_MAX_SAMPLES, RELAY_INNER_LEN, Raw, Relay, Status, Step, VERSION, msg_type,
};

impl Packet {
    /// The kind of the outer message.
    #[must_use]
    pub fn kind(&self) -> MessageKind {
        match self {
            Packet::Message(m) => m.body.kind(),
            Packet::Relay(_) => MessageKind::Relay,
        }
    }

    /// The outer header.
    #[must_use]
    pub fn header(&self) -> Header {
        match self {
            Packet::Message(m) => m.header,
            Packet::Relay(r) => r.header,
        }
    }

    /// The message a node originally sent (the inner one of a relay).
    #[must_use]
    pub fn origin(&self) -> &Message {
        match self {
            Packet::Message(m) => m,
            Packet::Relay(r) => &r.inner,
        }
    }

    /// Decodes one RF data field, applying every rule of §3.
    pub fn decode(rf: &[u8]) -> Result<Self, MessageError> {
        let (ty, header, body) = split_header(rf)?;
        if ty == msg_type::RELAY {
            let [rssi, m, inner @ ..] = body else {
                return Err(MessageError::BadLength);
            };
            let m = usize::from(*m);
            if !RELAY_INNER_LEN.contains(&m) || inner.len() != m {
                return Err(MessageError::BadRelayLength);
            }
            let (inner_ty, inner_header, inner_body) =
                split_header(inner).map_err(|_| MessageError::BadInner)?;
            if inner_ty == msg_type::RELAY {
                return Err(MessageError::NestedRelay);
            }
            let inner_body =
                decode_body(inner_ty, inner_body).map_err(|_| MessageError::BadInner)?;
            Ok(Packet::Relay(Relay {
                header,
                rssi_dbm: *rssi as i8,
                inner: Message {
                    header: inner_header,
                    body: inner_body,
                },
            }))
        } else {
            Ok(Packet::Message(Message {
                header,
                body: decode_body(ty, body)?,
            }))
        }
    }

    /// Appends the encoded packet to `out`.
    pub fn encode(&self, out: &mut Vec<u8>) {
        match self {
            Packet::Message(m) => m.encode(out),
            Packet::Relay(r) => r.encode(out),
        }
    }

    /// The encoded packet.
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(48);
        self.encode(&mut out);
        out
    }
}

impl Message {
    /// Appends the encoded message to `out`.
    pub fn encode(&self, out: &mut Vec<u8>) {
        write_header(out, self.body.msg_type(), self.header);
        match &self.body {
            Body::Step(s) => {
                out.extend_from_slice(&s.step_total.to_be_bytes());
                out.extend_from_slice(&s.heading1.to_be_bytes());
                out.extend_from_slice(&s.heading2.to_be_bytes());
                out.extend_from_slice(&s.north_cm.to_be_bytes());
                out.extend_from_slice(&s.east_cm.to_be_bytes());
            }
            Body::Activity(a) => {
                out.extend_from_slice(&a.minute.to_be_bytes());
                out.extend_from_slice(&a.counts.to_be_bytes());
                out.extend_from_slice(&a.steps.to_be_bytes());
            }
            Body::Raw(r) => {
                out.extend_from_slice(&r.rate_hz.to_be_bytes());
                out.extend_from_slice(&r.heading1.to_be_bytes());
                out.extend_from_slice(&r.heading2.to_be_bytes());
                let samples = r.samples();
                out.push(samples.len() as u8);
                for s in samples {
                    for v in s {
                        out.extend_from_slice(&v.to_be_bytes());
                    }
                }
            }
            Body::Status(s) => {
                out.extend_from_slice(&s.battery_mv.to_be_bytes());
                out.push(s.flags);
                out.extend_from_slice(&s.config_crc.to_be_bytes());
                out.extend_from_slice(&[s.fw_major, s.fw_minor, s.reserved]);
            }
            Body::BeaconStatus(b) => {
                out.extend_from_slice(&b.battery_mv.to_be_bytes());
                out.extend_from_slice(&[b.flags, b.reserved]);
            }
            Body::Config(c) => out.extend_from_slice(&c.body_bytes()),
            Body::ConfigAck(a) => {
                out.extend_from_slice(&a.config_crc.to_be_bytes());
                out.push(a.result);
            }
            Body::Fall(f) => {
                out.extend_from_slice(&f.fall_id.to_be_bytes());
                out.extend_from_slice(&f.impact_mg.to_be_bytes());
                out.extend_from_slice(&f.tilt_ddeg.to_be_bytes());
                out.extend_from_slice(&[f.still_s, f.flags]);
            }
            Body::FallAck(a) => out.extend_from_slice(&a.fall_id.to_be_bytes()),
        }
    }

    /// The encoded message.
    #[must_use]
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::with_capacity(32);
        self.encode(&mut out);
        out
    }
}

impl Relay {
    /// Appends the encoded relay to `out`.
    pub fn encode(&self, out: &mut Vec<u8>) {
        write_header(out, msg_type::RELAY, self.header);
        let at = out.len();
        out.extend_from_slice(&[self.rssi_dbm as u8, 0]);
        self.inner.encode(out);
        let m = out.len() - at - 2;
        if let Some(slot) = out.get_mut(at + 1) {
            *slot = m.min(255) as u8;
        }
    }
}

fn write_header(out: &mut Vec<u8>, ty: u8, h: Header) {
    out.extend_from_slice(&[VERSION, ty]);
    out.extend_from_slice(&h.node.to_be_bytes());
    out.extend_from_slice(&h.seq.to_be_bytes());
    out.extend_from_slice(&h.time_ms.to_be_bytes());
}

fn split_header(rf: &[u8]) -> Result<(u8, Header, &[u8]), MessageError> {
    let Some((h, body)) = rf.split_first_chunk::<HEADER_LEN>() else {
        return Err(MessageError::ShortHeader);
    };
    if h[0] != VERSION {
        return Err(MessageError::BadVersion);
    }
    let header = Header {
        node: u16::from_be_bytes([h[2], h[3]]),
        seq: u16::from_be_bytes([h[4], h[5]]),
        time_ms: u32::from_be_bytes([h[6], h[7], h[8], h[9]]),
    };
    Ok((h[1], header, body))
}

fn check_heading(h: u16, may_be_absent: bool) -> Result<u16, MessageError> {
    if h <= HEADING_MAX || (may_be_absent && h == NO_HEADING) {
        Ok(h)
    } else {
        Err(MessageError::BadHeading)
    }
}

/// The body as an array of exactly `N` bytes, or [`MessageError::BadLength`].
fn exact<const N: usize>(body: &[u8]) -> Result<&[u8; N], MessageError> {
    body.try_into().map_err(|_| MessageError::BadLength)
}

// Fixed-offset big-endian reads from a fixed-size array: the offsets are checked at compile
// time, so there is nothing to fail and nothing to bounds-check at run time.
fn u16_at<const N: usize>(b: &[u8; N], at: usize) -> u16 {
    u16::from_be_bytes([b[at], b[at + 1]])
}
fn i16_at<const N: usize>(b: &[u8; N], at: usize) -> i16 {
    i16::from_be_bytes([b[at], b[at + 1]])
}
fn u32_at<const N: usize>(b: &[u8; N], at: usize) -> u32 {
    u32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}
fn i32_at<const N: usize>(b: &[u8; N], at: usize) -> i32 {
    i32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

fn decode_body(ty: u8, body: &[u8]) -> Result<Body, MessageError> {
    Ok(match ty {
        msg_type::STEP => {
            let b = exact::<16>(body)?;
            Body::Step(Step {
                step_total: u32_at(b, 0),
                heading1: check_heading(u16_at(b, 4), false)?,
                heading2: check_heading(u16_at(b, 6), true)?,
                north_cm: i32_at(b, 8),
                east_cm: i32_at(b, 12),
            })
        }
        msg_type::ACTIVITY => {
            let b = exact::<10>(body)?;
            Body::Activity(Activity {
                minute: u32_at(b, 0),
                counts: u32_at(b, 4),
                steps: u16_at(b, 8),
            })
        }
        msg_type::RAW => decode_raw(body)?,
        msg_type::STATUS => {
            let b = exact::<10>(body)?;
            Body::Status(Status {
                battery_mv: u16_at(b, 0),
                flags: b[2],
                config_crc: u32_at(b, 3),
                fw_major: b[7],
                fw_minor: b[8],
                reserved: b[9],
            })
        }
        msg_type::BEACON_STATUS => {
            let b = exact::<4>(body)?;
            Body::BeaconStatus(BeaconStatus {
                battery_mv: u16_at(b, 0),
                flags: b[2],
                reserved: b[3],
            })
        }
        msg_type::CONFIG => {
            let b = exact::<{ Config::LEN }>(body)?;
            Body::Config(Config {
                stride_mm: u16_at(b, 0),
                threshold_mg2: u16_at(b, 2),
                window: b[4],
                compass_mode: b[5],
                comp_a_ddeg: i16_at(b, 6),
                raw_stream: b[8],
            })
        }
        msg_type::CONFIG_ACK => {
            let b = exact::<5>(body)?;
            Body::ConfigAck(ConfigAck {
                config_crc: u32_at(b, 0),
                result: b[4],
            })
        }
        msg_type::FALL => {
            let b = exact::<8>(body)?;
            let fall = Fall {
                fall_id: u16_at(b, 0),
                impact_mg: u16_at(b, 2),
                tilt_ddeg: u16_at(b, 4),
                still_s: b[6],
                flags: b[7],
            };
            if fall.tilt_ddeg > FALL_TILT_MAX || fall.flags & !FALL_MOVED != 0 {
                return Err(MessageError::BadFall);
            }
            Body::Fall(fall)
        }
        msg_type::FALL_ACK => {
            let b = exact::<2>(body)?;
            Body::FallAck(FallAck {
                fall_id: u16_at(b, 0),
            })
        }
        _ => return Err(MessageError::UnknownType),
    })
}

/// RAW: the sample count decides the length, so it is read (and checked) first.
fn decode_raw(body: &[u8]) -> Result<Body, MessageError> {
    let Some((fixed, rest)) = body.split_first_chunk::<7>() else {
        return Err(MessageError::BadLength);
    };
    let n = usize::from(fixed[6]);
    if n == 0 || n > RAW_MAX_SAMPLES {
        return Err(MessageError::BadSampleCount);
    }
    if rest.len() != 6 * n {
        return Err(MessageError::BadLength);
    }
    let rate_hz = u16_at(fixed, 0);
    if rate_hz == 0 || rate_hz > RAW_MAX_RATE_HZ {
        return Err(MessageError::BadRate);
    }
    let mut samples = [[0i16; 3]; RAW_MAX_SAMPLES];
    for (s, b) in samples.iter_mut().zip(rest.as_chunks::<6>().0) {
        *s = [i16_at(b, 0), i16_at(b, 2), i16_at(b, 4)];
    }
    Ok(Body::Raw(Raw {
        rate_hz,
        heading1: check_heading(u16_at(fixed, 2), false)?,
        heading2: check_heading(u16_at(fixed, 4), true)?,
        n: n as u8,
        samples,
    }))
}

/// CRC-32/ISO-HDLC (the zlib and Ethernet CRC): gzip's own, as `flate2` computes it (with
/// the processor's carry-less multiply where it has one: a month of logs is checked in a
/// fraction of a second).
#[must_use]
pub fn crc32(bytes: &[u8]) -> u32 {
    crc32_of(&[bytes])
}

/// The CRC-32 of pieces read one after the other, as if joined.
#[must_use]
pub fn crc32_of(pieces: &[&[u8]]) -> u32 {
    let mut crc = flate2::Crc::new();
    for p in pieces {
        crc.update(p);
    }
    crc.sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc32_check_value() {
        // The catalogue check value of CRC-32/ISO-HDLC.
        assert_eq!(crc32(b"123456789"), 0xCBF4_3926);
        assert_eq!(crc32_of(&[b"1234", b"", b"56789"]), 0xCBF4_3926);
        assert_eq!(crc32(b""), 0);
    }

    #[test]
    fn relay_length_is_filled_in() {
        let inner = Message {
            header: Header {
                node: 7,
                seq: 1,
                time_ms: 2,
            },
            body: Body::ConfigAck(ConfigAck {
                config_crc: 5,
                result: 0,
            }),
        };
        let p = Packet::Relay(Relay {
            header: Header::default(),
            rssi_dbm: -62,
            inner,
        });
        let bytes = p.to_bytes();
        assert_eq!(bytes[11], 15);
        assert_eq!(Packet::decode(&bytes), Ok(p));
    }
}
