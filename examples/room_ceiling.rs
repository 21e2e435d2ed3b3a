//! The room accuracy a perfect position would get on the shared BLE tracks: each walk's true
//! path fed to the same presence (as a position with no spread: sure once it has been a
//! second or so past the edge) and scored as `replay --summary` scores the corrected track, with the lab's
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
        // (A true position: no spread.)
        let exact = vec![0.0_f32; path.len()];
        if let Some(r) = sim.truth.room_score(
            pns_station::algo::rooms::LEVEL,
            wearer,
            (&st.rooms, &st.told()),
            (&path, &exact),
            |_| true,
            end,
        ) {
            let (share, n) = (r.share, r.samples);
            println!(
                "{}: {share:.3} of {n} s, room changes {} (truly {}), delay median {:.1} s, p90 {:.1} s",
                track.display(),
                r.shown_changes,
                r.true_changes,
                r.delay_quantile_s(0.5).unwrap_or(f64::NAN),
                r.delay_quantile_s(0.9).unwrap_or(f64::NAN)
            );
            hits += share * n as f64;
            all += n;
        }
    }
    println!("all: {:.3} of {all} s", hits / all.max(1) as f64);
}
