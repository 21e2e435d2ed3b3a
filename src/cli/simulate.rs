//! `pns-station simulate`: a scenario's bytes to a log (as fast as it goes) or to a
//! pseudo-terminal (in real time × speed), with the ground truth beside the log.

use std::io::{Read as _, Write as _};
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};
use serialport::SerialPort as _;

use crate::record::{LogHeader, VERSION, write_atomically, write_record};
use crate::sim::network::Simulation;
use crate::sim::scenario::Scenario;

/// Loads a scenario and applies a seed override.
pub fn load_scenario(path: &Path, seed: Option<u64>) -> anyhow::Result<Scenario> {
    let mut s = Scenario::load(path)?;
    if let Some(seed) = seed {
        s.seed = seed;
    }
    Ok(s)
}

/// Runs a whole scenario and returns the log bytes and the truth.
#[must_use]
pub fn simulate_to_log(scenario: Scenario) -> (Vec<u8>, crate::sim::truth::Truth) {
    let header = LogHeader {
        version: VERSION,
        mode: crate::protocol::xbee::ApiMode::from_ap(scenario.api_mode).unwrap_or_default(),
        start_unix_us: scenario.start_unix_s * 1_000_000,
        source: format!("simulation {} seed {}", scenario.name, scenario.seed),
    };
    let mut log = header.to_bytes();
    let mut sim = Simulation::new(scenario);
    // One record per 100 ms of serial traffic, stamped when its last byte "arrived".
    let slice_s = 0.1;
    let mut t = 0.0;
    while !sim.is_done() {
        t += slice_s;
        sim.run_until(t);
        let bytes = sim.take_wire();
        if !bytes.is_empty() {
            write_record(&mut log, (sim.time_s() * 1e6).round() as u64, &bytes);
        }
    }
    (log, sim.into_truth())
}

/// Whether a path asks for gzip (ends in `.gz`).
fn is_gz(p: &Path) -> bool {
    p.extension().is_some_and(|e| e == "gz")
}

/// Gzip-compresses bytes (for `.gz` outputs).
fn gzip(bytes: &[u8]) -> Vec<u8> {
    use flate2::write::GzEncoder;
    let mut e = GzEncoder::new(
        Vec::with_capacity(bytes.len() / 3),
        flate2::Compression::best(),
    );
    // Writing to a Vec cannot fail.
    let _ = e.write_all(bytes);
    e.finish().unwrap_or_default()
}

/// `--out LOG` (gzip-compressed, log and truth, when LOG ends in `.gz`).
pub fn to_log(scenario: Scenario, out: &Path) -> anyhow::Result<()> {
    let name = scenario.name.clone();
    let (log, truth) = simulate_to_log(scenario);
    let json = serde_json::to_vec(&truth).context("truth")?;
    let truth_path = truth_path(out);
    let (log, json) = if is_gz(out) {
        (gzip(&log), gzip(&json))
    } else {
        (log, json)
    };
    write_atomically(out, &log).with_context(|| format!("cannot write {}", out.display()))?;
    write_atomically(&truth_path, &json)
        .with_context(|| format!("cannot write {}", truth_path.display()))?;
    eprintln!(
        "pns-station: simulated {name}: {} bytes to {}, truth in {}",
        log.len(),
        out.display(),
        truth_path.display()
    );
    Ok(())
}

/// Where the truth of a log goes: `LOG.truth.json` (`X.truth.json.gz` for `X.gz`).
#[must_use]
pub fn truth_path(log: &Path) -> std::path::PathBuf {
    if is_gz(log) {
        let mut s = log.with_extension("").into_os_string();
        s.push(".truth.json.gz");
        return s.into();
    }
    let mut s = log.as_os_str().to_owned();
    s.push(".truth.json");
    s.into()
}

/// `--pty`: opens a pseudo-terminal pair, prints the device path to open, streams in real time
/// × `speed` until the scenario ends (or forever, looping, with `repeat`).
pub fn to_pty(scenario: Scenario, speed: f64) -> anyhow::Result<()> {
    if !(speed > 0.0 && speed <= 100_000.0) {
        bail!("--speed must be in (0, 100000], got {speed}");
    }
    let (mut master, slave) =
        serialport::TTYPort::pair().context("cannot open a pseudo-terminal pair")?;
    let path = slave.name().context("the pseudo-terminal has no name")?;
    println!("{path}");
    std::io::stdout().flush().ok();
    master
        .set_timeout(Duration::from_millis(5))
        .context("pseudo-terminal timeout")?;
    let mut sim = Simulation::new(scenario);
    let started = Instant::now();
    let mut buf = [0u8; 1024];
    while !sim.is_done() {
        let target = started.elapsed().as_secs_f64() * speed;
        sim.run_until(target);
        let bytes = sim.take_wire();
        if !bytes.is_empty() {
            master
                .write_all(&bytes)
                .context("cannot write the pseudo-terminal")?;
        }
        match master.read(&mut buf) {
            Ok(n) if n > 0 => sim.write_downlink(&buf[..n]),
            _ => {}
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    // Keep the slave open until the bytes have been read.
    std::thread::sleep(Duration::from_millis(200));
    drop(slave);
    Ok(())
}
