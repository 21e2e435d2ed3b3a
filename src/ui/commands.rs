//! What the user asks for while the window is drawn, and how it is applied once after.

use std::path::PathBuf;

use super::{App, Core, Feed, Session, SettingsForm, SourceKind};
use crate::model::WearerConfig;
use crate::protocol::xbee::ApiMode;

/// Something the user asked for, applied after drawing.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Select a wearer.
    Select(u16),
    /// Switch to the built-in simulation.
    OpenDemo,
    /// Connect to the serial port in the settings.
    ConnectSerial,
    /// Open a log.
    OpenLog(PathBuf),
    /// Play or pause a replay.
    TogglePlay,
    /// Seek a replay to a time (Unix s).
    Seek(f64),
    /// A minute forward (`true`) or back in a replay.
    StepMinute(bool),
    /// Replay speed up or down.
    Faster(bool),
    /// Set the replay speed.
    Speed(f64),
    /// New settings for a wearer (validated already): recompute the track.
    Apply(WearerConfig),
    /// Send a wearer's settings to the unit.
    Send(u16),
    /// Turn a wearer's raw streaming on or off (sends its settings with the flag).
    Stream(u16, bool),
    /// Use this step threshold (g²) for a wearer: apply, save and send.
    UseThreshold(u16, f64),
    /// Look back to this time (Unix s) while a live source keeps running.
    LookBack(f64),
    /// Acknowledge an alert.
    Acknowledge(crate::model::alerts::AlertKey),
    /// Acknowledge a fall alert as the session's acknowledger, saying what it was.
    AcknowledgeFall(
        crate::model::alerts::AlertKey,
        crate::model::alerts::FallCause,
    ),
    /// Who acknowledges falls at this screen.
    Acknowledger(String),
    /// Acknowledge every alert not yet acknowledged (but falls, each acknowledged alone).
    AcknowledgeAll,
    /// Show or hide the alert list.
    ToggleAlerts,
    /// Open the *Export day report* dialog.
    ShowExport,
    /// Open the *Trends* window.
    ShowTrends,
    /// Build the days the logs hold and the folder of days lacks (on a thread).
    BuildDays,
    /// Show the day starting at this local midnight (Unix s) as a replay.
    OpenDay(f64),
    /// Open the site editor.
    EditSite,
    /// Write the day report of the day shown into this folder.
    ExportReport(PathBuf),
    /// Open the *Shift handover* window (on the shift being handed over).
    ShowHandover,
    /// Work out the handover of this shift in the window.
    WorkOutHandover(crate::handover::Shift),
    /// Save the handover shown as HTML into this folder.
    SaveHandover(PathBuf),
    /// Open this folder in the desktop's file manager.
    OpenFolder(PathBuf),
    /// Load a compass calibration file into the settings form.
    LoadCalibration(String),
    /// List the serial ports again.
    RefreshPorts,
    /// Back to the live picture.
    Live,
    /// The demo's pace, simulated seconds per real second.
    DemoSpeed(f64),
    /// Stop watching the serial port (the demo is shown).
    Disconnect,
    /// The answer to "stop watching the port live?": yes switches to the source asked for.
    ConfirmSwitch(bool),
    /// Show or hide the station node panel.
    ToggleNode,
    /// Ask the station node for its settings.
    QueryNode,
    /// Send a confirmed fix to the station node (settings, then `WR`).
    FixNode(Vec<([u8; 2], Vec<u8>)>),
    /// Look for the node's baud and API mode.
    ProbeNode,
    /// Switch a transparent node at this baud to API mode 2 (confirmed).
    SwitchNodeToApi(u32),
    /// Connect again at this baud and API mode.
    UseLink(u32, ApiMode),
    /// Open the broker view (every station under the broker of the settings).
    WatchBroker,
    /// Close the broker view.
    CloseBroker,
    /// Acknowledge an alert of a station under the broker: its site and key.
    AcknowledgeRemote(
        String,
        serde_json::Value,
        Option<crate::model::alerts::FallCause>,
    ),
}

