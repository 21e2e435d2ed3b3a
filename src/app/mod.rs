//! The application core, outside the GUI: a [`Session`] owns what is being watched (one
//! [`Feed`]: the built-in simulation, a serial port or a log), the wearers' settings, the
//! alert journal, the day report and the corrected tracks. The GUI draws a session and turns
//! clicks into calls on it; the command line uses the same code. No egui in here.

mod alerts;
mod export;
mod falls;
pub mod feed;
pub mod handover;
mod log;
mod node;
pub use node::{ProbeResult, serial_ports};
pub(crate) mod open;
mod owners;
pub mod past;
mod playing;
mod presence;
mod serial;
mod source;
pub mod tracks;

use std::path::PathBuf;
use std::time::Duration;

pub use feed::{Demo, Feed, History, Log, Serial, TrueTracks};
pub use open::{logs_in, open_log, open_logs, scenario_of, site_path};

use crate::config::WearerSettings;
use crate::model::alerts::Alert;
use crate::model::{Station, WearerConfig};
use crate::protocol::xbee::ApiMode;
use crate::record::journal::Journal;

/// The scenario the demo runs.
pub const DEMO_SCENARIO: &str = include_str!("../../assets/scenarios/care-home-day.ron");
/// Where in its day the demo starts: 07:00, as the residents get up.
pub const DEMO_START_S: f64 = 7.0 * 3600.0;

/// What of a live feed's alerts has been journaled and notified, by key (an alert leaves
/// the live list a day after it closed: [`crate::limits::ALERT_ARCHIVE_AFTER_S`]).
#[derive(Debug, Default)]
struct AlertWatch {
    /// Whether the first look was taken (it journals what is there, and notifies nothing).
    looked: bool,
    /// Alerts whose raising was handled.
    raised: std::collections::HashSet<crate::model::alerts::AlertKey>,
    /// Alerts whose clearing was handled.
    cleared: std::collections::HashSet<crate::model::alerts::AlertKey>,
    /// Fall alerts: reminders handled, and whether their escalation was.
    falls: std::collections::HashMap<crate::model::alerts::AlertKey, (u32, bool)>,
}

