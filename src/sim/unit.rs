//! The wearer unit's firmware, as it would run on the ATmega: the program's own algorithms on
//! the body's samples, and the messages of protocol.md §2 they produce.
//!
//! * steps: the paper's detector with the W and Th of the CONFIG in force (the unit runs the
//!   configurable method; the station-side default method is for recordings);
//! * per step: compass reading(s), compensation (eq. 5, or eq. 6 then eq. 5 with two compasses),
//!   the on-board dead-reckoned position, and a STEP message;
//! * per device minute: counts/min (eq. 1 as `algo::counts` reads it) and an ACTIVITY message,
//!   kept in memory until a beacon has heard it (the radio's MAC acknowledgement, which can be
//!   lost too, so the station sees repeats), re-sent a few at a time after the next message that
//!   gets through, at most [`MEMORY_MINUTES`] kept (older ones are dropped and flagged);
//! * STATUS at boot and every 30 s; RAW while streaming is on;
//! * CONFIG applied when in range, answered with CONFIG_ACK;
//! * falls: the detector on the high-g accelerometer, FALL sent and repeated until `FALL_ACK`
//!   ([`super::fall_watch`]).

use std::collections::VecDeque;

use crate::algo::counts::CountsMeter;
use crate::algo::heading::{self, CompassMode, Compensation};
use crate::algo::steps::PaperDetector;
use crate::protocol::pns::{
    Activity, Body, Config, ConfigAck, Header, Message, NO_HEADING, Raw, STATUS_ACTIVITY_LOST,
    STATUS_DUAL_COMPASS, STATUS_RAW_STREAMING, Status, Step,
};

/// Minutes of activity the unit can keep (a day).
pub const MEMORY_MINUTES: usize = 1440;
/// Stored minutes re-sent alongside each message that gets through.
pub const RESEND_PER_CONTACT: usize = 4;
/// Firmware version reported in STATUS.
pub const FIRMWARE: (u8, u8) = (1, 0);

/// The unit's state.
#[derive(Clone, Debug)]
pub struct Unit {
    node: u16,
    seq: u16,
    boot_ms: u32,
    config: Config,
    dual_fitted: bool,
    detector: PaperDetector,
    counts: CountsMeter,
    step_total: u32,
    steps_this_minute: u16,
    north_cm: f64,
    east_cm: f64,
    /// Minutes not yet heard by any beacon.
    memory: VecDeque<Activity>,
    lost_activity: bool,
    next_status_ms: u64,
    raw: Vec<[i16; 3]>,
    raw_start_ms: u32,
    raw_headings: (u16, u16),
    falls: super::fall_watch::FallWatch,
}

impl Unit {
    /// A unit that booted `boot_ms` before the scenario began, with its first sequence number.
    #[must_use]
    pub fn new(node: u16, boot_ms: u32, first_seq: u16, config: Config, dual_fitted: bool) -> Self {
        Self {
            node,
            seq: first_seq,
            boot_ms,
            config,
            dual_fitted,
            detector: PaperDetector::new(
                usize::from(config.window),
                f64::from(config.threshold_mg2) / 1000.0,
            ),
            counts: CountsMeter::new(),
            step_total: 0,
            steps_this_minute: 0,
            north_cm: 0.0,
            east_cm: 0.0,
            memory: VecDeque::new(),
            lost_activity: false,
            next_status_ms: 0,
            raw: Vec::new(),
            raw_start_ms: 0,
            raw_headings: (0, NO_HEADING),
            falls: super::fall_watch::FallWatch::default(),
        }
    }

    /// The CONFIG in force.
    #[must_use]
    pub fn config(&self) -> Config {
        self.config
    }

    /// Steps counted since boot.
    #[must_use]
    pub fn step_total(&self) -> u32 {
        self.step_total
    }

    /// Minutes waiting in memory.
    #[must_use]
    pub fn stored_minutes(&self) -> usize {
        self.memory.len()
    }

