//! Where the picture comes from: the built-in simulation, a serial port, or a log. Live and
//! replay are one type to the rest of the program: each gives a [`Station`] as of its time.

use std::collections::BTreeMap;

pub use super::log::{Log, TrueTracks};

pub use super::serial::Serial;
use crate::algo::track::Position;
use crate::model::Station;
use crate::protocol::Decoder;
use crate::protocol::xbee::{ApiMode, Frame};
use crate::replay::Replay;
use crate::sim::network::Simulation;
use crate::sim::scenario::Scenario;
use crate::sim::scenario::station_for;

/// What a live source has delivered so far, as a log in memory, so that the caregiver can look
/// back in time while it keeps running.
pub struct History {
    /// Whether bytes are kept to look back on (not without a window: `serve` has its logs
    /// on disk). What arrives is handed on ([`Self::take_new`]) either way.
    pub keep: bool,
    /// The log, in chunks of [`HISTORY_CHUNK`] (a day of a large site is hundreds of MB:
    /// growing one buffer would copy it all at each doubling, on the GUI's thread, and leave
    /// the allocator holding every size on the way; equal chunks are reused day after day).
    log: Vec<Vec<u8>>,
    mode: ApiMode,
    /// What happened and was not yet taken by [`Self::take_new`].
    outbox: Vec<Arrival>,
    start_unix_s: f64,
    source: String,
    /// The station as configured at the start (replays start from it).
    initial: Station,
}

impl History {
    /// An empty history starting at `start_unix_s`.
    #[must_use]
    pub fn new(mode: ApiMode, start_unix_s: f64, source: &str, initial: Station) -> Self {
        let header = crate::record::LogHeader {
            version: crate::record::VERSION,
            mode,
            start_unix_us: (start_unix_s * 1e6) as i64,
            source: source.to_owned(),
        };
        Self {
            keep: true,
            log: vec![header.to_bytes()],
            outbox: Vec::new(),
            mode,
            start_unix_s,
            source: source.to_owned(),
            initial,
        }
    }

    /// Whether bytes arriving at `t_unix_s` begin a new day (the site's local day,
    /// [`crate::days`]): a live source then holds one day at a time, so that weeks of running
    /// cost what a day does.
    #[must_use]
    pub fn day_ends_before(&self, t_unix_s: f64) -> bool {
        let zone = self.initial.zone();
        zone.day_start(t_unix_s) > zone.day_start(self.start_unix_s)
    }

    /// Starts the history anew at `t_unix_s` from `station` (the model at the day's start,
    /// [`Station::next_day`]); the days before are in the recorded logs. What was not yet
    /// taken stays, followed by the new day.
    pub fn new_day(&mut self, t_unix_s: f64, station: Station) {
        let next = Self::new(self.mode, t_unix_s, &self.source, station.clone());
        let outbox = std::mem::take(&mut self.outbox);
        *self = Self {
            outbox,
            keep: self.keep,
            ..next
        };
        self.outbox.push(Arrival::NewDay(Box::new(station)));
    }

    /// Adds bytes received at `t_unix_s`.
    pub fn push(&mut self, t_unix_s: f64, bytes: &[u8]) {
        self.outbox.push(Arrival::Bytes(t_unix_s, bytes.to_vec()));
        if !self.keep {
            return;
        }
        let t_us = ((t_unix_s - self.start_unix_s) * 1e6).max(0.0).round() as u64;
        // (A record: a 15-byte head for each 64 KiB of the read.)
        let need = bytes.len() + 15 * (bytes.len() / usize::from(u16::MAX) + 1);
        if self
            .log
            .last()
            .is_none_or(|c| c.capacity() - c.len() < need)
        {
            self.log.push(Vec::with_capacity(HISTORY_CHUNK.max(need)));
        }
        if let Some(chunk) = self.log.last_mut() {
            crate::record::write_record(chunk, t_us, bytes);
        }
    }

    /// What arrived since the last call, in order.
    pub fn take_new(&mut self) -> Vec<Arrival> {
        std::mem::take(&mut self.outbox)
    }

