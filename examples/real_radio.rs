//! Drift correction on real radio: every shared BLE track (real RSSI, synthesised steps), five
//! seeds each with the errors (stride ±0.08, compass ±6°), through the station as
//! `simulate --recorded-track` and `replay --summary` run them. Prints, per track, the p75
//! position error (sampled every second) of plain dead reckoning, of three RSSI-only methods
//! (the strongest receiver; a weighted centroid; the survey's own model maximised on a 0.25 m
//! grid, each from one second's readings) and of the corrected track, with p50 and max of its
//! worst seed; then the medians and worsts, and the filter's CPU time per wearer-day.
//!
//! `cargo run --release --example real_radio [-- TRACK...]` (default: the seven tracks of
//! `data/ble_tracks/trk/`)

use std::path::PathBuf;

use pns_station::cli::simulate::{RecordedArgs, recorded_simulation};
use pns_station::model::fusion::FusionCache;
use pns_station::model::survey::RadioSurvey;
use pns_station::replay::Replay;
use pns_station::sim::recorded::{Devices, Reading, load_devices, load_track};
use pns_station::sim::scenario::station_for;

#[path = "common/mod.rs"]
mod common;

fn percentile(mut v: Vec<f64>, p: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * p).round() as usize]
}

/// The RSSI-only methods' p75 errors: (strongest receiver, weighted centroid, grid maximum
/// likelihood), each position from one second's readings alone.
fn rssi_only(dev: &Devices, readings: &[Reading], survey: Option<&RadioSurvey>) -> [f64; 3] {
    let (p0, exponent, sigma, height) = survey.map_or((-62.0, 1.4, 6.2, 1.0), |s| {
        (s.p0_dbm, s.exponent, s.sigma_db, s.unit_height_m)
    });
    let offset = |k: usize| {
        survey
            .and_then(|s| s.offset_of(&dev.receivers[k].mac))
            .unwrap_or(0.0)
    };
    let level = |r: &Reading| f64::from(r.rssi_dbm) - offset(r.receiver);
    let first = readings[0].t_unix_s;
    let last = readings[readings.len() - 1].t_unix_s;
    let mut errors = [Vec::new(), Vec::new(), Vec::new()];
    let mut now = first + 1.0;
    while now <= last {
        let second: Vec<&Reading> = readings
            .iter()
            .filter(|r| r.t_unix_s > now - 1.0 && r.t_unix_s <= now)
            .collect();
        let truth = readings.iter().rev().find(|r| r.t_unix_s <= now);
        if let (Some(truth), false) = (truth, second.is_empty()) {
            let error = |p: (f64, f64)| (p.0 - truth.truth[0]).hypot(p.1 - truth.truth[1]);
            if let Some(best) = second.iter().max_by(|a, b| level(a).total_cmp(&level(b))) {
                let pos = dev.receivers[best.receiver].pos;
                errors[0].push(error((pos[0], pos[1])));
            }
            let (mut sum_e, mut sum_n, mut sum_w) = (0.0, 0.0, 0.0);
            for r in &second {
                let weight = 10f64.powf(level(r) / 10.0);
                let pos = dev.receivers[r.receiver].pos;
                sum_e += weight * pos[0];
                sum_n += weight * pos[1];
                sum_w += weight;
            }
            errors[1].push(error((sum_e / sum_w, sum_n / sum_w)));
            let mut best = (f64::NEG_INFINITY, (0.0, 0.0));
            for i in 0..=84 {
                for j in 0..=72 {
                    let cell = (f64::from(i) * 0.25, f64::from(j) * 0.25);
                    let ll: f64 = second
                        .iter()
                        .map(|r| {
                            let pos = dev.receivers[r.receiver].pos;
                            let dist = ((pos[0] - cell.0).powi(2)
                                + (pos[1] - cell.1).powi(2)
                                + (pos[2] - height).powi(2))
                            .sqrt()
                            .max(0.5);
                            let z = (level(r) - (p0 - 10.0 * exponent * dist.log10())) / sigma;
                            -2.5 * (z * z / 4.0).ln_1p()
                        })
                        .sum();
                    if ll > best.0 {
                        best = (ll, cell);
                    }
                }
            }
            errors[2].push(error(best.1));
        }
        now += 1.0;
    }
    errors.map(|e| percentile(e, 0.75))
}

