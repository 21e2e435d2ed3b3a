//! Drift correction on real radio: every shared BLE track (real RSSI, synthesised steps), five
//! seeds each with the errors (stride ±0.08, compass ±6°), through the station as
//! `simulate --recorded-track` and `replay --summary` run them. Prints, per track, the p75
//! position error of plain dead reckoning, of the best RSSI-only method (the survey's model
//! on a 0.25 m grid, each second's readings alone, and the strongest-receiver and weighted-
//! centroid positions), and of the corrected track; then the medians and worsts, and the
//! filter's CPU time.
//!
//! `cargo run --release --example real_radio [-- TRACK...]` (default: the seven tracks of
//! `../shared/data/ble_tracks/trk/`)

use std::path::{Path, PathBuf};

use pns_station::cli::simulate::{RecordedArgs, recorded_simulation};
use pns_station::model::fusion::FusionCache;
use pns_station::model::site::station_for;
use pns_station::replay::Replay;
use pns_station::sim::recorded;

const SEEDS: [(u64, f64, f64); 5] = [
    (1, 0.08, 6.0),
    (2, -0.08, 6.0),
    (3, 0.08, -6.0),
    (4, -0.08, -6.0),
    (5, 0.08, -6.0),
];

fn p75(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * 0.75).round() as usize]
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// RSSI-only positions, once a second from that second's readings: (strongest receiver,
/// weighted centroid, maximum likelihood on a grid with the survey's model) p75 errors.
fn rssi_only(
    dev: &recorded::Devices,
    readings: &[recorded::Reading],
    survey: Option<&pns_station::model::survey::RadioSurvey>,
) -> (f64, f64, f64) {
    let (p0, n, sigma, h) = survey.map_or((-62.0, 1.4, 6.2, 1.0), |s| {
        (s.p0_dbm, s.exponent, s.sigma_db, s.unit_height_m)
    });
    let off = |k: usize| {
        survey
            .and_then(|s| s.offset_of(&dev.receivers[k].mac))
            .unwrap_or(0.0)
    };
    let t0 = readings[0].t_unix_s;
    let t1 = readings[readings.len() - 1].t_unix_s;
    let (mut e_s, mut e_c, mut e_ml) = (Vec::new(), Vec::new(), Vec::new());
    let mut t = t0 + 1.0;
    while t <= t1 {
        let win: Vec<&recorded::Reading> = readings
            .iter()
            .filter(|r| r.t_unix_s > t - 1.0 && r.t_unix_s <= t)
            .collect();
        if let Some(last) = readings.iter().rev().find(|r| r.t_unix_s <= t)
            && !win.is_empty()
        {
            let truth = (last.truth[0], last.truth[1]);
            let err = |p: (f64, f64)| (p.0 - truth.0).hypot(p.1 - truth.1);
            let best = win
                .iter()
                .max_by(|a, b| {
                    (f64::from(a.rssi_dbm) - off(a.receiver))
                        .total_cmp(&(f64::from(b.rssi_dbm) - off(b.receiver)))
                })
                .unwrap();
            let rp = dev.receivers[best.receiver].pos;
            e_s.push(err((rp[0], rp[1])));
            let (mut sx, mut sy, mut sw) = (0.0, 0.0, 0.0);
            for r in &win {
                let w = 10f64.powf((f64::from(r.rssi_dbm) - off(r.receiver)) / 10.0);
                let p = dev.receivers[r.receiver].pos;
                sx += w * p[0];
                sy += w * p[1];
                sw += w;
            }
            e_c.push(err((sx / sw, sy / sw)));
            let mut best = (f64::NEG_INFINITY, (0.0, 0.0));
            for i in 0..=84 {
                for j in 0..=72 {
                    let (x, y) = (f64::from(i) * 0.25, f64::from(j) * 0.25);
                    let mut ll = 0.0;
                    for r in &win {
                        let p = dev.receivers[r.receiver].pos;
                        let d = ((p[0] - x).powi(2) + (p[1] - y).powi(2) + (p[2] - h).powi(2))
                            .sqrt()
                            .max(0.5);
                        let z = (f64::from(r.rssi_dbm)
                            - (p0 + off(r.receiver) - 10.0 * n * d.log10()))
                            / sigma;
                        ll -= 2.5 * (z * z / 4.0).ln_1p();
                    }
                    if ll > best.0 {
                        best = (ll, (x, y));
                    }
                }
            }
            e_ml.push(err(best.1));
        }
        t += 1.0;
    }
    (p75(e_s), p75(e_c), p75(e_ml))
}

