//! A serial port as a feed: the link thread's events into the model and the history.

use crate::link::{LinkConfig, LinkEvent, LinkHandle, LinkStats};
use crate::model::Station;
use crate::model::alerts::AlertKind;
use crate::protocol::xbee::ApiMode;

use super::feed::{History, Log};

/// A serial port through the link thread.
pub struct Serial {
    link: LinkHandle,
    /// The model.
    pub station: Station,
    /// Latest counters.
    pub stats: LinkStats,
    /// "connected to …", "cannot open …; trying again in 0.4 s (3 of 6)", "stopped: …".
    pub status: String,
    /// The configured path.
    pub path: String,
    /// The station node's API mode (downlink is framed in it too).
    pub mode: ApiMode,
    /// Everything delivered, for looking back.
    pub history: History,
    /// Looking back in time (the link keeps running meanwhile).
    pub back: Option<Box<Log>>,
    /// Events applied to the model since the link started.
    pub events: u64,
    /// Bytes the link delivered since it started.
    pub bytes: u64,
    /// When the port last opened (the node is asked then).
    pub connected_at: Option<std::time::Instant>,
    /// The node has answered an AT query since the port opened.
    pub answered: bool,
    /// A probe of the node is running.
    pub probing: bool,
    /// What the last probe (or switch to API mode) found.
    pub probe: Option<crate::link::probe::ProbeResult>,
    /// The baud the link was started with.
    pub baud: u32,
    /// Where each wearer is by the drift correction (kept current by the session): a new
    /// day starts there.
    pub origins: std::collections::BTreeMap<u16, crate::algo::track::Position>,
    /// Something decoded since the port last opened (else, after [`NO_FRAMES_S`], the
    /// station says so: a wrong baud or API mode).
    pub heard: bool,
    /// When the port went away, while it is away (Unix s).
    pub lost_at: Option<f64>,
    /// The link's clock (the system's when `None`; a soak runs its days faster).
    clock: Option<std::sync::Arc<dyn Fn() -> f64 + Send + Sync>>,
}

/// How long an open port may decode nothing before the station says so, s.
pub const NO_FRAMES_S: f64 = 10.0;

/// This machine's clock, Unix s.
fn system_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::SystemTime::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// How long the node has to answer the queries at connect before the station says so, s.
pub const NO_ANSWER_S: f64 = 3.0;

impl Serial {
    /// Waits up to `timeout` for the link to say something, then drains what it said.
    pub fn wait(&mut self, timeout: std::time::Duration) {
        if let Some(ev) = self.link.recv_timeout(timeout) {
            self.take(ev);
        }
        self.drain(std::time::Duration::from_millis(10));
    }
    /// Connects (in the background) to `config.path`.
    pub fn connect(
        config: LinkConfig,
        station: Station,
        wake: impl Fn() + Send + 'static,
    ) -> std::io::Result<Self> {
        let path = config.path.clone();
        let clock = config.clock.clone();
        let now = clock.as_ref().map_or_else(system_now, |c| c());
        let mode = config.mode;
        let baud = config.baud;
        let history = History::new(mode, now, &path, station.clone());
        Ok(Self {
            link: LinkHandle::start(config, wake)?,
            station,
            stats: LinkStats::default(),
            status: "connecting…".into(),
            path,
            mode,
            history,
            back: None,
            events: 0,
            bytes: 0,
            origins: std::collections::BTreeMap::new(),
            connected_at: None,
            answered: false,
            probing: false,
            probe: None,
            baud,
            heard: false,
            lost_at: None,
            clock,
        })
    }

    /// Reads another port (or the same one at another baud or mode) and goes on with the
    /// day: the model, its tracks, steps and names, the history and the alerts stay. The old
    /// port is closed (its log ends; the new port's starts).
    ///
    /// # Errors
    /// When the link's thread cannot start (the old link then goes on).
    pub fn relink(
        &mut self,
        config: LinkConfig,
        wake: impl Fn() + Send + 'static,
    ) -> std::io::Result<()> {
        let (path, mode, baud) = (config.path.clone(), config.mode, config.baud);
        self.clock.clone_from(&config.clock);
        self.link = LinkHandle::start(config, wake)?;
        if mode != self.mode {
            // A history holds bytes of one mode: looking back starts here.
            self.history = History::new(mode, self.now_unix_s(), &path, self.station.clone());
        }
        self.path = path;
        self.mode = mode;
        self.baud = baud;
        self.status = "connecting…".into();
        // Not yet open: the new port failing to open at first (the old one still held a
        // moment) is not the receiver unplugged.
        self.connected_at = None;
        self.probing = false;
        self.probe = None;
        Ok(())
    }

    /// Drains the link's events into the model, for at most `budget`.
    pub fn drain(&mut self, budget: std::time::Duration) {
        let until = std::time::Instant::now() + budget;
        while std::time::Instant::now() < until {
            let Some(ev) = self.link.try_recv() else {
                break;
            };
            self.take(ev);
        }
    }

