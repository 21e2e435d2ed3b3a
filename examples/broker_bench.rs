//! Facility scale through one broker (issue 18's targets), on loopback with a Mosquitto of its
//! own: `cargo run --release --example broker_bench [-- --stations 20 --seconds 60
//! --outage-s 600]`.
//!
//! Phase 1: 20 stations, each the 20-wearer care-home day simulated live at 10x, each on its
//! own thread, publish to one broker; every 5 s each station gives one wearer a new stride and
//! sends it (a configuration sent and applied: two events). A viewer window (the broker view,
//! headless: logic, layout and tessellation) runs at 60 Hz. A third of the way in the broker
//! is stopped (SIGTERM) and started again 3 s later on the same port. Printed: the viewer's
//! frame time (median, p99, max), the event latency from the station's making the event to
//! the viewer's having it (p50, p99, max; events made while the broker was down are left out
//! of it and counted apart), and events made against events the viewer listed (none lost,
//! each once).
//!
//! Phase 2 (`--outage-s S`, default 0: skipped): one station, the broker unreachable for S s
//! while the station runs on at 10x; then the broker comes back and every event made
//! meanwhile must arrive.

#[path = "../tests/support/mosquitto.rs"]
mod mosquitto;

use std::collections::BTreeSet;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use pns_station::app::{Demo, Feed, Session};
use pns_station::mqtt::publish::{Options, Publisher};
use pns_station::mqtt::watch::Watcher;
use pns_station::ui::{App, Command, Persisted};

#[path = "common/mod.rs"]
mod common;

fn pct(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() as f64 - 1.0) * q).round() as usize]
}

/// What a station thread reports at its end.
struct Made {
    ids: Vec<String>,
    waiting: usize,
}

/// One station: the 20-wearer day live at 10x, named `site`, until `stop`; then it waits (up
/// to 30 s) for the broker to have every event.
fn station(
    site: String,
    url: pns_station::mqtt::BrokerUrl,
    dir: &std::path::Path,
    stop: &AtomicBool,
) -> Made {
    let mut sc = common::twenty_wearer_day();
    sc.name = site;
    let mut s = Session::new(Feed::None("bench".into()), dir.join("wearers.ron"));
    // From the day's first minute: a later start would simulate the hours before it for
    // every station first (minutes on two cores for twenty stations).
    let mut demo = Demo::new(sc, 60.0);
    demo.speed = 10.0;
    s.set_feed(Feed::Demo(Box::new(demo)), Some(dir.join("logs")));
    let mut p = Publisher::start(
        Options {
            url,
            raw: false,
            home_assistant: false,
            outbox: Some(dir.join("logs").join(pns_station::mqtt::outbox::FILE_NAME)),
        },
        &s,
    )
    .expect("publisher");
    let mut last = Instant::now();
    let mut since_change = 0.0;
    let mut turn = 0_usize;
    let mut tick = |s: &mut Session, p: &mut Publisher| {
        std::thread::sleep(Duration::from_millis(50));
        let dt = last.elapsed().as_secs_f64();
        last = Instant::now();
        s.tick(dt);
        s.watch_alerts();
        p.tick(s, dt);
        dt
    };
    while !stop.load(Ordering::Relaxed) {
        since_change += tick(&mut s, &mut p);
        if since_change >= 5.0 {
            since_change = 0.0;
            let ids: Vec<u16> = s
                .feed
                .station()
                .map(|st| st.wearers.keys().copied().collect())
                .unwrap_or_default();
            if let Some(id) = ids.get(turn % ids.len().max(1)) {
                let mut c = s.feed.station().expect("station").wearers[id]
                    .config
                    .clone();
                c.stride_m = 0.55 + 0.01 * (turn % 20) as f64;
                s.apply_settings(c);
                s.send_settings(*id);
            }
            turn += 1;
        }
    }
    let until = Instant::now() + Duration::from_secs(30);
    while p.waiting() > 0 && Instant::now() < until {
        tick(&mut s, &mut p);
    }
    Made {
        ids: p.made().map(str::to_owned).collect(),
        waiting: p.waiting(),
    }
}