/// One watched site: its feed, settings, journal and corrected tracks.
pub struct Session {
    /// What is being watched (read it freely; replace it only through [`Self::set_feed`],
    /// which restarts the corrected tracks on it).
    pub feed: Feed,
    /// The wearers' settings the user applied (kept across replay seeks, saved to disk).
    pub settings: WearerSettings,
    /// Where a serial session's alerts are journaled.
    pub journal: Option<Journal>,
    watch: AlertWatch,
    /// A problem with the alerts that lasts until the source changes ("acknowledged, but not
    /// saved: …", "alerts will not be saved: …").
    pub alert_message: String,
    /// What the last *Acknowledge all* did ("Acknowledged 5 alerts."; "1 fall still
    /// waits: …"); gone with the next acknowledgement.
    pub alert_note: String,
    /// Who acknowledges falls at this screen (journaled with each).
    pub acknowledger: String,
    /// Falls raised, raised again or escalated since the session began (each one is a
    /// sound).
    pub fall_news: u64,
    /// Why the fall alert's sound is not heard, once known (said once, in the status line).
    pub sound_note: Option<String>,
    /// Where day reports go.
    pub report_dir: PathBuf,
    /// The last word on the day report ("written to …").
    pub report_message: String,
    /// The last word on the station node ("asked", "sent").
    pub node_message: String,
    /// Wearers asked to stream raw samples.
    pub raw_on: std::collections::BTreeSet<u16>,
    next_frame_id: u8,
    /// The beacon-corrected tracks of the feed, computed on their own threads.
    pub tracks: tracks::Tracks,
    /// Which room each wearer is in ([`Self::presence`]).
    rooms: presence::Rooms,
    /// The site file for a serial port (`site.ron` beside the settings).
    pub site_path: PathBuf,
    /// Where a serial port's logs and alert journal go (`logs` beside the settings).
    pub logs_dir: PathBuf,
    /// Where acknowledgements made while replaying a log are journaled, one file a log
    /// (`replays` beside the settings: the user's own station folder).
    pub replays_dir: PathBuf,
    /// Why the site file (`site.ron`) could not be used at the last connect.
    pub site_problem: Option<String>,
    /// The last site read well (kept when the file turns bad).
    last_site: Option<Station>,
    /// Seconds of ticks since the settings file was last looked at.
    since_settings_check_s: f64,
    /// The site file's modification time when last read (it is read at the start and
    /// again when it changes, so its errors show before a port is connected).
    site_seen: Option<std::time::SystemTime>,
    /// The site file's modification time when the serial port shown was connected (a new
    /// port continues its day while the site is the same).
    site_of_serial: Option<SiteStamp>,
    /// The days a replay had loaded when its corrected tracks started (another day shown
    /// starts them anew).
    log_loads: u64,
    /// A desktop helper that is missing (`notify-send`), said once in the status line.
    pub desktop_note: Option<String>,
    /// Why the station core's last step failed, if one did (said in the status line).
    pub core_fault: Option<String>,
    /// How many wearers the live model had at the last tick (one more is given its saved
    /// settings).
    wearers_seen: usize,
    /// Counts the feeds watched: a view of one wearer knows when the source changed under it.
    pub generation: u64,
    /// A source asked for while a serial port is watched live: it waits for a yes
    /// ([`Self::confirm_switch`]), and the port goes on meanwhile.
    pub pending: Option<Pending>,
    /// The last word on choosing a source ("cannot open …"): the source shown stays.
    pub source_message: String,
    /// Every port connected is tried for ever, even one that has not opened yet (a station
    /// PC started with `--port`, before its adapter is found).
    pub keep_trying: bool,
    /// The bytes the feed delivered, with their time, for a broker's `raw` topic
    /// ([`Self::take_raw`]; `None` until first taken).
    raw_tap: Option<Vec<(f64, Vec<u8>)>>,
}

/// A site file as it was when read: its modification time (none: no file).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct SiteStamp(Option<std::time::SystemTime>);

/// A source waiting for the user's yes before it replaces a live one.
pub struct Pending {
    /// The source, opened already (so a bad one is refused before anything is asked).
    pub feed: Feed,
    /// What it is, in words ("the log care-home-day.pnslog.gz").
    pub what: String,
}

/// How often the settings file is looked at for changes made outside the program, s.
const SETTINGS_CHECK_S: f64 = 2.0;

/// An alert in one line, for lists and notifications: "Mrs Kim: inactive — no steps, …".
#[must_use]
pub fn alert_text(st: &Station, a: &Alert) -> String {
    format!(
        "{}: {} — {}",
        st.name_of(a.subject),
        a.kind.label(),
        a.detail
    )
}

/// Puts the caregiver's settings onto a model (a replay's checkpoints hold the log's own);
/// returns those that changed.
fn settings_onto(
    settings: &std::collections::BTreeMap<u16, WearerConfig>,
    st: &mut Station,
) -> Vec<WearerConfig> {
    let mut changed = Vec::new();
    for (id, c) in settings {
        if let Some(w) = st.wearers.get_mut(id)
            && w.config != *c
        {
            w.set_config(c.clone());
            changed.push(c.clone());
        }
    }
    if !changed.is_empty() {
        // New alert thresholds may make a silence due sooner than last reckoned.
        st.alerts.recheck();
    }
    changed
}

