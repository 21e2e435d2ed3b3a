//! Starting the window: the source a start asks for, and eframe's options.

use std::path::PathBuf;

use super::{App, Command, DEMO_START_S, EframeApp, Feed, Persisted, Session, SourceKind};

/// How the GUI starts (from the command line).
#[derive(Clone, Debug, Default)]
pub struct Start {
    /// Open this log instead of the demo.
    pub log: Option<PathBuf>,
    /// With a log: its site and wearers (a scenario or site file), instead of the one it
    /// finds.
    pub site: Option<PathBuf>,
    /// With a log: seek to this time of its first day, s.
    pub at_s: Option<f64>,
    /// Select this wearer.
    pub select: Option<u16>,
    /// Connect to this serial port at start: path, baud, API mode.
    pub port: Option<(String, u32, u8)>,
    /// Open the site editor at start.
    pub edit_site: bool,
    /// Open the broker view of this broker at start (`pns-station watch URL`).
    pub broker: Option<String>,
    /// It may be a broker with no login, or plain text over a network
    /// (`--insecure-broker`).
    pub insecure_broker: bool,
}

/// The source a start asks for, or the persisted one (a log opened where its replay was
/// left), or the demo.
pub fn first_source(start: &Start, persisted: &mut Persisted) -> anyhow::Result<Feed> {
    if let Some(p) = &start.log {
        let mut log = crate::app::Log::open_many(std::slice::from_ref(p), start.site.as_deref())
            .map_err(|e| anyhow::anyhow!("{e:#}"))?;
        if let Some(at) = start.at_s {
            let t0 = log.replay.span_s().0;
            // A wall-clock time of the log's first local day.
            let zone = log.replay.station().zone();
            // The first time the local clock shows it at or after the log's start (a log
            // split at UTC midnight starts at 09:00 in Seoul: 08:00 is the next morning).
            let minute = (at / 60.0).floor() as u32;
            let mut t = zone.at_minute(t0, minute) + at.rem_euclid(60.0);
            if t < t0 {
                t = zone.at_minute(zone.next_day_start(t0), minute) + at.rem_euclid(60.0);
            }
            log.seek(t);
        }
        persisted.source = SourceKind::Log;
        persisted.log_path = p.display().to_string();
        return Ok(Feed::Log(Box::new(log)));
    }
    Ok(match persisted.source {
        SourceKind::Log if !persisted.log_path.is_empty() => {
            match crate::app::Log::open(std::path::Path::new(&persisted.log_path)) {
                Ok(mut l) => {
                    if let Some(t) = persisted.log_at_s {
                        l.seek(t);
                    }
                    Feed::Log(Box::new(l))
                }
                Err(_) => Session::demo_feed(DEMO_START_S),
            }
        }
        // A serial port is never opened unasked: start on the demo.
        _ => Session::demo_feed(DEMO_START_S),
    })
}

/// The program's name on the desktop: the window's app id (X11 `WM_CLASS`, Wayland
/// `app_id`), the desktop entry `pns-station.desktop` and the icon `pns-station`.
pub const APP_ID: &str = "pns-station";

/// The window's icon: the package's 128 px hicolor icon, built into the program.
#[must_use]
pub fn window_icon() -> egui::IconData {
    let png = include_bytes!("../../assets/icons/hicolor/128x128/apps/pns-station.png");
    match image::load_from_memory(png) {
        Ok(i) => {
            let i = i.to_rgba8();
            egui::IconData {
                width: i.width(),
                height: i.height(),
                rgba: i.into_raw(),
            }
        }
        // Cannot happen with the file built in (a test decodes it); no icon rather than none
        // of the program.
        Err(_) => egui::IconData::default(),
    }
}

/// Opens the GUI window (blocks until it is closed).
pub fn run(start: Start) -> anyhow::Result<()> {
    if let Some(url) = &start.broker {
        // A URL that cannot be used is said on the command line, before any window.
        let parsed = crate::mqtt::BrokerUrl::parse(url).map_err(anyhow::Error::msg)?;
        if let Some(why) = parsed.trust_problem().filter(|_| !start.insecure_broker) {
            anyhow::bail!("{why}");
        }
    }
    if let Some(p) = &start.log {
        // Fail on the command line, before any window, if the log (or a folder of them)
        // cannot be read.
        if p.is_dir() {
            crate::app::open::logs_in(std::slice::from_ref(p))?;
        } else {
            crate::files::read_maybe_gz(p)
                .map_err(|e| anyhow::anyhow!("cannot read {}: {e}", p.display()))?;
        }
    }
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1400.0, 880.0])
            .with_min_inner_size([900.0, 600.0])
            .with_title("pns-station")
            // The desktop entry's name (StartupWMClass) and icon: the task bar groups the
            // window under the installed launcher and shows its icon.
            .with_app_id(APP_ID)
            .with_icon(window_icon()),
        ..eframe::NativeOptions::default()
    };
    eframe::run_native(
        APP_ID,
        options,
        Box::new(move |cc| {
            let mut persisted: Persisted = cc
                .storage
                .and_then(|s| eframe::get_value(s, eframe::APP_KEY))
                .unwrap_or_default();
            let feed =
                first_source(&start, &mut persisted).unwrap_or_else(|e| Feed::None(e.to_string()));
            let settings = crate::config::config_dir().join("wearers.ron");
            let mut app = App::new(persisted, feed, settings);
            {
                let mut core = app.core.lock();
                core.notify = true;
                let s = &mut core.session;
                if !app.view.persisted.report_dir.is_empty() {
                    s.report_dir = PathBuf::from(&app.view.persisted.report_dir);
                } else if let Some(home) = std::env::var_os("HOME") {
                    s.report_dir = PathBuf::from(home).join("pns-station-reports");
                }
                s.keep_trying = start.port.is_some();
            }
            if let Some(url) = &start.broker {
                // `pns-station watch URL` is a viewer: it publishes nothing, whatever the
                // window saved.
                app.view.viewer_only = true;
                app.view.persisted.broker_url.clone_from(url);
                app.view.persisted.insecure_broker = start.insecure_broker;
                app.commands.push(Command::WatchBroker);
            }
            let ctx = cc.egui_ctx.clone();
            app.start_core(move || ctx.request_repaint())?;
            if let Some((path, baud, mode)) = &start.port {
                app.view.persisted.port_path.clone_from(path);
                app.view.persisted.baud = *baud;
                app.view.persisted.api_mode = *mode;
                app.commands.push(Command::ConnectSerial);
            }
            if let Some(id) = start.select {
                app.commands.push(Command::Select(id));
            }
            if start.edit_site {
                app.commands.push(Command::EditSite);
            }
            Ok(Box::new(EframeApp(app)))
        }),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the window: {e}"))
}
