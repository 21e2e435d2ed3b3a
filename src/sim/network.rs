//! The whole simulated network in time order: wearers (body, compasses, unit firmware),
//! the radio, beacons and the station node, turning a [`Scenario`] into the exact bytes the
//! station node would write to the serial port, with the ground truth beside them.
//!
//! Beacons relay every wearer message they hear (several may relay one) to the station node,
//! which frames each as a 0x90 ZigBee Receive Packet from the beacon. The station's 0x10
//! downlink reaches a wearer when some beacon is in range; the node answers 0x8B.

use crate::algo::heading;
use crate::protocol::pns::{BEACON_MAINS, BeaconStatus, Body, Header, Message, Packet, Relay};
use crate::protocol::xbee::Frame;
use crate::rng::Rng;
use crate::sim::body::{Body as Physique, Motion};
use crate::sim::scenario::{Activity, Compass, Scenario, TAIL_SCALE};
use crate::sim::truth::{Truth, TruthMessage, TruthMinute, TruthPoint};
use crate::sim::unit::Unit;

mod day_truth;

/// Chance that a beacon hears a message but its MAC acknowledgement is lost (the unit then
/// re-sends a stored minute the station already has).
const ACK_LOSS: f64 = 0.03;
/// Seconds between BEACON_STATUS messages.
const BEACON_STATUS_S: f64 = 60.0;
/// A wearer's unit is worn this high, m (for beacons whose mounting height is given).
const UNIT_HEIGHT_M: f64 = 1.0;

struct SimWearer {
    spec: crate::sim::scenario::Wearer,
    body: Physique,
    unit: Unit,
    east_m: f64,
    north_m: f64,
    /// True map heading of travel, degrees.
    heading_deg: f64,
    item: usize,
    item_until_s: f64,
    /// Walking: the path, laps left, index of the next waypoint.
    path: Vec<(f64, f64)>,
    next_wp: usize,
    laps_left: u32,
    minute_motion: Vec<Motion>,
}

struct SimBeacon {
    spec: crate::sim::scenario::Beacon,
    seq: u16,
    boot_ms: u32,
    next_status_s: f64,
    src16: u16,
}

/// The running simulation.
pub struct Simulation {
    scenario: Scenario,
    /// The station node: its settings and modes, as AT commands leave them.
    node: crate::sim::node::Node,
    rng: Rng,
    t_s: f64,
    tick_s: f64,
    wearers: Vec<SimWearer>,
    beacons: Vec<SimBeacon>,
    truth: Truth,
    /// Bytes ready for the serial port.
    wire: Vec<u8>,
    scratch: Vec<u8>,
    /// Each beacon's own offset, dB.
    beacon_offsets: Vec<f64>,
    /// The slow part of the shadowing per (wearer, beacon): its value (dB) and when, s.
    slow: Vec<(f64, f64)>,
    /// The building's outline (the floor plan's extent): min east, min north, max east, max
    /// north, m.
    building: Option<[f64; 4]>,
    /// Where the truth taken a day at a time ([`Self::take_truth_until`]) was last cut.
    taken: day_truth::Taken,
}

impl SimWearer {
    /// A wearer at the start of the scenario, its body seeded with `body_seed`.
    fn new(w: &super::scenario::Wearer, body_seed: u64) -> Self {
        let dual = w.compasses.len() == 2;
        Self {
            spec: w.clone(),
            body: Physique::new(w.placement, body_seed),
            unit: Unit::new(w.id, w.boot_time_ms, w.first_seq, w.config, dual),
            east_m: w.start.0,
            north_m: w.start.1,
            heading_deg: 0.0,
            item: 0,
            item_until_s: 0.0,
            path: Vec::new(),
            next_wp: 0,
            laps_left: 0,
            minute_motion: Vec::new(),
        }
    }
}

