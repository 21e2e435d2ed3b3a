//! One wearer as the station sees them.

use std::collections::{BTreeMap, VecDeque};

use crate::algo::counts::{CutPoints, Level};
use crate::algo::heading::{self, CompassMode, Compensation};
use crate::algo::track::{DeadReckoner, Position};
use crate::protocol::pns::{Body, Config, Message, NO_HEADING};

mod clock;
pub mod falls;

use super::DEDUP_WINDOW_S;
use super::alerts::AlertRules;

/// A wearer's settings on the station.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct WearerConfig {
    /// PNS node id.
    pub id: u16,
    /// Name shown.
    pub name: String,
    /// 64-bit XBee address (for downlink).
    pub address: u64,
    /// Stride, m.
    pub stride_m: f64,
    /// Step threshold the unit uses, g².
    pub threshold_g2: f64,
    /// Moving-average window the unit uses, samples.
    pub window: u8,
    /// Compass mode.
    pub compass: CompassMode,
    /// Heading compensation.
    pub compensation: Compensation,
    /// Activity cut points, counts/min.
    pub cut_points: CutPoints,
    /// Where the wearer's track starts on the map, (east, north) m.
    pub start: (f64, f64),
    /// Alert thresholds and hours.
    pub alerts: AlertRules,
}

impl Default for WearerConfig {
    fn default() -> Self {
        Self::unconfigured(0)
    }
}

impl WearerConfig {
    /// The settings of a wearer the station has not been told about: the paper's defaults.
    #[must_use]
    pub fn unconfigured(id: u16) -> Self {
        Self {
            id,
            name: format!("Wearer {id}"),
            address: 0,
            stride_m: crate::algo::stride::DEFAULT_STRIDE_M,
            threshold_g2: 1.3,
            window: 10,
            compass: CompassMode::Single,
            compensation: Compensation::PaperA(10.2),
            cut_points: CutPoints::default(),
            start: (0.0, 0.0),
            alerts: AlertRules::default(),
        }
    }

    /// The CONFIG body these settings send to the unit (fitted curves send no A: 0).
    #[must_use]
    pub fn to_config(&self, raw_stream: bool) -> Config {
        Config {
            stride_mm: (self.stride_m * 1000.0).round().clamp(0.0, 65535.0) as u16,
            threshold_mg2: (self.threshold_g2 * 1000.0).round().clamp(0.0, 65535.0) as u16,
            window: self.window,
            compass_mode: u8::from(self.compass == CompassMode::Dual),
            comp_a_ddeg: match self.compensation {
                Compensation::PaperA(a) => (a * 10.0).round().clamp(-32768.0, 32767.0) as i16,
                Compensation::Fitted(_) => 0,
            },
            raw_stream: u8::from(raw_stream),
        }
    }
}

/// One STEP as received.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepEvent {
    /// Receive time, s.
    pub t_s: f64,
    /// When the unit took it, on the receive clock: its own time through the clock's offset
    /// (the least delay seen), at most the receive time, s.
    pub taken_s: f64,
    /// Steps since boot, this one included.
    pub step_total: u32,
    /// Compass 1, degrees.
    pub heading1_deg: f64,
    /// Compass 2, degrees.
    pub heading2_deg: Option<f64>,
    /// The unit's own position, (east, north) m from its start.
    pub onboard: (f64, f64),
}

/// Whether the unit runs the configuration the station sent.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ConfigSync {
    /// Nothing sent yet; the unit reports its own.
    #[default]
    Unknown,
    /// Sent, not yet confirmed.
    Pending {
        /// CRC of what was sent.
        crc: u32,
        /// Downlink frame id.
        frame_id: u8,
    },
    /// The unit reports the CRC that was sent.
    InSync,
    /// The unit refused it (CONFIG_ACK result 1).
    Rejected,
    /// The station node could not deliver it (0x8B delivery status).
    Undelivered(u8),
}

/// One wall-clock minute of activity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Minute {
    /// Counts/min.
    pub counts: u32,
    /// Steps in the minute.
    pub steps: u16,
    /// The unit's device minute index it came from.
    pub device_index: u32,
}

/// What became of a message a wearer sent ([`WearerState::observe`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Heard {
    /// New: taken in.
    Fresh,
    /// Already had (another beacon's relay of it, or a repeat within the dedup window).
    Duplicate,
    /// Not believed ([`super::trust`]).
    Refused(super::trust::Refusal),
}