impl Session {
    /// A session on `feed`, with the wearers' settings of `settings_path`; the site file,
    /// the logs and the reports are beside it (`site.ron`, `logs/`, `reports/`).
    #[must_use]
    pub fn new(feed: Feed, settings_path: PathBuf) -> Self {
        let dir = settings_path
            .parent()
            .map_or_else(|| PathBuf::from("."), std::path::Path::to_path_buf);
        let mut s = Self {
            feed,
            settings: WearerSettings::load(settings_path),
            journal: None,
            watch: AlertWatch::default(),
            alert_message: String::new(),
            alert_note: String::new(),
            acknowledger: String::new(),
            fall_news: 0,
            sound_note: None,
            report_dir: dir.join("reports"),
            site_path: dir.join("site.ron"),
            logs_dir: dir.join("logs"),
            replays_dir: dir.join("replays"),
            report_message: String::new(),
            node_message: String::new(),
            raw_on: std::collections::BTreeSet::new(),
            next_frame_id: 1,
            tracks: tracks::Tracks::new(),
            site_problem: None,
            last_site: None,
            since_settings_check_s: 0.0,
            site_seen: None,
            site_of_serial: None,
            wearers_seen: 0,
            core_fault: None,
            desktop_note: None,
            log_loads: 0,
            generation: 0,
            pending: None,
            source_message: String::new(),
            keep_trying: false,
            rooms: presence::Rooms::default(),
            raw_tap: None,
        };
        s.check_site();
        if let Feed::Log(l) = &mut s.feed {
            l.journal_in(&s.replays_dir);
        }
        s.reapply_settings();
        s.restart_tracks();
        s
    }

    /// Starts the corrected tracks anew on the feed's model and settings.
    fn restart_tracks(&mut self) {
        match &mut self.feed {
            Feed::Log(l) => {
                let mode = l.replay.header.mode;
                self.log_loads = l.replay.loads();
                let end = l
                    .replay
                    .take_end()
                    .unwrap_or_else(|| l.replay.station().clone());
                self.tracks.start(end, mode);
            }
            Feed::Demo(d) => {
                // The model as it stands (the demo runs hours ahead at its start), and the
                // decoder as it left it: the bytes so far need not be decoded again.
                self.tracks
                    .start_with(d.station.clone(), d.decoder().clone());
                d.history.take_new();
            }
            Feed::Serial(s) => {
                self.tracks
                    .start(s.history.initial().clone(), s.history.mode());
                for a in s.history.take_new() {
                    self.tracks.arrival(a);
                }
            }
            Feed::None(_) => self.tracks.start(Station::default(), ApiMode::default()),
        }
        for c in self.settings.wearers.values() {
            self.tracks.config(c.clone());
        }
    }

    /// Hands the corrected tracks' worker what the feed received since the last time.
    fn forward_bytes(&mut self) {
        let history = match &mut self.feed {
            Feed::Demo(d) => &mut d.history,
            Feed::Serial(s) => &mut s.history,
            Feed::Log(_) | Feed::None(_) => return,
        };
        for a in history.take_new() {
            if let (Some(tap), feed::Arrival::Bytes(t, b)) = (&mut self.raw_tap, &a) {
                // Bounded: a tap nobody takes from keeps only its newest reads.
                if tap.len() >= 4096 {
                    tap.drain(..2048);
                }
                tap.push((*t, b.clone()));
            }
            self.tracks.arrival(a);
        }
    }

    /// The bytes delivered since the last call (from the first call on), Unix s.
    pub fn take_raw(&mut self) -> Vec<(f64, Vec<u8>)> {
        std::mem::take(self.raw_tap.get_or_insert_with(Vec::new))
    }

    /// Whether `wearer`'s corrected track reaches the time shown (else the map shows plain
    /// dead reckoning: a track computed to 11:42 shown at 12:30 would put them where they
    /// were at 11:42).
    #[must_use]
    pub fn corrected_ready(&self, wearer: u16) -> bool {
        /// A live feed's newest bytes take the worker a moment: not worth a word.
        const SLACK_S: f64 = 2.0;
        // Stopped tracks do not come: what there is is shown (the status says they stopped).
        self.tracks.failed()
            || self
                .tracks
                .complete_until(wearer, self.feed.now_unix_s() - SLACK_S)
    }

    /// While a wearer's corrected track does not reach the time shown: the share of the
    /// corrected tracks' work done, 0 to 1. `None` when every track shown is ready.
    #[must_use]
    pub fn tracks_progress(&self) -> Option<f64> {
        let st = self.feed.station()?;
        if !st.fusion_on() || st.wearers.keys().all(|id| self.corrected_ready(*id)) {
            return None;
        }
        Some(self.tracks.done_fraction())
    }