impl Simulation {
    /// A simulation at time 0 of a validated scenario.
    #[must_use]
    pub fn new(scenario: Scenario) -> Self {
        let mut rng = Rng::new(scenario.seed);
        let beacons: Vec<SimBeacon> = scenario
            .site
            .beacons
            .iter()
            .enumerate()
            .map(|(i, b)| SimBeacon {
                spec: b.clone(),
                seq: (rng.next_u64() & 0xFFFF) as u16,
                boot_ms: (rng.below(3_600_000)) as u32,
                next_status_s: rng.f64() * BEACON_STATUS_S,
                src16: 0x1000 + i as u16 * 0x111,
            })
            .collect();
        let wearers: Vec<SimWearer> = scenario
            .wearers
            .iter()
            .map(|w| SimWearer::new(w, rng.next_u64()))
            .collect();
        let mut offsets: Vec<f64> = beacons
            .iter()
            .map(|_| scenario.radio.beacon_offset_db * rng.normal())
            .collect();
        let mean = offsets.iter().sum::<f64>() / offsets.len().max(1) as f64;
        for o in &mut offsets {
            *o -= mean;
        }
        let slow = vec![(0.0, f64::NEG_INFINITY); beacons.len() * wearers.len()];
        let mut truth = Truth::new(&scenario);
        truth.beacon_offsets_db = scenario
            .site
            .beacons
            .iter()
            .zip(&offsets)
            .map(|(b, o)| (b.id, (o * 100.0).round() / 100.0))
            .collect();
        for w in &scenario.wearers {
            truth.track.push(TruthPoint {
                t_s: 0.0,
                wearer: w.id,
                east_m: w.start.0,
                north_m: w.start.1,
                steps: 0,
            });
        }
        let mut sim = Self {
            tick_s: 1.0 / scenario.rate_hz,
            node: crate::sim::node::Node::new(scenario.node.clone(), scenario.api_mode),
            scenario,
            rng,
            t_s: 0.0,
            wearers,
            beacons,
            truth,
            wire: Vec::new(),
            scratch: Vec::new(),
            beacon_offsets: offsets,
            slow,
            building: None,
            taken: day_truth::Taken::default(),
        };
        sim.building = crate::site::floor_plan_bounds(&sim.scenario.site);
        for i in 0..sim.wearers.len() {
            sim.start_item(i);
        }
        sim
    }

    /// Simulated time, s.
    #[must_use]
    pub fn time_s(&self) -> f64 {
        self.t_s
    }

    /// Whether the scenario's duration has been simulated.
    #[must_use]
    pub fn is_done(&self) -> bool {
        self.t_s >= self.scenario.duration_s
    }

    /// The scenario.
    #[must_use]
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The ground truth so far.
    #[must_use]
    pub fn truth(&self) -> &Truth {
        &self.truth
    }

    /// Falls wearer `id`'s unit keeps unanswered (no `FALL_ACK` yet).
    #[must_use]
    pub fn unanswered_falls(&self, id: u16) -> usize {
        self.wearers
            .iter()
            .find(|w| w.spec.id == id)
            .map_or(0, |w| w.unit.unanswered_falls())
    }

    /// Takes the truth out (at the end).
    #[must_use]
    pub fn into_truth(mut self) -> Truth {
        self.finish_minutes();
        self.truth
    }

    /// The station node as it runs.
    #[must_use]
    pub fn node(&self) -> &crate::sim::node::Node {
        &self.node
    }

    /// Takes the serial bytes produced so far.
    pub fn take_wire(&mut self) -> Vec<u8> {
        std::mem::take(&mut self.wire)
    }

    /// Bytes the station wrote to the serial port (0x10 Transmit Requests, and 0x08 AT
    /// Commands, which the node answers at once).
    pub fn write_downlink(&mut self, bytes: &[u8]) {
        let requests = self.node.downlink(self.t_s, bytes, &mut self.wire);
        for (frame_id, dst64, dst16, data) in requests {
            self.deliver_downlink(frame_id, dst64, dst16, &data);
        }
    }

