//! The drift correction's CPU time over the 20-wearer day of `station_bench` alone (for a
//! profiler), with the site's walls and, side by side in the same run, without them:
//! `cargo run --release --example fusion_bench`.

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
    let mut station = replay.station().clone();
    let n = station.wearers.len().max(1) as f64;
    let walled = station.walls.is_some();
    let time = |station: &pns_station::model::Station| {
        let t = std::time::Instant::now();
        let fusion = pns_station::model::fusion::FusionCache::of(station);
        let s = t.elapsed().as_secs_f64();
        drop(fusion);
        s
    };
    let with = time(&station);
    station.walls = None;
    let without = time(&station);
    println!(
        "{{\"fusion_whole_day_s\": {with:.3}, \"fusion_s_per_wearer_day\": {:.3}, \
         \"walls\": {walled}, \"without_walls_whole_day_s\": {without:.3}}}",
        with / n
    );
}
