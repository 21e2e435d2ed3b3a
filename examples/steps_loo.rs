//! How the default step detector's rules' settings are chosen: by leaving each walk out in
//! turn. `cargo run --release --example steps_loo` (data from `data`, or `PNS_DATA_DIR`).
//!
//! Over the 17 truth-file walks and the gaitmap walk's two feet, each walk as recorded and
//! resampled to 25, 50 and 100 Hz, against its checked truth (the foot switches' count less
//! their bounces and scuffs plus their missed landings, `algo::switches`; the listed count
//! where a walk has no switches; 58 for the feet), every setting of the grid below is scored.
//! For each walk the setting chosen on the others (fewest walk-rates outside ±2 %, then the
//! lowest mean absolute error; of equals the first in the grid's order, which starts with no
//! turn limit, the loosest stride ratio and no last-step rule) scores it. The two feet are one
//! walk: each is left out with the other. Prints the table of `docs/accuracy.md`, the
//! left-out means, and the setting chosen on all walks beside the one that ships.

use std::path::{Path, PathBuf};

use pns_station::algo::Sample;
use pns_station::algo::resample::resample;
use pns_station::algo::steps::{StepParams, StepTuning, tuned_steps};
use pns_station::recording::{load, switches_beside, truth_walks};

/// One walk: its name, whether a truth file lists it, its true steps, and its samples as
/// recorded and at 25, 50 and 100 Hz.
struct Walk {
    name: String,
    /// Walks of one group are left out together (the two feet of one walk).
    group: String,
    listed: bool,
    truth: f64,
    inputs: Vec<Vec<Sample>>,
}

const RATES: [Option<f64>; 4] = [None, Some(25.0), Some(50.0), Some(100.0)];

fn walks(data: &Path) -> Vec<Walk> {
    let mut out = Vec::new();
    let inputs = |s: &[Sample]| -> Vec<Vec<Sample>> {
        RATES
            .iter()
            .map(|r| r.map_or_else(|| s.to_vec(), |r| resample(s, r)))
            .collect()
    };
    for w in truth_walks(data).unwrap_or_else(|e| panic!("{e:#}")) {
        let switches = switches_beside(&w.path).unwrap_or_else(|e| panic!("{e:#}"));
        let truth = switches.map_or(w.listed as f64, |c| c.checked() as f64);
        let name = w
            .path
            .parent()
            .filter(|_| switches.is_some())
            .and_then(Path::file_name)
            .or_else(|| w.path.file_name())
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let rec = load(&w.path, None, None).expect("loads");
        out.push(Walk {
            group: name.clone(),
            name,
            listed: true,
            truth,
            inputs: inputs(&rec.samples),
        });
    }
    for sensor in ["left_sensor", "right_sensor"] {
        let rec = load(
            &data.join("gaitmap_foot_example/imu_sample.csv.gz"),
            None,
            Some(sensor),
        )
        .expect("loads");
        out.push(Walk {
            group: "gaitmap_foot_example".to_owned(),
            name: format!("foot_{sensor}"),
            listed: false,
            truth: 58.0,
            inputs: inputs(&rec.samples),
        });
    }
    out
}

/// One setting of the grid: onset stride ratio, onset steps, first-step slack, last-step
/// rule (level, window).
#[derive(Clone, Copy, PartialEq)]
struct Setting {
    tuning: StepTuning,
    min_bout: usize,
}

impl Setting {
    fn label(&self) -> String {
        let t = &self.tuning;
        let tail = t.tail.map_or_else(
            || "no last-step rule".to_owned(),
            |(l, w)| format!("{l} h, {:.0} %", 100.0 * w),
        );
        let turn = t
            .turn_deg
            .map_or_else(|| "any turn".to_owned(), |d| format!("turn ≤ {d}°"));
        format!(
            "{}×, {} steps, {}, {tail}, {turn}",
            t.regularity, self.min_bout, t.onset_slack
        )
    }
}

/// The unit's turn over a walk's onset: no limit, or one of these (degrees). `PNS_TURNS`
/// (comma-separated, `none` for no limit) sets them.
fn turns() -> Vec<Option<f64>> {
    std::env::var("PNS_TURNS").map_or_else(
        |_| vec![None, Some(30.0), Some(45.0), Some(60.0)],
        |v| v.split(',').map(|x| x.trim().parse().ok()).collect(),
    )
}

fn grid() -> Vec<Setting> {
    let mut out = Vec::new();
    for regularity in [1.2, 1.3, 1.4, 1.6] {
        for min_bout in [4, 5] {
            for onset_slack in [0.2, 0.3] {
                let tails = [None, Some((0.3, 0.2)), Some((0.3, 0.3)), Some((0.5, 0.2))];
                for tail in tails.into_iter().chain([Some((0.5, 0.3))]) {
                    for turn_deg in turns() {
                        out.push(Setting {
                            tuning: StepTuning {
                                regularity,
                                onset_slack,
                                tail,
                                turn_deg,
                            },
                            min_bout,
                        });
                    }
                }
            }
        }
    }
    out
}

