//! The monitoring-station GUI (eframe/egui). What is watched is a [`Session`] (`app`); the
//! window adds a [`View`]. Each panel is a `*_ui` function that reads the session, changes
//! only the view, and pushes [`Command`]s, applied once after drawing in [`App::apply`].

mod bar;
mod broker;
mod commands;
pub mod editor;
mod editor_bar;
mod editor_coverage;
mod editor_lists;
mod editor_map;
mod editor_survey;
mod export;
mod handover;
pub mod help;
mod layout;
mod map;
mod map_header;
pub mod map_labels;
mod node;
mod panels;
mod settings;
mod source;
mod trends;
mod trends_chart;

pub use commands::Command;
pub use layout::WIDE_PT;
pub use panels::battery_level;
pub use settings::SettingsForm;

use std::path::PathBuf;
use std::time::Duration;

pub use crate::app::{DEMO_SCENARIO, DEMO_START_S, Feed, Session, alert_text};
pub use crate::station::{Core, Shared};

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
    /// The station node's API mode (1 or 2).
    pub api_mode: u8,
    /// The last log opened.
    pub log_path: String,
    /// Where its replay was left, Unix s (a second start opens it there).
    pub log_at_s: Option<f64>,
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
    /// The folder day reports were last exported into (empty: the default).
    pub report_dir: String,
    /// The replay speed last chosen, log seconds per real second.
    pub replay_speed: f64,
    /// The MQTT broker's URL (`docs/mqtt.md`).
    pub broker_url: String,
    /// Publish this station to the broker (a serial port's).
    pub publish: bool,
    /// Publish the built-in demo too, as `demo-…` (never unless asked for the demo itself).
    pub publish_demo: bool,
    /// Publish the serial bytes too.
    pub publish_raw: bool,
    /// Publish Home Assistant discovery messages too.
    pub publish_home_assistant: bool,
    /// Use the broker though it has no login, or is plain text over a network.
    pub insecure_broker: bool,
    /// The name this window acknowledges broker alerts as (empty: the broker user's).
    pub caregiver: String,
    /// The site last chosen in the broker view: always followed, whatever the sites cap.
    pub broker_site: Option<String>,
}

impl Persisted {
    /// The remembered replay speed, if it is one offered (else 1×).
    #[must_use]
    pub fn replay_speed(&self) -> f64 {
        crate::replay::Playback::SPEEDS
            .into_iter()
            .find(|s| (s - self.replay_speed).abs() < 1e-9)
            .unwrap_or(1.0)
    }
}

impl Default for Persisted {
    fn default() -> Self {
        Self {
            source: SourceKind::Demo,
            port_path: String::new(),
            baud: 115_200,
            api_mode: 2,
            log_path: String::new(),
            log_at_s: None,
            selected: None,
            track_minutes: 60,
            show_raw: true,
            follow: false,
            activity_day: false,
            show_truth: true,
            report_dir: String::new(),
            replay_speed: 1.0,
            broker_url: String::new(),
            publish: false,
            publish_demo: false,
            publish_raw: false,
            publish_home_assistant: false,
            insecure_broker: false,
            caregiver: String::new(),
            broker_site: None,
        }
    }
}