    fn deliver_downlink(&mut self, frame_id: u8, dst64: u64, dst16: u16, data: &[u8]) {
        let target = self.wearers.iter().position(|w| w.spec.address == dst64);
        let reachable = target.is_some_and(|i| !self.hearers(i).is_empty());
        if let (Some(i), true) = (target, reachable)
            && let Ok(Packet::Message(m)) = Packet::decode(data)
        {
            match m.body {
                Body::Config(c) => {
                    let ack = self.wearers[i].unit.configure(self.t_s, c);
                    self.transmit(i, ack, false);
                }
                Body::FallAck(a) => self.wearers[i].unit.fall_answered(a.fall_id),
                _ => {}
            }
        }
        if frame_id != 0 {
            self.node.emit(
                &Frame::TransmitStatus {
                    frame_id,
                    dst16,
                    retries: if reachable { 0 } else { 3 },
                    // 0x00 success, 0x21 network ACK failure (the wearer is out of range).
                    delivery: if reachable { 0x00 } else { 0x21 },
                    discovery: 0,
                },
                &mut self.wire,
            );
        }
    }

    /// Simulates up to time `until_s` (or the end of the scenario).
    pub fn run_until(&mut self, until_s: f64) {
        let end = until_s.min(self.scenario.duration_s);
        while self.t_s < end {
            self.tick();
            self.t_s += self.tick_s;
        }
    }

    fn tick(&mut self) {
        let t = self.t_s;
        self.node.tick(t, &mut self.wire);
        for i in 0..self.beacons.len() {
            if t >= self.beacons[i].next_status_s {
                self.beacons[i].next_status_s += BEACON_STATUS_S;
                self.beacon_status(i);
            }
        }
        for i in 0..self.wearers.len() {
            self.wearer_tick(i);
        }
    }

    fn beacon_status(&mut self, i: usize) {
        let t = self.t_s;
        let b = &mut self.beacons[i];
        if b.spec.off_at(t) {
            return;
        }
        let m = Message {
            header: Header {
                node: b.spec.id,
                seq: b.seq,
                time_ms: b.boot_ms.wrapping_add((t * 1000.0) as u64 as u32),
            },
            body: Body::BeaconStatus(BeaconStatus {
                battery_mv: b.spec.battery_mv,
                flags: if b.spec.mains { BEACON_MAINS } else { 0 },
                reserved: 0,
            }),
        };
        b.seq = b.seq.wrapping_add(1);
        self.scratch.clear();
        m.encode(&mut self.scratch);
        let (src64, src16) = (b.spec.address, b.src16);
        if self.node.joined() {
            let frame = self.node.spec.rx_frame(src64, src16, &self.scratch);
            self.node.emit(&frame, &mut self.wire);
        }
        self.truth.beacon_messages += 1;
    }