/// Per cent error of each walk at each rate, for one setting.
fn errors(s: &Setting, walks: &[Walk]) -> Vec<[f64; 4]> {
    let params = StepParams {
        min_bout: s.min_bout,
        ..StepParams::default()
    };
    walks
        .iter()
        .map(|w| {
            let mut e = [0.0; 4];
            for (k, input) in w.inputs.iter().enumerate() {
                let n = tuned_steps(input, params, s.tuning).len() as f64;
                e[k] = 100.0 * (n - w.truth) / w.truth;
            }
            e
        })
        .collect()
}

/// A setting's score on the walks `on`: walk-rates outside ±2 %, then mean absolute error.
fn score(errs: &[[f64; 4]], on: impl Iterator<Item = usize>) -> (usize, f64) {
    let (mut outside, mut sum, mut n) = (0, 0.0, 0);
    for w in on {
        for e in errs[w] {
            outside += usize::from(e.abs() > 2.0);
            sum += e.abs();
            n += 1;
        }
    }
    (outside, sum / f64::from(n.max(1)))
}

/// The mean absolute error at each rate.
fn means(errs: &[[f64; 4]]) -> [f64; 4] {
    let mut m = [0.0; 4];
    for e in errs {
        for (m, e) in m.iter_mut().zip(e) {
            *m += e.abs() / errs.len() as f64;
        }
    }
    m
}

/// The setting (an index of `all`) with the best score on `on`; the first of equals.
fn choose(all: &[Vec<[f64; 4]>], on: &[usize]) -> usize {
    let mut best = (0, (usize::MAX, f64::INFINITY));
    for (k, errs) in all.iter().enumerate() {
        let s = score(errs, on.iter().copied());
        if s.0 < best.1.0 || (s.0 == best.1.0 && s.1 < best.1.1 - 1e-9) {
            best = (k, s);
        }
    }
    best.0
}

fn main() {
    let data = std::env::var_os("PNS_DATA_DIR").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data"),
        PathBuf::from,
    );
    let walks = walks(&data);
    let grid = grid();
    let all: Vec<Vec<[f64; 4]>> = grid.iter().map(|s| errors(s, &walks)).collect();
    println!(
        "| walk | setting chosen on the others | as recorded | at 25 Hz | at 50 Hz | at 100 Hz |"
    );
    println!("|---|---|---|---|---|---|");
    let mut left_out = Vec::new();
    let every: Vec<usize> = (0..walks.len()).collect();
    let on_all = choose(&all, &every);
    let mut same = 0;
    for (w, walk) in walks.iter().enumerate() {
        let others: Vec<usize> = every
            .iter()
            .copied()
            .filter(|&k| walks[k].group != walk.group)
            .collect();
        let k = choose(&all, &others);
        same += usize::from(k == on_all);
        let e = all[k][w];
        println!(
            "| {} | {} | {:+.1} % | {:+.1} % | {:+.1} % | {:+.1} % |",
            walk.name,
            grid[k].label(),
            e[0],
            e[1],
            e[2],
            e[3]
        );
        if walk.listed {
            left_out.push(e);
        }
    }
    let m = means(&left_out);
    println!();
    println!(
        "left out, mean absolute error over the {} truth-file walks: {:.2} % as recorded, {:.2} % at 25 Hz, {:.2} % at 50 Hz, {:.2} % at 100 Hz; walk-rates outside ±2 %: {}",
        left_out.len(),
        m[0],
        m[1],
        m[2],
        m[3],
        left_out.iter().flatten().filter(|e| e.abs() > 2.0).count()
    );
    let shipped = Setting {
        tuning: StepTuning::default(),
        min_bout: StepParams::default().min_bout,
    };
    let listed: Vec<usize> = every.iter().copied().filter(|&k| walks[k].listed).collect();
    // The shipped setting is scored already when the grid holds it.
    let shipped_errs = grid
        .iter()
        .position(|g| *g == shipped)
        .map_or_else(|| errors(&shipped, &walks), |k| all[k].clone());
    for (what, s, errs) in [
        ("chosen on all walks", grid[on_all], &all[on_all]),
        ("shipped", shipped, &shipped_errs),
    ] {
        let (outside, _) = score(errs, every.iter().copied());
        let truth_files: Vec<[f64; 4]> = listed.iter().map(|&k| errs[k]).collect();
        let m = means(&truth_files);
        println!(
            "{what}: {}; over the truth-file walks {:.2} / {:.2} / {:.2} / {:.2} % (as recorded / 25 / 50 / 100 Hz); walk-rates outside ±2 %, the feet too: {outside}",
            s.label(),
            m[0],
            m[1],
            m[2],
            m[3],
        );
    }
    println!(
        "{same} of the {} left-out choices are the setting chosen on all walks; it is {}the shipped one",
        walks.len(),
        if grid[on_all] == shipped { "" } else { "NOT " }
    );
}
