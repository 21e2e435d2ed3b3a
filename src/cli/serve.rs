//! `pns-station serve` (and its old name, `record`): the station core with no window, for a
//! PC where the station runs as a service. It is the GUI's live path line for line
//! ([`crate::station`]): the port, the site, the wearers' settings, the logs, the alert
//! journal and the broker. One line per change of state goes to standard error; a JSON
//! status goes to standard output every `--status-interval` seconds.

use std::path::Path;
use std::time::{Duration, Instant};

use crate::app::{Feed, Session};
use crate::protocol::xbee::ApiMode;
use crate::station::{Core, PublishChoice, Running, Shared};

/// `serve`'s arguments (`record` takes the same).
#[derive(Debug, clap::Args)]
#[allow(clippy::struct_excessive_bools)] // each is one of the command line's switches
pub struct ServeArgs {
    /// The port: /dev/ttyUSB0, /dev/serial/by-id/..., or a pseudo-terminal
    #[arg(long)]
    pub port: String,
    /// Baud rate
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// XBee API mode of the station node: 1 or 2
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(1..=2))]
    pub api_mode: u8,
    /// Folder for the logs and the alert journal (one log per session, a new one each day
    /// or at 256 MB; default: logs in the config folder)
    #[arg(long)]
    pub out: Option<std::path::PathBuf>,
    /// Stop after this many seconds (default: run until killed)
    #[arg(long)]
    pub seconds: Option<f64>,
    /// Wait for a port that is not there yet (else: exit 2)
    #[arg(long)]
    pub wait: bool,
    /// The site file (default: site.ron in the config folder)
    #[arg(long)]
    pub site: Option<std::path::PathBuf>,
    /// The wearers' settings (default: wearers.ron in the config folder)
    #[arg(long)]
    pub settings: Option<std::path::PathBuf>,
    /// Print the station's status as one JSON line on standard output every S seconds
    #[arg(long, value_name = "S")]
    pub status_interval: Option<f64>,
    /// Publish to this MQTT broker as well (docs/mqtt.md):
    /// `mqtts://USER@host[:port]?password_file=FILE&key_file=FILE`; the password may come
    /// from `PNS_MQTT_PASSWORD` instead, never from the command line
    #[arg(long)]
    pub mqtt: Option<String>,
    /// With --mqtt: use a broker with no login, or plain text over a network (anyone who
    /// reaches it can read the alerts and forge them)
    #[arg(long, requires = "mqtt")]
    pub insecure_broker: bool,
    /// With --mqtt: publish the serial bytes too (pns/<site>/raw)
    #[arg(long, requires = "mqtt")]
    pub mqtt_raw: bool,
    /// With --mqtt: Home Assistant discovery messages too (each wearer's battery, room,
    /// activity and steps as sensors)
    #[arg(long, requires = "mqtt")]
    pub home_assistant: bool,
}