    fn start_item(&mut self, i: usize) {
        let t = self.t_s;
        let w = &mut self.wearers[i];
        let motion = match w.spec.schedule.get(w.item) {
            None => {
                w.item_until_s = f64::INFINITY;
                Motion::Sitting
            }
            Some(Activity::Sit { s }) => {
                w.item_until_s = t + s;
                Motion::Sitting
            }
            Some(Activity::Lie { s }) => {
                w.item_until_s = t + s;
                Motion::Lying
            }
            Some(Activity::WalkInPlace { s }) => {
                w.item_until_s = t + s;
                Motion::Walking
            }
            Some(Activity::RunInPlace { s }) => {
                w.item_until_s = t + s;
                Motion::Running
            }
            Some(Activity::TakeOff { s }) => {
                w.item_until_s = t + s;
                Motion::NotWorn
            }
            Some(Activity::Move { kind, s }) => {
                w.item_until_s = t + kind.duration_s() + s;
                w.body.start_move(t, *kind);
                let name = serde_json::to_value(kind)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_owned))
                    .unwrap_or_default();
                self.truth.moves.push((w.spec.id, t, name, kind.is_fall()));
                kind.ends().0
            }
            Some(Activity::Walk { path, laps }) => {
                w.item_until_s = f64::INFINITY;
                w.path.clone_from(path);
                w.next_wp = 0;
                w.laps_left = *laps;
                Motion::Walking
            }
        };
        w.body.set_motion(motion);
    }

    fn next_item(&mut self, i: usize) {
        self.wearers[i].item += 1;
        self.wearers[i].path.clear();
        self.start_item(i);
    }

    /// One step along the path; returns false when the path is done.
    fn walk_step(w: &mut SimWearer) -> bool {
        let mut left = w.spec.stride_m;
        while left > 1e-9 {
            let Some(&(e, n)) = w.path.get(w.next_wp) else {
                return false;
            };
            let (de, dn) = (e - w.east_m, n - w.north_m);
            let d = de.hypot(dn);
            if d > 1e-9 {
                w.heading_deg = heading::wrap_deg(de.atan2(dn).to_degrees());
            }
            if d > left {
                w.east_m += de / d * left;
                w.north_m += dn / d * left;
                left = 0.0;
            } else {
                w.east_m = e;
                w.north_m = n;
                left -= d;
                w.next_wp += 1;
                if w.next_wp >= w.path.len() {
                    w.laps_left = w.laps_left.saturating_sub(1);
                    if w.laps_left == 0 {
                        return false;
                    }
                    w.next_wp = 0;
                }
            }
        }
        true
    }

    fn compass_reading(&mut self, i: usize) -> (f64, Option<f64>) {
        let w = &self.wearers[i];
        // Compasses read magnetic headings: the map's up is `rotation` clockwise of north.
        let magnetic = heading::wrap_deg(w.heading_deg + self.scenario.site.rotation_deg);
        let read = |c: &Compass, turned: f64, rng: &mut Rng| {
            let t = magnetic.to_radians();
            let dev = c.amplitude_deg * (t + c.phase_deg.to_radians()).sin()
                + c.second_deg * (2.0 * t).sin();
            heading::wrap_deg(magnetic + turned + dev + c.noise_deg * rng.normal())
        };
        let compasses = w.spec.compasses.clone();
        let h1 = read(&compasses[0], 0.0, &mut self.rng);
        let h2 = compasses.get(1).map(|c| read(c, 180.0, &mut self.rng));
        (h1, h2)
    }

    fn wearer_tick(&mut self, i: usize) {
        let t = self.t_s;
        if t >= self.wearers[i].item_until_s {
            self.next_item(i);
        }
        let (a, began) = self.wearers[i].body.sample(t);
        if began && !self.wearers[i].path.is_empty() {
            let w = &mut self.wearers[i];
            let going = Self::walk_step(w);
            self.truth.track.push(TruthPoint {
                t_s: t,
                wearer: w.spec.id,
                east_m: w.east_m,
                north_m: w.north_m,
                steps: w.body.steps(),
            });
            if !going {
                self.next_item(i);
            }
        }
        if began {
            self.truth.step_times.push((self.wearers[i].spec.id, t));
        }
        let compass = self.compass_reading(i);
        let w = &mut self.wearers[i];
        // Full again at each charge, if the unit is charged.
        let since = w
            .spec
            .charged_every_h
            .map_or(t, |h| t.rem_euclid(h * 3600.0));
        let battery =
            (w.spec.battery_mv - w.spec.drain_mv_per_h * since / 3600.0).clamp(0.0, 65535.0) as u16;
        let minute = (t / 60.0) as usize;
        if w.minute_motion.len() <= minute {
            w.minute_motion.push(w.body.motion());
        }
        let mut out = Vec::new();
        let high_g = w.body.high_g();
        w.unit
            .sample_with_high_g(t, a, high_g, compass, battery, &mut out);
        for m in out {
            self.transmit(i, m, true);
        }
    }

    /// Beacons that hear wearer `i` now, with their RSSI.
    fn hearers(&mut self, wearer: usize) -> Vec<(usize, i8)> {
        let now = self.t_s;
        let (east, north) = (self.wearers[wearer].east_m, self.wearers[wearer].north_m);
        let radio = self.scenario.radio.clone();
        let slow_sd = radio.shadowing_db * radio.slow_share.sqrt();
        let fast_sd = radio.shadowing_db * (1.0 - radio.slow_share).sqrt()
            / (1.0 + radio.tail_share * (TAIL_SCALE * TAIL_SCALE - 1.0)).sqrt();
        let nb = self.beacons.len();
        let outside = self.building.is_some_and(|[e0, n0, e1, n1]| {
            !((e0..=e1).contains(&east) && (n0..=n1).contains(&north))
        });
        let walls = if outside { radio.outside_loss_db } else { 0.0 };
        let mut out = Vec::new();
        for (k, b) in self.beacons.iter().enumerate() {
            if b.spec.off_at(now) {
                continue;
            }
            let dz = b.spec.height_m.map_or(0.0, |h| h - UNIT_HEIGHT_M);
            let dist =
                ((b.spec.east_m - east).powi(2) + (b.spec.north_m - north).powi(2) + dz * dz)
                    .sqrt()
                    .max(1.0);
            // The slow part: an Ornstein–Uhlenbeck process per wearer and beacon.
            let (value, at) = &mut self.slow[wearer * nb + k];
            let keep = (-(now - *at).max(0.0) / radio.slow_s).exp();
            *value = *value * keep + slow_sd * (1.0 - keep * keep).sqrt() * self.rng.normal();
            *at = now;
            let wide = if self.rng.chance(radio.tail_share) {
                TAIL_SCALE
            } else {
                1.0
            };
            let rssi = radio.mean_dbm(dist) + self.beacon_offsets[k] - walls
                + *value
                + wide * fast_sd * self.rng.normal();
            if rssi >= radio.sensitivity_dbm && !self.rng.chance(radio.loss) {
                out.push((k, rssi.round().clamp(-127.0, 0.0) as i8));
            }
        }
        out
    }

    /// Sends a wearer message over the radio: every beacon that hears it relays it.
    fn transmit(&mut self, i: usize, m: Message, may_resend: bool) {
        let hearers = self.hearers(i);
        let t = self.t_s;
        self.truth.messages.push(TruthMessage {
            t_s: t,
            node: m.header.node,
            seq: m.header.seq,
            kind: m.body.kind().name().to_owned(),
            relayed_by: hearers
                .iter()
                .map(|(k, _)| self.beacons[*k].spec.id)
                .collect(),
            rssi_dbm: hearers.iter().map(|(_, r)| *r).collect(),
        });
        if let Body::Activity(a) = m.body {
            self.truth.minutes_sent.push(TruthMinute {
                wearer: m.header.node,
                minute: a.minute,
                counts: a.counts,
                steps: a.steps,
                motion: String::new(),
            });
        }
        for (k, rssi) in &hearers {
            let b = &mut self.beacons[*k];
            let relay = Packet::Relay(Relay {
                header: Header {
                    node: b.spec.id,
                    seq: b.seq,
                    time_ms: b.boot_ms.wrapping_add((t * 1000.0) as u64 as u32),
                },
                rssi_dbm: *rssi,
                inner: m,
            });
            b.seq = b.seq.wrapping_add(1);
            self.scratch.clear();
            relay.encode(&mut self.scratch);
            if self.node.joined() {
                let frame = self
                    .node
                    .spec
                    .rx_frame(b.spec.address, b.src16, &self.scratch);
                self.node.emit(&frame, &mut self.wire);
            }
        }
        if !hearers.is_empty() && !self.rng.chance(ACK_LOSS) {
            let w = &mut self.wearers[i];
            w.unit.acknowledged(&m);
            if may_resend {
                for r in w.unit.resends(t) {
                    self.transmit(i, r, false);
                }
            }
        }
    }

    fn finish_minutes(&mut self) {
        for w in &self.wearers {
            for (minute, motion) in w.minute_motion.iter().enumerate() {
                self.truth.minute_motion.push((
                    w.spec.id,
                    minute as u32,
                    format!("{motion:?}").to_lowercase(),
                ));
            }
            self.truth
                .final_step_total
                .push((w.spec.id, w.unit.step_total()));
        }
    }
}