/// One track's five seeds.
struct Run {
    raw_p75: Vec<f64>,
    cor_p75: Vec<f64>,
    /// The worst seed's corrected (p75, p50, max).
    worst: (f64, f64, f64),
    survey: Option<RadioSurvey>,
    filter_cpu_s: f64,
    walked_s: f64,
}

/// The tracks that walk any of `track`'s path: a fifth of its true positions or more within
/// 0.5 m of theirs (the track itself among them).
fn retracing(dev: &Devices, tracks: &[PathBuf], track: &std::path::Path) -> Vec<PathBuf> {
    let path = |t: &std::path::Path| -> Vec<[f64; 2]> {
        let (readings, _) = load_track(t, dev).expect("track");
        let mut p: Vec<[f64; 2]> = readings.iter().map(|r| [r.truth[0], r.truth[1]]).collect();
        p.dedup_by(|a, b| (a[0] - b[0]).hypot(a[1] - b[1]) < 0.1);
        p
    };
    let mine = path(track);
    tracks
        .iter()
        .filter(|other| {
            let theirs = path(other);
            let near = mine
                .iter()
                .filter(|a| {
                    theirs
                        .iter()
                        .any(|b| (a[0] - b[0]).hypot(a[1] - b[1]) < 0.5)
                })
                .count();
            5 * near >= mine.len()
        })
        .cloned()
        .collect()
}

fn run_seeds(
    track: &std::path::Path,
    devices: &std::path::Path,
    survey: Option<&std::path::Path>,
) -> Run {
    let mut run = Run {
        raw_p75: Vec::new(),
        cor_p75: Vec::new(),
        worst: (0.0, 0.0, 0.0),
        survey: None,
        filter_cpu_s: 0.0,
        walked_s: 0.0,
    };
    for (seed, stride_error, bias) in common::SEEDS {
        let args = RecordedArgs {
            seed,
            stride_error: Some(stride_error),
            heading_bias_deg: Some(bias),
            radio_calibration: survey.map(std::path::Path::to_path_buf),
        };
        let (sim, _) = recorded_simulation(track, devices, &args).expect("simulate");
        run.survey.clone_from(&sim.site.site.survey);
        let mut replay = Replay::from_bytes(sim.log, station_for(&sim.site)).expect("log");
        replay.run_to_end();
        let st = replay.station();
        let clock = std::time::Instant::now();
        let fusion = FusionCache::of(st);
        run.filter_cpu_s += clock.elapsed().as_secs_f64();
        let (t0, t1) = replay.span_s();
        run.walked_s += t1 - t0;
        let w = st.wearers.values().next().expect("wearer");
        let f = fusion.get(w.config.id).expect("filter");
        let dr = sim
            .truth
            .position_errors(w.config.id, &w.track, w.config.start, t1);
        let cor = sim
            .truth
            .position_errors(w.config.id, &f.track, w.config.start, t1);
        let (dr, cor) = (dr.expect("raw"), cor.expect("corrected"));
        run.raw_p75.push(dr.p75_m);
        run.cor_p75.push(cor.p75_m);
        if cor.p75_m > run.worst.0 {
            run.worst = (cor.p75_m, cor.p50_m, cor.max_m);
        }
    }
    run
}

/// The five seeds of `left_out[0]`, with a survey of every track but those of `left_out`.
fn held_out(
    dev: &Devices,
    tracks: &[PathBuf],
    left_out: &[PathBuf],
    devices: &std::path::Path,
) -> Run {
    let file = common::survey_without(dev, tracks, left_out, &left_out.len().to_string());
    let run = run_seeds(&left_out[0], devices, Some(&file));
    let _ = std::fs::remove_file(&file);
    run
}

/// A track's name without the recording's suffix.
fn short(track: &std::path::Path) -> String {
    track.file_name().map_or_else(String::new, |n| {
        n.to_string_lossy().replace("_all_sensors.mbd.gz", "")
    })
}

/// The medians, worsts and runs over 1.2 m of the two held-out columns.
fn held_out_summary(off_path: &[f64], others: &[f64]) {
    for (what, v) in [
        ("the tracks off each one's path", off_path),
        ("the other six tracks", others),
    ] {
        println!(
            "with the survey of {what}: median corrected p75 {:.2} m, worst {:.2} m, {} of {} \
             runs over 1.2 m",
            percentile(v.to_vec(), 0.5),
            v.iter().copied().fold(0.0, f64::max),
            v.iter().filter(|p| **p > 1.2).count(),
            v.len()
        );
    }
}

