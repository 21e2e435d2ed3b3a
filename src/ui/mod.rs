//! The monitoring-station GUI (eframe/egui). State lives in [`App`] and its [`Source`]; each
//! panel is a `*_ui` function that reads it and pushes [`Command`]s, applied once after
//! drawing in [`App::apply`].

mod map;
mod panels;
mod settings;
pub mod source;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Duration;

use crate::model::WearerConfig;
pub use source::{Source, SourceKind};

/// What persists between runs (eframe storage).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
#[allow(clippy::struct_excessive_bools)] // each is one of the caregiver's on/off choices
pub struct Persisted {
    /// The last source kind chosen.
    pub source: SourceKind,
    /// Serial port path typed or picked.
    pub port_path: String,
    /// Baud rate.
    pub baud: u32,
    /// The last log opened.
    pub log_path: String,
    /// The selected wearer.
    pub selected: Option<u16>,
    /// Minutes of track shown (0 = the whole day).
    pub track_minutes: u32,
    /// Draw the plain dead-reckoned track beside the corrected one.
    pub show_raw: bool,
    /// Keep the selected wearer in view.
    pub follow: bool,
    /// Activity bars for the whole day (else the last hour).
    pub activity_day: bool,
    /// Draw the true path, when a truth file sits beside the log.
    pub show_truth: bool,
}

impl Default for Persisted {
    fn default() -> Self {
        Self {
            source: SourceKind::Demo,
            port_path: String::new(),
            baud: 115_200,
            log_path: String::new(),
            selected: None,
            track_minutes: 60,
            show_raw: true,
            follow: false,
            activity_day: false,
            show_truth: true,
        }
    }
}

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
    /// One step of a replay (forward or back, in records or a minute).
    Step(bool),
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
    /// Acknowledge every alert not yet acknowledged.
    AcknowledgeAll,
    /// Show or hide the alert list.
    ToggleAlerts,
    /// Write the day report of the day shown.
    ExportReport,
    /// Back to the live picture.
    Live,
}

/// The settings being edited for a wearer, as text, validated on Apply.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SettingsForm {
    /// Which wearer.
    pub wearer: u16,
    /// Name.
    pub name: String,
    /// Stride, m.
    pub stride_m: String,
    /// Threshold, g².
    pub threshold_g2: String,
    /// Window, samples.
    pub window: String,
    /// Dual compass.
    pub dual: bool,
    /// Compensation A, degrees.
    pub comp_a_deg: String,
    /// Walking cut point.
    pub cut_walking: String,
    /// Running cut point.
    pub cut_running: String,
    /// Age, for the stride suggestion.
    pub age: String,
    /// Female, for the stride suggestion.
    pub female: bool,
    /// The last message (error or "saved to …").
    pub message: String,
    /// Calibration walk: the steps the wearer walked.
    pub walked_steps: String,
    /// A compass calibration file (what `compass-fit` printed, or its CSV input).
    pub calibration_file: String,
    /// The five-coefficient curve loaded from it.
    pub fitted: Option<crate::algo::heading::Deviation>,
}

impl SettingsForm {
    /// A form showing a wearer's settings.
    #[must_use]
    pub fn of(c: &WearerConfig) -> Self {
        Self {
            wearer: c.id,
            name: c.name.clone(),
            stride_m: format!("{:.3}", c.stride_m),
            threshold_g2: format!("{:.2}", c.threshold_g2),
            window: c.window.to_string(),
            dual: c.compass == crate::algo::heading::CompassMode::Dual,
            comp_a_deg: match c.compensation {
                crate::algo::heading::Compensation::PaperA(a) => format!("{a:.1}"),
                crate::algo::heading::Compensation::Fitted(_) => "fitted".into(),
            },
            cut_walking: c.cut_points.walking.to_string(),
            cut_running: c.cut_points.running.to_string(),
            age: String::new(),
            female: false,
            message: String::new(),
            walked_steps: String::new(),
            calibration_file: String::new(),
            fitted: match c.compensation {
                crate::algo::heading::Compensation::Fitted(d) => Some(d),
                crate::algo::heading::Compensation::PaperA(_) => None,
            },
        }
    }