    /// The clock of the site shown: its `timezone`, else the system's.
    #[must_use]
    pub fn zone(&self) -> &crate::days::Zone {
        static SYSTEM: std::sync::LazyLock<crate::days::Zone> =
            std::sync::LazyLock::new(crate::days::Zone::system);
        self.feed.station().map_or(&SYSTEM, |st| st.zone())
    }

    /// What is wrong with the station's own files, in words (for the status line).
    #[must_use]
    pub fn problems(&self) -> Vec<String> {
        let settings = self.settings.problem.as_ref().map(|p| {
            format!(
                "Wearer settings not loaded: {p} (the file is left as it is; the next Apply \
                     moves it aside)"
            )
        });
        let recording = match &self.feed {
            Feed::Serial(s) => s.stats.recording_problem.clone(),
            _ => None,
        };
        let tracks = self.tracks.failed().then(|| {
            "The corrected tracks stopped (their worker failed): the map shows dead reckoning \
             only; restart the program"
                .to_owned()
        });
        self.core_fault
            .clone()
            .into_iter()
            .chain(settings)
            .chain(self.site_problem.clone())
            .chain(recording)
            .chain(tracks)
            .collect()
    }

    /// The built-in demo, `from_s` into its day.
    #[must_use]
    pub fn demo_feed(from_s: f64) -> Feed {
        match crate::sim::scenario::Scenario::from_ron(DEMO_SCENARIO, "care-home-day.ron") {
            Ok(s) => Feed::Demo(Box::new(Demo::new(s, from_s))),
            Err(e) => Feed::None(e.to_string()),
        }
    }

    /// The applied settings onto every model the feed holds (after a seek rebuilt one).
    ///
    /// A live feed's model is the one the corrected tracks' worker copies: what changed in it
    /// is sent to the worker too (a wearer the station learnt since, given its saved
    /// settings). A replay's model is rebuilt by every seek, and the worker's copy of the log
    /// has the settings already.
    fn reapply_settings(&mut self) {
        let settings = &self.settings.wearers;
        let apply = |st: &mut Station| settings_onto(settings, st);
        if let Some(b) = self.feed.back_mut() {
            apply(b.replay.station_mut());
        }
        let live = self.feed.is_live();
        let changed = self.feed.station_mut().map(apply).unwrap_or_default();
        if live {
            for c in changed {
                self.tracks.config(c);
            }
        }
    }

    /// Advances live feeds and the replay clock by `dt_s` real seconds.
    pub fn tick(&mut self, dt_s: f64) {
        let dt_s = dt_s.clamp(0.0, 1.0);
        self.since_settings_check_s += dt_s;
        if self.since_settings_check_s >= SETTINGS_CHECK_S {
            self.since_settings_check_s = 0.0;
            self.check_site();
            if let Some(before) = self.settings.reload_if_changed() {
                self.reapply_settings();
                if matches!(self.feed, Feed::Log(_)) {
                    // The worker's copy of the log: the settings that changed.
                    for (id, c) in &self.settings.wearers {
                        if before.get(id) != Some(c) {
                            self.tracks.config(c.clone());
                        }
                    }
                }
            }
        }
        let origins = self.day_origins();
        match &mut self.feed {
            Feed::Demo(d) => {
                d.origins = origins;
                let t = d.clock_s() + dt_s * d.speed;
                d.advance(t);
            }
            Feed::Serial(s) => {
                s.origins = origins;
                s.drain(Duration::from_millis(10));
                // Silence is an alert even when nothing at all arrives.
                let now = s.now_unix_s();
                s.watch_link(now);
                s.station.tick(now);
            }
            Feed::Log(l) => l.tick(dt_s),
            Feed::None(_) => {}
        }
        self.play_back(dt_s);
        // A wearer first heard over a live link gets the settings saved for it, as one
        // named in the site does (the window and `serve` alike: this is their one path).
        let wearers = self.feed.live_station().map_or(0, |st| st.wearers.len());
        if wearers != self.wearers_seen {
            self.wearers_seen = wearers;
            self.reapply_settings();
        }
        self.answer_falls();
        self.forward_bytes();
        self.follow_log_day();
        self.tracks.update();
        self.refresh_rooms(dt_s);
    }