/// Keeps watch on `a.port` until killed (or for `a.seconds`). A port that is not a serial
/// device, one absent at the start (unless `wait`), a folder the logs cannot be written in,
/// or a broker URL that cannot be used is one line and exit 2; a port lost later is
/// reconnected, and said (an alert, journaled and published).
pub fn run(a: &ServeArgs) -> anyhow::Result<()> {
    let dir = crate::config::config_dir();
    let out = a.out.clone().unwrap_or_else(|| dir.join("logs"));
    let choice = match &a.mqtt {
        Some(url) => {
            let parsed = crate::mqtt::BrokerUrl::parse(url).map_err(anyhow::Error::msg)?;
            if let Some(why) = parsed.trust_problem().filter(|_| !a.insecure_broker) {
                anyhow::bail!("{why}");
            }
            Some(PublishChoice {
                url: url.clone(),
                raw: a.mqtt_raw,
                home_assistant: a.home_assistant,
                serial: true,
                demo: false,
                insecure: a.insecure_broker,
            })
        }
        None => None,
    };
    // The port after the broker: a URL that cannot be used is said before a port is opened.
    let mode = checked(a, &out)?;
    let settings = a
        .settings
        .clone()
        .unwrap_or_else(|| dir.join("wearers.ron"));
    let mut session = Session::new(Feed::None("starting".into()), settings);
    if let Some(site) = &a.site {
        if !site.exists() {
            anyhow::bail!("{}: no such site file", site.display());
        }
        session.site_path.clone_from(site);
    }
    session.logs_dir.clone_from(&out);
    session.keep_trying = true;
    let mut core = Core::new(session);
    core.publishing.choose(choice);
    let shared = Shared::new(core);
    let running = Running::spawn(shared.clone(), |_| {})?;
    {
        let mut core = shared.lock();
        let wake = core.waker().as_fn();
        if let Some(note) = core.session.connect_serial(&a.port, a.baud, mode, wake) {
            anyhow::bail!("{note}");
        }
        // No window to look back in: the day is in the logs on disk, not in memory.
        if let Feed::Serial(s) = &mut core.session.feed {
            s.history.keep = false;
        }
    }
    let started = Instant::now();
    let mut said = Said::default();
    let mut status_at = Instant::now();
    while a
        .seconds
        .is_none_or(|s| started.elapsed().as_secs_f64() < s)
    {
        std::thread::sleep(Duration::from_millis(100));
        let mut core = shared.lock();
        if let Some(e) = said.changes(&mut core, &out) {
            anyhow::bail!("{e}");
        }
        if let Some(every) = a.status_interval
            && status_at.elapsed().as_secs_f64() >= every.max(0.1)
        {
            status_at = Instant::now();
            let line = status(&core).to_string();
            drop(core);
            super::print_line(line)?;
        }
    }
    // What is still waiting for the broker stays in the outbox for the next run.
    drop(running);
    Ok(())
}

/// What was said on standard error, so that each change is said once.
#[derive(Default)]
struct Said {
    link: String,
    recording: Option<String>,
    broker: Option<String>,
}

impl Said {
    /// Says what changed; the error that ended the link, if it ended.
    fn changes(&mut self, core: &mut Core, out: &Path) -> Option<String> {
        for text in core.take_raised() {
            eprintln!("pns-station: alert: {text}");
        }
        if let Feed::Serial(s) = &core.session.feed {
            if s.status != self.link {
                self.link.clone_from(&s.status);
                if s.status.starts_with("connected") {
                    eprintln!(
                        "pns-station: {}; recording into {}",
                        s.status,
                        out.display()
                    );
                } else {
                    eprintln!("pns-station: {}", s.status);
                }
                if s.status.starts_with("stopped") {
                    return Some(s.status.clone());
                }
            }
            if s.stats.recording_problem != self.recording {
                self.recording.clone_from(&s.stats.recording_problem);
                match &self.recording {
                    Some(why) => eprintln!("pns-station: {why}"),
                    None => eprintln!("pns-station: recording again"),
                }
            }
        }
        // The broker's state in words, not its counts of events ("…; 3 events waiting"):
        // said when it changes.
        let p = &core.publishing;
        let broker = p.publisher.as_ref().map_or_else(
            || (!p.error.is_empty()).then(|| format!("Not publishing: {}", p.error)),
            |p| Some(p.status()),
        );
        let state = |b: &Option<String>| {
            b.as_deref()
                .map(|b| b.split(';').next().unwrap_or(b).to_owned())
        };
        if state(&broker) != state(&self.broker) {
            if let Some(text) = &broker {
                eprintln!("pns-station: {text}");
            }
            self.broker = broker;
        }
        None
    }
}

