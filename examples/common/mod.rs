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
