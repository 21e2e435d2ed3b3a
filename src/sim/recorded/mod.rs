//! A recorded walk as a simulation source: real RSSI, heard by real receivers at known
//! positions from an emitter carried along a path known to centimetres (the format of
//! `ble_tracks/`: a `.dev` receivers file and `.mbd` tracks), turned into the station log the
//! network would have produced had the emitter been a wearer's unit.
//!
//! * The receivers become the site's beacons (named by alias, at their recorded x, y; their
//!   MAC-48 becomes the EUI-64 address `xx:xx:xx:FF:FE:xx:xx:xx`).
//! * The emitter becomes one wearer, starting at the track's first true position. The unit
//!   walks the true path: a step each time the path has gone one true stride on, the heading of
//!   travel from that step's position to the next one's, a pause where the path stands still.
//!   Its accelerometer, compass and firmware are the simulator's own ([`super::body`],
//!   [`super::unit`]); the unit's configured stride is off by `stride_error` (−0.08: its
//!   strides are 8 % short) and its compass by a fixed `heading_bias_deg`, on top of the
//!   compass's deviation curve and noise.
//! * **Each recorded reading becomes a relay**, by that receiver, at the recorded RSSI and the
//!   reading's own time, of the wearer's message nearest to it in time. The radio is the
//!   recording: nothing is modelled. A receiver may relay one message twice (it reads about
//!   twice a second, the unit steps about twice a second); a message no reading falls on is
//!   lost, as on air. The unit treats every message as acknowledged (the recording says
//!   nothing of acknowledgements), so it re-sends nothing.
//! * The truth is the recorded positions.

mod input;

pub use input::{
    Devices, Reading, Receiver, eui64_of_mac, load_devices, load_track, mac_of_address,
};

use crate::algo::heading;
use crate::protocol::pns::{
    BEACON_MAINS, BeaconStatus, Body, Config, Header, Message, Packet, Relay,
};
use crate::protocol::xbee::{ApiMode, Frame};
use crate::rng::Rng;
use crate::sim::body::{Body as Physique, Motion, Pace, Placement};
use crate::sim::scenario::{Compass, Scenario};
use crate::sim::truth::{Truth, TruthMessage, TruthPoint};
use crate::sim::unit::Unit;

/// How a recorded walk is simulated.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Seed of the unit's randomness (and of the errors not given).
    pub seed: u64,
    /// The unit's stride error, a signed fraction (drawn within ±0.10 when `None`).
    pub stride_error: Option<f64>,
    /// The compass's fixed bias, degrees (drawn within ±8° when `None`).
    pub heading_bias_deg: Option<f64>,
    /// The walker's true stride, m.
    pub stride_m: f64,
    /// A name for the log (the track's file name without extensions).
    pub name: String,
}

/// Wearer node id of the emitter.
pub const WEARER_ID: u16 = 1;
/// Node id of the first receiver (the others follow in the `.dev` file's order).
pub const FIRST_BEACON_ID: u16 = 101;
/// Steps further apart than this are a pause: the walker stood still in between, s (a slow
/// shuffle still steps every two or three seconds).
const LONGEST_STEP_S: f64 = 3.0;
/// How long the step into a pause lasts, s.
const STEP_INTO_PAUSE_S: f64 = 0.6;
/// Path moves shorter than this are the position system's jitter, not walking, m.
const JITTER_M: f64 = 0.05;
/// Accelerometer sample rate of the unit, Hz.
const RATE_HZ: f64 = 50.0;
/// Seconds between a receiver's BEACON_STATUS messages.
const BEACON_STATUS_S: f64 = 60.0;

/// What a recorded walk becomes.
#[derive(Clone, Debug)]
pub struct Simulated {
    /// The station log.
    pub log: Vec<u8>,
    /// The truth: the recorded positions, the true steps, every message and who relayed it.
    pub truth: Truth,
    /// The site and wearer, as a scenario (its `radio` is unused: the radio was recorded).
    pub site: Scenario,
    /// The errors the unit was given: (stride error, heading bias °).
    pub errors: (f64, f64),
}