/// What the station knows of a wearer.
#[derive(Clone, Debug)]
pub struct WearerState {
    /// Settings.
    pub config: WearerConfig,
    rotation_deg: f64,
    /// Sequence numbers seen within the dedup window: a bit per number, and their expiry order.
    seen: Box<[u64; 1024]>,
    recent: VecDeque<(u16, f64)>,
    last_seq: Option<u16>,
    expected: u64,
    received: u64,
    /// Last time a message arrived, s.
    pub last_seen_s: Option<f64>,
    /// First message, s.
    pub first_seen_s: Option<f64>,
    /// Last message a beacon (not the station node itself) relayed, s.
    pub last_relayed_s: Option<f64>,
    /// Battery from STATUS, mV.
    pub battery_mv: Option<u16>,
    /// STATUS flags.
    pub status_flags: Option<u8>,
    /// Firmware version.
    pub firmware: Option<(u8, u8)>,
    /// CONFIG CRC the unit last reported.
    pub reported_crc: Option<u32>,
    /// Sync state of the station's configuration.
    pub sync: ConfigSync,
    /// STEP events, in arrival order.
    pub steps: Vec<StepEvent>,
    /// Station-side track: (time s, east m, north m), one point per STEP, from `start`.
    pub track: Vec<(f64, f64, f64)>,
    reckoner: DeadReckoner,
    /// Counts per wall-clock minute (Unix minute index).
    pub minutes: BTreeMap<i64, Minute>,
    /// Receive time − device time, s, as [`Self::clock_offset`] keeps it, and when it was
    /// last updated (receive time, s).
    offset_s: Option<(f64, f64)>,
    /// Since when (receive time, s) every message has been later than the offset allows, and
    /// the least of their differences: a new clock once it persists.
    offset_above: Option<(f64, f64)>,
    /// Per beacon: last RSSI and when; and how many messages it carried.
    pub rssi: BTreeMap<u16, (i8, f64, u64)>,
    /// Recent raw samples (RAW messages, while streaming is on): time s and acceleration g,
    /// at most [`RAW_KEEP_S`] of them.
    pub raw: VecDeque<(f64, [f64; 3])>,
    /// Sample rate of the latest RAW message, Hz.
    pub raw_rate_hz: Option<u16>,
    /// What the drift correction is fed (when the site's beacons are configured).
    pub fusion_inputs: super::fusion::InputLog,
    /// Counts the settings given by [`Self::set_config`] (views that follow the settings
    /// compare this number, not the settings).
    pub config_version: u64,
    /// Configurations sent to the unit so far.
    pub configs_sent: u64,
    /// Whether the frame that last carried one of its messages was encrypted on its last
    /// hop (receive option 0x20); `None` until a frame that can say (0x90, 0x91) arrives.
    pub encrypted: Option<bool>,
    /// The device time of the last STEP taken in, s (for [`Self::refusal`]).
    last_step_device_s: Option<f64>,
    /// Where today's tracks start when the wearer was followed before today: the position at
    /// the end of the day before ([`super::Station::next_day`]); `None` on the first day,
    /// whose tracks start at the configured start. Its spread, m: 0 for a corrected
    /// position or the configured start, more for a dead-reckoned guess.
    pub origin: Option<Position>,
    /// How unsure [`Self::origin`] is, m (0: known).
    pub origin_spread_m: f64,
    /// The falls its unit reported, oldest first, at most [`falls::FALLS_KEPT`].
    pub falls: Vec<falls::FallSeen>,
    /// Falls taken in so far (their serials).
    fall_serial: u64,
}

/// How fast the clock offset may grow without a message to show it, s per s: 200 ppm, four
/// times a cheap crystal's worst.
pub const OFFSET_CREEP: f64 = 200e-6;
/// A clock offset that changes by more than this is a new clock (a reboot, a wrap), s.
pub const OFFSET_JUMP_S: f64 = 600.0;
/// A message this much later than the clock offset allows counts as late, s.
pub const OFFSET_LATE_S: f64 = 2.0;
/// Every message late for this long (receive time) is a new clock, s: longer than a
/// reconnect, shorter than a minute of activity.
pub const OFFSET_NEW_CLOCK_S: f64 = 45.0;

/// Seconds of raw samples kept per wearer (a calibration walk).
pub const RAW_KEEP_S: f64 = 120.0;