    /// Validates the form into settings based on `base`; the error names the field.
    pub fn validate(&self, base: &WearerConfig) -> Result<WearerConfig, String> {
        let num = |s: &str, what: &str| -> Result<f64, String> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| format!("{what}: {s:?} is not a number"))
        };
        let mut c = base.clone();
        let name = self.name.trim();
        if name.is_empty() || name.len() > 60 {
            return Err("Name: 1 to 60 characters".into());
        }
        name.clone_into(&mut c.name);
        let stride = num(&self.stride_m, "Stride")?;
        if !(0.3..=1.5).contains(&stride) {
            return Err(format!("Stride: {stride} m is outside 0.30–1.50 m"));
        }
        c.stride_m = stride;
        let th = num(&self.threshold_g2, "Step threshold")?;
        if !(1.0..=4.0).contains(&th) {
            return Err(format!("Step threshold: {th} g² is outside 1.00–4.00 g²"));
        }
        c.threshold_g2 = th;
        let w = num(&self.window, "Window")?;
        if !(1.0..=50.0).contains(&w) || w.fract() != 0.0 {
            return Err(format!(
                "Window: {w} is not a whole number of samples in 1–50"
            ));
        }
        c.window = w as u8;
        c.compass = if self.dual {
            crate::algo::heading::CompassMode::Dual
        } else {
            crate::algo::heading::CompassMode::Single
        };
        if self.comp_a_deg.trim() == "fitted" {
            if let Some(d) = self.fitted {
                c.compensation = crate::algo::heading::Compensation::Fitted(d);
            }
        } else {
            let a = num(&self.comp_a_deg, "Compensation A")?;
            if !(-30.0..=30.0).contains(&a) {
                return Err(format!("Compensation A: {a}° is outside -30–30°"));
            }
            c.compensation = crate::algo::heading::Compensation::PaperA(a);
        }
        let walking = num(&self.cut_walking, "Walking cut point")?;
        let running = num(&self.cut_running, "Running cut point")?;
        let cuts = crate::algo::counts::CutPoints {
            walking: walking.clamp(0.0, 1e9) as u32,
            running: running.clamp(0.0, 1e9) as u32,
        };
        if !cuts.is_valid() || walking.fract() != 0.0 || running.fract() != 0.0 {
            return Err("Cut points: whole counts/min, walking above 0 and below running".into());
        }
        c.cut_points = cuts;
        Ok(c)
    }
}

/// The application.
pub struct App {
    /// Persisted state.
    pub persisted: Persisted,
    /// The source shown.
    pub source: Source,
    /// Wearer settings the user applied (kept across replay seeks and saved to disk).
    pub overrides: BTreeMap<u16, WearerConfig>,
    /// The settings form.
    pub form: Option<SettingsForm>,
    /// Commands pushed while drawing.
    pub commands: Vec<Command>,
    /// Where wearer settings are saved.
    pub settings_path: PathBuf,
    next_frame_id: u8,
    /// Text of the log-path field.
    pub log_field: String,
    /// Fit the map to the site on the next frame (at start, on a new source, on request).
    pub fit_map: bool,
    /// Wearers asked to stream raw samples.
    pub raw_on: std::collections::BTreeSet<u16>,
    /// The floor-plan texture loaded, by image path (or why it could not be).
    pub floor_texture: Option<(String, Result<egui::TextureHandle, String>)>,
    last_time: Option<f64>,
    /// Show the alert list.
    pub show_alerts: bool,
    /// The last word on alerts ("acknowledged, but not saved: …").
    pub alert_message: String,
    /// Send desktop notifications of new alerts (off in tests).
    pub notify: bool,
    /// Where a serial session's alerts are journaled.
    pub journal: Option<crate::record::journal::Journal>,
    /// Where day reports go.
    pub report_dir: PathBuf,
    /// The last word on the day report ("written to …").
    pub report_message: String,
    watch: AlertWatch,
    notifiers: Vec<std::process::Child>,
    /// The beacon-corrected positions of the source shown.
    pub fusion: crate::model::fusion::FusionCache,
}

/// What of a live source's alerts has been journaled and notified.
#[derive(Debug, Default)]
struct AlertWatch {
    /// Alerts seen so far (indices below are handled); `None` before the first look.
    raised: Option<usize>,
    /// Alerts whose clearing was handled.
    cleared: std::collections::BTreeSet<usize>,
}