/// The times at which a walker of `stride_m` completes each step along the recorded path, and
/// each step's heading of travel (map degrees, clockwise from up = +y), from the readings'
/// true positions (relative to `t0`).
fn step_schedule(points: &[(f64, f64, f64)], stride_m: f64) -> Vec<(f64, f64)> {
    // The path without the position system's jitter.
    let mut path: Vec<(f64, f64, f64)> = Vec::new();
    for &p in points {
        match path.last() {
            Some(&(_, x, y)) if (p.1 - x).hypot(p.2 - y) < JITTER_M => {}
            _ => path.push(p),
        }
    }
    let mut times = Vec::new();
    let mut walked = 0.0;
    let mut next = stride_m;
    for w in path.windows(2) {
        let ((t0, x0, y0), (t1, x1, y1)) = (w[0], w[1]);
        let d = (x1 - x0).hypot(y1 - y0);
        while walked + d >= next {
            let f = (next - walked) / d;
            times.push(t0 + f * (t1 - t0));
            next += stride_m;
        }
        walked += d;
    }
    // Each step's heading: from where it began to where it ends.
    let at = |t: f64| -> (f64, f64) {
        let k = path
            .partition_point(|p| p.0 <= t)
            .clamp(1, path.len().max(1))
            - 1;
        match (path.get(k), path.get(k + 1)) {
            (Some(a), Some(b)) if b.0 > a.0 => {
                let f = ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
                (a.1 + f * (b.1 - a.1), a.2 + f * (b.2 - a.2))
            }
            (Some(a), _) => (a.1, a.2),
            _ => (0.0, 0.0),
        }
    };
    let mut out = Vec::with_capacity(times.len());
    let mut from = path.first().map_or((0.0, 0.0), |p| (p.1, p.2));
    for &t in &times {
        let to = at(t);
        let h = heading::wrap_deg((to.0 - from.0).atan2(to.1 - from.1).to_degrees());
        out.push((t, h));
        from = to;
    }
    // A step's heading is the one it walks: the unit reads its compass as the step lands, so
    // step k carries the heading from step k−1's end to its own.
    out
}

/// Each message of the walk and who heard it, for the truth file.
fn truth_messages(messages: &[(f64, Message)], heard: Vec<Vec<(u16, i8)>>) -> Vec<TruthMessage> {
    messages
        .iter()
        .zip(heard)
        .map(|((t, m), by)| TruthMessage {
            t_s: *t,
            node: m.header.node,
            seq: m.header.seq,
            kind: m.body.kind().name().to_owned(),
            relayed_by: by.iter().map(|h| h.0).collect(),
            rssi_dbm: by.iter().map(|h| h.1).collect(),
        })
        .collect()
}