impl WearerState {
    /// A wearer with these settings on a map with this rotation.
    #[must_use]
    pub fn new(config: WearerConfig, rotation_deg: f64) -> Self {
        let start = Position {
            east_m: config.start.0,
            north_m: config.start.1,
        };
        Self {
            config,
            rotation_deg,
            seen: Box::new([0; 1024]),
            recent: VecDeque::new(),
            last_seq: None,
            expected: 0,
            received: 0,
            last_seen_s: None,
            first_seen_s: None,
            last_relayed_s: None,
            battery_mv: None,
            status_flags: None,
            firmware: None,
            reported_crc: None,
            sync: ConfigSync::Unknown,
            steps: Vec::new(),
            track: Vec::new(),
            reckoner: DeadReckoner::new(start, rotation_deg),
            minutes: BTreeMap::new(),
            offset_s: None,
            offset_above: None,
            rssi: BTreeMap::new(),
            raw: VecDeque::new(),
            raw_rate_hz: None,
            fusion_inputs: super::fusion::InputLog::default(),
            config_version: 0,
            configs_sent: 0,
            encrypted: None,
            origin: None,
            origin_spread_m: 0.0,
            falls: Vec::new(),
            fall_serial: 0,
            last_step_device_s: None,
        }
    }

    /// Processes one of the wearer's messages (relayed by `via`: beacon id and RSSI). Returns
    /// whether it was new, a duplicate (which only adds its observation) or refused (which
    /// changes nothing: [`crate::model::trust`]).
    pub fn observe(&mut self, t_s: f64, m: &Message, via: Option<(u16, i8)>) -> Heard {
        // Refused before anything of it is kept: a replay must not make a silent unit look
        // heard, nor an impossible step count.
        if let Some(why) = self.refusal(t_s, m) {
            return Heard::Refused(why);
        }
        if let Some((beacon, rssi)) = via {
            let e = self.rssi.entry(beacon).or_insert((rssi, t_s, 0));
            *e = (rssi, t_s, e.2 + 1);
            if beacon != 0 {
                self.last_relayed_s = Some(self.last_relayed_s.map_or(t_s, |l| l.max(t_s)));
            }
        }
        self.last_seen_s = Some(self.last_seen_s.map_or(t_s, |l| l.max(t_s)));
        self.first_seen_s.get_or_insert(t_s);
        while let Some(&(old, t)) = self.recent.front() {
            if t_s - t <= DEDUP_WINDOW_S {
                break;
            }
            self.seen[usize::from(old >> 6)] &= !(1u64 << (old & 63));
            self.recent.pop_front();
        }
        let seq = m.header.seq;
        let (word, bit) = (usize::from(seq >> 6), 1u64 << (seq & 63));
        if self.seen[word] & bit != 0 {
            return Heard::Duplicate;
        }
        self.seen[word] |= bit;
        self.recent.push_back((seq, t_s));
        self.count_sequence(seq);
        self.clock_offset(t_s, f64::from(m.header.time_ms) / 1000.0);
        self.apply_body(t_s, m);
        Heard::Fresh
    }

    /// What a new (not duplicate) message says, into the wearer's state.
    fn apply_body(&mut self, t_s: f64, m: &Message) {
        match m.body {
            Body::Step(s) => {
                let device_s = f64::from(m.header.time_ms) / 1000.0;
                let ev = StepEvent {
                    t_s,
                    taken_s: self.offset_s.map_or(t_s, |o| (o.0 + device_s).min(t_s)),
                    step_total: s.step_total,
                    heading1_deg: f64::from(s.heading1) / 10.0,
                    heading2_deg: (s.heading2 != NO_HEADING).then(|| f64::from(s.heading2) / 10.0),
                    onboard: (f64::from(s.east_cm) / 100.0, f64::from(s.north_cm) / 100.0),
                };
                self.steps.push(ev);
                self.last_step_device_s = Some(f64::from(m.header.time_ms) / 1000.0);
                self.extend_track(ev);
                self.walked_after_falls();
            }
            Body::Activity(a) => {
                let offset = self.offset_s.map_or(0.0, |o| o.0);
                let mid_s = offset + f64::from(a.minute) * 60.0 + 30.0;
                self.minutes.insert(
                    (mid_s / 60.0).floor() as i64,
                    Minute {
                        counts: a.counts,
                        steps: a.steps,
                        device_index: a.minute,
                    },
                );
            }
            Body::Status(s) => {
                self.battery_mv = Some(s.battery_mv);
                self.status_flags = Some(s.flags);
                self.firmware = Some((s.fw_major, s.fw_minor));
                self.reported_crc = Some(s.config_crc);
                if let ConfigSync::Pending { crc, .. } = self.sync
                    && crc == s.config_crc
                {
                    self.sync = ConfigSync::InSync;
                }
            }
            Body::ConfigAck(a) => {
                self.reported_crc = Some(a.config_crc);
                if let ConfigSync::Pending { crc, .. } = self.sync {
                    self.sync = if a.result == 0 && a.config_crc == crc {
                        ConfigSync::InSync
                    } else {
                        ConfigSync::Rejected
                    };
                }
            }
            Body::Raw(r) => self.add_raw(t_s, m, &r),
            Body::Fall(f) => self.fall_heard(t_s, m, f),
            Body::BeaconStatus(_) | Body::Config(_) | Body::FallAck(_) => {}
        }
    }

