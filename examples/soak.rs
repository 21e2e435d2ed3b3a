//! Days of the live station under trouble, through a real pseudo-terminal: the care-home
//! day simulated at `--speed` times real time (default 100), day after day for `--hours`
//! (default 48), the plug pulled every 10 simulated minutes, a burst of radio noise every 7,
//! and the log disk full from 13:00 to 14:00. The station's clock runs at the simulated pace.
//! Prints, each simulated hour, the bytes written and received and the process's resident
//! memory, then one JSON object: whether every byte written reached the model and the logs,
//! every event, and every alert the same days raise when decoded without any trouble (plus
//! the "recording stopped" of the full hours); and the resident memory of each day (the
//! live station holds one day at a time, so the second day's should be the first's).
//!
//! What the days should give is worked out first, in a pass of its own, so that the
//! measured process holds nothing of its own beside the station (only counts and hashes).
//!
//! `cargo run --release --example soak [-- --speed 100 --hours 48]`

use std::io::Write as _;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use pns_station::app::Serial;
use pns_station::link::LinkConfig;
use pns_station::model::alerts::{AlertKind, Subject};
use pns_station::model::site::station_for;
use pns_station::protocol::Decoder;
use pns_station::protocol::xbee::ApiMode;
use pns_station::sim::network::Simulation;
use pns_station::sim::scenario::Scenario;

#[path = "common/mod.rs"]
mod common;

