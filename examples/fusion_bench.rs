//! The drift correction's CPU time over the 20-wearer day of `station_bench` alone (for a
//! profiler): `cargo run --release --example fusion_bench`.

#[path = "common/mod.rs"]
mod common;

fn main() {
    let (scenario, _, bytes) = common::twenty_wearer_log();
    let mut replay = pns_station::replay::Replay::from_bytes(
        bytes,
        pns_station::sim::scenario::station_for(&scenario),
    )
    .expect("log");
    replay.run_to_end();
    let t = std::time::Instant::now();
    let fusion = pns_station::model::fusion::FusionCache::of(replay.station());
    let s = t.elapsed().as_secs_f64();
    let n = replay.station().wearers.len().max(1) as f64;
    println!(
        "{{\"fusion_whole_day_s\": {s:.3}, \"fusion_s_per_wearer_day\": {:.3}}}",
        s / n
    );
    drop(fusion);
}