fn main() {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/data/ble_tracks");
    let devices = data.join("cnf/tetam.dev");
    let mut tracks: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    if tracks.is_empty() {
        tracks = std::fs::read_dir(data.join("trk"))
            .expect("ble_tracks/trk")
            .flatten()
            .map(|e| e.path())
            .filter(|p| p.to_string_lossy().ends_with(".mbd.gz"))
            .collect();
        tracks.sort();
    }
    let dev = recorded::load_devices(&devices).expect("devices");
    println!(
        "track: raw p75 x5 | rssi-only p75 (strongest, centroid, grid ML) | corrected p75 x5 (p50 / max of the worst seed)"
    );
    let (mut all_c, mut all_raw, mut best_rssi) = (Vec::new(), Vec::new(), Vec::new());
    let mut cpu = 0.0;
    let mut track_s = 0.0;
    for track in &tracks {
        let name = track
            .file_name()
            .unwrap()
            .to_string_lossy()
            .replace("_all_sensors.mbd.gz", "");
        let (readings, _) = recorded::load_track(track, &dev).expect("track");
        let mut raw = Vec::new();
        let mut cor = Vec::new();
        let mut worst = (0.0, 0.0, 0.0);
        let mut survey = None;
        for (seed, se, hb) in SEEDS {
            let (sim, _) = recorded_simulation(
                track,
                &devices,
                &RecordedArgs {
                    seed,
                    stride_error: Some(se),
                    heading_bias_deg: Some(hb),
                    radio_calibration: None,
                },
            )
            .expect("simulate");
            survey.clone_from(&sim.site.site.survey);
            let mut r = Replay::from_bytes(sim.log, station_for(&sim.site)).expect("log");
            r.run_to_end();
            let st = r.station();
            let t = std::time::Instant::now();
            let fusion = FusionCache::of(st);
            cpu += t.elapsed().as_secs_f64();
            let end = r.span_s().1;
            let w = st.wearers.values().next().expect("wearer");
            track_s += end - r.span_s().0;
            let e_raw = sim
                .truth
                .position_errors(w.config.id, &w.track, w.config.start, end)
                .expect("raw");
            let f = fusion.get(w.config.id).expect("filter");
            let e = sim
                .truth
                .position_errors(w.config.id, &f.track, w.config.start, end)
                .expect("corrected");
            raw.push(e_raw.p75_m);
            cor.push(e.p75_m);
            if e.p75_m > worst.0 {
                worst = (e.p75_m, e.p50_m, e.max_m);
            }
        }
        let (s, c, ml) = rssi_only(&dev, &readings, survey.as_ref());
        let fmt = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.2}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        println!(
            "{name}: raw {} | rssi-only {s:.2} {c:.2} {ml:.2} | corrected {} ({:.2} / {:.2})",
            fmt(&raw),
            fmt(&cor),
            worst.1,
            worst.2
        );
        best_rssi.push(s.min(c).min(ml));
        all_raw.extend(raw);
        all_c.extend(cor);
    }
    let worst = all_c.iter().copied().fold(0.0, f64::max);
    println!(
        "median corrected p75 {:.2} m, worst {worst:.2} m; median raw {:.2} m; best RSSI-only median {:.2} m",
        median(all_c.clone()),
        median(all_raw),
        median(best_rssi)
    );
    println!(
        "filter CPU {:.3} s for {:.0} s of tracks: {:.3} s per wearer-day",
        cpu,
        track_s,
        cpu / track_s * 86400.0
    );
    let _ = Path::new(".");
}
