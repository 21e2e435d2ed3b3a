//! `pns-station record`: headless recording of a serial port into session logs, through the
//! same serial feed the GUI watches (`app::Serial`).

use std::path::Path;
use std::time::{Duration, Instant};

use crate::app::feed::{LinkNote, Serial};
use crate::link::LinkConfig;
use crate::protocol::xbee::ApiMode;

/// Records `port` into `out` until killed (or for `seconds`). A port that is not a serial
/// device, one absent at the start (unless `wait`), or a folder the logs cannot be written in
/// is one line and exit 2; a port lost later is reconnected, as the link does.
pub fn run(r: &Recording) -> anyhow::Result<()> {
    let mode = checked(r)?;
    let config = LinkConfig {
        path: r.port.clone(),
        baud: r.baud,
        mode,
        usb_serial: None,
        record_dir: Some(r.out.clone()),
        log_opener: None,
        clock: None,
        // `--wait` waited for the port already; once recording, a lost port is sought for
        // ever.
        tries_until_opened: None,
    };
    let mut serial = Serial::headless(config)?;
    let started = Instant::now();
    loop {
        if r.seconds
            .is_some_and(|s| started.elapsed().as_secs_f64() >= s)
        {
            break;
        }
        serial.wait(Duration::from_millis(200));
        for note in serial
            .notes
            .as_mut()
            .map(std::mem::take)
            .unwrap_or_default()
        {
            match note {
                LinkNote::Connected(dev) => {
                    eprintln!("pns-station: recording {dev} into {}", r.out.display());
                }
                LinkNote::Disconnected(why) | LinkNote::Recording(Some(why)) => {
                    eprintln!("pns-station: {why}");
                }
                LinkNote::Stats => {
                    let s = &serial.stats;
                    if let Some(p) = &s.recording {
                        eprintln!(
                            "pns-station: {:.0} B/s, {} frames ok, {} rejected, {} events, log {}",
                            s.bytes_per_s,
                            s.frames.accepted_total(),
                            s.frames.rejected_total(),
                            serial.events,
                            p.display()
                        );
                    }
                }
                LinkNote::Recording(None) => eprintln!("pns-station: recording again"),
                LinkNote::Stopped(Some(e)) => anyhow::bail!("{e}"),
                LinkNote::Stopped(None) => return Ok(()),
            }
        }
    }
    Ok(())
}

/// The API mode, once the logs' folder and the port are found fit to record.
fn checked(r: &Recording) -> anyhow::Result<ApiMode> {
    let mode =
        ApiMode::from_ap(r.api_mode).ok_or_else(|| anyhow::anyhow!("API mode must be 1 or 2"))?;
    check_folder(&r.out)?;
    check_port(&r.port, r.baud, r.wait)?;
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

/// What `record` records.
pub struct Recording {
    /// The port.
    pub port: String,
    /// Its baud.
    pub baud: u32,
    /// The node's API mode.
    pub api_mode: u8,
    /// The logs' folder.
    pub out: std::path::PathBuf,
    /// Stop after this long.
    pub seconds: Option<f64>,
    /// Wait for a port not there yet.
    pub wait: bool,
}

/// `record --mqtt`: records as [`run`] does, and also builds the station's picture, as the
/// GUI does (site, alerts journaled in the logs' folder, corrected tracks), and publishes it
/// to the broker (`crate::mqtt::publish`). The broker being away changes nothing of the
/// recording: events wait in the logs' folder (`mqtt-outbox.jsonl`) until it is back.
pub fn run_publishing(
    r: &Recording,
    url: &str,
    (raw, home_assistant): (bool, bool),
    site: Option<std::path::PathBuf>,
) -> anyhow::Result<()> {
    use crate::app::{Feed, Session};
    use crate::mqtt::publish::{Options, Publisher};
    let url = crate::mqtt::BrokerUrl::parse(url).map_err(anyhow::Error::msg)?;
    let mode = checked(r)?;
    let dir = crate::config::config_dir();
    let mut session = Session::new(Feed::None("starting".into()), dir.join("wearers.ron"));
    if let Some(site) = site {
        if !site.exists() {
            anyhow::bail!("{}: no such site file", site.display());
        }
        session.site_path = site;
    }
    session.logs_dir.clone_from(&r.out);
    session.keep_trying = true;
    if let Some(note) = session.connect_serial(&r.port, r.baud, mode, || {}) {
        anyhow::bail!("{note}");
    }
    let outbox = r.out.join(crate::mqtt::outbox::FILE_NAME);
    let mut publisher = Publisher::start(
        Options {
            url,
            raw,
            home_assistant,
            outbox: Some(outbox),
        },
        &session,
    )
    .map_err(anyhow::Error::msg)?;
    for n in &publisher.notes {
        eprintln!("pns-station: {n}");
    }
    let started = Instant::now();
    let mut last = Instant::now();
    let (mut said_link, mut said_broker) = (String::new(), String::new());
    while r
        .seconds
        .is_none_or(|s| started.elapsed().as_secs_f64() < s)
    {
        std::thread::sleep(Duration::from_millis(50));
        let dt = last.elapsed().as_secs_f64();
        last = Instant::now();
        session.tick(dt);
        session.watch_alerts();
        publisher.tick(&mut session, dt);
        if let Feed::Serial(s) = &session.feed
            && s.status != said_link
        {
            said_link.clone_from(&s.status);
            eprintln!("pns-station: {said_link}");
            if s.status.starts_with("stopped") {
                anyhow::bail!("{}", s.status);
            }
        }
        let b = publisher.status();
        if b != said_broker {
            eprintln!("pns-station: {b}");
            said_broker = b;
        }
    }
    // What is still waiting stays in the outbox for the next run.
    Ok(())
}

/// `watch URL --summary`: connects, collects the retained state for `seconds`, prints it.
pub fn watch_summary(url: &str, site: Option<&str>, seconds: f64) -> anyhow::Result<()> {
    let url = crate::mqtt::BrokerUrl::parse(url).map_err(anyhow::Error::msg)?;
    let mut w = crate::mqtt::watch::Watcher::start(&url, None, None).map_err(anyhow::Error::msg)?;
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
