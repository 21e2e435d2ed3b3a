//! A day of the live station under trouble, through a real pseudo-terminal: the care-home
//! day simulated at `--speed` times real time (default 100), the plug pulled every 10
//! simulated minutes, a burst of radio noise every 7, and the log disk full from 13:00 to
//! 14:00. The station's clock runs at the simulated day's pace. Prints, each simulated hour,
//! the bytes written and received and the process's resident memory, then one JSON object:
//! whether every byte written reached the model, every event, and every alert the same day
//! raises when decoded without any trouble (plus the "recording stopped" of the full hour).
//!
//! `cargo run --release --example soak [-- --speed 100 --hours 24]`

use std::io::Write as _;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use pns_station::app::Serial;
use pns_station::link::LinkConfig;
use pns_station::model::site::station_for;
use pns_station::protocol::Decoder;
use pns_station::protocol::xbee::ApiMode;
use pns_station::sim::network::Simulation;
use pns_station::sim::scenario::Scenario;

#[path = "common/mod.rs"]
mod common;

/// The bytes of every log in `dir`, in order.
fn logged_bytes(dir: &std::path::Path) -> Vec<u8> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map(|d| d.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    files.sort();
    let mut out = Vec::new();
    for f in files {
        let Ok(b) = std::fs::read(&f) else { continue };
        let Ok((_, start)) = pns_station::record::parse_header(&b) else {
            continue;
        };
        for r in pns_station::record::Records::new(&b, start) {
            out.extend_from_slice(r.bytes);
        }
    }
    out
}

fn arg(name: &str, default: f64) -> f64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// A new pseudo-terminal under the stable name `link`.
fn plug_in(link: &std::path::Path) -> (serialport::TTYPort, serialport::TTYPort) {
    let (master, slave) = serialport::TTYPort::pair().expect("pty");
    let _ = std::fs::remove_file(link);
    std::os::unix::fs::symlink(serialport::SerialPort::name(&slave).expect("name"), link)
        .expect("symlink");
    (master, slave)
}

fn wait_connected(serial: &mut Serial) {
    let until = Instant::now() + Duration::from_secs(10);
    while !serial.status.starts_with("connected") && Instant::now() < until {
        serial.wait(Duration::from_millis(5));
    }
}

