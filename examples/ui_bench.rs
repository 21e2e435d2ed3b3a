//! GUI frame cost, headless (logic, layout and tessellation; no GPU):
//! `cargo run --release --example ui_bench`.
//!
//! On a 24 h log of 20 wearers (the `station_bench` cache, or simulated here once): frames at
//! 60 Hz until the corrected tracks' worker has finished the day (`fusion_catch_up_whole_day_s`
//! from the app's opening, and those frames' times); the whole day's tracks shown ("whole
//! day"), a wearer selected, 300 frames at the end of the day; then
//! replay at 3600x from 07:00 for 600 frames of 16.7 ms each. Prints one JSON object with the
//! median, p99 and max frame time of each.

use std::time::Instant;

use pns_station::app::{Feed, Log};
use pns_station::replay::Replay;
use pns_station::sim::scenario::station_for;
use pns_station::ui::{App, Command, Persisted};

#[path = "common/mod.rs"]
mod common;

fn stats(mut v: Vec<f64>) -> serde_json::Value {
    v.sort_by(f64::total_cmp);
    let p = |q: f64| v[((v.len() as f64 - 1.0) * q) as usize];
    serde_json::json!({"median_ms": p(0.5), "p99_ms": p(0.99), "max_ms": p(1.0)})
}

fn main() {
    let (scenario, cache, bytes) = common::twenty_wearer_log();
    let replay = Replay::from_bytes(bytes, station_for(&scenario)).expect("log");
    let (t0, t1) = replay.span_s();
    let mut log = Log::of_replay(replay, cache.clone());
    log.seek(t1);
    let persisted = Persisted {
        track_minutes: 0,
        ..Persisted::default()
    };
    let dir = std::env::temp_dir().join("pns-ui-bench");
    // The corrected tracks start on their worker as the app opens the log; the window's
    // frames go on meanwhile as eframe would run them: when the app asks for a repaint, and
    // no faster than 60 Hz (vsync).
    let catch_up = Instant::now();
    let mut app = App::new(persisted, Feed::Log(Box::new(log)), dir.join("wearers.ron"));
    app.commands.push(Command::Select(1));
    let ctx = egui::Context::default();
    let mut t = 0.0;
    let mut catch_up_frames = Vec::new();
    loop {
        let (ms, delay) = common::paced_frame(&ctx, &mut app, t);
        catch_up_frames.push(ms);
        if app.session().tracks_caught_up() || catch_up_frames.len() > 5000 {
            break;
        }
        let wait = delay.as_secs_f64().max(1.0 / 60.0 - ms / 1000.0).max(0.0);
        std::thread::sleep(std::time::Duration::from_secs_f64(wait));
        t += (ms / 1000.0 + wait).max(1.0 / 60.0);
    }
    let fusion_catch_up_s = catch_up.elapsed().as_secs_f64();
    let mut still = Vec::new();
    for _ in 0..300 {
        t += 1.0 / 60.0;
        still.push(common::frame(&ctx, &mut app, t));
    }
    // Replay at 3600x from 07:00.
    if let Feed::Log(l) = &mut app.session().feed {
        l.seek((t0 / 86_400.0).floor() * 86_400.0 + 7.0 * 3600.0);
        l.playback.speed = 3600.0;
        l.playback.playing = true;
    }
    let mut playing = Vec::new();
    for _ in 0..600 {
        t += 1.0 / 60.0;
        playing.push(common::frame(&ctx, &mut app, t));
    }
    println!(
        "{}",
        serde_json::json!({
            "wearers": 20,
            "fusion_catch_up_whole_day_s": fusion_catch_up_s,
            "fusion_catch_up_frames": catch_up_frames.len(),
            "catch_up_frame": stats(catch_up_frames),
            "whole_day_tracks_frame": stats(still),
            "replay_3600x_frame": stats(playing),
        })
    );
}