    /// The API mode of its bytes.
    #[must_use]
    pub fn mode(&self) -> ApiMode {
        self.mode
    }

    /// The model the history starts from.
    #[must_use]
    pub fn initial(&self) -> &Station {
        &self.initial
    }

    /// When the history starts, Unix s.
    #[must_use]
    pub fn start_unix_s(&self) -> f64 {
        self.start_unix_s
    }

    /// A replay of everything so far (none when the bytes are not kept).
    #[must_use]
    pub fn replay(&self) -> Option<Replay> {
        if !self.keep {
            return None;
        }
        Replay::from_bytes(self.log.concat(), self.initial.clone()).ok()
    }
}

/// Bytes of a history chunk.
pub const HISTORY_CHUNK: usize = 1 << 20;

/// What a live source's history hands on ([`History::take_new`]).
#[derive(Debug)]
pub enum Arrival {
    /// Bytes received at a time, Unix s.
    Bytes(f64, Vec<u8>),
    /// A new day began here, from this model ([`History::new_day`]).
    NewDay(Box<Station>),
}

/// The built-in simulation, running live in real time.
pub struct Demo {
    sim: Simulation,
    decoder: Decoder,
    /// The model.
    pub station: Station,
    start_unix_s: f64,
    /// Scenario name.
    pub name: String,
    /// Everything delivered, for looking back.
    pub history: History,
    /// Looking back in time (the demo keeps running meanwhile).
    pub back: Option<Box<Log>>,
    /// Where each wearer is by the drift correction (kept current by the session): a new
    /// day starts there.
    pub origins: BTreeMap<u16, Position>,
    /// Simulated seconds per real second (*Fast-forward*).
    pub speed: f64,
    /// The latest time of day asked for, s: the demo's clock. The simulation runs in whole
    /// samples, so it may stand up to one past it; the next step counts from here, not from
    /// there, or each step would gain that much (at 20 steps a second, the demo's day ran
    /// 18 % fast).
    asked_s: f64,
}

impl Demo {
    /// The paces the demo offers (faster would simulate more than a frame can).
    pub const SPEEDS: [f64; 5] = [1.0, 10.0, 60.0, 300.0, 600.0];

    /// Starts `scenario`, fast-forwarded to `from_s` of its day.
    #[must_use]
    pub fn new(scenario: Scenario, from_s: f64) -> Self {
        let station = station_for(&scenario);
        let mode = ApiMode::from_ap(scenario.api_mode).unwrap_or_default();
        let start_unix_s = scenario.start_unix_s as f64;
        let name = scenario.name.clone();
        let history = History::new(
            mode,
            start_unix_s,
            &format!("simulation {name}"),
            station.clone(),
        );
        let mut demo = Self {
            sim: Simulation::new(scenario),
            decoder: Decoder::new(mode),
            station,
            start_unix_s,
            name,
            history,
            back: None,
            origins: BTreeMap::new(),
            speed: 1.0,
            asked_s: 0.0,
        };
        demo.write(&crate::model::node::query_frames(mode));
        demo.advance(from_s);
        demo
    }

    /// Advances the simulation to `t_s` of its day, feeding the model as bytes arrive.
    pub fn advance(&mut self, t_s: f64) {
        self.asked_s = self.asked_s.max(t_s);
        while self.sim.time_s() < t_s && !self.sim.is_done() {
            let next = (self.sim.time_s() + 0.1).min(t_s);
            self.sim.run_until(next);
            let bytes = self.sim.take_wire();
            if bytes.is_empty() {
                continue;
            }
            let now = self.start_unix_s + self.sim.time_s();
            if self.history.day_ends_before(now) {
                let day = std::mem::take(&mut self.station);
                self.station = day.next_day(|id| self.origins.get(&id).copied());
                self.history.new_day(now, self.station.clone());
            }
            self.history.push(now, &bytes);
            self.station.ingest(&mut self.decoder, now, &bytes);
        }
    }

