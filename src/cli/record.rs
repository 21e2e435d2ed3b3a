//! `pns-station record`: headless recording of a serial port into session logs.

use std::path::Path;
use std::time::{Duration, Instant};

use crate::link::{LinkConfig, LinkEvent, LinkHandle};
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
    let link = LinkHandle::start(config, || {})?;
    let started = Instant::now();
    let mut messages = 0usize;
    loop {
        if seconds.is_some_and(|s| started.elapsed().as_secs_f64() >= s) {
            break;
        }
        match link.recv_timeout(Duration::from_millis(200)) {
            Some(LinkEvent::Connected(dev)) => {
                eprintln!("pns-station: recording {dev} into {}", out.display());
            }
            Some(LinkEvent::Disconnected(why)) => eprintln!("pns-station: {why}; reconnecting…"),
            Some(LinkEvent::Events(batch)) => messages += batch.len(),
            Some(LinkEvent::Stats(s)) => {
                if let Some(p) = s.recording {
                    eprintln!(
                        "pns-station: {:.0} B/s, {} frames ok, {} rejected, {messages} events, log {}",
                        s.bytes_per_s,
                        s.frames.accepted_total(),
                        s.frames.rejected_total(),
                        p.display()
                    );
                }
            }
            Some(LinkEvent::Stopped(Some(e))) => anyhow::bail!("{e}"),
            Some(LinkEvent::Stopped(None)) => break,
            Some(LinkEvent::Bytes(..)) | None => {}
        }
    }
    Ok(())
}