/// The tracks named on the command line, or every shared one.
fn tracks_asked(data: &std::path::Path) -> Vec<PathBuf> {
    let tracks: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    if tracks.is_empty() {
        common::ble_tracks(data)
    } else {
        tracks
    }
}

/// The room's survey in a line.
fn print_survey(s: &RadioSurvey) {
    println!(
        "survey: P0 {:.1} dBm, exponent {:.2}, sigma {:.2} dB, {:.1} % beyond 2 sigma, \
         independent over {:.1} s, unit height {:.2} m, {} readings",
        s.p0_dbm,
        s.exponent,
        s.sigma_db,
        100.0 * s.beyond_2_sigma,
        s.correlation_s,
        s.unit_height_m,
        s.readings
    );
}

fn main() {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/ble_tracks");
    let devices = data.join("cnf/tetam.dev");
    let tracks = tracks_asked(&data);
    let dev = load_devices(&devices).expect("devices");
    println!(
        "| track | dead reckoning p75 (5 seeds) | RSSI-only p75: strongest, centroid, grid ML \
         | corrected p75 (5 seeds) | worst seed p50 / max | corrected p75, survey of the other \
         six tracks | corrected p75, survey of the tracks off its path (left out with it) |"
    );
    println!("|---|---|---|---|---|---|---|");
    let (mut corrected, mut raw, mut best_rssi) = (Vec::new(), Vec::new(), Vec::new());
    let mut corrected_loo = Vec::new();
    let mut corrected_off_path = Vec::new();
    let (mut filter_cpu_s, mut walked_s) = (0.0, 0.0);
    let mut survey = None;
    for track in &tracks {
        let name = short(track);
        let (readings, _) = load_track(track, &dev).expect("track");
        let run = run_seeds(track, &devices, None);
        let loo = held_out(&dev, &tracks, std::slice::from_ref(track), &devices);
        corrected_loo.extend(loo.cor_p75.iter().copied());
        // A survey of only the walks that never walked this one's path.
        let mut group = retracing(&dev, &tracks, track);
        group.retain(|t| t != track);
        group.insert(0, track.clone());
        let off_path = held_out(&dev, &tracks, &group, &devices);
        corrected_off_path.extend(off_path.cor_p75.iter().copied());
        let left_with: Vec<String> = group
            .iter()
            .filter(|t| *t != track)
            .map(|t| short(t))
            .collect();
        survey.clone_from(&run.survey);
        filter_cpu_s += run.filter_cpu_s;
        walked_s += run.walked_s;
        let (raw_p75, cor_p75, worst) = (run.raw_p75, run.cor_p75, run.worst);
        let rssi = rssi_only(&dev, &readings, survey.as_ref());
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.2}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        println!(
            "| {name} | {} | {:.2}, {:.2}, {:.2} | {} | {:.2} / {:.2} | {} | {} ({}) |",
            list(&raw_p75),
            rssi[0],
            rssi[1],
            rssi[2],
            list(&cor_p75),
            worst.1,
            worst.2,
            list(&loo.cor_p75),
            list(&off_path.cor_p75),
            if left_with.is_empty() {
                "none".to_owned()
            } else {
                left_with.join(", ")
            }
        );
        best_rssi.push(rssi.iter().copied().fold(f64::INFINITY, f64::min));
        raw.extend(raw_p75);
        corrected.extend(cor_p75);
    }
    let worst = corrected.iter().copied().fold(0.0, f64::max);
    held_out_summary(&corrected_off_path, &corrected_loo);
    println!(
        "\nmedian corrected p75 {:.2} m, worst {worst:.2} m; median dead reckoning {:.2} m; \
         the best of the three RSSI-only methods per track, median {:.2} m",
        percentile(corrected, 0.5),
        percentile(raw, 0.5),
        percentile(best_rssi, 0.5)
    );
    if let Some(s) = &survey {
        print_survey(s);
    }
    println!(
        "filter CPU {filter_cpu_s:.3} s for {walked_s:.0} s of walks: {:.2} s per wearer-day \
         at this reading rate",
        filter_cpu_s / walked_s * 86_400.0
    );
}