    /// Simulated time of day, s.
    #[must_use]
    pub fn time_s(&self) -> f64 {
        self.sim.time_s()
    }

    /// The demo's clock, time of day, s: the latest time it was advanced to (the simulation
    /// may stand a sample past it).
    #[must_use]
    pub fn clock_s(&self) -> f64 {
        self.asked_s.max(0.0)
    }

    /// Wall-clock time shown, Unix s.
    #[must_use]
    pub fn now_unix_s(&self) -> f64 {
        self.start_unix_s + self.sim.time_s()
    }

    /// Downlink bytes from the station.
    pub fn write(&mut self, bytes: &[u8]) {
        self.sim.write_downlink(bytes);
    }

    /// Decoder counters.
    #[must_use]
    pub fn decoder(&self) -> &Decoder {
        &self.decoder
    }
}

/// The feed being watched.
pub enum Feed {
    /// Built-in simulation.
    Demo(Box<Demo>),
    /// Serial port.
    Serial(Box<Serial>),
    /// Log replay.
    Log(Box<Log>),
    /// Nothing (a source failed to open).
    None(String),
}

impl Feed {
    /// The time a day report is of: a replay's playhead; for a live source, now, even while
    /// looking back (its report is of the live day until now).
    #[must_use]
    pub fn report_now_unix_s(&self) -> f64 {
        match self {
            Feed::Log(_) => self.now_unix_s(),
            _ => self.live_now_unix_s(),
        }
    }

    /// Whether it is a live source (the demo or a serial port), not a replay.
    #[must_use]
    pub fn is_live(&self) -> bool {
        matches!(self, Feed::Demo(_) | Feed::Serial(_))
    }

    /// When a live source's session began, Unix s (how far back one can look).
    #[must_use]
    pub fn live_start_unix_s(&self) -> Option<f64> {
        match self {
            Feed::Demo(d) => Some(d.history.start_unix_s()),
            Feed::Serial(s) => Some(s.history.start_unix_s()),
            Feed::Log(_) | Feed::None(_) => None,
        }
    }

    /// The view back in time of a live source, if the caregiver is looking back.
    #[must_use]
    pub fn back(&self) -> Option<&Log> {
        match self {
            Feed::Demo(d) => d.back.as_deref(),
            Feed::Serial(s) => s.back.as_deref(),
            _ => None,
        }
    }

    /// The same, to move it.
    pub fn back_mut(&mut self) -> Option<&mut Log> {
        match self {
            Feed::Demo(d) => d.back.as_deref_mut(),
            Feed::Serial(s) => s.back.as_deref_mut(),
            _ => None,
        }
    }

    /// The playback shown: a replay's, or the look-back's of a live source (whose own pace
    /// is not a playback's).
    pub fn playback_mut(&mut self) -> Option<&mut crate::replay::Playback> {
        match self {
            Feed::Log(l) => Some(&mut l.playback),
            live => live.back_mut().map(|b| &mut b.playback),
        }
    }

    /// A live source's history and its view back (to set or clear).
    pub fn history_and_back(&mut self) -> Option<(&History, &mut Option<Box<Log>>)> {
        match self {
            Feed::Demo(d) => Some((&d.history, &mut d.back)),
            Feed::Serial(s) => Some((&s.history, &mut s.back)),
            _ => None,
        }
    }

    /// The model as of the time shown.
    #[must_use]
    pub fn station(&self) -> Option<&Station> {
        if let Some(b) = self.back() {
            return Some(b.replay.station());
        }
        match self {
            Feed::Demo(d) => Some(&d.station),
            Feed::Serial(s) => Some(&s.station),
            Feed::Log(l) => Some(l.replay.station()),
            Feed::None(_) => None,
        }
    }

    /// The true tracks of the log shown, when a truth file sits beside it.
    #[must_use]
    pub fn truth(&self) -> Option<&TrueTracks> {
        match self {
            Feed::Log(l) => l.truth.as_deref(),
            _ => None,
        }
    }