    /// The unit's clock, ms: a 32-bit count that wraps every 49.7 days, as the ATmega's.
    fn device_ms(&self, t_s: f64) -> u32 {
        self.boot_ms
            .wrapping_add((t_s * 1000.0).round() as u64 as u32)
    }

    /// Time since the unit's clock was 0, s, without the wrap: what the firmware's
    /// wrap-safe interval arithmetic amounts to (the fall watch measures its windows and
    /// repeats by it; a clock going back at the wrap would stop them).
    fn uptime_s(&self, t_s: f64) -> f64 {
        (u64::from(self.boot_ms) + (t_s * 1000.0).round() as u64) as f64 / 1000.0
    }

    fn message(&mut self, t_s: f64, body: Body) -> Message {
        let m = Message {
            header: Header {
                node: self.node,
                seq: self.seq,
                time_ms: self.device_ms(t_s),
            },
            body,
        };
        self.seq = self.seq.wrapping_add(1);
        m
    }

    /// One accelerometer sample (g, as quantised) with the compass readings at that moment
    /// (degrees; the second `None` with one compass). Pushes the messages it causes to `out`.
    pub fn sample(
        &mut self,
        t_s: f64,
        a_g: [f64; 3],
        compass: (f64, Option<f64>),
        battery_mv: u16,
        out: &mut Vec<Message>,
    ) {
        self.sample_with_high_g(t_s, a_g, a_g, compass, battery_mv, out);
    }

    /// [`Self::sample`] with the high-g accelerometer's reading of the same moment (the fall
    /// detector's: the ±2 g one clips an impact).
    pub fn sample_with_high_g(
        &mut self,
        t_s: f64,
        a_g: [f64; 3],
        high_g: [f64; 3],
        compass: (f64, Option<f64>),
        battery_mv: u16,
        out: &mut Vec<Message>,
    ) {
        let now_ms = u64::from(self.device_ms(t_s));
        let mut falls = Vec::new();
        self.falls.sample(self.uptime_s(t_s), high_g, &mut falls);
        for f in falls {
            let m = self.message(t_s, Body::Fall(f));
            out.push(m);
        }
        if t_s * 1000.0 >= self.next_status_ms as f64 {
            self.next_status_ms = (t_s * 1000.0) as u64 + 30_000;
            let s = self.status(battery_mv);
            let m = self.message(t_s, Body::Status(s));
            out.push(m);
        }
        // Counts run on device minutes: minute k is device time [60k, 60k + 60) s.
        let device_s = now_ms as f64 / 1000.0;
        if let Some(done) = self.counts.push(device_s, a_g) {
            let a = Activity {
                minute: done.minute as u32,
                counts: done.counts,
                steps: self.steps_this_minute,
            };
            self.steps_this_minute = 0;
            if self.memory.len() >= MEMORY_MINUTES {
                self.memory.pop_front();
                self.lost_activity = true;
            }
            self.memory.push_back(a);
            let m = self.message(t_s, Body::Activity(a));
            out.push(m);
        }
        let h1 = heading_ddeg(compass.0);
        let h2 = compass.1.map_or(NO_HEADING, heading_ddeg);
        if self.detector.push(a_g) {
            self.step_total += 1;
            self.steps_this_minute = self.steps_this_minute.saturating_add(1);
            let mode = if self.config.compass_mode == 1 && self.dual_fitted {
                CompassMode::Dual
            } else {
                CompassMode::Single
            };
            let theta2 = (h2 != NO_HEADING).then(|| f64::from(h2) / 10.0);
            let phi = heading::heading(
                f64::from(h1) / 10.0,
                theta2,
                mode,
                Compensation::PaperA(f64::from(self.config.comp_a_ddeg) / 10.0),
            );
            let stride_cm = f64::from(self.config.stride_mm) / 10.0;
            let (s, c) = phi.to_radians().sin_cos();
            self.north_cm += stride_cm * c;
            self.east_cm += stride_cm * s;
            let step = Step {
                step_total: self.step_total,
                heading1: h1,
                heading2: h2,
                north_cm: self.north_cm.round() as i32,
                east_cm: self.east_cm.round() as i32,
            };
            let m = self.message(t_s, Body::Step(step));
            out.push(m);
        }
        self.raw_sample(t_s, a_g, (h1, h2), out);
    }

