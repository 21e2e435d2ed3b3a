//! Days of the live station under trouble, through its core ([`pns_station::station`]) and a
//! real pseudo-terminal, as a window would watch them: the care-home day simulated at
//! `--speed` times real time (default 3000), day after day for `--days` (default 30), the
//! plug pulled every `--pull-every-s` simulated seconds (default 3600), a burst of radio
//! noise every 7 minutes, and the log disk full from 13:00 to 14:00. The core steps on its
//! own thread; the window's app is built on it and draws only when measured. The station's
//! clock is the simulated one (the second whose bytes are being written).
//!
//! Prints, each simulated hour, the bytes written and received and the process's resident
//! memory, then one JSON object: whether every byte written reached the model and the logs,
//! every event, and every alert the same days raise when decoded without any trouble (from
//! the alert journal: the live list keeps a day or two); the resident memory of each day
//! (flat: the live station holds one day, its alerts a day past closing); and the window's
//! frame drawing the first day and the last, at the same hour.
//!
//! What the days should give is worked out first, in a pass of its own, so that the
//! measured process holds nothing of its own beside the station (only counts and hashes).
//!
//! `cargo run --release --example soak [-- --speed 3000 --days 30 --pull-every-s 3600]`

use std::io::Write as _;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use pns_station::app::Feed;
use pns_station::link::LinkConfig;
use pns_station::model::alerts::{AlertKind, Subject};
use pns_station::protocol::Decoder;
use pns_station::protocol::xbee::ApiMode;
use pns_station::sim::network::Simulation;
use pns_station::sim::scenario::Scenario;
use pns_station::sim::scenario::station_for;
use pns_station::ui::App;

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
    /// When each was raised, by kind and subject, Unix s.
    raised: Vec<(AlertKind, Subject, f64)>,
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
        raised: st
            .alerts
            .list
            .iter()
            .map(|a| (a.kind, a.subject, a.raised_s))
            .collect(),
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

/// The link's counts: bytes and events received, and when the port last opened.
fn link_of(app: &App) -> (u64, u64, Option<Instant>) {
    match &app.core.lock().session.feed {
        Feed::Serial(s) => (s.bytes, s.events, s.connected_at),
        _ => (0, 0, None),
    }
}