    /// The live model (not the view back in time).
    #[must_use]
    pub fn live_station(&self) -> Option<&Station> {
        match self {
            Feed::Demo(d) => Some(&d.station),
            Feed::Serial(s) => Some(&s.station),
            Feed::Log(l) => Some(l.replay.station()),
            Feed::None(_) => None,
        }
    }

    /// The model, to change settings.
    pub fn station_mut(&mut self) -> Option<&mut Station> {
        match self {
            Feed::Demo(d) => Some(&mut d.station),
            Feed::Serial(s) => Some(&mut s.station),
            // A replay's model is rebuilt from the log; settings changes apply to it too.
            Feed::Log(l) => Some(l.replay.station_mut()),
            Feed::None(_) => None,
        }
    }

    /// The time shown, Unix s.
    #[must_use]
    pub fn now_unix_s(&self) -> f64 {
        if let Some(b) = self.back() {
            return b.playback.t_s;
        }
        self.live_now_unix_s()
    }

    /// The source's own present (for live sources, even while looking back).
    #[must_use]
    pub fn live_now_unix_s(&self) -> f64 {
        match self {
            Feed::Demo(d) => d.now_unix_s(),
            Feed::Serial(s) => s.station.now_s,
            Feed::Log(l) => l.playback.t_s,
            Feed::None(_) => 0.0,
        }
    }

    /// A one-line description for the title and status line.
    #[must_use]
    pub fn describe(&self) -> String {
        match self {
            Feed::Demo(d) if d.back.is_some() => {
                format!("Demo: simulated {} (looking back; live goes on)", d.name)
            }
            Feed::Demo(d) => format!("Demo: simulated {} (live)", d.name),
            Feed::Serial(s) => format!("Serial port {}: {}", s.path, s.status),
            Feed::Log(l) => format!("Replay of {}", l.path.display()),
            Feed::None(why) => format!("No source: {why}"),
        }
    }

    /// Sends a CONFIG to a wearer as a 0x10 Transmit Request with this frame id.
    pub fn send_config(
        &mut self,
        wearer: u16,
        frame_id: u8,
        config: crate::protocol::pns::Config,
    ) -> Result<(), String> {
        self.send_down(wearer, frame_id, crate::protocol::pns::Body::Config(config))?;
        if let Some(w) = self
            .station_mut()
            .and_then(|st| st.wearers.get_mut(&wearer))
        {
            w.config_sent(config.crc(), frame_id);
        }
        Ok(())
    }

    /// Sends a station-to-wearer message (CONFIG, `FALL_ACK`) as a 0x10 Transmit Request with
    /// this frame id.
    pub fn send_down(
        &mut self,
        wearer: u16,
        frame_id: u8,
        body: crate::protocol::pns::Body,
    ) -> Result<(), String> {
        let Some(st) = self.station() else {
            return Err("no source".into());
        };
        let Some(w) = st.wearers.get(&wearer) else {
            return Err("unknown wearer".into());
        };
        let address = w.config.address;
        if address == 0 {
            return Err("this wearer's 64-bit address is not configured".into());
        }
        let rf = crate::protocol::pns::Message {
            header: crate::protocol::pns::Header {
                node: wearer,
                seq: u16::from(frame_id),
                time_ms: 0,
            },
            body,
        }
        .to_bytes();
        let mut frame = Vec::new();
        // The station node reads downlink in the API mode it writes.
        let mode = match self {
            Feed::Serial(s) => s.mode,
            Feed::Demo(d) => d.decoder().mode(),
            Feed::Log(_) | Feed::None(_) => ApiMode::Escaped,
        };
        Frame::TransmitRequest {
            frame_id,
            dst64: address,
            dst16: 0xFFFE,
            radius: 0,
            options: 0,
            data: &rf,
        }
        .encode(mode, &mut frame);
        match self {
            Feed::Demo(d) => d.write(&frame),
            Feed::Serial(s) => {
                if !s.write(frame) {
                    return Err("the link is not running".into());
                }
            }
            Feed::Log(_) | Feed::None(_) => {
                return Err("a replay cannot send to a wearer".into());
            }
        }
        Ok(())
    }
}
