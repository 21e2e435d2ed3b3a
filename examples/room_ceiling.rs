//! The room accuracy a perfect position would get on the shared BLE tracks: each walk's true
//! path fed to the same presence (0.5 m past a room's edge and 5 s there, or 1 m past and
//! 1 s) and scored as `replay --summary` scores the corrected track, with the lab's
//! quadrants (`assets/sites/ble-lab.ron`). What the hysteresis costs, whatever the filter:
//! `cargo run --release --example room_ceiling`.

use std::path::PathBuf;

use pns_station::cli::simulate::{RecordedArgs, recorded_simulation};
use pns_station::replay::Replay;
use pns_station::sim::scenario::station_for;

#[path = "common/mod.rs"]
mod common;

fn main() {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/ble_tracks");
    let tracks = common::ble_tracks(&data);
    let (mut hits, mut all) = (0.0, 0usize);
    for track in &tracks {
        let args = RecordedArgs {
            seed: 1,
            stride_error: None,
            heading_bias_deg: None,
            radio_calibration: None,
        };
        let (sim, _) =
            recorded_simulation(track, &data.join("cnf/tetam.dev"), &args).expect("simulate");
        let replay = Replay::from_bytes(sim.log.clone(), station_for(&sim.site)).expect("log");
        let st = replay.station();
        let Some(&wearer) = st.wearers.keys().next() else {
            continue;
        };
        let t0 = sim.truth.start_unix_s as f64;
        let path: Vec<(f64, f64, f64)> = sim
            .truth
            .track
            .iter()
            .filter(|p| p.wearer == wearer)
            .map(|p| (t0 + p.t_s, p.east_m, p.north_m))
            .collect();
        let end = path.last().map_or(t0, |p| p.0);
        if let Some((share, n)) = sim
            .truth
            .room_accuracy(wearer, &st.rooms, &path, |_| true, end)
        {
            println!("{}: {share:.3} of {n} s", track.display());
            hits += share * n as f64;
            all += n;
        }
    }
    println!("all: {:.3} of {all} s", hits / all.max(1) as f64);
}
