//! Synthetic wire streams with a known content, for benchmarks, property tests and fuzz seeds:
//! wearers' STEP, ACTIVITY and STATUS messages relayed by beacons in 0x90 frames, beacon
//! status, and the odd modem status, as a station node would send them. (The simulator builds
//! physically meaningful streams; this one only has to be realistic in shape and mix.)

use crate::protocol::pns::{
    Activity, BeaconStatus, Body, Header, Message, NO_HEADING, Packet, Relay, Status, Step,
};
use crate::protocol::xbee::{ApiMode, Frame};
use crate::rng::Rng;

/// A stream of about `target_bytes` bytes and the packets it carries, in order.
#[must_use]
pub fn stream(seed: u64, target_bytes: usize, mode: ApiMode) -> (Vec<u8>, Vec<Packet>) {
    let mut rng = Rng::new(seed);
    let wearers = 20u16;
    let beacons = 5u16;
    let mut seqs = vec![0u16; usize::from(wearers + beacons)];
    let mut steps = vec![0u32; usize::from(wearers)];
    let mut wire = Vec::with_capacity(target_bytes + 128);
    let mut packets = Vec::new();
    let mut rf = Vec::with_capacity(96);
    let mut t_ms: u32 = 0;
    while wire.len() < target_bytes {
        t_ms = t_ms.wrapping_add(rng.below(40) as u32);
        let roll = rng.below(1000);
        let beacon = rng.below(u64::from(beacons)) as u16;
        let beacon_node = 100 + beacon;
        let packet = if roll < 8 {
            let seq = next_seq(&mut seqs, usize::from(wearers + beacon));
            Packet::Message(Message {
                header: Header {
                    node: beacon_node,
                    seq,
                    time_ms: t_ms,
                },
                body: Body::BeaconStatus(BeaconStatus {
                    battery_mv: 3000 + rng.below(600) as u16,
                    flags: 1,
                    reserved: 0,
                }),
            })
        } else {
            let w = rng.below(u64::from(wearers)) as u16;
            let seq = next_seq(&mut seqs, usize::from(w));
            let body = wearer_body(&mut rng, roll, w, t_ms, &mut steps[usize::from(w)]);
            let inner = Message {
                header: Header {
                    node: w + 1,
                    seq,
                    time_ms: t_ms,
                },
                body,
            };
            let bseq = next_seq(&mut seqs, usize::from(wearers + beacon));
            Packet::Relay(Relay {
                header: Header {
                    node: beacon_node,
                    seq: bseq,
                    time_ms: t_ms,
                },
                rssi_dbm: -(40 + rng.below(50) as i8),
                inner,
            })
        };
        rf.clear();
        packet.encode(&mut rf);
        Frame::ZigbeeRx {
            src64: 0x0013_A200_4100_0000 | u64::from(beacon_node),
            src16: 0x1000 + beacon,
            options: 1,
            data: &rf,
        }
        .encode(mode, &mut wire);
        packets.push(packet);
        if rng.below(5000) == 0 {
            Frame::ModemStatus { status: 6 }.encode(mode, &mut wire);
        }
    }
    (wire, packets)
}

/// A wearer's message body: mostly STEP, some ACTIVITY, the odd STATUS (by `roll` of 1000).
fn wearer_body(rng: &mut Rng, roll: u64, w: u16, t_ms: u32, total: &mut u32) -> Body {
    if roll < 900 {
        *total += 1;
        Body::Step(Step {
            step_total: *total,
            heading1: rng.below(3600) as u16,
            heading2: if w.is_multiple_of(2) {
                NO_HEADING
            } else {
                rng.below(3600) as u16
            },
            north_cm: rng.below(4000) as i32 - 2000,
            east_cm: rng.below(4000) as i32 - 2000,
        })
    } else if roll < 980 {
        Body::Activity(Activity {
            minute: t_ms / 60_000,
            counts: rng.below(2500) as u32,
            steps: rng.below(120) as u16,
        })
    } else {
        Body::Status(Status {
            battery_mv: 3300 + rng.below(900) as u16,
            flags: (w % 2) as u8,
            config_crc: rng.next_u64() as u32,
            fw_major: 1,
            fw_minor: 2,
            reserved: 0,
        })
    }
}

fn next_seq(seqs: &mut [u16], i: usize) -> u16 {
    match seqs.get_mut(i) {
        Some(s) => {
            let v = *s;
            *s = s.wrapping_add(1);
            v
        }
        None => 0,
    }
}
