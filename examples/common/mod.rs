//! What the benches and examples share: the day of 20 wearers they measure on, and the
//! process's memory. (Each example uses part of it.)
#![allow(dead_code)]

use std::path::PathBuf;

/// `care-home-day` with its four residents replicated five times over (20 wearers).
pub fn twenty_wearer_day() -> pns_station::sim::scenario::Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/care-home-day.ron"
    );
    pns_station::sim::scenario::Scenario::load(std::path::Path::new(path))
        .unwrap_or_else(|e| panic!("{e}"))
        .replicated(5, 300.0)
}

/// The day's log: simulated once, then read from `target/bench-data/`. Returns the scenario,
/// the cache's path and the log's bytes.
pub fn twenty_wearer_log() -> (pns_station::sim::scenario::Scenario, PathBuf, Vec<u8>) {
    let cache = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/bench-data/day20.pnslog");
    let scenario = twenty_wearer_day();
    if !cache.exists() {
        eprintln!(
            "simulating 24 h of 20 wearers once (cached in {})…",
            cache.display()
        );
        let (log, _) = pns_station::cli::simulate::simulate_to_log(scenario.clone());
        std::fs::create_dir_all(cache.parent().expect("dir")).expect("cache dir");
        std::fs::write(&cache, log).expect("cache");
    }
    let bytes = std::fs::read(&cache).expect("cached log");
    (scenario, cache, bytes)
}

/// A memory figure of this process from `/proc/self/status` (`VmRSS`: resident now;
/// `VmHWM`: the peak), MB.
pub fn memory_mb(key: &str) -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with(key))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

/// The number after `name` on the command line (`--seconds 60`), or `default`.
pub fn arg(name: &str, default: f64) -> f64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// One headless frame (logic, layout, tessellation; no GPU) at time `t`, 1400 × 880 points:
/// its cost, ms, and the delay the app asked before the next repaint.
pub fn paced_frame(
    ctx: &egui::Context,
    app: &mut pns_station::ui::App,
    t: f64,
) -> (f64, std::time::Duration) {
    let input = egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(1400.0, 880.0),
        )),
        time: Some(t),
        ..egui::RawInput::default()
    };
    let start = std::time::Instant::now();
    // The core's step and the drawing, one after the other, as before the core had a
    // thread of its own (the figures stay comparable).
    let out = ctx.run_ui(input, |ui| {
        app.step_core(ui);
        app.ui(ui);
    });
    let delay = out
        .viewport_output
        .get(&egui::ViewportId::ROOT)
        .map_or(std::time::Duration::ZERO, |v| v.repaint_delay);
    let prims = ctx.tessellate(out.shapes, out.pixels_per_point);
    std::hint::black_box(prims);
    (start.elapsed().as_secs_f64() * 1000.0, delay)
}

/// One headless frame at time `t`: its cost, ms.
pub fn frame(ctx: &egui::Context, app: &mut pns_station::ui::App, t: f64) -> f64 {
    paced_frame(ctx, app, t).0
}

/// The shared BLE tracks (`data/ble_tracks/trk/*.mbd.gz` under `data`), sorted.
pub fn ble_tracks(data: &std::path::Path) -> Vec<PathBuf> {
    let mut tracks: Vec<PathBuf> = std::fs::read_dir(data.join("trk"))
        .expect("ble_tracks/trk")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().ends_with(".mbd.gz"))
        .collect();
    tracks.sort();
    tracks
}

/// The room's survey fitted on every track but those `left_out`, written to a temporary file
/// (a survey that never saw the walk it is scored on, or never walked its path).
pub fn survey_without(
    dev: &pns_station::sim::recorded::Devices,
    tracks: &[PathBuf],
    left_out: &[PathBuf],
    tag: &str,
) -> PathBuf {
    use pns_station::model::survey::fit;
    use pns_station::sim::recorded::load_track;
    let mut all = Vec::new();
    for (session, t) in tracks
        .iter()
        .enumerate()
        .filter(|(_, t)| !left_out.contains(t))
    {
        let (readings, _) = load_track(t, dev).expect("track");
        all.extend(readings.iter().map(|r| r.survey(dev, session)));
    }
    let macs: Vec<String> = dev.receivers.iter().map(|r| r.mac.clone()).collect();
    let survey = fit(&all, &macs).expect("fit");
    let path = std::env::temp_dir().join(format!(
        "pns-real-radio-{}-{tag}-{}.ron",
        std::process::id(),
        left_out[0]
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
    ));
    std::fs::write(&path, survey.to_ron()).expect("survey file");
    path
}

/// The real-radio runs' (seed, stride error, compass bias °): the five, the same for
/// `real_radio` and `real_rooms`.
pub const SEEDS: [(u64, f64, f64); 5] = [
    (1, 0.08, 6.0),
    (2, -0.08, 6.0),
    (3, 0.08, -6.0),
    (4, -0.08, -6.0),
    (5, 0.08, -6.0),
];
