//! Where the picture comes from: the built-in simulation, a serial port, or a log. Live and
//! replay are one type to the rest of the UI: each gives a [`Station`] as of its time.
//! No egui in here.

use std::path::{Path, PathBuf};

use crate::link::{LinkConfig, LinkEvent, LinkHandle, LinkStats};
use crate::model::Station;
use crate::model::site::station_for;
use crate::protocol::Decoder;
use crate::protocol::xbee::{ApiMode, Frame};
use crate::replay::{Playback, Replay};
use crate::sim::network::Simulation;
use crate::sim::scenario::Scenario;

/// The kind of source, as persisted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum SourceKind {
    /// The built-in simulation.
    #[default]
    Demo,
    /// A serial port.
    Serial,
    /// A log file.
    Log,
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
}

impl Demo {
    /// Starts `scenario`, fast-forwarded to `from_s` of its day.
    #[must_use]
    pub fn new(scenario: Scenario, from_s: f64) -> Self {
        let station = station_for(&scenario);
        let mode = ApiMode::from_ap(scenario.api_mode).unwrap_or_default();
        let start_unix_s = scenario.start_unix_s as f64;
        let name = scenario.name.clone();
        let mut demo = Self {
            sim: Simulation::new(scenario),
            decoder: Decoder::new(mode),
            station,
            start_unix_s,
            name,
        };
        demo.advance(from_s);
        demo
    }

    /// Advances the simulation to `t_s` of its day, feeding the model as bytes arrive.
    pub fn advance(&mut self, t_s: f64) {
        while self.sim.time_s() < t_s && !self.sim.is_done() {
            let next = (self.sim.time_s() + 0.1).min(t_s);
            self.sim.run_until(next);
            let bytes = self.sim.take_wire();
            if bytes.is_empty() {
                continue;
            }
            let now = self.start_unix_s + self.sim.time_s();
            self.decoder.push(&bytes);
            while let Some(ev) = self.decoder.next_event() {
                self.station.apply(now, &ev);
            }
        }
    }

    /// Simulated time of day, s.
    #[must_use]
    pub fn time_s(&self) -> f64 {
        self.sim.time_s()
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

/// A serial port through the link thread.
pub struct Serial {
    link: LinkHandle,
    /// The model.
    pub station: Station,
    /// Latest counters.
    pub stats: LinkStats,
    /// "connected", "reconnecting…: why".
    pub status: String,
    /// The configured path.
    pub path: String,
}

impl Serial {
    /// Connects (in the background) to `config.path`.
    pub fn connect(
        config: LinkConfig,
        station: Station,
        wake: impl Fn() + Send + 'static,
    ) -> std::io::Result<Self> {
        let path = config.path.clone();
        Ok(Self {
            link: LinkHandle::start(config, wake)?,
            station,
            stats: LinkStats::default(),
            status: "connecting…".into(),
            path,
        })
    }

    /// Drains the link's events into the model, for at most `budget`.
    pub fn drain(&mut self, budget: std::time::Duration) {
        let until = std::time::Instant::now() + budget;
        while std::time::Instant::now() < until {
            let Some(ev) = self.link.try_recv() else {
                break;
            };
            match ev {
                LinkEvent::Connected(d) => self.status = format!("connected to {d}"),
                LinkEvent::Disconnected(why) => self.status = format!("reconnecting… ({why})"),
                LinkEvent::Events(batch) => {
                    for (t, e) in &batch {
                        self.station.apply(*t, e);
                    }
                }
                LinkEvent::Stats(s) => self.stats = s,
                LinkEvent::Stopped(e) => {
                    self.status = e.map_or_else(|| "stopped".into(), |e| format!("stopped: {e}"));
                }
            }
        }
    }

    /// Writes downlink bytes.
    pub fn write(&mut self, bytes: Vec<u8>) -> bool {
        self.link.send(bytes)
    }
}

/// A log being replayed.
pub struct Log {
    /// The replay.
    pub replay: Replay,
    /// Its clock.
    pub playback: Playback,
    /// The file.
    pub path: PathBuf,
}

impl Log {
    /// Opens a log, with its site if it names one.
    pub fn open(path: &Path) -> anyhow::Result<Self> {
        let replay = crate::cli::replay::open(path, None)?;
        let (t0, _) = replay.span_s();
        Ok(Self {
            replay,
            playback: Playback::new(t0),
            path: path.to_owned(),
        })
    }

    /// Advances the clock by real time and applies the log up to it.
    pub fn tick(&mut self, real_dt_s: f64) {
        let (t0, t1) = self.replay.span_s();
        let t = self.playback.tick(real_dt_s).clamp(t0, t1);
        self.playback.t_s = t;
        if t >= t1 {
            self.playback.playing = false;
        }
        self.replay.advance_to(t);
    }

    /// Moves to a time.
    pub fn seek(&mut self, t_s: f64) {
        let (t0, t1) = self.replay.span_s();
        let t = t_s.clamp(t0, t1);
        self.playback.t_s = t;
        self.replay.seek(t);
    }
}

/// The source in use.
pub enum Source {
    /// Built-in simulation.
    Demo(Box<Demo>),
    /// Serial port.
    Serial(Box<Serial>),
    /// Log replay.
    Log(Box<Log>),
    /// Nothing (a source failed to open).
    None(String),
}

impl Source {
    /// The model as of the source's time.
    #[must_use]
    pub fn station(&self) -> Option<&Station> {
        match self {
            Source::Demo(d) => Some(&d.station),
            Source::Serial(s) => Some(&s.station),
            Source::Log(l) => Some(l.replay.station()),
            Source::None(_) => None,
        }
    }

    /// The model, to change settings.
    pub fn station_mut(&mut self) -> Option<&mut Station> {
        match self {
            Source::Demo(d) => Some(&mut d.station),
            Source::Serial(s) => Some(&mut s.station),
            // A replay's model is rebuilt from the log; settings changes apply to it too.
            Source::Log(l) => Some(l.replay.station_mut()),
            Source::None(_) => None,
        }
    }

    /// The time shown, Unix s.
    #[must_use]
    pub fn now_unix_s(&self) -> f64 {
        match self {
            Source::Demo(d) => d.now_unix_s(),
            Source::Serial(s) => s.station.now_s,
            Source::Log(l) => l.playback.t_s,
            Source::None(_) => 0.0,
        }
    }

    /// A one-line description for the title and status line.
    #[must_use]
    pub fn describe(&self) -> String {
        match self {
            Source::Demo(d) => format!("Demo: simulated {} (live)", d.name),
            Source::Serial(s) => format!("Serial port {}: {}", s.path, s.status),
            Source::Log(l) => format!("Replay of {}", l.path.display()),
            Source::None(why) => format!("No source: {why}"),
        }
    }

    /// Sends a CONFIG to a wearer as a 0x10 Transmit Request. Returns the frame id used.
    pub fn send_config(
        &mut self,
        wearer: u16,
        frame_id: u8,
        config: crate::protocol::pns::Config,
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
            body: crate::protocol::pns::Body::Config(config),
        }
        .to_bytes();
        let mut frame = Vec::new();
        let mode = ApiMode::Escaped;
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
            Source::Demo(d) => d.write(&frame),
            Source::Serial(s) => {
                if !s.write(frame) {
                    return Err("the link is not running".into());
                }
            }
            Source::Log(_) | Source::None(_) => {
                return Err("a replay cannot send to a wearer".into());
            }
        }
        if let Some(w) = self
            .station_mut()
            .and_then(|st| st.wearers.get_mut(&wearer))
        {
            w.config_sent(config.crc(), frame_id);
        }
        Ok(())
    }
}