#[allow(clippy::too_many_lines)] // one scripted day, read top to bottom
fn main() {
    let speed = arg("--speed", 100.0);
    let hours = arg("--hours", 24.0);
    let scenario =
        Scenario::from_ron(pns_station::app::DEMO_SCENARIO, "care-home-day.ron").expect("demo");
    let start = scenario.start_unix_s as f64;
    let dir = std::env::temp_dir().join(format!("pns-soak-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let link_path = dir.join("ttyPNS");
    let (mut master, mut slave) = plug_in(&link_path);
    let full = Arc::new(AtomicBool::new(false));
    let wall0 = Instant::now();
    let mut config = LinkConfig::new(link_path.to_str().expect("utf-8"));
    config.record_dir = Some(dir.join("logs"));
    config.clock = Some(Arc::new(move || {
        start + wall0.elapsed().as_secs_f64() * speed
    }));
    config.log_opener = Some(pns_station::record::writer::filling(full.clone()));
    let mut serial = Serial::connect(config, station_for(&scenario), || {}).expect("link");
    wait_connected(&mut serial);
    let mut sim = Simulation::new(scenario.clone());
    let mut rng = pns_station::rng::Rng::new(7);
    // The same bytes decoded without any trouble, at the times they were written.
    let mut calm = station_for(&scenario);
    let mut calm_dec = Decoder::new(ApiMode::from_ap(scenario.api_mode).unwrap_or_default());
    let (mut written, mut events_expected, mut pulls, mut bursts) = (0u64, 0u64, 0, 0);
    let mut rss = Vec::new();
    let mut all_written = Vec::new();
    let end_s = hours * 3600.0;
    let mut t = 0.0;
    while t < end_s {
        t += 1.0;
        sim.run_until(t);
        let mut bytes = sim.take_wire();
        let minute = (t / 60.0).floor() as i64;
        if t % 420.0 == 0.0 {
            // Noise on the air: random bytes between frames.
            bursts += 1;
            bytes.extend((0..64).map(|_| rng.below(256) as u8));
        }
        full.store(
            (13.0 * 3600.0..14.0 * 3600.0).contains(&t),
            Ordering::SeqCst,
        );
        // Keep pace with the simulated clock.
        let due = Duration::from_secs_f64(t / speed);
        while wall0.elapsed() < due {
            serial.drain(Duration::from_millis(2));
            std::thread::sleep(Duration::from_micros(500));
        }
        if !bytes.is_empty() {
            master.write_all(&bytes).expect("write");
            written += bytes.len() as u64;
            all_written.extend_from_slice(&bytes);
            calm_dec.decode(&bytes, |ev| {
                events_expected += 1;
                calm.apply(start + t, &ev);
            });
        }
        serial.drain(Duration::from_millis(2));
        if t % 600.0 == 0.0 && t < end_s {
            // Pull the plug; a new device appears under the same name. What was written
            // before is read first.
            let until = Instant::now() + Duration::from_secs(5);
            while serial.bytes < written && Instant::now() < until {
                serial.wait(Duration::from_millis(2));
            }
            pulls += 1;
            drop(master);
            drop(slave);
            (master, slave) = plug_in(&link_path);
            serial.wait(Duration::from_millis(5));
            wait_connected(&mut serial);
        }
        if t % 3600.0 == 0.0 {
            let mb = common::memory_mb("VmRSS:");
            rss.push((mb * 10.0).round() / 10.0);
            eprintln!(
                "{:02}:00 simulated: {written} bytes written, {} received, {} events, {mb:.1} MB \
                 resident{}",
                (minute / 60) % 24,
                serial.bytes,
                serial.events,
                serial
                    .stats
                    .recording_problem
                    .as_deref()
                    .map_or(String::new(), |p| format!(", {p}"))
            );
        }
    }
    let until = Instant::now() + Duration::from_secs(10);
    while (serial.bytes < written || serial.events < events_expected) && Instant::now() < until {
        serial.wait(Duration::from_millis(5));
    }
    let (bytes_received, events) = (serial.bytes, serial.events);
    let live_alerts = serial.station.alerts.list.clone();
    drop(serial);
    let logged = logged_bytes(&dir.join("logs"));
    let key = |a: &pns_station::model::alerts::Alert| (a.kind, a.subject);
    let live: std::collections::BTreeSet<_> = live_alerts.iter().map(key).collect();
    let calm_alerts: std::collections::BTreeSet<_> = calm.alerts.list.iter().map(key).collect();
    let missing: Vec<String> = calm_alerts
        .difference(&live)
        .map(|k| format!("{:?} {:?}", k.0, k.1))
        .collect();
    let extra: Vec<String> = live
        .difference(&calm_alerts)
        .map(|k| format!("{:?} {:?}", k.0, k.1))
        .collect();
    println!(
        "{}",
        serde_json::json!({
            "simulated_hours": hours,
            "speed": speed,
            "wall_s": (wall0.elapsed().as_secs_f64() * 10.0).round() / 10.0,
            "plug_pulls": pulls,
            "noise_bursts": bursts,
            "bytes_written": written,
            "bytes_received": bytes_received,
            "every_byte_reached_the_model": bytes_received == written,
            "bytes_logged": logged.len(),
            "the_logs_hold_every_byte": logged == all_written,
            "events": events,
            "events_expected": events_expected,
            "alerts_live": live_alerts.len(),
            "alerts_calm": calm.alerts.list.len(),
            "alerts_missing": missing,
            "alerts_extra": extra,
            "rss_mb_each_hour": rss,
        })
    );
    drop(slave);
    let _ = std::fs::remove_dir_all(&dir);
}