    /// RAW while streaming is on: eight samples a message.
    fn raw_sample(
        &mut self,
        t_s: f64,
        a_g: [f64; 3],
        (h1, h2): (u16, u16),
        out: &mut Vec<Message>,
    ) {
        if self.config.raw_stream == 1 {
            if self.raw.is_empty() {
                self.raw_start_ms = self.device_ms(t_s);
                self.raw_headings = (h1, h2);
            }
            self.raw.push(a_g.map(|v| (v * 1000.0).round() as i16));
            if self.raw.len() == 8 {
                let mut samples = [[0i16; 3]; 8];
                samples.copy_from_slice(&self.raw);
                self.raw.clear();
                let raw = Raw {
                    rate_hz: 50,
                    heading1: self.raw_headings.0,
                    heading2: self.raw_headings.1,
                    n: 8,
                    samples,
                };
                let mut m = self.message(t_s, Body::Raw(raw));
                m.header.time_ms = self.raw_start_ms;
                out.push(m);
            }
        }
    }

    fn status(&self, battery_mv: u16) -> Status {
        let mut flags = 0;
        if self.dual_fitted {
            flags |= STATUS_DUAL_COMPASS;
        }
        if self.config.raw_stream == 1 {
            flags |= STATUS_RAW_STREAMING;
        }
        if self.lost_activity {
            flags |= STATUS_ACTIVITY_LOST;
        }
        Status {
            battery_mv,
            flags,
            config_crc: self.config.crc(),
            fw_major: FIRMWARE.0,
            fw_minor: FIRMWARE.1,
            reserved: 0,
        }
    }

    /// The radio acknowledged `sent` (a beacon heard it): a stored ACTIVITY leaves memory.
    pub fn acknowledged(&mut self, sent: &Message) {
        match sent.body {
            Body::Activity(a) => self.memory.retain(|m| m.minute != a.minute),
            Body::Fall(f) => self.falls.delivered(f.fall_id),
            _ => {}
        }
    }

    /// A `FALL_ACK` arrived for `fall_id`: its copies stop.
    pub fn fall_answered(&mut self, fall_id: u16) {
        self.falls.answered(fall_id);
    }

    /// Falls the station has not answered.
    #[must_use]
    pub fn unanswered_falls(&self) -> usize {
        self.falls.unanswered()
    }

    /// After a message got through: up to [`RESEND_PER_CONTACT`] stored minutes, oldest first,
    /// to send again now.
    pub fn resends(&mut self, t_s: f64) -> Vec<Message> {
        let falls = self.falls.resends(self.uptime_s(t_s));
        let mut out: Vec<Message> = falls
            .into_iter()
            .map(|f| self.message(t_s, Body::Fall(f)))
            .collect();
        let minutes: Vec<Activity> = self
            .memory
            .iter()
            .take(RESEND_PER_CONTACT)
            .copied()
            .collect();
        out.extend(
            minutes
                .into_iter()
                .map(|a| self.message(t_s, Body::Activity(a))),
        );
        out
    }

    /// A CONFIG arrived: apply it if every field is in range. Returns the CONFIG_ACK.
    pub fn configure(&mut self, t_s: f64, config: Config) -> Message {
        let result = if config.check().is_ok() {
            self.config = config;
            self.detector = PaperDetector::new(
                usize::from(config.window),
                f64::from(config.threshold_mg2) / 1000.0,
            );
            self.raw.clear();
            0
        } else {
            1
        };
        let ack = ConfigAck {
            config_crc: self.config.crc(),
            result,
        };
        self.message(t_s, Body::ConfigAck(ack))
    }
}

/// A compass reading in degrees as the HMC6352 reports it: tenths, 0..=3599.
#[must_use]
pub fn heading_ddeg(deg: f64) -> u16 {
    ((heading::wrap_deg(deg) * 10.0).round() as u16) % 3600
}