/// Simulates a recorded walk. `beacons` gives the site the receivers make (their ids, names,
/// addresses and positions, from [`site_beacons`]).
#[must_use]
pub fn simulate(devices: &Devices, readings: &[Reading], opts: &Options) -> Simulated {
    let mut rng = Rng::new(opts.seed ^ 0x7EC0_12DE);
    let mut draw =
        |given: Option<f64>, within: f64| given.unwrap_or_else(|| within * (2.0 * rng.f64() - 1.0));
    let (stride_error, bias) = (
        draw(opts.stride_error, 0.10),
        draw(opts.heading_bias_deg, 8.0),
    );
    let t0_unix = readings.first().map_or(0.0, |r| r.t_unix_s);
    let start_unix_s = t0_unix.floor() as i64;
    let rel = |t: f64| t - start_unix_s as f64;
    let points: Vec<(f64, f64, f64)> = readings
        .iter()
        .map(|r| (rel(r.t_unix_s), r.truth[0], r.truth[1]))
        .collect();
    let start = points.first().map_or((0.0, 0.0), |p| (p.1, p.2));
    let end_s = points.last().map_or(0.0, |p| p.0) + 1.0;
    let schedule = step_schedule(&points, opts.stride_m);

    let config = Config {
        stride_mm: ((opts.stride_m * (1.0 + stride_error)) * 1000.0)
            .round()
            .clamp(300.0, 1500.0) as u16,
        ..Config::default()
    };
    let site = site_scenario(devices, opts, start, start_unix_s, end_s, config);

    let mut truth = Truth {
        scenario: opts.name.clone(),
        seed: opts.seed,
        start_unix_s,
        ..Truth::default()
    };
    let (messages, step_total) = walk(&schedule, config, bias, end_s, &mut rng, &mut truth);

    // The radio: each reading relays the message nearest to it in time.
    let mode = ApiMode::Escaped;
    let addresses: Vec<u64> = site.site.beacons.iter().map(|b| b.address).collect();
    let n = devices.receivers.len();
    let seqs: Vec<u16> = (0..n).map(|_| (rng.next_u64() & 0xFFFF) as u16).collect();
    let boots: Vec<u32> = (0..n).map(|_| rng.below(3_600_000) as u32).collect();
    let mut rx = Receivers {
        mode,
        addresses,
        seqs,
        boots,
    };
    let (mut frames, heard) = rx.relay(readings, start_unix_s as f64, &messages, &mut truth);
    let Receivers {
        addresses,
        mut seqs,
        boots,
        ..
    } = rx;
    // The receivers say they are alive, as beacons do.
    for (b, &address) in addresses.iter().enumerate() {
        let first = rng.f64() * BEACON_STATUS_S;
        for (t, bytes) in beacon_statuses(mode, (b, address), &mut seqs[b], boots[b], first, end_s)
        {
            frames.push((t, bytes));
            truth.beacon_messages += 1;
        }
    }
    frames.sort_by(|a, b| a.0.total_cmp(&b.0));
    truth.messages = truth_messages(&messages, heard);
    truth.final_step_total.push((WEARER_ID, step_total));
    if let Some(first) = truth.track.first().copied() {
        // The walk starts where the first reading was taken.
        truth.track.insert(0, TruthPoint { t_s: 0.0, ..first });
    }

    let header = crate::record::LogHeader {
        version: crate::record::VERSION,
        mode,
        start_unix_us: start_unix_s * 1_000_000,
        source: format!("recorded track {} seed {}", opts.name, opts.seed),
    };
    Simulated {
        log: log_of(&header, &frames),
        truth,
        site,
        errors: (stride_error, bias),
    }
}

/// A log of frames stamped with their times (s since the header's start), in order.
fn log_of(header: &crate::record::LogHeader, frames: &[(f64, Vec<u8>)]) -> Vec<u8> {
    let mut log = header.to_bytes();
    for (t, bytes) in frames {
        crate::record::write_record(&mut log, (t.max(0.0) * 1e6).round() as u64, bytes);
    }
    log
}

