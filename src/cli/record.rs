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
pub fn run(
    port: &str,
    baud: u32,
    ap: u8,
    out: &Path,
    seconds: Option<f64>,
    wait: bool,
) -> anyhow::Result<()> {
    let mode = ApiMode::from_ap(ap).ok_or_else(|| anyhow::anyhow!("API mode must be 1 or 2"))?;
    check_folder(out)?;
    check_port(port, baud, wait)?;
    let config = LinkConfig {
        path: port.to_owned(),
        baud,
        mode,
        usb_serial: None,
        record_dir: Some(out.to_owned()),
        log_opener: None,
        clock: None,
        // `--wait` waited for the port already; once recording, a lost port is sought for
        // ever.
        tries_until_opened: None,
    };
    let mut serial = Serial::headless(config)?;
    let started = Instant::now();
    loop {
        if seconds.is_some_and(|s| started.elapsed().as_secs_f64() >= s) {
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
                    eprintln!("pns-station: recording {dev} into {}", out.display());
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