/// What the window shows beside the session: choices, fields being typed, textures. The
/// panels draw a [`Session`] and change only this; what they ask of the session they push
/// as [`Command`]s, applied once after drawing.
#[allow(clippy::struct_excessive_bools)] // each is one of the window's on/off states
pub struct View {
    /// Persisted state.
    pub persisted: Persisted,
    /// The settings form.
    pub form: Option<SettingsForm>,
    /// Text of the log-path field.
    pub log_field: String,
    /// Fit the map to the site on the next frame (at start, on a new source, on request).
    pub fit_map: bool,
    /// The floor-plan texture loaded, by image path (or why it could not be).
    pub floor_texture: Option<(String, Result<egui::TextureHandle, String>)>,
    /// Show the alert list.
    pub show_alerts: bool,
    /// Show the station node panel.
    pub show_node: bool,
    /// The station node fix waiting for the user's yes.
    pub node_confirm: Option<usize>,
    /// The serial ports offered (refreshed on a timer and on request, never each frame).
    pub ports: Vec<String>,
    /// The *Export day report* dialog, when open.
    pub export: Option<export::ExportDialog>,
    /// The handover written beside an exported day report, on its thread: the file written.
    pub export_handover: Option<std::thread::JoinHandle<Result<Option<PathBuf>, String>>>,
    /// The *Trends* window, when open.
    pub trends: Option<trends::TrendsView>,
    /// The *Shift handover* window, when open.
    pub handover: Option<handover::HandoverWindow>,
    /// What the map showed last, m: west, south, east, north.
    pub map_bounds: Option<[f64; 4]>,
    /// Where the map was drawn last, points.
    pub map_rect: Option<egui::Rect>,
    /// The labels the map placed last (names of residents, beacons, rooms), points.
    pub map_labels: map_labels::Drawn,
    /// The "Where is" field.
    pub find_field: String,
    /// What "Where is" says (the wearer found, where they are now; or that nobody was).
    pub find_message: String,
    /// The wearer "Where is" found, followed as time goes on.
    pub find_found: Option<u16>,
    /// Centre the map on this wearer on the next frame.
    pub center_on: Option<u16>,
    /// The side panel in front when they take turns (a narrow window).
    pub side_tab: Option<layout::Side>,
    /// The side panels open last frame (one opened since comes to the front).
    pub sides_before: Vec<layout::Side>,
    /// How many alerts of the live source waited last frame (none yet seen: `None`): one
    /// more opens the alert list in front.
    pub waiting_before: Option<usize>,
    /// A viewer only (`pns-station watch URL`): this window publishes nothing.
    pub viewer_only: bool,
    /// The replay bar's *Go to* field ("12:30"), and why its last entry was not a time.
    pub goto: (String, String),
    /// The help window is open (F1, *Help*), at this page.
    pub help: (bool, help::Page),
    /// The window's title as last sent.
    pub title: String,
}

/// The application: a view of the station core ([`crate::station`]), which keeps watch on
/// its own thread, and the [`View`] the window adds. Drawing locks the core for the frame,
/// reads it, and applies what the user asked for; it never advances it.
pub struct App {
    /// The watch: the session, the broker publisher, the notifications.
    pub core: Shared,
    /// The core's own thread (none in tests and benchmarks, which step it themselves with
    /// [`Self::step_core`]).
    running: Option<crate::station::Running>,
    /// What the window adds.
    pub view: View,
    /// Commands pushed while drawing.
    pub commands: Vec<Command>,
    last_time: Option<f64>,
    /// Programs the window started (a file manager): reaped as they end.
    children: Vec<std::process::Child>,
    ports_listed_at: Option<f64>,
    /// The settings' version the form was filled from.
    settings_seen: u64,
    /// The system's fonts are installed in the context.
    fonts_installed: bool,
    /// The session's feed the settings form was filled from ([`Session::generation`]).
    form_generation: u64,
    /// The site editor, while it is open.
    pub editor: Option<editor::Editor>,
    /// The broker: publishing this station, and the view of every station under it.
    pub broker: broker::Broker,
}

