//! Simulation speed: `cargo bench --bench simulate`.
//!
//! 20 wearers (care-home-day's four residents, five times over) for two hours of their day,
//! 07:00 to 09:00, when they are up and walking. divan's "item/s" counts simulated seconds per
//! second: the real-time factor (target: >= 1000x for a 24 h day of 20 wearers).

use divan::counter::ItemsCount;
use pns_station::sim::network::Simulation;
use pns_station::sim::scenario::{Activity, Scenario};

fn main() {
    divan::main();
}

fn twenty_wearers() -> Scenario {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/assets/scenarios/care-home-day.ron"
    );
    let mut s = Scenario::load(std::path::Path::new(path)).unwrap_or_else(|e| panic!("{e}"));
    let base = s.wearers.clone();
    s.wearers.clear();
    for k in 0..5u16 {
        for w in &base {
            let mut w = w.clone();
            w.id += 10 * k;
            w.address += u64::from(k) << 16;
            // Start the day at 06:50: skip the night.
            if let Some(Activity::Lie { s } | Activity::TakeOff { s }) = w.schedule.first_mut() {
                *s = 600.0;
            }
            s.wearers.push(w);
        }
    }
    s.duration_s = 7200.0;
    s
}

#[divan::bench(sample_count = 3)]
fn two_hours_of_twenty_wearers(bencher: divan::Bencher) {
    let scenario = twenty_wearers();
    bencher
        .counter(ItemsCount::new(scenario.duration_s as u64))
        .bench(|| {
            let mut sim = Simulation::new(scenario.clone());
            let mut bytes = 0;
            while !sim.is_done() {
                sim.run_until(sim.time_s() + 10.0);
                bytes += sim.take_wire().len();
            }
            bytes
        });
}