fn main() {
    let stations = common::arg("--stations", 20.0) as usize;
    let seconds = common::arg("--seconds", 60.0);
    let outage_s = common::arg("--outage-s", 0.0);
    let dir = mosquitto::fresh_dir("bench");
    let mut broker = mosquitto::Mosquitto::start(&dir, "allow_anonymous true", "");
    let url = broker.url();
    let stop = Arc::new(AtomicBool::new(false));
    let threads: Vec<_> = (0..stations)
        .map(|k| {
            let (url, stop) = (url.clone(), stop.clone());
            let d = dir.join(format!("station-{k:02}"));
            std::thread::Builder::new()
                .name(format!("station {k}"))
                .spawn(move || station(format!("wing-{k:02}"), url, &d, &stop))
                .expect("thread")
        })
        .collect();
    let mut app = App::new(
        Persisted {
            broker_url: format!("mqtt://127.0.0.1:{}", broker.port),
            insecure_broker: true,
            ..Persisted::default()
        },
        Feed::None("viewer".into()),
        dir.join("viewer").join("wearers.ron"),
    );
    app.commands.push(Command::WatchBroker);
    let ctx = egui::Context::default();
    let started = Instant::now();
    let mut frames = Vec::new();
    let (mut down_from, mut down_to) = (None, None);
    while started.elapsed().as_secs_f64() < seconds {
        let t = started.elapsed().as_secs_f64();
        let ms = common::frame(&ctx, &mut app, t);
        // The first seconds build the stations' days: not the steady state.
        if t > 5.0 {
            frames.push(ms);
        }
        if down_from.is_none() && t > seconds / 3.0 {
            broker.stop();
            down_from = Some(pns_station::mqtt::now_unix_s());
            std::thread::sleep(Duration::from_secs(3));
            broker.run();
            down_to = Some(pns_station::mqtt::now_unix_s());
        }
        std::thread::sleep(Duration::from_secs_f64((1.0 / 60.0 - ms / 1000.0).max(0.0)));
    }
    stop.store(true, Ordering::Relaxed);
    let made: Vec<Made> = threads
        .into_iter()
        .map(|t| t.join().expect("station"))
        .collect();
    // The viewer takes what is still on its way.
    let settle = Instant::now();
    let all: BTreeSet<String> = made.iter().flat_map(|m| m.ids.iter().cloned()).collect();
    let listed = |app: &App| -> BTreeSet<String> {
        app.core
            .lock()
            .viewing
            .as_ref()
            .map(|w| w.events.iter().map(|e| e.id.clone()).collect())
            .unwrap_or_default()
    };
    while settle.elapsed() < Duration::from_secs(20) && !all.is_subset(&listed(&app)) {
        common::frame(&ctx, &mut app, started.elapsed().as_secs_f64());
        std::thread::sleep(Duration::from_millis(16));
    }
    let out = summary(
        &app,
        &made,
        &all,
        (down_from, down_to),
        (stations, seconds),
        &mut frames,
    );
    println!("{}", serde_json::to_string_pretty(&out).expect("json"));
    drop(app);
    if outage_s > 0.0 {
        outage(&dir, outage_s);
    }
}