/// The walk along the schedule of steps (time, heading): body, compass (with its fixed
/// `bias`) and firmware, sampled at the unit's rate up to `end_s`. Returns every message the
/// unit sent, with its time, and the steps it counted; the true step times go to `truth`.
fn walk(
    schedule: &[(f64, f64)],
    config: Config,
    bias: f64,
    end_s: f64,
    rng: &mut Rng,
    truth: &mut Truth,
) -> (Vec<(f64, Message)>, u32) {
    let mut body = Physique::new(Placement::Chest, rng.next_u64());
    let mut unit = Unit::new(WEARER_ID, (rng.below(3_600_000)) as u32, 0, config, false);
    let compass = Compass::default();
    let mut messages: Vec<(f64, Message)> = Vec::new();
    let mut next = 0usize; // the next scheduled step
    let mut heading_deg = schedule.first().map_or(0.0, |s| s.1);
    let mut pause_from = f64::INFINITY;
    let tick = 1.0 / RATE_HZ;
    let mut out = Vec::new();
    let mut k = 0u64;
    loop {
        let t = k as f64 * tick;
        if t > end_s {
            break;
        }
        k += 1;
        if t >= pause_from {
            body.set_motion(Motion::Sitting);
            pause_from = f64::INFINITY;
        }
        if let Some(&(ts, h)) = schedule.get(next)
            && t + 0.5 * tick >= ts
        {
            // This step begins now (its heel strike): its length is the time to the next
            // one, or a short step into standing still when the walker pauses in between.
            let gap = schedule.get(next + 1).map_or(f64::INFINITY, |n| n.0 - ts);
            let to_rest = gap > LONGEST_STEP_S;
            let len = if to_rest { STEP_INTO_PAUSE_S } else { gap };
            if body.motion() != Motion::Walking {
                body.set_motion(Motion::Walking);
            }
            body.set_pace(Some(Pace {
                step_s: len,
                to_rest,
            }));
            if to_rest {
                // (From this sample: the body's step runs from here.)
                pause_from = t + len;
            }
            heading_deg = h;
            next += 1;
        }
        let (a, began) = body.sample(t);
        if began {
            truth.step_times.push((WEARER_ID, t));
        }
        let magnetic = heading_deg;
        let read = |rng: &mut Rng| {
            let th = magnetic.to_radians();
            let dev = compass.amplitude_deg * (th + compass.phase_deg.to_radians()).sin()
                + compass.second_deg * (2.0 * th).sin();
            heading::wrap_deg(magnetic + bias + dev + compass.noise_deg * rng.normal())
        };
        let h1 = read(rng);
        out.clear();
        unit.sample(t, a, (h1, None), 4000, &mut out);
        for m in out.drain(..) {
            unit.acknowledged(&m);
            messages.push((t, m));
        }
    }

    (messages, unit.step_total())
}

/// Frames the station node writes, with their times (s since the log's start).
type Frames = Vec<(f64, Vec<u8>)>;

/// The receivers of a recording, as the station node frames what they send.
struct Receivers {
    mode: ApiMode,
    addresses: Vec<u64>,
    seqs: Vec<u16>,
    boots: Vec<u32>,
}

impl Receivers {
    /// Each reading as a relay, by its receiver at its RSSI and time (s since
    /// `start_unix_s`), of the message nearest it in time. Returns the frames and, per
    /// message, who relayed it at what RSSI; the readings' true positions go to `truth`.
    fn relay(
        &mut self,
        readings: &[Reading],
        start_unix_s: f64,
        messages: &[(f64, Message)],
        truth: &mut Truth,
    ) -> (Frames, Vec<Vec<(u16, i8)>>) {
        let mut heard: Vec<Vec<(u16, i8)>> = vec![Vec::new(); messages.len()];
        let mut frames: Vec<(f64, Vec<u8>)> = Vec::with_capacity(readings.len() + 64);
        let mut scratch = Vec::new();
        for r in readings {
            let t = r.t_unix_s - start_unix_s;
            let Some(i) = nearest(messages, t) else {
                continue;
            };
            let id = FIRST_BEACON_ID + r.receiver as u16;
            heard[i].push((id, r.rssi_dbm));
            let relay = Packet::Relay(Relay {
                header: Header {
                    node: id,
                    seq: self.seqs[r.receiver],
                    time_ms: self.boots[r.receiver].wrapping_add((t * 1000.0) as u32),
                },
                rssi_dbm: r.rssi_dbm,
                inner: messages[i].1,
            });
            self.seqs[r.receiver] = self.seqs[r.receiver].wrapping_add(1);
            scratch.clear();
            relay.encode(&mut scratch);
            frames.push((
                t,
                from_beacon(self.mode, self.addresses[r.receiver], r.receiver, &scratch),
            ));
            truth.track.push(TruthPoint {
                t_s: t,
                wearer: WEARER_ID,
                east_m: r.truth[0],
                north_m: r.truth[1],
                steps: truth.step_times.partition_point(|s| s.1 <= t) as u64,
            });
        }
        (frames, heard)
    }
}

/// A frame from the `k`-th receiver (its 64-bit address), as the station node writes it.
fn from_beacon(mode: ApiMode, address: u64, k: usize, data: &[u8]) -> Vec<u8> {
    let mut bytes = Vec::new();
    Frame::ZigbeeRx {
        src64: address,
        src16: 0x1000 + k as u16 * 0x111,
        options: 0x01,
        data,
    }
    .encode(mode, &mut bytes);
    bytes
}