    /// Raw samples, placed on the receive clock (sample i was taken at device time + i/rate),
    /// the last [`RAW_KEEP_S`] kept.
    fn add_raw(&mut self, t_s: f64, m: &Message, r: &crate::protocol::pns::Raw) {
        let offset = self.offset_s.map_or(t_s, |o| o.0);
        let t0 = offset + f64::from(m.header.time_ms) / 1000.0;
        let dt = 1.0 / f64::from(r.rate_hz.max(1));
        for (i, s) in r.samples().iter().enumerate() {
            let a = [
                f64::from(s[0]) / 1000.0,
                f64::from(s[1]) / 1000.0,
                f64::from(s[2]) / 1000.0,
            ];
            self.raw.push_back((t0 + i as f64 * dt, a));
        }
        self.raw_rate_hz = Some(r.rate_hz);
        while self
            .raw
            .front()
            .zip(self.raw.back())
            .is_some_and(|(f, b)| b.0 - f.0 > RAW_KEEP_S)
        {
            self.raw.pop_front();
        }
    }

    fn count_sequence(&mut self, seq: u16) {
        self.received += 1;
        match self.last_seq {
            None => {
                self.expected += 1;
                self.last_seq = Some(seq);
            }
            Some(last) => {
                if crate::model::trust::seq_ahead(seq, last) {
                    self.expected += u64::from(seq.wrapping_sub(last));
                    self.last_seq = Some(seq);
                }
                // Otherwise an older message arriving late: it fills a gap already counted.
            }
        }
    }

    /// Messages lost on the way, per cent (sequence gaps against what arrived).
    #[must_use]
    pub fn loss_pct(&self) -> f64 {
        if self.expected == 0 {
            return 0.0;
        }
        (100.0 * (1.0 - self.received as f64 / self.expected as f64)).max(0.0)
    }

    /// A step's compensated magnetic heading under the wearer's settings, degrees.
    #[must_use]
    pub fn heading_of(&self, ev: &StepEvent) -> f64 {
        heading::heading(
            ev.heading1_deg,
            ev.heading2_deg,
            self.config.compass,
            self.config.compensation,
        )
    }

    fn extend_track(&mut self, ev: StepEvent) {
        let phi = self.heading_of(&ev);
        let p = self.reckoner.step(self.config.stride_m, phi);
        self.track.push((ev.t_s, p.east_m, p.north_m));
    }

    /// New settings: the whole station-side track is recomputed at once.
    pub fn set_config(&mut self, config: WearerConfig) {
        self.config = config;
        self.config_version += 1;
        self.recompute_track();
    }

    /// Recomputes the station-side track from the raw STEP headings.
    pub fn recompute_track(&mut self) {
        self.reckoner = DeadReckoner::new(self.origin(), self.rotation_deg);
        self.track.clear();
        let steps = std::mem::take(&mut self.steps);
        for ev in &steps {
            self.extend_track(*ev);
        }
        self.steps = steps;
    }

    /// The latest station-side position, or where the day's track starts.
    #[must_use]
    pub fn position(&self) -> Position {
        self.track
            .last()
            .map_or(self.origin(), |&(_, e, n)| Position::new(e, n))
    }

    /// Where the day's tracks start: the configured start on the first day, then where the
    /// day before ended.
    #[must_use]
    pub fn origin(&self) -> Position {
        self.origin.unwrap_or_else(|| self.config.start.into())
    }

