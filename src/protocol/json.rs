//! The JSON lines of protocol.md §5: one object per accepted PNS message, and the counts object
//! printed at the end.
//!
//! ```text
//! {"frame":"zigbee_rx","src64":"0013A20041A7B2C3","src16":"7D33","rssi":null,"options":1,
//!  "msg":{"type":"step","node":3,"seq":17,"time_ms":52000,"step_total":41,...}}
//! ```
//! Field names are the contract's table names; `heading2` is `null` for 0xFFFF; a relay has
//! `rssi`, `m` and `inner`, the inner message as an object of the same form.
//!
//! `decode` prints millions of these, so each object is written straight into a byte buffer, key
//! by key, with no value tree in between. Every value is an integer, `null` or a string from a
//! fixed set (type and reason names, upper-case hex), so nothing needs escaping; the output is
//! what `serde_json` prints for the same object, compact, keys in this order.

use super::pns::{Body, Header, Message, MessageError, MessageKind, NO_HEADING, Packet, Relay};
use super::xbee::{FrameKind, FrameStats, Reject};
use super::{MessageStats, Received};

/// Appends the §5 object for one received message to `out`, without a newline.
pub fn write_received(out: &mut Vec<u8>, r: &Received) {
    out.extend_from_slice(b"{\"frame\":");
    name(out, r.link.kind.name());
    out.extend_from_slice(b",\"src64\":");
    match r.link.src64 {
        Some(v) => hex::<16>(out, v),
        None => null(out),
    }
    out.extend_from_slice(b",\"src16\":");
    match r.link.src16 {
        Some(v) => hex::<4>(out, u64::from(v)),
        None => null(out),
    }
    out.extend_from_slice(b",\"rssi\":");
    match r.link.rssi_dbm {
        Some(v) => int(out, v.into()),
        None => null(out),
    }
    field(out, b",\"options\":", r.link.options.into());
    out.extend_from_slice(b",\"msg\":");
    match &r.packet {
        Packet::Message(m) => message(out, m),
        Packet::Relay(r) => relay(out, r),
    }
    out.push(b'}');
}