    /// Puts the settings back and starts the corrected tracks anew when the replay shows
    /// another day (a replay holds one day at a time, as a live station does).
    fn follow_log_day(&mut self) {
        if let Feed::Log(l) = &self.feed
            && l.replay.loads() != self.log_loads
        {
            // The new day's model starts from the site's configuration: the caregiver's
            // settings go onto it again.
            self.reapply_settings();
            self.restart_tracks();
        }
    }

    /// Where a new day would start each wearer: the corrected track's last point once the
    /// tracks have caught up with the feed (while they lag or are being recomputed after new
    /// settings, their last point is not where the wearer is: none, and the dead-reckoned
    /// position is used).
    fn day_origins(&self) -> std::collections::BTreeMap<u16, crate::algo::track::Position> {
        if self.tracks.caught_up() {
            self.tracks.positions()
        } else {
            std::collections::BTreeMap::new()
        }
    }

    /// Waits until the corrected tracks have caught up with the day shown (they are computed
    /// on their own threads, as in the window), or failed.
    pub fn wait_for_tracks(&mut self) {
        while !self.tracks_caught_up() && !self.tracks.failed() {
            std::thread::sleep(Duration::from_millis(5));
        }
    }

    /// Takes in the corrected tracks computed since the last look; whether they have caught
    /// up with everything the feed delivered.
    pub fn tracks_caught_up(&mut self) -> bool {
        self.tracks.update();
        self.tracks.caught_up()
    }

    /// Applies new settings to a wearer and saves them; the word on it.
    pub fn apply_settings(&mut self, c: WearerConfig) -> String {
        let id = c.id;
        if let Some(st) = self.feed.station_mut()
            && let Some(w) = st.wearers.get_mut(&id)
        {
            w.set_config(c.clone());
            // New alert thresholds may make a silence due sooner than last reckoned.
            st.alerts.recheck();
        }
        self.tracks.config(c.clone());
        match self.settings.set(c) {
            Ok(()) => format!("Applied and saved to {}", self.settings.path.display()),
            Err(e) => format!("Applied, but not saved: {e}"),
        }
    }

    /// Uses this step threshold (g²) for a wearer: applies, saves and sends it; the word on
    /// it, or `None` for an unknown wearer.
    pub fn use_threshold(&mut self, id: u16, th: f64) -> Option<String> {
        let mut c = self.feed.station()?.wearers.get(&id)?.config.clone();
        c.threshold_g2 = th;
        self.apply_settings(c);
        Some(self.send_settings(id))
    }

    /// Turns a wearer's raw streaming on or off (sends its settings with the flag).
    pub fn stream(&mut self, id: u16, on: bool) -> String {
        if on {
            self.raw_on.insert(id);
        } else {
            self.raw_on.remove(&id);
        }
        self.send_settings(id)
    }

    /// Sends a wearer's settings to the unit; the word on it.
    pub fn send_settings(&mut self, id: u16) -> String {
        let config = self
            .feed
            .station()
            .and_then(|st| st.wearers.get(&id))
            .map(|w| w.config.to_config(self.raw_on.contains(&id)));
        let frame_id = self.next_frame_id;
        self.next_frame_id = self.next_frame_id.checked_add(1).unwrap_or(1);
        match config.map(|c| (c.check(), c)) {
            None => "no such wearer".to_owned(),
            Some((Err(e), _)) => format!("Not sent: {e}"),
            Some((Ok(()), c)) => match self.feed.send_config(id, frame_id, c) {
                Ok(()) => "Sent; waiting for the wearer's answer".to_owned(),
                Err(e) => format!("Not sent: {e}"),
            },
        }
    }
}