/// Loads a floor-plan image (relative paths are looked up in `assets/` here, then beside the
/// program's sources) into a texture.
pub fn load_floor_plan(ctx: &egui::Context, image: &str) -> Result<egui::TextureHandle, String> {
    let path =
        crate::site::find_asset(image).ok_or_else(|| format!("floor plan {image} not found"))?;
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

/// Gives egui the system's fonts for the scripts its own lack ([`crate::fonts`]), after its
/// own, for proportional and monospace text alike.
pub fn install_fonts(ctx: &egui::Context) {
    let mut defs = egui::FontDefinitions::default();
    for f in crate::fonts::fallbacks() {
        let name = format!("{} ({})", f.family, f.index);
        let blob: egui::epaint::text::Blob = f.data.clone();
        defs.font_data.insert(
            name.clone(),
            std::sync::Arc::new(egui::FontData::from_blob(blob, f.index)),
        );
        for family in [egui::FontFamily::Proportional, egui::FontFamily::Monospace] {
            defs.families.entry(family).or_default().push(name.clone());
        }
    }
    ctx.set_fonts(defs);
}

/// How often the serial-port list is refreshed while the source bar is shown, s.
const PORTS_EVERY_S: f64 = 3.0;

impl App {
    /// The app on a source, with persisted state; wearer settings from `settings_path`.
    #[must_use]
    pub fn new(persisted: Persisted, feed: Feed, settings_path: PathBuf) -> Self {
        let log_field = persisted.log_path.clone();
        let mut feed = feed;
        if let Feed::Log(l) = &mut feed {
            l.playback.speed = persisted.replay_speed();
        }
        Self {
            core: Shared::new(Core::new(Session::new(feed, settings_path))),
            running: None,
            view: View {
                persisted,
                form: None,
                log_field,
                fit_map: true,
                floor_texture: None,
                show_alerts: false,
                show_node: false,
                node_confirm: None,
                ports: Vec::new(),
                export: None,
                export_handover: None,
                trends: None,
                handover: None,
                map_bounds: None,
                map_rect: None,
                map_labels: map_labels::Drawn::default(),
                find_field: String::new(),
                find_message: String::new(),
                find_found: None,
                waiting_before: None,
                goto: (String::new(), String::new()),
                help: (false, help::Page::default()),
                title: String::new(),
                center_on: None,
                side_tab: None,
                sides_before: Vec::new(),
                viewer_only: false,
            },
            commands: Vec::new(),
            last_time: None,
            children: Vec::new(),
            ports_listed_at: None,
            settings_seen: 0,
            fonts_installed: false,
            form_generation: 0,
            editor: None,
            broker: broker::Broker::default(),
        }
    }

    /// Notes where the replay shown is, for the next start (saved with the other choices).
    pub fn remember_playhead(&mut self) {
        let at = match &self.session().feed {
            Feed::Log(l) => Some(l.playback.t_s),
            _ => None,
        };
        if let Some(t) = at {
            self.view.persisted.log_at_s = Some(t);
        }
    }

    /// The session, locked (the core's thread waits meanwhile: let go soon, and never hold
    /// it across a frame).
    #[must_use]
    pub fn session(&self) -> SessionGuard<'_> {
        SessionGuard(self.core.lock())
    }

    /// Starts the core's own thread: from then on it keeps watch whether or not a frame is
    /// drawn, and `after_step` (a repaint request) is called after each of its steps.
    ///
    /// # Errors
    /// When the system will not start a thread.
    pub fn start_core(&mut self, after_step: impl Fn() + Send + 'static) -> std::io::Result<()> {
        if self.running.is_none() {
            self.running = Some(crate::station::Running::spawn(
                self.core.clone(),
                move |_| after_step(),
            )?);
        }
        Ok(())
    }

    /// Steps the core by the time the window's input says passed since the last call, when
    /// it has no thread of its own (tests and benchmarks drive it so, frame by frame, for
    /// repeatable runs). With its thread running this does nothing.
    pub fn step_core(&mut self, ui: &egui::Ui) {
        let now = ui.input(|i| i.time);
        let dt = self.last_time.map_or(0.0, |t| now - t);
        self.last_time = Some(now);
        if self.running.is_none() {
            self.core.lock().step(dt);
        }
    }

    /// Says `msg` in the settings form, when one is open.
    fn say(&mut self, msg: String) {
        if let Some(f) = &mut self.view.form {
            f.message = msg;
        }
    }

    /// Loads a compass calibration into the settings form (Apply then uses it).
    fn load_calibration(&mut self, file: &str) {
        let Some(form) = &mut self.view.form else {
            return;
        };
        match crate::config::calibration::calibration(std::path::Path::new(file.trim())) {
            Ok(d) => {
                form.fitted = Some(d);
                form.comp_a_deg = "fitted".into();
                form.message = "Calibration loaded: Apply to use it.".into();
            }
            Err(e) => form.message = format!("Calibration not loaded: {e:#}"),
        }
    }

    /// Loads the floor plan of the site shown into a texture, once per image.
    fn load_floor_plan(&mut self, ctx: &egui::Context, session: &Session) {
        let Some(image) = session
            .feed
            .station()
            .and_then(|st| st.floor_plan.as_ref())
            .map(|p| &p.image)
        else {
            return;
        };
        if self
            .view
            .floor_texture
            .as_ref()
            .is_none_or(|(img, _)| img != image)
        {
            let texture = load_floor_plan(ctx, image);
            self.view.floor_texture = Some((image.clone(), texture));
        }
    }

    /// The open settings form is always of the selected wearer as the source shown has it:
    /// after a change of source (another site's wearer 1 is not this one) it is filled
    /// again, or closed when the new source has no such wearer.
    fn follow_selection(&mut self, session: &Session) {
        let Some(form) = &self.view.form else {
            return;
        };
        let generation = session.generation;
        if form.wearer == self.view.persisted.selected.unwrap_or(form.wearer)
            && self.form_generation == generation
        {
            return;
        }
        self.form_generation = generation;
        let wanted = self.view.persisted.selected.unwrap_or(form.wearer);
        self.view.form = session
            .feed
            .station()
            .and_then(|st| st.wearers.get(&wanted))
            .map(|w| SettingsForm::of(&w.config));
    }

    /// When the settings file changed outside the program, the open form shows its values
    /// (an Apply from a stale form would put the old ones back).
    fn follow_settings_file(&mut self, session: &Session) {
        let version = session.settings.version;
        if version == self.settings_seen {
            return;
        }
        self.settings_seen = version;
        let Some(form) = &self.view.form else {
            return;
        };
        let Some(saved) = session.settings.wearers.get(&form.wearer) else {
            return;
        };
        let mut fresh = SettingsForm::of(saved);
        fresh.message = "The settings file changed: the form shows what it holds now.".into();
        self.view.form = Some(fresh);
    }

    /// Lists the serial ports again when the list is stale (and the source bar wants it).
    fn refresh_ports(&mut self, now: f64) {
        if self
            .ports_listed_at
            .is_none_or(|t| now - t >= PORTS_EVERY_S || now < t)
        {
            self.view.ports = crate::app::serial_ports();
            self.ports_listed_at = Some(now);
        }
    }

    /// Draws the whole window, and applies what the user asked for. The watch goes on
    /// without it ([`crate::station`]): nothing here advances time.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        if !self.fonts_installed {
            install_fonts(ui.ctx());
            self.fonts_installed = true;
        }
        let now = ui.input(|i| i.time);
        self.children
            .retain_mut(|c| c.try_wait().is_ok_and(|done| done.is_none()));
        let shared = self.core.clone();
        let mut core = shared.lock();
        self.choose_publishing(&mut core);
        self.follow_settings_file(&core.session);
        self.follow_selection(&core.session);
        self.refresh_ports(now);
        if !core.session.tracks.caught_up() {
            // The corrected tracks are being computed: show them as they come.
            ui.ctx().request_repaint_after(Duration::from_millis(50));
        }
        if self.editor.is_some() {
            self.editor_panels(ui, &mut core);
        } else if core.viewing.is_some() {
            self.broker_panels(ui, &mut core);
        } else {
            panels::keys(ui, &core.session, &mut self.commands);
            self.panels(ui, &mut core);
        }
        source::switch_question(ui.ctx(), &core.session, &mut self.commands);
        export::export_ui(ui.ctx(), &core.session, &mut self.view, &mut self.commands);
        self.trends_done(&mut core.session);
        trends::trends_ui(ui.ctx(), &core.session, &mut self.view, &mut self.commands);
        if let Some(w) = &mut self.view.handover {
            w.keep_up(&mut core.session);
        }
        handover::handover_ui(ui.ctx(), &mut self.view, &mut self.commands);
        if ui.input(|i| i.key_pressed(egui::Key::F1)) {
            self.view.help.0 = !self.view.help.0;
        }
        let (open, page) = &mut self.view.help;
        help::help_ui(ui.ctx(), open, page);
        let ctx = ui.ctx().clone();
        let wake = move || ctx.request_repaint();
        self.apply(&mut core, &wake);
        // Sent only when it changes: a viewport command asks for the next frame at once, so
        // a title sent every frame kept the window drawing 60 frames a second, idle or not.
        let title = format!("pns-station — {}", core.session.feed.describe());
        if title != self.view.title {
            ui.ctx()
                .send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.view.title = title;
        }
        drop(core);
        ui.ctx().request_repaint_after(Duration::from_millis(100));
    }
}

/// The session of a locked core ([`App::session`]).
pub struct SessionGuard<'a>(std::sync::MutexGuard<'a, Core>);

impl std::ops::Deref for SessionGuard<'_> {
    type Target = Session;
    fn deref(&self) -> &Session {
        &self.0.session
    }
}

impl std::ops::DerefMut for SessionGuard<'_> {
    fn deref_mut(&mut self) -> &mut Session {
        &mut self.0.session
    }
}

/// The eframe wrapper: persistence through eframe storage.
pub struct EframeApp(pub App);

impl eframe::App for EframeApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.0.ui(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        self.0.remember_playhead();
        eframe::set_value(storage, eframe::APP_KEY, &self.0.view.persisted);
    }
}

mod start;
pub use start::{APP_ID, Start, first_source, run, window_icon};