/// The share of a frame the drift correction may take to catch up; a replay at thousands of
/// times real time sees the corrected track follow a few frames behind.
const FUSION_BUDGET: Duration = Duration::from_millis(8);

/// The scenario the demo runs.
pub const DEMO_SCENARIO: &str = include_str!("../../assets/scenarios/care-home-day.ron");
/// Where in its day the demo starts: 07:00, as the residents get up.
pub const DEMO_START_S: f64 = 7.0 * 3600.0;

/// Loads a floor-plan image (relative paths are looked up in `assets/` here, then beside the
/// program's sources) into a texture.
pub fn load_floor_plan(ctx: &egui::Context, image: &str) -> Result<egui::TextureHandle, String> {
    let path = crate::model::site::find_asset(image)
        .ok_or_else(|| format!("floor plan {image} not found"))?;
    let bytes = std::fs::read(&path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let img = image::load_from_memory(&bytes)
        .map_err(|e| format!("{}: {e}", path.display()))?
        .to_rgba8();
    let size = [img.width() as usize, img.height() as usize];
    let color = egui::ColorImage::from_rgba_unmultiplied(size, img.as_raw());
    Ok(ctx.load_texture(
        format!("floor plan {image}"),
        color,
        egui::TextureOptions::LINEAR,
    ))
}

/// The real site for a serial port: `site.ron` in the config folder (the format of a scenario
/// file; its site — beacons, floor plan, rotation — and wearers are used), or an empty station
/// that learns wearers and beacons as they speak. Returns a note when the file is unusable.
#[must_use]
pub fn site_station() -> (crate::model::Station, Option<String>) {
    site_station_from(&config_dir().join("site.ron"))
}

/// [`site_station`] from a given file.
#[must_use]
pub fn site_station_from(path: &std::path::Path) -> (crate::model::Station, Option<String>) {
    if !path.exists() {
        return (crate::model::Station::default(), None);
    }
    match crate::sim::scenario::Scenario::load(path) {
        Ok(s) => (crate::model::site::station_for(&s), None),
        Err(e) => (
            crate::model::Station::default(),
            Some(format!("Site not loaded: {e}")),
        ),
    }
}

/// The folder for the station's own files (`$XDG_CONFIG_HOME/pns-station`).
#[must_use]
pub fn config_dir() -> PathBuf {
    std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))
        .unwrap_or_else(|| PathBuf::from("."))
        .join("pns-station")
}

impl App {
    /// The app on a source, with persisted state.
    #[must_use]
    pub fn new(persisted: Persisted, source: Source, settings_path: PathBuf) -> Self {
        let overrides = load_overrides(&settings_path);
        let report_dir = settings_path
            .parent()
            .map_or_else(|| PathBuf::from("."), std::path::Path::to_path_buf)
            .join("reports");
        let log_field = persisted.log_path.clone();
        let mut app = Self {
            persisted,
            source,
            overrides,
            form: None,
            commands: Vec::new(),
            settings_path,
            next_frame_id: 1,
            log_field,
            fit_map: true,
            raw_on: std::collections::BTreeSet::new(),
            floor_texture: None,
            last_time: None,
            show_alerts: false,
            alert_message: String::new(),
            notify: false,
            journal: None,
            report_dir,
            report_message: String::new(),
            watch: AlertWatch::default(),
            notifiers: Vec::new(),
            fusion: crate::model::fusion::FusionCache::default(),
        };
        app.reapply_overrides();
        app
    }

    /// The built-in demo, `from_s` into its day.
    #[must_use]
    pub fn demo_source(from_s: f64) -> Source {
        match crate::sim::scenario::Scenario::from_ron(DEMO_SCENARIO, "care-home-day.ron") {
            Ok(s) => Source::Demo(Box::new(source::Demo::new(s, from_s))),
            Err(e) => Source::None(e.to_string()),
        }
    }

    fn reapply_overrides(&mut self) {
        let overrides = self.overrides.clone();
        if let Some(b) = self.source.back_mut() {
            for (id, c) in &overrides {
                if let Some(w) = b.replay.station_mut().wearers.get_mut(id)
                    && w.config != *c
                {
                    w.set_config(c.clone());
                }
            }
        }
        if let Some(st) = self.source.station_mut() {
            for (id, c) in overrides {
                if let Some(w) = st.wearers.get_mut(&id)
                    && w.config != c
                {
                    w.set_config(c);
                }
            }
        }
    }