/// The BEACON_STATUS frames of receiver `(k, address)` from `first` s to `end_s`, every
/// [`BEACON_STATUS_S`], its sequence numbers from `seq` on, its clock `boot_ms` at time 0.
fn beacon_statuses(
    mode: ApiMode,
    (k, address): (usize, u64),
    seq: &mut u16,
    boot_ms: u32,
    first: f64,
    end_s: f64,
) -> Vec<(f64, Vec<u8>)> {
    let mut out = Vec::new();
    let mut scratch = Vec::new();
    let mut t = first;
    while t < end_s {
        let m = Message {
            header: Header {
                node: FIRST_BEACON_ID + k as u16,
                seq: *seq,
                time_ms: boot_ms.wrapping_add((t * 1000.0) as u32),
            },
            body: Body::BeaconStatus(BeaconStatus {
                battery_mv: 3300,
                flags: BEACON_MAINS,
                reserved: 0,
            }),
        };
        *seq = seq.wrapping_add(1);
        scratch.clear();
        m.encode(&mut scratch);
        out.push((t, from_beacon(mode, address, k, &scratch)));
        t += BEACON_STATUS_S;
    }
    out
}

/// The latest message sent at or before `t` (messages are in time order): a receiver relays
/// what has been sent, never a message still to come.
fn nearest(messages: &[(f64, Message)], t: f64) -> Option<usize> {
    messages.partition_point(|m| m.0 <= t).checked_sub(1)
}

/// The site and wearer a recording makes, as a scenario: the receivers as beacons, the
/// emitter as one wearer with the unit's configuration.
fn site_scenario(
    devices: &Devices,
    opts: &Options,
    start: (f64, f64),
    start_unix_s: i64,
    end_s: f64,
    config: Config,
) -> Scenario {
    use crate::sim::scenario::{Beacon, Site, Wearer};
    let beacons = devices
        .receivers
        .iter()
        .enumerate()
        .map(|(i, r)| Beacon {
            id: FIRST_BEACON_ID + i as u16,
            name: r.alias.clone(),
            address: eui64_of_mac(&r.mac).unwrap_or(i as u64),
            east_m: r.pos[0],
            north_m: r.pos[1],
            height_m: Some(r.pos[2]),
            mains: true,
            battery_mv: 3300,
            off_from_s: None,
            off_until_s: None,
        })
        .collect();
    let emitter = devices.emitters.first().cloned().unwrap_or_default();
    Scenario {
        version: crate::sim::scenario::VERSION,
        name: opts.name.clone(),
        duration_s: end_s,
        seed: opts.seed,
        start_unix_s,
        rate_hz: RATE_HZ,
        api_mode: 2,
        node: crate::sim::node::NodeSpec::default(),
        site: Site {
            rotation_deg: 0.0,
            floor_plan: None,
            beacons,
            walls: None,
            rooms: Vec::new(),
            survey: None,
            survey_file: None,
            wall_lines: Vec::new(),
            require_encrypted: false,
            caregivers: Vec::new(),
            fall_remind_min: 2,
            fall_escalate_min: 5,
            norms: None,
            // A recording's clock is its own: shown as it is, on any machine.
            timezone: Some("UTC".into()),
        },
        radio: crate::sim::scenario::Radio::default(),
        wearers: vec![Wearer {
            id: WEARER_ID,
            name: if emitter.is_empty() {
                "Walker".to_owned()
            } else {
                format!("Walker ({emitter})")
            },
            address: eui64_of_mac(&emitter).unwrap_or(0x0013_A200_0000_0001),
            placement: Placement::Chest,
            stride_m: opts.stride_m,
            compasses: vec![Compass::default()],
            start,
            battery_mv: 4000.0,
            drain_mv_per_h: 0.0,
            boot_time_ms: 0,
            first_seq: 0,
            config,
            alerts: crate::model::alerts::AlertRules::default(),
            charged_every_h: None,
            schedule: Vec::new(),
        }],
        days: None,
        load_notes: Vec::new(),
    }
}
