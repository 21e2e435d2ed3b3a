//! `pns-station record`: headless recording of a serial port into session logs, through the
//! same serial feed the GUI watches (`app::Serial`).

use std::path::Path;
use std::time::{Duration, Instant};

use crate::app::feed::{LinkNote, Serial};
use crate::link::LinkConfig;
use crate::protocol::xbee::ApiMode;

/// Records `port` into `out` until killed (or for `seconds`).
pub fn run(port: &str, baud: u32, ap: u8, out: &Path, seconds: Option<f64>) -> anyhow::Result<()> {
    let mode = ApiMode::from_ap(ap).ok_or_else(|| anyhow::anyhow!("API mode must be 1 or 2"))?;
    let config = LinkConfig {
        path: port.to_owned(),
        baud,
        mode,
        usb_serial: None,
        record_dir: Some(out.to_owned()),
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
                LinkNote::Disconnected(why) => eprintln!("pns-station: {why}; reconnecting…"),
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
                LinkNote::Stopped(Some(e)) => anyhow::bail!("{e}"),
                LinkNote::Stopped(None) => return Ok(()),
            }
        }
    }
    Ok(())
}