    /// The port opened.
    fn connected(&mut self, d: &str) {
        self.status = format!("connected to {d}");
        // A node may have been swapped while the port was away: ask it again.
        self.write(crate::model::node::query_frames(self.mode));
        self.connected_at = Some(std::time::Instant::now());
        self.answered = false;
        // What another node said is not this one's.
        self.station.node = crate::model::node::NodeInfo::default();
        self.heard = false;
        if self.lost_at.take().is_some() {
            self.station
                .alerts
                .site_condition(AlertKind::ReceiverLost, self.now_unix_s(), None);
        }
    }

    /// The port went away (or did not open).
    fn disconnected(&mut self, why: &str) {
        self.probing = false;
        why.clone_into(&mut self.status);
        // A port that was open and went away: nobody is watched until it is back.
        if self.connected_at.is_some() {
            let now = self.now_unix_s();
            let t = *self.lost_at.get_or_insert(now);
            self.station.alerts.site_condition(
                AlertKind::ReceiverLost,
                t,
                Some(format!("{}: {why}", self.path)),
            );
            self.station
                .alerts
                .site_condition(AlertKind::NoFrames, t, None);
        }
    }

    fn take(&mut self, ev: LinkEvent) {
        match ev {
            LinkEvent::Connected(d) => self.connected(&d),
            LinkEvent::Disconnected(why) => self.disconnected(&why),
            LinkEvent::Events(batch) => {
                self.answered |= batch
                    .iter()
                    .any(|(_, e)| matches!(e, crate::protocol::Event::AtResponse(_)));
                if !batch.is_empty() && !self.heard {
                    self.heard = true;
                    self.station.alerts.site_condition(
                        AlertKind::NoFrames,
                        self.now_unix_s(),
                        None,
                    );
                }
                for (t, e) in &batch {
                    self.station.apply(*t, e);
                }
                self.events += batch.len() as u64;
            }
            LinkEvent::Stats(s) => {
                let was = self.stats.recording_problem.take();
                self.stats = *s;
                let now = self.stats.recording_problem.clone();
                if now != was {
                    let t = self.station.now_s.max(self.history.start_unix_s());
                    self.station.alerts.recording(t, now);
                }
            }
            LinkEvent::Bytes(t, b) => {
                self.bytes += b.len() as u64;
                // The events of these bytes follow them: the day before is complete here.
                if self.history.day_ends_before(t) {
                    let day = std::mem::take(&mut self.station);
                    self.station = day.next_day(|id| self.origins.get(&id).copied());
                    let mut start = self.station.clone();
                    start.alerts.forget_deafness();
                    self.history.new_day(t, start);
                }
                self.history.push(t, &b);
            }
            LinkEvent::Probe(found) => {
                self.probing = false;
                if matches!(found, crate::link::probe::ProbeResult::Switched { .. }) {
                    // The node now writes API frames: a log holds one mode as it was written.
                    let _ = self.link.new_log();
                }
                self.probe = Some(found);
            }
            LinkEvent::Stopped(e) => {
                self.status = e
                    .as_ref()
                    .map_or_else(|| "stopped".into(), |e| format!("stopped: {e}"));
            }
        }
    }

    /// Looks for the node's baud and API mode (the link stops reading meanwhile).
    pub fn probe(&mut self) -> bool {
        self.probing = self.link.probe();
        self.probe = None;
        self.probing
    }

    /// Switches a transparent node at `baud` to API mode 2 (the station's mode) and saves it.
    pub fn switch_to_api(&mut self, baud: u32) -> bool {
        self.probing = self.link.switch_to_api(baud, self.mode);
        self.probe = None;
        self.probing
    }

    /// Seconds the node has been asked without answering (from 3 s on): then nothing of it
    /// parses at this baud and mode, or it is in transparent mode.
    #[must_use]
    pub fn unanswered_s(&self) -> Option<f64> {
        let s = self.connected_at?.elapsed().as_secs_f64();
        (!self.answered && s >= NO_ANSWER_S).then_some(s)
    }

    /// Now, by the link's clock, Unix s (silence is reckoned on it).
    #[must_use]
    pub fn now_unix_s(&self) -> f64 {
        self.clock.as_ref().map_or_else(system_now, |c| c())
    }

    /// Seconds the port has been open with nothing decoded (from [`NO_FRAMES_S`] on).
    #[must_use]
    pub fn no_frames_s(&self) -> Option<f64> {
        let s = self.connected_at?.elapsed().as_secs_f64();
        (self.lost_at.is_none() && !self.heard && s >= NO_FRAMES_S).then_some(s)
    }

    /// What must be said of the link as time passes, with no event to say it: a port open
    /// that decodes nothing is an alert.
    pub fn watch_link(&mut self, now_unix_s: f64) {
        if let Some(s) = self.no_frames_s() {
            self.station.alerts.site_condition(
                AlertKind::NoFrames,
                now_unix_s - s,
                Some(format!(
                    "{} is open at {} baud, but nothing in it decodes: wrong baud or API mode? \
                     (the station node panel can look for the right ones)",
                    self.path, self.baud
                )),
            );
        }
    }

    /// Starts a new log file with the next bytes.
    #[must_use]
    pub fn new_log(&self) -> bool {
        self.link.new_log()
    }

    /// Writes downlink bytes.
    pub fn write(&mut self, bytes: Vec<u8>) -> bool {
        self.link.send(bytes)
    }
}