impl App {
    /// Applies the commands pushed while drawing.
    pub fn apply(&mut self, core: &mut Core, wake: &(impl Fn() + Send + Clone + 'static)) {
        let generation = core.session.generation;
        // Commands may push more (a link setting connects again): all are applied.
        while !self.commands.is_empty() {
            for c in std::mem::take(&mut self.commands) {
                self.apply_one(c, core, wake);
            }
        }
        let fresh = core.session.generation != generation;
        if fresh {
            self.view.fit_map = true;
            self.view.find_message.clear();
            self.view.find_found = None;
            self.remember_source(&core.session);
        }
        // A new replay plays at the speed last chosen; a speed chosen is remembered.
        if let Feed::Log(l) = &mut core.session.feed {
            if fresh {
                l.playback.speed = self.view.persisted.replay_speed();
            } else {
                self.view.persisted.replay_speed = l.playback.speed;
            }
        }
        // What this window saved is no news to its own form.
        self.settings_seen = core.session.settings.version;
    }

    fn apply_one(
        &mut self,
        c: Command,
        core: &mut Core,
        wake: &(impl Fn() + Send + Clone + 'static),
    ) {
        // The link wakes the core, which keeps watch; the window follows it.
        let link_wake = core.waker().as_fn();
        let s = &mut core.session;
        match c {
            Command::Select(id) => {
                self.view.persisted.selected = Some(id);
                self.view.form = s
                    .feed
                    .station()
                    .and_then(|st| st.wearers.get(&id))
                    .map(|w| SettingsForm::of(&w.config));
                self.form_generation = s.generation;
            }
            Command::OpenDemo => s.open_demo(),
            Command::ConnectSerial => {
                if let Some(note) = s.connect_serial(
                    &self.view.persisted.port_path,
                    self.view.persisted.baud,
                    ApiMode::from_ap(self.view.persisted.api_mode).unwrap_or_default(),
                    link_wake,
                ) {
                    self.say(note);
                }
            }
            Command::OpenLog(p) => s.open_log(&p),
            Command::TogglePlay => s.toggle_play(),
            Command::LookBack(t) => s.look_back(t),
            Command::Live => s.live(),
            Command::Seek(t) => s.seek(t),
            Command::StepMinute(forward) => s.step_minute(forward),
            Command::Faster(up) => s.faster(up),
            Command::Speed(v) => s.set_speed(v),
            Command::DemoSpeed(v) => {
                if let Feed::Demo(d) = &mut s.feed {
                    d.speed = v;
                }
            }
            c @ (Command::Apply(_)
            | Command::Send(_)
            | Command::Stream(..)
            | Command::UseThreshold(..)) => self.apply_wearer(c, s),
            Command::LoadCalibration(file) => self.load_calibration(&file),
            Command::RefreshPorts => self.ports_listed_at = None,
            Command::Acknowledge(key) => s.acknowledge(key),
            Command::AcknowledgeFall(key, cause) => {
                let by = s.acknowledger.clone();
                s.acknowledge_fall(key, &by, cause);
            }
            Command::Acknowledger(who) => s.acknowledger = who,
            Command::AcknowledgeAll => s.acknowledge_all(),
            Command::ToggleAlerts => self.view.show_alerts = !self.view.show_alerts,
            Command::ToggleNode => self.view.show_node = !self.view.show_node,
            Command::ProbeNode => s.node_message = s.probe_node(),
            Command::SwitchNodeToApi(baud) => s.node_message = s.switch_node_to_api(baud),
            Command::UseLink(baud, mode) => {
                self.view.persisted.baud = baud;
                self.view.persisted.api_mode = mode.ap();
                self.commands.push(Command::ConnectSerial);
            }
            Command::QueryNode => s.node_message = s.query_node(),
            Command::FixNode(commands) => s.node_message = s.fix_node(&commands),
            c @ (Command::ShowExport | Command::ExportReport(_) | Command::OpenFolder(_)) => {
                self.apply_export(c, s);
            }
            c
            @ (Command::ShowHandover | Command::WorkOutHandover(_) | Command::SaveHandover(_)) => {
                self.apply_handover(c, s);
            }
            Command::EditSite => self.open_editor(s),
            c @ (Command::ShowTrends | Command::BuildDays | Command::OpenDay(_)) => {
                let busy = core.daily.building();
                self.apply_trends(&c, &mut core.session, busy);
            }
            c @ (Command::WatchBroker | Command::CloseBroker | Command::AcknowledgeRemote(..)) => {
                self.apply_broker(c, &mut core.viewing, s, wake);
            }
            Command::Disconnect => s.disconnect(),
            Command::ConfirmSwitch(yes) => s.confirm_switch(yes),
        }
    }

    /// A wearer's settings: applied, sent, streamed; the word on it in the form.
    fn apply_wearer(&mut self, c: Command, s: &mut Session) {
        let msg = match c {
            Command::Apply(c) => s.apply_settings(c),
            Command::Send(id) => s.send_settings(id),
            Command::Stream(id, on) => s.stream(id, on),
            Command::UseThreshold(id, th) => {
                let Some(msg) = s.use_threshold(id, th) else {
                    return;
                };
                if let Some(f) = &mut self.view.form {
                    f.threshold_g2 = format!("{th:.2}");
                }
                msg
            }
            _ => return,
        };
        self.say(msg);
    }

    /// The *Export day report* dialog's commands.
    fn apply_export(&mut self, c: Command, session: &mut Session) {
        match c {
            Command::ShowExport => {
                self.view.export = Some(super::export::ExportDialog {
                    folder: session.report_dir.display().to_string(),
                    ..Default::default()
                });
                session.report_message.clear();
            }
            Command::ExportReport(dir) => {
                let (written, job) = session.export_report(&dir);
                // The handover beside it on a thread of its own: the watch does not wait.
                let pending = job.and_then(|job| {
                    let dir = dir.clone();
                    std::thread::Builder::new()
                        .name("pns-handover-export".into())
                        .spawn(move || job.write(&dir))
                        .ok()
                });
                if !written.is_empty() {
                    self.view.persisted.report_dir = dir.display().to_string();
                }
                if let Some(d) = &mut self.view.export {
                    d.written = written;
                }
                self.view.export_handover = pending;
            }
            Command::OpenFolder(dir) => match super::export::open_folder(&dir) {
                Ok(child) => self.children.push(child),
                Err(why) => {
                    if let Some(d) = &mut self.view.export {
                        d.open_message = why;
                    }
                }
            },
            _ => {}
        }
    }

    /// What is remembered for the next start is the source shown (a refused switch, or one
    /// still waiting for a yes, changes nothing).
    fn remember_source(&mut self, session: &Session) {
        let p = &mut self.view.persisted;
        match &session.feed {
            Feed::Demo(_) => p.source = SourceKind::Demo,
            Feed::Serial(_) => p.source = SourceKind::Serial,
            Feed::Log(l) => {
                p.source = SourceKind::Log;
                p.log_path = l.path.display().to_string();
                p.log_at_s = Some(l.playback.t_s);
            }
            Feed::None(_) => {}
        }
    }
}
