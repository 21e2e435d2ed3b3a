//! The JSON lines of protocol.md §5: one object per accepted PNS message, and the counts object
//! printed at the end.
//!
//! ```text
//! {"frame":"zigbee_rx","src64":"0013A20041A7B2C3","src16":"7D33","rssi":null,"options":1,
//!  "msg":{"type":"step","node":3,"seq":17,"time_ms":52000,"step_total":41,...}}
//! ```
//! Field names are the contract's table names; `heading2` is `null` for 0xFFFF; a relay has
//! `rssi`, `m` and `inner`, the inner message as an object of the same form.

use serde_json::{Map, Value, json};

use super::pns::{Body, Header, Message, MessageError, MessageKind, NO_HEADING, Packet, Relay};
use super::xbee::{FrameKind, FrameStats, Reject};
use super::{MessageStats, Received};

/// Upper-case hex of a 64-bit address, 16 digits.
#[must_use]
pub fn hex64(v: u64) -> String {
    format!("{v:016X}")
}

/// Upper-case hex of a 16-bit address, 4 digits.
#[must_use]
pub fn hex16(v: u16) -> String {
    format!("{v:04X}")
}

/// The §5 line for one received message.
#[must_use]
pub fn received(r: &Received) -> Value {
    json!({
        "frame": r.link.kind.name(),
        "src64": r.link.src64.map(hex64),
        "src16": r.link.src16.map(hex16),
        "rssi": r.link.rssi_dbm,
        "options": r.link.options,
        "msg": packet(&r.packet),
    })
}

/// The `msg` object of a packet.
#[must_use]
pub fn packet(p: &Packet) -> Value {
    match p {
        Packet::Message(m) => message(m),
        Packet::Relay(r) => relay(r),
    }
}

fn head(kind: MessageKind, h: Header) -> Map<String, Value> {
    let mut o = Map::new();
    o.insert("type".into(), kind.name().into());
    o.insert("node".into(), h.node.into());
    o.insert("seq".into(), h.seq.into());
    o.insert("time_ms".into(), h.time_ms.into());
    o
}

fn heading2(v: u16) -> Value {
    if v == NO_HEADING {
        Value::Null
    } else {
        v.into()
    }
}

fn relay(r: &Relay) -> Value {
    let mut o = head(MessageKind::Relay, r.header);
    o.insert("rssi".into(), r.rssi_dbm.into());
    o.insert("m".into(), r.inner.to_bytes().len().into());
    o.insert("inner".into(), message(&r.inner));
    Value::Object(o)
}

/// The `msg` object of a node's own message.
#[must_use]
pub fn message(m: &Message) -> Value {
    let mut o = head(m.body.kind(), m.header);
    let mut put = |k: &str, v: Value| {
        o.insert(k.into(), v);
    };
    match &m.body {
        Body::Step(s) => {
            put("step_total", s.step_total.into());
            put("heading1", s.heading1.into());
            put("heading2", heading2(s.heading2));
            put("north_cm", s.north_cm.into());
            put("east_cm", s.east_cm.into());
        }
        Body::Activity(a) => {
            put("minute", a.minute.into());
            put("counts", a.counts.into());
            put("steps", a.steps.into());
        }
        Body::Raw(r) => {
            put("rate_hz", r.rate_hz.into());
            put("heading1", r.heading1.into());
            put("heading2", heading2(r.heading2));
            put("n", r.n.into());
            put(
                "samples",
                Value::Array(r.samples().iter().map(|s| json!(s)).collect()),
            );
        }
        Body::Status(s) => {
            put("battery_mv", s.battery_mv.into());
            put("flags", s.flags.into());
            put("config_crc", s.config_crc.into());
            put("fw_major", s.fw_major.into());
            put("fw_minor", s.fw_minor.into());
            put("reserved", s.reserved.into());
        }
        Body::BeaconStatus(b) => {
            put("battery_mv", b.battery_mv.into());
            put("flags", b.flags.into());
            put("reserved", b.reserved.into());
        }
        Body::Config(c) => {
            put("stride_mm", c.stride_mm.into());
            put("threshold_mg2", c.threshold_mg2.into());
            put("window", c.window.into());
            put("compass_mode", c.compass_mode.into());
            put("comp_a_ddeg", c.comp_a_ddeg.into());
            put("raw_stream", c.raw_stream.into());
        }
        Body::ConfigAck(a) => {
            put("config_crc", a.config_crc.into());
            put("result", a.result.into());
        }
    }
    Value::Object(o)
}

/// The counts object printed on standard error after the last message. Every key is present,
/// zero or not, so that scripts need not guess.
#[must_use]
pub fn counts(frames: &FrameStats, messages: &MessageStats) -> Value {
    let map = |it: &mut dyn Iterator<Item = (&'static str, u64)>| {
        Value::Object(it.map(|(k, v)| (k.to_owned(), v.into())).collect())
    };
    json!({
        "bytes": frames.bytes,
        "frames_accepted": map(&mut FrameKind::ALL.iter().map(|k| (k.name(), frames.accepted(*k)))),
        "frames_rejected": map(&mut Reject::ALL.iter().map(|r| (r.name(), frames.rejected(*r)))),
        "messages_accepted": map(&mut MessageKind::ALL.iter().map(|k| (k.name(), messages.accepted(*k)))),
        "messages_rejected": map(&mut MessageError::ALL.iter().map(|r| (r.name(), messages.rejected(*r)))),
    })
}
