//! Choosing what is watched: the demo, a serial port or a log; a live port is not given up
//! by a slip (the user is asked), and a source that cannot be opened leaves the shown one.

use std::path::PathBuf;

use super::{AlertWatch, DEMO_START_S, Feed, Log, Pending, Serial, Session};
use crate::protocol::xbee::ApiMode;
use crate::record::journal::Journal;

impl Session {
    /// Watches a new feed: its alerts are new; a serial session journals them in `dir`.
    pub fn set_feed(&mut self, feed: Feed, journal_dir: Option<PathBuf>) {
        self.feed = feed;
        self.generation += 1;
        // What was said of, or asked about, the source before is past.
        self.source_message.clear();
        self.pending = None;
        self.node_message.clear();
        self.watch = AlertWatch::default();
        self.journal = None;
        self.alert_message.clear();
        self.alert_note.clear();
        if let Some(dir) = journal_dir {
            match Journal::open_in(&dir) {
                Ok(j) => self.journal = Some(j),
                Err(e) => self.alert_message = format!("alerts will not be saved: {e}"),
            }
        }
        self.reapply_settings();
        self.restart_tracks();
    }

    /// Switches to the built-in simulation (asking first when a port is watched live).
    pub fn open_demo(&mut self) {
        self.switch_to(Self::demo_feed(DEMO_START_S), "the demo".into());
    }

    /// Stops watching the serial port: the demo is shown.
    pub fn disconnect(&mut self) {
        self.pending = None;
        self.set_feed(Self::demo_feed(DEMO_START_S), None);
    }

    /// Shows `feed`, or, when a serial port is watched live, keeps it waiting for a yes:
    /// a caregiver does not stop live monitoring by a slip.
    fn switch_to(&mut self, feed: Feed, what: String) {
        self.source_message.clear();
        // A port that never opened is not live monitoring: nothing to stop.
        if matches!(&self.feed, Feed::Serial(s) if s.connected_at.is_some()) {
            self.pending = Some(Pending { feed, what });
        } else {
            self.pending = None;
            self.set_feed(feed, None);
        }
    }

    /// The answer to the question of [`Self::pending`]: yes shows the source asked for
    /// (the port is closed), no keeps the live one.
    pub fn confirm_switch(&mut self, yes: bool) {
        if let Some(p) = self.pending.take()
            && yes
        {
            self.set_feed(p.feed, None);
        }
    }

    /// Connects to a serial port (in the background) at `baud`, reading API mode `mode`, with the site of `site.ron` in the
    /// config folder. Returns a note when that site could not be used.
    pub fn connect_serial(
        &mut self,
        port: &str,
        baud: u32,
        mode: ApiMode,
        wake: impl Fn() + Send + 'static,
    ) -> Option<String> {
        // A mistyped name does not replace what is shown (a replay, the demo) with nothing:
        // said, and the source shown stays. A station started on its port waits for it.
        let path = port.trim();
        if !self.keep_trying
            && !std::path::Path::new(path).exists()
            && !matches!(&self.feed, Feed::Serial(s) if s.path == path)
        {
            self.source_message = format!(
                "Not connected: {path} does not exist (check the name, and that the adapter is \
                 plugged in). Still showing: {}",
                self.feed.describe()
            );
            return None;
        }
        let mut cfg = crate::link::LinkConfig::new(port.trim());
        cfg.baud = baud;
        cfg.mode = mode;
        // A port open earlier in this session (a Reconnect while it is briefly away), or the
        // one a station PC was started on, is tried for ever.
        let known = matches!(&self.feed, Feed::Serial(s)
            if s.path == port.trim() && s.connected_at.is_some());
        if self.keep_trying || known {
            cfg.tries_until_opened = None;
        }
        self.connect_link(cfg, wake)
    }

    /// Connects with a link configured in full (its logs go to [`Self::logs_dir`]); what
    /// [`Self::connect_serial`] does once the port is found, for a soak or a test that sets
    /// the link's clock or its log files.
    pub fn connect_link(
        &mut self,
        mut cfg: crate::link::LinkConfig,
        wake: impl Fn() + Send + 'static,
    ) -> Option<String> {
        let logs = self.logs_dir.clone();
        cfg.record_dir = Some(logs.clone());
        let (station, note) = crate::config::site_station_from(&self.site_path);
        // A live port's day goes on over a new port path, baud or mode (the receiver moved
        // to another USB socket), unless the site changed since it was connected.
        let site_now = super::SiteStamp(
            std::fs::metadata(&self.site_path)
                .and_then(|m| m.modified())
                .ok(),
        );
        if note.is_none()
            && self.site_of_serial == Some(site_now)
            && let Feed::Serial(s) = &mut self.feed
            && s.connected_at.is_some()
        {
            self.pending = None;
            let mode_was = s.mode;
            return match s.relink(cfg, wake) {
                Ok(()) => {
                    // The corrected tracks decode the bytes anew in the new mode.
                    if s.mode != mode_was {
                        self.restart_tracks();
                    }
                    None
                }
                Err(e) => {
                    self.source_message = format!("Not connected: cannot start the link: {e}");
                    None
                }
            };
        }
        self.site_of_serial = note.is_none().then_some(site_now);
        let station = if note.is_some() {
            self.last_site.clone().unwrap_or(station)
        } else {
            self.last_site = Some(station.clone());
            station
        };
        let feed = match Serial::connect(cfg, station, wake) {
            Ok(s) => Feed::Serial(Box::new(s)),
            Err(e) => Feed::None(format!("cannot start the link: {e}")),
        };
        self.set_feed(feed, Some(logs));
        if let Some(n) = &note {
            eprintln!("pns-station: {n}");
        }
        self.site_problem.clone_from(&note);
        note
    }

    /// Reads the site file when it is new or changed: its problem, if any, is shown at once
    /// (a serial station uses the site from its next Connect).
    pub(super) fn check_site(&mut self) {
        let seen = std::fs::metadata(&self.site_path)
            .and_then(|m| m.modified())
            .ok();
        if seen == self.site_seen {
            return;
        }
        self.site_seen = seen;
        if seen.is_none() {
            self.site_problem = None;
            return;
        }
        let (station, note) = crate::config::site_station_from(&self.site_path);
        if note.is_none() {
            self.last_site = Some(station);
        } else if let Some(n) = &note {
            eprintln!("pns-station: {n}");
        }
        let connected = matches!(self.feed, Feed::Serial(_));
        self.site_problem = match note {
            Some(n) => Some(n),
            None if connected && self.last_site.is_some() => Some(format!(
                "{} changed: it is used from the next Connect",
                self.site_path.display()
            )),
            None => None,
        };
    }

    /// Opens a log to replay (asking first when a port is watched live). One that cannot
    /// be read is named in [`Self::source_message`], and the source shown stays.
    pub fn open_log(&mut self, path: &std::path::Path) {
        match Log::open(path) {
            Ok(mut l) => {
                l.journal_in(&self.replays_dir);
                let name = path.file_name().map_or_else(
                    || path.display().to_string(),
                    |n| n.to_string_lossy().into(),
                );
                self.switch_to(Feed::Log(Box::new(l)), format!("the log {name}"));
            }
            Err(e) => {
                self.source_message =
                    format!("Not opened: {e:#}. Still showing: {}", self.feed.describe());
            }
        }
    }
}