/// Phase 1's figures.
fn summary(
    app: &App,
    made: &[Made],
    all: &BTreeSet<String>,
    (down_from, down_to): (Option<f64>, Option<f64>),
    (stations, seconds): (usize, f64),
    frames: &mut [f64],
) -> serde_json::Value {
    let core = app.core.lock();
    let w = core.viewing.as_ref().expect("watcher");
    let seen: BTreeSet<String> = w.events.iter().map(|e| e.id.clone()).collect();
    let lost = all.difference(&seen).count();
    let (d0, d1) = (down_from.unwrap_or(0.0), down_to.unwrap_or(0.0) + 1.0);
    let mut latencies = Vec::new();
    let mut around_restart = 0;
    for e in &w.events {
        let (Some(p), r) = (e.payload["published_unix_s"].as_f64(), e.received_s) else {
            continue;
        };
        if p >= d0 - 0.5 && p <= d1 {
            around_restart += 1;
        } else {
            latencies.push((r - p) * 1000.0);
        }
    }
    // The latency of each kind of event (p50, p99), outside the restart.
    let mut by: std::collections::BTreeMap<String, Vec<f64>> = std::collections::BTreeMap::new();
    for e in &w.events {
        if let Some(p) = e.payload["published_unix_s"].as_f64()
            && (p < d0 - 0.5 || p > d1)
        {
            by.entry(e.payload["event"].as_str().unwrap_or("?").to_owned())
                .or_default()
                .push((e.received_s - p) * 1000.0);
        }
    }
    let by_kind: serde_json::Map<String, serde_json::Value> = by
        .into_iter()
        .map(|(k, mut v)| (k, serde_json::json!([pct(&mut v, 0.5), pct(&mut v, 0.99)])))
        .collect();
    serde_json::json!({
        "stations": stations,
        "wearers_per_station": 20,
        "speed": 10,
        "seconds": seconds,
        "viewer_frame_ms": {
            "median": pct(frames, 0.5), "p99": pct(frames, 0.99),
            "max": pct(frames, 1.0), "frames": frames.len(),
        },
        "event_latency_ms": {
            "p50": pct(&mut latencies, 0.5), "p99": pct(&mut latencies, 0.99),
            "max": pct(&mut latencies, 1.0), "events": latencies.len(),
            "made_around_the_restart_left_out": around_restart,
        },
    "latency_ms_p50_p99_by_kind": by_kind,
        "events_by_kind": w.events.iter().fold(std::collections::BTreeMap::<String, usize>::new(), |mut m, e| {
            *m.entry(e.payload["event"].as_str().unwrap_or("?").to_owned()).or_default() += 1;
            m
        }),
        "events_made": all.len(),
        "events_listed": w.events.len(),
        "events_lost": lost,
        "duplicates_not_listed_twice": w.duplicates,
        "still_waiting_at_stations": made.iter().map(|m| m.waiting).sum::<usize>(),
        "sites_seen": w.sites.len(),
        "messages": w.messages,
    })
}

/// Phase 2: one station, the broker away for `outage_s`.
fn outage(dir: &std::path::Path, outage_s: f64) {
    let d = dir.join("outage");
    std::fs::create_dir_all(&d).expect("dir");
    let mut broker = mosquitto::Mosquitto::start(&d, "allow_anonymous true", "");
    let url = broker.url();
    // The viewer subscribes first (its session is kept by the broker through the outage).
    let mut w = Watcher::start(&url, None, Some("pns-bench-outage-viewer".into())).expect("viewer");
    let until = Instant::now() + Duration::from_secs(10);
    while !w.connected() && Instant::now() < until {
        w.poll();
        std::thread::sleep(Duration::from_millis(20));
    }
    broker.stop();
    let stop = Arc::new(AtomicBool::new(false));
    let d = dir.join("outage-station");
    let st = {
        let (url, stop) = (url.clone(), stop.clone());
        std::thread::Builder::new()
            .name("outage station".into())
            .spawn(move || station("outage".into(), url, &d, &stop))
            .expect("thread")
    };
    let away = Instant::now();
    while away.elapsed().as_secs_f64() < outage_s {
        w.poll();
        std::thread::sleep(Duration::from_millis(100));
    }
    broker.run();
    std::thread::sleep(Duration::from_secs(2));
    stop.store(true, Ordering::Relaxed);
    let made = st.join().expect("station");
    let until = Instant::now() + Duration::from_secs(20);
    let all: BTreeSet<String> = made.ids.iter().cloned().collect();
    loop {
        w.poll();
        let seen: BTreeSet<String> = w.events.iter().map(|e| e.id.clone()).collect();
        if all.is_subset(&seen) || Instant::now() > until {
            let out = serde_json::json!({
                    "outage_s": outage_s,
                    "events_by_kind": w.events.iter().fold(std::collections::BTreeMap::<String, usize>::new(), |mut m, e| {
                *m.entry(e.payload["event"].as_str().unwrap_or("?").to_owned()).or_default() += 1;
                m
            }),
            "events_made": all.len(),
                    "events_delivered": all.intersection(&seen).count(),
                    "events_lost": all.difference(&seen).count(),
                    "still_waiting_at_station": made.waiting,
                });
            println!("{}", serde_json::to_string_pretty(&out).expect("json"));
            return;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}