    /// Advances live sources and the replay clock by `dt_s` real seconds.
    pub fn tick(&mut self, dt_s: f64) {
        match &mut self.source {
            Source::Demo(d) => {
                let t = d.time_s() + dt_s.clamp(0.0, 1.0);
                d.advance(t);
            }
            Source::Serial(s) => {
                s.drain(Duration::from_millis(10));
                // Silence is an alert even when nothing at all arrives.
                let now = std::time::SystemTime::now()
                    .duration_since(std::time::SystemTime::UNIX_EPOCH)
                    .map_or(0.0, |d| d.as_secs_f64());
                s.station.tick(now);
            }
            Source::Log(l) => l.tick(dt_s.clamp(0.0, 1.0)),
            Source::None(_) => {}
        }
        if let Some(b) = self.source.back_mut()
            && b.playback.playing
        {
            b.tick(dt_s.clamp(0.0, 1.0));
        }
    }

    /// Applies the commands pushed while drawing.
    pub fn apply(&mut self, wake: &(impl Fn() + Send + Clone + 'static)) {
        for c in std::mem::take(&mut self.commands) {
            match c {
                Command::Select(id) => {
                    self.persisted.selected = Some(id);
                    self.form = self
                        .source
                        .station()
                        .and_then(|st| st.wearers.get(&id))
                        .map(|w| SettingsForm::of(&w.config));
                }
                Command::OpenDemo => {
                    self.fit_map = true;
                    self.persisted.source = SourceKind::Demo;
                    self.source = Self::demo_source(DEMO_START_S);
                    self.new_source(None);
                }
                Command::ConnectSerial => {
                    self.fit_map = true;
                    self.persisted.source = SourceKind::Serial;
                    let mut cfg = crate::link::LinkConfig::new(self.persisted.port_path.trim());
                    cfg.baud = self.persisted.baud;
                    cfg.record_dir = Some(config_dir().join("logs"));
                    let wake = wake.clone();
                    let (station, note) = site_station();
                    if let (Some(note), Some(f)) = (note, &mut self.form) {
                        f.message = note;
                    }
                    self.source = match source::Serial::connect(cfg, station, wake) {
                        Ok(s) => Source::Serial(Box::new(s)),
                        Err(e) => Source::None(format!("cannot start the link: {e}")),
                    };
                    self.new_source(Some(config_dir().join("logs")));
                }
                Command::OpenLog(p) => {
                    self.fit_map = true;
                    self.persisted.source = SourceKind::Log;
                    self.persisted.log_path = p.display().to_string();
                    self.source = match source::Log::open(&p) {
                        Ok(l) => Source::Log(Box::new(l)),
                        Err(e) => Source::None(format!("{e:#}")),
                    };
                    self.new_source(None);
                }
                Command::TogglePlay => {
                    if let Source::Log(l) = &mut self.source {
                        l.playback.playing = !l.playback.playing;
                    } else if let Some(b) = self.source.back_mut() {
                        b.playback.playing = !b.playback.playing;
                    }
                }
                Command::LookBack(t) => self.look_back(t),
                Command::Live => {
                    if let Some((_, back)) = self.source.history_and_back() {
                        *back = None;
                    }
                }
                Command::Seek(t) => {
                    if let Source::Log(l) = &mut self.source {
                        l.seek(t);
                    }
                    self.reapply_overrides();
                }
                Command::Step(forward) => {
                    if let Source::Log(l) = &mut self.source {
                        let t = l.playback.t_s + if forward { 60.0 } else { -60.0 };
                        l.seek(t);
                    }
                    self.reapply_overrides();
                }
                Command::Faster(up) => {
                    if let Source::Log(l) = &mut self.source {
                        l.playback.faster(up);
                    }
                }
                Command::Speed(s) => {
                    if let Source::Log(l) = &mut self.source {
                        l.playback.speed = s.clamp(0.25, 10_000.0);
                    }
                }
                Command::Apply(c) => self.apply_settings(c),
                Command::Send(id) => self.send_settings(id),
                Command::Stream(id, on) => {
                    if on {
                        self.raw_on.insert(id);
                    } else {
                        self.raw_on.remove(&id);
                    }
                    self.send_settings(id);
                }
                Command::UseThreshold(id, th) => self.use_threshold(id, th),
                Command::Acknowledge(key) => self.acknowledge(key),
                Command::AcknowledgeAll => self.acknowledge_all(),
                Command::ToggleAlerts => self.show_alerts = !self.show_alerts,
                Command::ExportReport => self.export_report(),
            }
        }
    }

    fn export_report(&mut self) {
        let Some(st) = self.source.station() else {
            self.report_message = "No source to report on.".into();
            return;
        };
        let day = crate::report::day_of(self.source.now_unix_s());
        let report = crate::report::DayReport::of(st, day);
        self.report_message = match report.write(&self.report_dir) {
            Ok(files) => format!(
                "Day report {} written to {} ({} files)",
                report.date(),
                self.report_dir.display(),
                files.len()
            ),
            Err(e) => format!("Day report not written: {e}"),
        };
    }

    fn acknowledge_all(&mut self) {
        let keys: Vec<_> = self
            .source
            .live_station()
            .map(|st| {
                st.alerts
                    .unacknowledged()
                    .map(crate::model::alerts::Alert::key)
                    .collect()
            })
            .unwrap_or_default();
        for k in keys {
            self.acknowledge(k);
        }
    }

    fn look_back(&mut self, t: f64) {
        if let Some((history, back)) = self.source.history_and_back() {
            // A fresh snapshot when looking past the one held.
            let stale = back.as_ref().is_none_or(|b| t > b.replay.span_s().1);
            if stale && let Some(replay) = history.replay() {
                *back = Some(Box::new(source::Log {
                    playback: crate::replay::Playback::new(t),
                    replay,
                    path: "this session".into(),
                    acks: Vec::new(),
                    truth: None,
                }));
            }
            if let Some(b) = back {
                b.seek(t);
            }
        }
        self.reapply_overrides();
    }

    /// After the source changed: its alerts are new; a serial session journals them in `dir`.
    fn new_source(&mut self, journal_dir: Option<PathBuf>) {
        self.watch = AlertWatch::default();
        self.fusion = crate::model::fusion::FusionCache::default();
        self.journal = None;
        self.alert_message.clear();
        if let Some(dir) = journal_dir {
            match crate::record::journal::Journal::open_in(&dir) {
                Ok(j) => self.journal = Some(j),
                Err(e) => self.alert_message = format!("alerts will not be saved: {e}"),
            }
        }
        self.reapply_overrides();
    }

    fn acknowledge(&mut self, key: crate::model::alerts::AlertKey) {
        use crate::record::journal::{JournalEntry, JournalEvent};
        if let Source::Log(l) = &mut self.source {
            self.alert_message = l.acknowledge(key).err().unwrap_or_default();
            return;
        }
        let now = self.source.live_now_unix_s();
        let Some(st) = self.source.station_mut() else {
            return;
        };
        if !st.alerts.acknowledge(key, now) {
            return;
        }
        let entry = st
            .alerts
            .list
            .iter()
            .find(|a| a.key() == key)
            .map(|a| JournalEntry::of(a, JournalEvent::Acknowledged, now));
        if let (Some(j), Some(e)) = (&mut self.journal, entry)
            && let Err(err) = j.append(&e)
        {
            self.alert_message = format!("acknowledged, but not saved: {err}");
        }
    }

    /// Journals and notifies what a live source's alerts did since the last frame.
    fn watch_alerts(&mut self) {
        use crate::record::journal::{JournalEntry, JournalEvent};
        self.notifiers
            .retain_mut(|c| c.try_wait().is_ok_and(|done| done.is_none()));
        if matches!(self.source, Source::Log(_) | Source::None(_)) {
            return;
        }
        let Some(st) = self.source.live_station() else {
            return;
        };
        let list = &st.alerts.list;
        let first = self.watch.raised.is_none();
        let from = self.watch.raised.unwrap_or(0);
        let mut entries = Vec::new();
        let mut fresh = Vec::new();
        for a in list.iter().skip(from) {
            entries.push(JournalEntry::of(a, JournalEvent::Raised, a.raised_s));
            if !first {
                fresh.push(alert_text(st, a));
            }
        }
        for (i, a) in list.iter().enumerate() {
            if let Some(c) = a.cleared_s
                && self.watch.cleared.insert(i)
            {
                entries.push(JournalEntry::of(a, JournalEvent::Cleared, c));
            }
        }
        self.watch.raised = Some(list.len());
        if let Some(j) = &mut self.journal {
            for e in &entries {
                if let Err(err) = j.append(e) {
                    self.alert_message = format!("alerts not saved: {err}");
                    break;
                }
            }
        }
        if self.notify {
            for text in fresh {
                // Where the desktop offers notifications (notify-send, libnotify); else the
                // window's badge and flash are the alert.
                if let Ok(child) = std::process::Command::new("notify-send")
                    .args(["--app-name=pns-station", "pns-station alert", &text])
                    .stdin(std::process::Stdio::null())
                    .stdout(std::process::Stdio::null())
                    .stderr(std::process::Stdio::null())
                    .spawn()
                {
                    self.notifiers.push(child);
                }
            }
        }
    }

    fn use_threshold(&mut self, id: u16, th: f64) {
        let base = self
            .source
            .station()
            .and_then(|st| st.wearers.get(&id))
            .map(|w| w.config.clone());
        if let Some(mut c) = base {
            c.threshold_g2 = th;
            self.apply_settings(c);
            if let Some(f) = &mut self.form {
                f.threshold_g2 = format!("{th:.2}");
            }
            self.send_settings(id);
        }
    }

    fn apply_settings(&mut self, c: WearerConfig) {
        let id = c.id;
        self.overrides.insert(id, c.clone());
        if let Some(st) = self.source.station_mut()
            && let Some(w) = st.wearers.get_mut(&id)
        {
            w.set_config(c);
            // New alert thresholds may make a silence due sooner than last reckoned.
            st.alerts.recheck();
        }
        let msg = match save_overrides(&self.settings_path, &self.overrides) {
            Ok(()) => format!("Applied and saved to {}", self.settings_path.display()),
            Err(e) => format!("Applied, but not saved: {e}"),
        };
        if let Some(f) = &mut self.form {
            f.message = msg;
        }
    }

    fn send_settings(&mut self, id: u16) {
        let config = self
            .source
            .station()
            .and_then(|st| st.wearers.get(&id))
            .map(|w| w.config.to_config(self.raw_on.contains(&id)));
        let frame_id = self.next_frame_id;
        self.next_frame_id = self.next_frame_id.checked_add(1).unwrap_or(1);
        let msg = match config.map(|c| (c.check(), c)) {
            None => "no such wearer".to_owned(),
            Some((Err(e), _)) => format!("Not sent: {e}"),
            Some((Ok(()), c)) => match self.source.send_config(id, frame_id, c) {
                Ok(()) => "Sent; waiting for the wearer's answer".to_owned(),
                Err(e) => format!("Not sent: {e}"),
            },
        };
        if let Some(f) = &mut self.form {
            f.message = msg;
        }
    }

    /// Draws the whole window (and applies commands, and advances time).
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        let now = ui.input(|i| i.time);
        let dt = self.last_time.map_or(0.0, |t| now - t);
        self.last_time = Some(now);
        self.tick(dt);
        self.watch_alerts();
        if let Some(st) = self.source.station()
            && !self.fusion.sync_within(st, Some(FUSION_BUDGET))
        {
            // Catching up (a fast replay, a long jump): go on next frame.
            ui.ctx().request_repaint();
        }
        panels::keys(ui, self);
        egui::Panel::top("source").show(ui, |ui| panels::source_ui(ui, self));
        egui::Panel::bottom("activity")
            .resizable(true)
            .min_size(230.0)
            .default_size(280.0)
            .show(ui, |ui| panels::bottom_ui(ui, self));
        egui::Panel::left("wearers")
            .resizable(true)
            .default_size(330.0)
            .show(ui, |ui| panels::wearers_ui(ui, self));
        if self.show_alerts {
            egui::Panel::right("alerts")
                .resizable(true)
                .default_size(330.0)
                .show(ui, |ui| panels::alerts_ui(ui, self));
        }
        if self.form.is_some() {
            egui::Panel::right("settings")
                .resizable(true)
                .default_size(290.0)
                .show(ui, |ui| settings::settings_ui(ui, self));
        }
        egui::CentralPanel::default().show(ui, |ui| map::map_ui(ui, self));
        let ctx = ui.ctx().clone();
        let wake = move || ctx.request_repaint();
        self.apply(&wake);
        ui.ctx()
            .send_viewport_cmd(egui::ViewportCommand::Title(format!(
                "pns-station — {}",
                self.source.describe()
            )));
        ui.ctx().request_repaint_after(Duration::from_millis(100));
    }
}

