//! Station-core speed, measured as a `--release` example:
//! `cargo run --release --example station_bench`.
//!
//! 1. decode + model update, messages per second, on an 8 MB realistic stream;
//! 2. a 24 h log of 20 wearers (simulated once and cached in target/): open and index time,
//!    seek time to random times (p50, max), and peak memory (`VmHWM`) of the whole process;
//!    and the drift correction's CPU time over the whole day (per wearer-day);
//! 3. latency from bytes written to a pseudo-terminal to the model updated, through the real
//!    link thread: p50, p99, max over 2,000 frames.
//!
//! Prints one JSON object.

use std::io::Write as _;
use std::time::{Duration, Instant};

use pns_station::link::{LinkConfig, LinkEvent, LinkHandle};
use pns_station::model::Station;
use pns_station::protocol::xbee::{ApiMode, Frame};
use pns_station::protocol::{Decoder, pns};
use pns_station::replay::Replay;
use pns_station::sim::scenario::station_for;

#[path = "common/mod.rs"]
mod common;

fn peak_rss_mb() -> f64 {
    common::memory_mb("VmHWM:")
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[allow(clippy::too_many_lines)] // three measurements read top to bottom
fn main() {
    // 1. decode + model.
    let (wire, packets) = pns_station::sample::stream(1, 8 << 20, ApiMode::Escaped);
    let mut rates = Vec::new();
    for _ in 0..5 {
        let t = Instant::now();
        let mut dec = Decoder::new(ApiMode::Escaped);
        let mut st = Station::default();
        for chunk in wire.chunks(4096) {
            dec.push(chunk);
            while let Some(ev) = dec.next_event() {
                st.apply(1.0e9, &ev);
            }
        }
        std::hint::black_box(&st);
        rates.push(packets.len() as f64 / t.elapsed().as_secs_f64());
    }
    let decode_model_msgs_per_s = median(&mut rates);

    // 2. A day of 20 wearers.
    let (scenario, _, bytes) = common::twenty_wearer_log();
    let log_mb = bytes.len() as f64 / 1e6;
    let rss_before = peak_rss_mb();
    let t = Instant::now();
    let mut replay = Replay::from_bytes(bytes, station_for(&scenario)).expect("log");
    let open_s = t.elapsed().as_secs_f64();
    let (t0, t1) = replay.span_s();
    let mut rng = pns_station::rng::Rng::new(7);
    let mut seeks = Vec::new();
    for _ in 0..200 {
        let target = t0 + rng.f64() * (t1 - t0);
        let t = Instant::now();
        replay.seek(target);
        seeks.push(t.elapsed().as_secs_f64() * 1000.0);
    }
    let seek_max_ms = seeks.iter().copied().fold(0.0, f64::max);
    let seek_p50_ms = median(&mut seeks);
    let rss_after = peak_rss_mb();
    // The drift correction over the whole day, every wearer (the GUI runs it as a view).
    replay.seek(t1);
    let t = Instant::now();
    let fusion = pns_station::model::fusion::FusionCache::of(replay.station());
    let fusion_s = t.elapsed().as_secs_f64();
    let wearers = replay.station().wearers.len().max(1) as f64;
    let relays: usize = replay
        .station()
        .wearers
        .values()
        .map(|w| w.fusion_inputs.len())
        .sum();
    drop(fusion);

    // 3. Latency through a real pseudo-terminal and the link thread.
    let (mut master, slave) = serialport::TTYPort::pair().expect("pty");
    let path = serialport::SerialPort::name(&slave).expect("name");
    let link = LinkHandle::start(LinkConfig::new(&path), || {}).expect("link");
    while !matches!(
        link.recv_timeout(Duration::from_secs(5)),
        Some(LinkEvent::Connected(_))
    ) {}
    std::thread::sleep(Duration::from_millis(100));
    let mut station = Station::default();
    let mut lat = Vec::new();
    for i in 0..2000u32 {
        let m = pns::Message {
            header: pns::Header {
                node: 1,
                seq: i as u16,
                time_ms: i * 20,
            },
            body: pns::Body::Activity(pns::Activity {
                minute: i,
                counts: 100,
                steps: 0,
            }),
        };
        let mut out = Vec::new();
        Frame::ZigbeeRx {
            src64: 1,
            src16: 2,
            options: 1,
            data: &m.to_bytes(),
        }
        .encode(ApiMode::Escaped, &mut out);
        let sent = Instant::now();
        master.write_all(&out).expect("write");
        loop {
            match link.recv_timeout(Duration::from_secs(1)) {
                Some(LinkEvent::Events(b)) => {
                    for (t, ev) in &b {
                        station.apply(*t, ev);
                    }
                    break;
                }
                Some(_) => {}
                None => panic!("no event"),
            }
        }
        lat.push(sent.elapsed().as_secs_f64() * 1000.0);
        std::thread::sleep(Duration::from_millis(2));
    }
    lat.sort_by(f64::total_cmp);
    let p = |q: f64| lat[((lat.len() as f64 - 1.0) * q) as usize];
    drop(link);
    drop(slave);
    println!(
        "{}",
        serde_json::json!({
            "decode_model_msgs_per_s": decode_model_msgs_per_s.round(),
            "day_log_mb": (log_mb * 10.0).round() / 10.0,
            "open_index_s": (open_s * 1000.0).round() / 1000.0,
            "seek_p50_ms": (seek_p50_ms * 100.0).round() / 100.0,
            "seek_max_ms": (seek_max_ms * 100.0).round() / 100.0,
            "peak_rss_mb_before_open": rss_before.round(),
            "peak_rss_mb_after_open_and_seeks": rss_after.round(),
            "fusion_whole_day_s": (fusion_s * 1000.0).round() / 1000.0,
            "fusion_s_per_wearer_day": (fusion_s / wearers * 1000.0).round() / 1000.0,
            "fusion_inputs": relays,
            "pty_to_model_latency_ms": {"p50": p(0.5), "p99": p(0.99), "max": p(1.0)},
        })
    );
}