/// Waits until the port opened after `after` (the core reconnects on its own).
fn wait_connected(app: &App, after: Option<Instant>) {
    let until = Instant::now() + Duration::from_secs(20);
    while Instant::now() < until {
        let (_, _, at) = link_of(app);
        if at.is_some() && at != after {
            return;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// The window drawing the station now: the median and the 95th percentile of `n` frames, ms.
fn frames(ctx: &egui::Context, app: &mut App, t: &mut f64, n: usize) -> (f64, f64) {
    let mut ms: Vec<f64> = (0..n)
        .map(|_| {
            *t += 1.0 / 60.0;
            common::frame(ctx, app, *t)
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    let round = |v: f64| (v * 100.0).round() / 100.0;
    (round(ms[n / 2]), round(ms[n * 95 / 100]))
}

#[allow(clippy::too_many_lines)] // one scripted run, read top to bottom
fn main() {
    let speed = common::arg("--speed", 3000.0);
    let days = common::arg("--days", 30.0);
    let pull_every = common::arg("--pull-every-s", 3600.0).max(60.0).round();
    let scenario =
        Scenario::from_ron(pns_station::app::DEMO_SCENARIO, "care-home-day.ron").expect("demo");
    let start = scenario.start_unix_s as f64;
    let end_s = days * 86_400.0;
    let calm = calm_days(&scenario, end_s);
    let dir = std::env::temp_dir().join(format!("pns-soak-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    std::fs::write(dir.join("site.ron"), pns_station::app::DEMO_SCENARIO).expect("site");
    let link_path = dir.join("ttyPNS");
    let (mut master, mut slave) = plug_in(&link_path);
    let full = Arc::new(AtomicBool::new(false));
    let wall0 = Instant::now();
    let mut config = LinkConfig::new(link_path.to_str().expect("utf-8"));
    // The station's clock is the wire's: the simulated second being written (a reconnect
    // takes real time, which at 3000x would be minutes of the day arriving at once).
    let wire_s = Arc::new(std::sync::atomic::AtomicU64::new(0f64.to_bits()));
    let clock_s = wire_s.clone();
    config.clock = Some(Arc::new(move || {
        start + f64::from_bits(clock_s.load(Ordering::Relaxed))
    }));
    config.log_opener = Some(pns_station::record::writer::filling(full.clone()));
    config.tries_until_opened = None;
    let mut app = App::new(
        pns_station::ui::Persisted {
            track_minutes: 0,
            ..Default::default()
        },
        Feed::None("soak".into()),
        dir.join("wearers.ron"),
    );
    {
        let mut core = app.core.lock();
        core.session.logs_dir = dir.join("logs");
        core.session.keep_trying = true;
        let wake = core.waker().as_fn();
        assert!(core.session.connect_link(config, wake).is_none());
    }
    app.start_core(|| {}).expect("core thread");
    wait_connected(&app, None);
    let ctx = egui::Context::default();
    let mut frame_t = 0.0;
    let mut drawn = Vec::new();
    let mut wire = Wire::new(&scenario);
    let (mut written, mut hash, mut pulls, mut bursts) = (0u64, Fnv::new(), 0, 0);
    let mut rss: Vec<f64> = Vec::new();
    let mut t = 0.0;
    let mut paced_from = Duration::ZERO;
    while t < end_s {
        t += 1.0;
        let bytes = wire.second(t);
        if t % 420.0 == 0.0 {
            bursts += 1;
        }
        let hour_of_day = (t % 86_400.0) / 3600.0;
        full.store((13.0..14.0).contains(&hour_of_day), Ordering::SeqCst);
        // Keep pace with the simulated clock (from where the last reconnect left it: a
        // station node does not send a minute of the day at once after its port is back).
        let due = paced_from + Duration::from_secs_f64(t / speed);
        match due.checked_sub(wall0.elapsed()) {
            Some(rest) => std::thread::sleep(rest),
            // Behind (the next day's simulation being built): go on from here rather than
            // send what is late all at once, ahead of what the station has read.
            None => paced_from += wall0.elapsed().saturating_sub(due),
        }
        wire_s.store(t.to_bits(), Ordering::Relaxed);
        if !bytes.is_empty() {
            master.write_all(&bytes).expect("write");
            written += bytes.len() as u64;
            hash.add(&bytes);
        }
        if t % pull_every == 0.0 && t < end_s {
            // Pull the plug; a new device appears under the same name. What was written
            // before is read first.
            let until = Instant::now() + Duration::from_secs(5);
            while link_of(&app).0 < written && Instant::now() < until {
                std::thread::sleep(Duration::from_millis(1));
            }
            pulls += 1;
            let was = link_of(&app).2;
            let pulled = Instant::now();
            drop(master);
            drop(slave);
            (master, slave) = plug_in(&link_path);
            wait_connected(&app, was);
            paced_from += pulled.elapsed();
        }
        // The window, the first day and the last, at 20:00: the day's tracks drawn whole.
        let day = ((t - 1.0) / 86_400.0).floor();
        let (sec, last_day) = (t as u64, days.round() as u64);
        if sec % 86_400 == 20 * 3600 && (day as u64 == 0 || day as u64 + 1 == last_day) {
            let (median, p95) = frames(&ctx, &mut app, &mut frame_t, 300);
            drawn.push(serde_json::json!({"day": day + 1.0, "median_ms": median, "p95_ms": p95}));
        }
        if t % 3600.0 == 0.0 {
            let mb = common::memory_mb("VmRSS:");
            rss.push((mb * 10.0).round() / 10.0);
            let (received, events, _) = link_of(&app);
            if t % 21_600.0 == 0.0 {
                eprintln!(
                    "day {} {:02}:00: {written} bytes written, {received} received, {events} \
                     events, {mb:.1} MB resident",
                    day + 1.0,
                    ((t - 1.0) / 3600.0) as u64 % 24 + 1,
                );
            }
        }
    }
    let until = Instant::now() + Duration::from_secs(20);
    while (link_of(&app).0 < written || link_of(&app).1 < calm.events) && Instant::now() < until {
        std::thread::sleep(Duration::from_millis(5));
    }
    let (bytes_received, events, _) = link_of(&app);
    let held_alerts = app
        .core
        .lock()
        .session
        .feed
        .live_station()
        .map_or(0, |st| st.alerts.all().count());
    drop(app);
    let journal = pns_station::record::journal::read(
        &dir.join("logs")
            .join(pns_station::record::journal::FILE_NAME),
    );
    let raised: Vec<_> = journal
        .iter()
        .filter(|e| e.event == pns_station::record::journal::JournalEvent::Raised)
        .collect();
    let (logged_hash, logged) = logged_bytes(&dir.join("logs"));
    let live: std::collections::BTreeSet<_> = raised
        .iter()
        .map(|e| (e.key.kind, e.key.subject))
        .filter(|(k, _)| *k != AlertKind::RecordingStopped && *k != AlertKind::ReceiverLost)
        .collect();
    let calm_kinds: std::collections::BTreeSet<_> = calm.alerts.iter().copied().collect();
    let show = |k: &(AlertKind, Subject)| format!("{:?} {:?}", k.0, k.1);
    let missing: Vec<String> = calm_kinds.difference(&live).map(show).collect();
    let extra: Vec<String> = live.difference(&calm_kinds).map(show).collect();
    let count = |kind: AlertKind| raised.iter().filter(|e| e.key.kind == kind).count();
    // Each alert of the calm days, and whether the journal has it raised within a minute of
    // the same time.
    let unmatched: Vec<String> = calm
        .raised
        .iter()
        .filter(|(k, who, t)| {
            !raised.iter().any(|e| {
                e.key.kind == *k
                    && e.key.subject == *who
                    && (e.key.raised_ms as f64 / 1000.0 - t).abs() <= 60.0
            })
        })
        .map(|(k, who, t)| format!("{k:?} {who:?} at {:.0} s", t - start))
        .collect();
    // And the other way: what the journal has that the calm days do not (but for the
    // trouble's own alerts).
    let unexpected: Vec<String> = raised
        .iter()
        .filter(|e| {
            !matches!(
                e.key.kind,
                AlertKind::RecordingStopped | AlertKind::ReceiverLost
            )
        })
        .filter(|e| {
            let t = e.key.raised_ms as f64 / 1000.0;
            !calm.raised.iter().any(|(k, who, tc)| {
                *k == e.key.kind && *who == e.key.subject && (t - tc).abs() <= 60.0
            })
        })
        .map(|e| {
            format!(
                "{:?} {:?} at {:.0} s",
                e.key.kind,
                e.key.subject,
                e.key.raised_ms as f64 / 1000.0 - start
            )
        })
        .collect();
    let peak = |day: &[f64]| day.iter().copied().fold(0.0, f64::max);
    let peaks: Vec<f64> = rss.chunks(24).map(peak).collect();
    let after_day_2 = peaks.iter().skip(2).copied().fold(0.0, f64::max);
    println!(
        "{}",
        serde_json::json!({
            "simulated_days": days,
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
            "alerts_journaled": raised.len(),
            "alerts_calm": calm.alert_count,
            "alerts_missing": missing,
            "alerts_extra": extra,
            "calm_alerts_not_journaled_within_a_minute": unmatched,
            "journaled_not_in_the_calm_days": unexpected,
            "recording_stopped_journaled": count(AlertKind::RecordingStopped),
            "receiver_unplugged_journaled": count(AlertKind::ReceiverLost),
            "alerts_held_at_the_end": held_alerts,
            "rss_mb_peak_each_day": peaks,
            "rss_mb_peak_after_day_2_over_day_2": peaks.get(1).map(|d2| after_day_2 / d2),
            "frames": drawn,
        })
    );
    drop(slave);
    if std::env::var_os("PNS_SOAK_KEEP").is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    } else {
        eprintln!("kept {}", dir.display());
    }
}