/// Appends the counts object printed on standard error after the last message. Every key is
/// present, zero or not, so that scripts need not guess.
pub fn write_counts(out: &mut Vec<u8>, frames: &FrameStats, messages: &MessageStats) {
    fn group(out: &mut Vec<u8>, key: &[u8], it: impl Iterator<Item = (&'static str, u64)>) {
        out.extend_from_slice(key);
        for (i, (k, v)) in it.enumerate() {
            if i > 0 {
                out.push(b',');
            }
            name(out, k);
            out.push(b':');
            uint(out, v);
        }
        out.push(b'}');
    }
    field(out, b"{\"bytes\":", frames.bytes);
    let accepted = FrameKind::ALL
        .iter()
        .map(|k| (k.name(), frames.accepted(*k)));
    group(out, b",\"frames_accepted\":{", accepted);
    let rejected = Reject::ALL.iter().map(|r| (r.name(), frames.rejected(*r)));
    group(out, b",\"frames_rejected\":{", rejected);
    let accepted = MessageKind::ALL
        .iter()
        .map(|k| (k.name(), messages.accepted(*k)));
    group(out, b",\"messages_accepted\":{", accepted);
    let rejected = MessageError::ALL
        .iter()
        .map(|r| (r.name(), messages.rejected(*r)));
    group(out, b",\"messages_rejected\":{", rejected);
    out.push(b'}');
}

/// `{"type":…,"node":…,"seq":…,"time_ms":…`, the object left open for the body's fields.
fn head(out: &mut Vec<u8>, kind: MessageKind, h: Header) {
    out.extend_from_slice(b"{\"type\":");
    name(out, kind.name());
    field(out, b",\"node\":", h.node.into());
    field(out, b",\"seq\":", h.seq.into());
    field(out, b",\"time_ms\":", h.time_ms.into());
}

fn relay(out: &mut Vec<u8>, r: &Relay) {
    head(out, MessageKind::Relay, r.header);
    out.extend_from_slice(b",\"rssi\":");
    int(out, r.rssi_dbm.into());
    // `m` is the inner message's encoded length: encode it past the end, measure, take it back.
    let at = out.len();
    r.inner.encode(out);
    let m = out.len() - at;
    out.truncate(at);
    field(out, b",\"m\":", m as u64);
    out.extend_from_slice(b",\"inner\":");
    message(out, &r.inner);
    out.push(b'}');
}

fn message(out: &mut Vec<u8>, m: &Message) {
    head(out, m.body.kind(), m.header);
    match &m.body {
        Body::Step(s) => {
            field(out, b",\"step_total\":", s.step_total.into());
            field(out, b",\"heading1\":", s.heading1.into());
            heading2(out, s.heading2);
            out.extend_from_slice(b",\"north_cm\":");
            int(out, s.north_cm.into());
            out.extend_from_slice(b",\"east_cm\":");
            int(out, s.east_cm.into());
        }
        Body::Activity(a) => {
            field(out, b",\"minute\":", a.minute.into());
            field(out, b",\"counts\":", a.counts.into());
            field(out, b",\"steps\":", a.steps.into());
        }
        Body::Raw(r) => {
            field(out, b",\"rate_hz\":", r.rate_hz.into());
            field(out, b",\"heading1\":", r.heading1.into());
            heading2(out, r.heading2);
            field(out, b",\"n\":", r.n.into());
            out.extend_from_slice(b",\"samples\":[");
            for (i, s) in r.samples().iter().enumerate() {
                out.extend_from_slice(if i == 0 { b"[" } else { b",[" });
                int(out, s[0].into());
                out.push(b',');
                int(out, s[1].into());
                out.push(b',');
                int(out, s[2].into());
                out.push(b']');
            }
            out.push(b']');
        }
        Body::Status(s) => {
            field(out, b",\"battery_mv\":", s.battery_mv.into());
            field(out, b",\"flags\":", s.flags.into());
            field(out, b",\"config_crc\":", s.config_crc.into());
            field(out, b",\"fw_major\":", s.fw_major.into());
            field(out, b",\"fw_minor\":", s.fw_minor.into());
            field(out, b",\"reserved\":", s.reserved.into());
        }
        Body::BeaconStatus(b) => {
            field(out, b",\"battery_mv\":", b.battery_mv.into());
            field(out, b",\"flags\":", b.flags.into());
            field(out, b",\"reserved\":", b.reserved.into());
        }
        Body::Config(c) => {
            field(out, b",\"stride_mm\":", c.stride_mm.into());
            field(out, b",\"threshold_mg2\":", c.threshold_mg2.into());
            field(out, b",\"window\":", c.window.into());
            field(out, b",\"compass_mode\":", c.compass_mode.into());
            out.extend_from_slice(b",\"comp_a_ddeg\":");
            int(out, c.comp_a_ddeg.into());
            field(out, b",\"raw_stream\":", c.raw_stream.into());
        }
        Body::ConfigAck(a) => {
            field(out, b",\"config_crc\":", a.config_crc.into());
            field(out, b",\"result\":", a.result.into());
        }
        Body::Fall(f) => {
            field(out, b",\"fall_id\":", f.fall_id.into());
            field(out, b",\"impact_mg\":", f.impact_mg.into());
            field(out, b",\"tilt_ddeg\":", f.tilt_ddeg.into());
            field(out, b",\"still_s\":", f.still_s.into());
            field(out, b",\"flags\":", f.flags.into());
        }
        Body::FallAck(a) => field(out, b",\"fall_id\":", a.fall_id.into()),
    }
    out.push(b'}');
}

fn heading2(out: &mut Vec<u8>, v: u16) {
    out.extend_from_slice(b",\"heading2\":");
    if v == NO_HEADING {
        null(out);
    } else {
        uint(out, v.into());
    }
}

/// `key` (with its comma, quotes and colon) and an unsigned value.
fn field(out: &mut Vec<u8>, key: &[u8], v: u64) {
    out.extend_from_slice(key);
    uint(out, v);
}

fn null(out: &mut Vec<u8>) {
    out.extend_from_slice(b"null");
}

/// A quoted name from the program's own fixed set, which needs no escaping.
fn name(out: &mut Vec<u8>, s: &str) {
    debug_assert!(s.bytes().all(|b| b.is_ascii_alphanumeric() || b == b'_'));
    out.push(b'"');
    out.extend_from_slice(s.as_bytes());
    out.push(b'"');
}

/// Quoted upper-case hex, `N` digits.
fn hex<const N: usize>(out: &mut Vec<u8>, v: u64) {
    const DIGITS: &[u8; 16] = b"0123456789ABCDEF";
    let mut buf = [b'"'; 18];
    for (i, d) in buf[1..=N].iter_mut().enumerate() {
        *d = DIGITS[((v >> (4 * (N - 1 - i))) & 0xF) as usize];
    }
    out.extend_from_slice(&buf[..N + 2]);
}

/// Decimal, as `serde_json` prints an integer.
fn uint(out: &mut Vec<u8>, mut v: u64) {
    let mut buf = [0u8; 20];
    let mut at = buf.len();
    loop {
        at -= 1;
        buf[at] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    out.extend_from_slice(&buf[at..]);
}

fn int(out: &mut Vec<u8>, v: i64) {
    if v < 0 {
        out.push(b'-');
    }
    uint(out, v.unsigned_abs());
}