/// An alert in one line, for lists and notifications: "Mrs Kim: inactive — no steps, …".
#[must_use]
pub fn alert_text(st: &crate::model::Station, a: &crate::model::alerts::Alert) -> String {
    format!(
        "{}: {} — {}",
        st.name_of(a.subject),
        a.kind.label(),
        a.detail
    )
}

fn load_overrides(path: &std::path::Path) -> BTreeMap<u16, WearerConfig> {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| ron::from_str::<Vec<WearerConfig>>(&t).ok())
        .map(|v| v.into_iter().map(|c| (c.id, c)).collect())
        .unwrap_or_default()
}

fn save_overrides(path: &std::path::Path, o: &BTreeMap<u16, WearerConfig>) -> std::io::Result<()> {
    let list: Vec<&WearerConfig> = o.values().collect();
    let text = ron::ser::to_string_pretty(&list, ron::ser::PrettyConfig::default())
        .map_err(std::io::Error::other)?;
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    crate::record::write_atomically(path, text.as_bytes())
}

/// The eframe wrapper: persistence through eframe storage.
pub struct EframeApp(pub App);

impl eframe::App for EframeApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.0.ui(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, eframe::APP_KEY, &self.0.persisted);
    }
}

/// How the GUI starts (from the command line).
#[derive(Clone, Debug, Default)]
pub struct Start {
    /// Open this log instead of the demo.
    pub log: Option<PathBuf>,
    /// With a log: seek to this time of its first day, s.
    pub at_s: Option<f64>,
    /// Select this wearer.
    pub select: Option<u16>,
}