/// The station's status as JSON: the link, the log, the wearers, the open alerts, the broker.
#[must_use]
pub fn status(core: &Core) -> serde_json::Value {
    let s = &core.session;
    let mut v = serde_json::json!({
        "t_unix_s": crate::mqtt::now_unix_s(),
        "source": s.feed.describe(),
        "steps": core.steps,
    });
    if let Feed::Serial(l) = &s.feed {
        v["link"] = serde_json::json!({
            "port": l.path,
            "status": l.status,
            "connected": l.lost_at.is_none() && l.status.starts_with("connected"),
            "frames_decoded": l.heard,
            "bytes": l.bytes,
            "events": l.events,
            "frames_ok": l.stats.frames.accepted_total(),
            "frames_rejected": l.stats.frames.rejected_total(),
            "bytes_per_s": l.stats.bytes_per_s,
            "log": l.stats.recording.as_ref().map(|p| p.display().to_string()),
            "recording_problem": l.stats.recording_problem,
        });
    }
    if let Some(st) = s.feed.live_station() {
        let open: Vec<String> = st
            .alerts
            .all()
            .filter(|a| a.cleared_s.is_none())
            .map(|a| crate::app::alert_text(st, a))
            .collect();
        v["site"] = serde_json::json!(st.site_name);
        v["wearers"] = serde_json::json!(st.wearers.len());
        v["beacons"] = serde_json::json!(st.beacons.len());
        v["open_alerts"] = serde_json::json!(open);
    }
    let p = &core.publishing;
    if let Some(pb) = &p.publisher {
        v["broker"] = serde_json::json!({"connected": pb.connected(), "status": pb.status(), "trust": pb.guard.json()});
    } else if !p.error.is_empty() {
        v["broker"] = serde_json::json!({"connected": false, "status": p.error});
    }
    v
}

/// The API mode, once the logs' folder and the port are found fit to record.
fn checked(a: &ServeArgs, out: &Path) -> anyhow::Result<ApiMode> {
    let mode =
        ApiMode::from_ap(a.api_mode).ok_or_else(|| anyhow::anyhow!("API mode must be 1 or 2"))?;
    check_folder(out)?;
    check_port(&a.port, a.baud, a.wait)?;
    Ok(mode)
}

/// The logs' folder can be written in (made, private, if missing).
fn check_folder(out: &Path) -> anyhow::Result<()> {
    let probe = out.join(".pns-station-probe");
    crate::files::private_dir_all(out)
        .and_then(|()| {
            crate::files::private_file()
                .write(true)
                .create(true)
                .truncate(true)
                .open(&probe)
        })
        .and_then(|_| std::fs::remove_file(&probe))
        .map_err(|e| anyhow::anyhow!("cannot write logs in {}: {e}", out.display()))
}

/// The port is a serial device (termios accepts it; a pseudo-terminal is one), or absent
/// with `wait`.
fn check_port(port: &str, baud: u32, wait: bool) -> anyhow::Result<()> {
    let path = Path::new(port);
    if !path.exists() {
        if wait {
            return Ok(());
        }
        anyhow::bail!("{port}: no such device (give --wait to wait for it)");
    }
    if path.is_dir() || path.is_file() {
        anyhow::bail!(
            "{port}: not a serial device (a {})",
            if path.is_dir() { "folder" } else { "file" }
        );
    }
    match serialport::new(port, baud)
        .timeout(Duration::from_millis(10))
        .open()
    {
        Ok(p) => {
            drop(p);
            Ok(())
        }
        Err(e)
            if matches!(
                e.kind,
                serialport::ErrorKind::Io(std::io::ErrorKind::NotFound)
            ) && wait =>
        {
            Ok(())
        }
        Err(e) => anyhow::bail!("{port}: cannot be opened as a serial device ({e})"),
    }
}

/// `watch URL --summary`: connects, collects the retained state for `seconds`, prints it.
pub fn watch_summary(
    url: &str,
    insecure: bool,
    site: Option<&str>,
    seconds: f64,
) -> anyhow::Result<()> {
    let mut url = crate::mqtt::BrokerUrl::parse(url).map_err(anyhow::Error::msg)?;
    url.insecure = insecure;
    // A site named is subscribed to alone: no number of other sites can hide it.
    let mut w = crate::mqtt::watch::Watcher::start_for(&url, None, None, site)
        .map_err(anyhow::Error::msg)?;
    let started = Instant::now();
    let mut was_connected = false;
    while started.elapsed().as_secs_f64() < seconds.max(0.1) {
        std::thread::sleep(Duration::from_millis(50));
        w.poll();
        was_connected |= w.connected();
    }
    if !was_connected {
        anyhow::bail!("{}", w.status());
    }
    let out = w.summary(site, crate::mqtt::now_unix_s());
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}