    /// The same wearer at the start of a new day that begins at `origin`: what it knows of
    /// the unit (sequence numbers, battery, firmware, clock, settings, last heard) is kept,
    /// and the minutes from `minutes_from` on (an inactivity or not-worn stretch that runs
    /// through midnight goes on being judged, and its alert is not ended by the date); the
    /// day's steps, track and filter inputs are not.
    #[must_use]
    pub fn into_next_day(self, (origin, spread_m): (Position, f64), minutes_from: i64) -> Self {
        let mut w = self;
        w.origin_spread_m = spread_m;
        w.steps = Vec::new();
        w.track = Vec::new();
        w.minutes = w.minutes.split_off(&minutes_from);
        w.fusion_inputs = super::fusion::InputLog::default();
        w.origin = Some(origin);
        w.reckoner = DeadReckoner::new(origin, w.rotation_deg);
        w
    }

    /// The latest compensated heading, degrees.
    #[must_use]
    pub fn heading_deg(&self) -> Option<f64> {
        self.steps.last().map(|ev| self.heading_of(ev))
    }

    /// The unit's own latest position on the map: its start plus its on-board offset, which
    /// the unit keeps in magnetic axes, turned into the map's.
    #[must_use]
    pub fn onboard_position(&self) -> Option<(f64, f64)> {
        let (s, c) = self.rotation_deg.to_radians().sin_cos();
        self.steps.last().map(|ev| {
            let (e, n) = ev.onboard;
            (
                self.config.start.0 + e * c - n * s,
                self.config.start.1 + n * c + e * s,
            )
        })
    }

    /// Steps taken between two times (from step totals, so dropped STEP messages still
    /// count; a unit reboot restarts its total and is handled).
    #[must_use]
    pub fn steps_between(&self, from_s: f64, to_s: f64) -> u64 {
        let mut prev: Option<u32> = None;
        let mut n = 0u64;
        for ev in &self.steps {
            if ev.t_s > to_s {
                break;
            }
            let delta = match prev {
                Some(p) if ev.step_total > p => u64::from(ev.step_total - p),
                Some(_) => u64::from(ev.step_total.min(1)), // reboot or a repeat
                None => 1,
            };
            prev = Some(ev.step_total);
            if ev.t_s >= from_s {
                n += delta;
            }
        }
        n
    }

    /// All steps seen.
    #[must_use]
    pub fn total_steps(&self) -> u64 {
        self.steps_between(f64::NEG_INFINITY, f64::INFINITY)
    }

    /// Distance walked between two times, m.
    #[must_use]
    pub fn distance_between_m(&self, from_s: f64, to_s: f64) -> f64 {
        self.steps_between(from_s, to_s) as f64 * self.config.stride_m
    }

    /// The latest minute at `now_s` (Unix s), if one came in the last three: what the wearer
    /// is doing now.
    #[must_use]
    pub fn latest_minute(&self, now_s: f64) -> Option<&Minute> {
        let minute = (now_s / 60.0).floor() as i64;
        self.minutes
            .range(minute - 3..=minute)
            .next_back()
            .map(|(_, m)| m)
    }

    /// Minutes at each level in a time range (Unix seconds).
    #[must_use]
    pub fn minutes_per_level(&self, from_s: f64, to_s: f64) -> [u32; 3] {
        let mut out = [0; 3];
        let lo = (from_s / 60.0).floor() as i64;
        let hi = (to_s / 60.0).ceil() as i64;
        for (_, m) in self.minutes.range(lo..hi) {
            let k = match self.config.cut_points.level(m.counts) {
                Level::Sitting => 0,
                Level::Walking => 1,
                Level::Running => 2,
            };
            out[k] += 1;
        }
        out
    }

    /// The station sent a CONFIG with this CRC in downlink frame `frame_id`.
    pub fn config_sent(&mut self, crc: u32, frame_id: u8) {
        self.sync = ConfigSync::Pending { crc, frame_id };
        self.configs_sent += 1;
    }

    /// A 0x8B arrived for `frame_id`.
    pub fn transmit_status(&mut self, frame_id: u8, delivery: u8) {
        if let ConfigSync::Pending { frame_id: f, .. } = self.sync
            && f == frame_id
            && delivery != 0
        {
            self.sync = ConfigSync::Undelivered(delivery);
        }
    }
}