/// The source a start asks for, or the persisted one, or the demo.
fn first_source(start: &Start, persisted: &mut Persisted) -> anyhow::Result<Source> {
    if let Some(p) = &start.log {
        let mut log = source::Log::open(p).map_err(|e| anyhow::anyhow!("{e:#}"))?;
        if let Some(at) = start.at_s {
            let day = (log.replay.span_s().0 / 86_400.0).floor() * 86_400.0;
            log.seek(day + at);
        }
        persisted.source = SourceKind::Log;
        persisted.log_path = p.display().to_string();
        return Ok(Source::Log(Box::new(log)));
    }
    Ok(match persisted.source {
        SourceKind::Log if !persisted.log_path.is_empty() => {
            match source::Log::open(std::path::Path::new(&persisted.log_path)) {
                Ok(l) => Source::Log(Box::new(l)),
                Err(_) => App::demo_source(DEMO_START_S),
            }
        }
        // A serial port is never opened unasked: start on the demo.
        _ => App::demo_source(DEMO_START_S),
    })
}

/// Opens the GUI window (blocks until it is closed).
pub fn run(start: Start) -> anyhow::Result<()> {
    if let Some(p) = &start.log {
        // Fail on the command line, before any window, if the log cannot be read.
        crate::replay::read_maybe_gz(p)
            .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", p.display()))?;
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1400.0, 880.0])
            .with_min_inner_size([900.0, 600.0])
            .with_title("pns-station"),
        ..eframe::NativeOptions::default()
    };
    eframe::run_native(
        "pns-station",
        options,
        Box::new(move |cc| {
            let mut persisted: Persisted = cc
                .storage
                .and_then(|s| eframe::get_value(s, eframe::APP_KEY))
                .unwrap_or_default();
            let source = first_source(&start, &mut persisted)
                .unwrap_or_else(|e| Source::None(e.to_string()));
            let mut app = App::new(persisted, source, config_dir().join("wearers.ron"));
            app.notify = true;
            if let Some(home) = std::env::var_os("HOME") {
                app.report_dir = PathBuf::from(home).join("pns-station-reports");
            }
            if matches!(app.source, Source::Serial(_)) {
                app.new_source(Some(config_dir().join("logs")));
            }
            if let Some(id) = start.select {
                app.commands.push(Command::Select(id));
            }
            Ok(Box::new(EframeApp(app)))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the window: {e}"))
}