/// FNV-1a over a stream of bytes.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn add(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// The hash and length of the bytes of every log in `dir`, in order.
fn logged_bytes(dir: &std::path::Path) -> (Fnv, u64) {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map(|d| d.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    files.sort();
    let (mut hash, mut n) = (Fnv::new(), 0);
    for f in files {
        let Ok(b) = std::fs::read(&f) else { continue };
        let Ok((_, start)) = pns_station::record::parse_header(&b) else {
            continue;
        };
        for r in pns_station::record::Records::new(&b, start) {
            hash.add(r.bytes);
            n += r.bytes.len() as u64;
        }
    }
    (hash, n)
}

/// The wire of the days: the scenario's day again and again, with noise bursts.
struct Wire {
    scenario: Scenario,
    day: u32,
    sim: Simulation,
    rng: pns_station::rng::Rng,
}

impl Wire {
    fn new(scenario: &Scenario) -> Self {
        Self {
            scenario: scenario.clone(),
            day: 0,
            sim: Simulation::new(scenario.clone()),
            rng: pns_station::rng::Rng::new(7),
        }
    }

    /// What the wire carries in the second before `t` s from the first day's start.
    fn second(&mut self, t: f64) -> Vec<u8> {
        let day = ((t - 1.0) / 86_400.0).floor() as u32;
        if day != self.day {
            self.day = day;
            let mut next = self.scenario.clone();
            next.start_unix_s += i64::from(day) * 86_400;
            self.sim = Simulation::new(next);
        }
        self.sim.run_until(t - f64::from(day) * 86_400.0);
        let mut bytes = self.sim.take_wire();
        if t % 420.0 == 0.0 {
            // Noise on the air: random bytes between frames.
            bytes.extend((0..64).map(|_| self.rng.below(256) as u8));
        }
        bytes
    }
}

/// What the days give decoded without any trouble: bytes (count and hash), events, and the
/// alerts raised.
struct Calm {
    bytes: u64,
    hash: Fnv,
    events: u64,
    alerts: std::collections::BTreeSet<(AlertKind, Subject)>,
    alert_count: usize,
}

fn calm_days(scenario: &Scenario, end_s: f64) -> Calm {
    let start = scenario.start_unix_s as f64;
    let mut wire = Wire::new(scenario);
    let mut st = station_for(scenario);
    let mut dec = Decoder::new(ApiMode::from_ap(scenario.api_mode).unwrap_or_default());
    let (mut bytes, mut hash, mut events) = (0, Fnv::new(), 0);
    let mut t = 0.0;
    while t < end_s {
        t += 1.0;
        let b = wire.second(t);
        bytes += b.len() as u64;
        hash.add(&b);
        dec.decode(&b, |ev| {
            events += 1;
            st.apply(start + t, &ev);
        });
    }
    Calm {
        bytes,
        hash,
        events,
        alerts: st.alerts.list.iter().map(|a| (a.kind, a.subject)).collect(),
        alert_count: st.alerts.list.len(),
    }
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

#[allow(clippy::too_many_lines)] // one scripted run, read top to bottom
fn main() {
    let speed = common::arg("--speed", 100.0);
    let hours = common::arg("--hours", 48.0);
    let scenario =
        Scenario::from_ron(pns_station::app::DEMO_SCENARIO, "care-home-day.ron").expect("demo");
    let start = scenario.start_unix_s as f64;
    let end_s = hours * 3600.0;
    let calm = calm_days(&scenario, end_s);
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
    let mut wire = Wire::new(&scenario);
    let (mut written, mut hash, mut pulls, mut bursts) = (0u64, Fnv::new(), 0, 0);
    let mut rss: Vec<f64> = Vec::new();
    let mut t = 0.0;
    while t < end_s {
        t += 1.0;
        let bytes = wire.second(t);
        if t % 420.0 == 0.0 {
            bursts += 1;
        }
        let hour_of_day = (t % 86_400.0) / 3600.0;
        full.store((13.0..14.0).contains(&hour_of_day), Ordering::SeqCst);
        // Keep pace with the simulated clock.
        let due = Duration::from_secs_f64(t / speed);
        while wall0.elapsed() < due {
            serial.drain(Duration::from_millis(2));
            std::thread::sleep(Duration::from_micros(500));
        }
        if !bytes.is_empty() {
            master.write_all(&bytes).expect("write");
            written += bytes.len() as u64;
            hash.add(&bytes);
        }
        serial.drain(Duration::from_millis(2));
        // What a window's session hands on to its corrected tracks each frame.
        drop(serial.history.take_new());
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
                "day {} {:02}:00: {written} bytes written, {} received, {} events, {} STEPs \
                 held, {mb:.1} MB resident{}",
                ((t - 1.0) / 86_400.0).floor() + 1.0,
                ((t - 1.0) / 3600.0) as u64 % 24 + 1,
                serial.bytes,
                serial.events,
                serial
                    .station
                    .wearers
                    .values()
                    .map(|w| w.steps.len())
                    .sum::<usize>(),
                serial
                    .stats
                    .recording_problem
                    .as_deref()
                    .map_or(String::new(), |p| format!(", {p}"))
            );
        }
    }
    let until = Instant::now() + Duration::from_secs(10);
    while (serial.bytes < written || serial.events < calm.events) && Instant::now() < until {
        serial.wait(Duration::from_millis(5));
    }
    let (bytes_received, events) = (serial.bytes, serial.events);
    let live_alerts = serial.station.alerts.list.clone();
    drop(serial);
    let (logged_hash, logged) = logged_bytes(&dir.join("logs"));
    let live: std::collections::BTreeSet<_> =
        live_alerts.iter().map(|a| (a.kind, a.subject)).collect();
    let show = |k: &(AlertKind, Subject)| format!("{:?} {:?}", k.0, k.1);
    let missing: Vec<String> = calm.alerts.difference(&live).map(show).collect();
    let extra: Vec<String> = live.difference(&calm.alerts).map(show).collect();
    let peak = |day: &[f64]| day.iter().copied().fold(0.0, f64::max);
    let days: Vec<f64> = rss.chunks(24).map(peak).collect();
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
            "every_byte_reached_the_model": bytes_received == written && written == calm.bytes
                && hash == calm.hash,
            "bytes_logged": logged,
            "the_logs_hold_every_byte": logged == written && logged_hash == hash,
            "events": events,
            "events_expected": calm.events,
            "alerts_live": live_alerts.len(),
            "alerts_calm": calm.alert_count,
            "alerts_missing": missing,
            "alerts_extra": extra,
            "rss_mb_each_hour": rss,
            "rss_mb_peak_each_day": days,
        })
    );
    drop(slave);
    let _ = std::fs::remove_dir_all(&dir);
}
