//! Step-count accuracy of the paper's method and the default method on every real walk in
//! `data` (or `PNS_DATA_DIR`): `cargo run --release --example accuracy`.
//!
//! Prints a Markdown table (the one in docs/accuracy.md) and the mean absolute error per method.

use std::path::{Path, PathBuf};

use pns_station::algo::resample::{median_rate_hz, resample};
use pns_station::algo::steps::{PaperDetector, StepParams, default_steps, paper_steps};
use pns_station::algo::switches::SwitchCheck;
use pns_station::recording::{load, switches_beside, truth_walks};

struct Walk {
    file: PathBuf,
    label: String,
    sensor: Option<&'static str>,
    truth: u64,
    /// Listed in a truth file (the targets are over these).
    listed: bool,
}

/// The default method's counts of one walk: as recorded, then at each resample rate.
struct Counted {
    label: String,
    truth: u64,
    listed: bool,
    default: Vec<usize>,
    /// The walk's foot switches, checked (Oxford optimisation walks).
    switches: Option<SwitchCheck>,
}

fn walks(data: &Path) -> Vec<Walk> {
    let mut out: Vec<Walk> = truth_walks(data)
        .unwrap_or_else(|e| panic!("{e:#}"))
        .into_iter()
        .map(|w| {
            let mut parts = w.file.split('/');
            let folder = parts.nth(1).unwrap_or("");
            Walk {
                label: format!("{} ({})", w.placement, parts.next().unwrap_or(folder)),
                file: w.path,
                sensor: None,
                truth: w.listed,
                listed: true,
            }
        })
        .collect();
    // gaitmap: one IMU on each foot; 28 left and 30 right hand-labelled strides, so the walk
    // has 58 steps, and each foot's sensor should report them all.
    for sensor in ["left_sensor", "right_sensor"] {
        out.push(Walk {
            file: data.join("gaitmap_foot_example/imu_sample.csv.gz"),
            label: format!("foot ({sensor})"),
            sensor: Some(sensor),
            truth: 58,
            listed: false,
        });
    }
    out
}

/// The paper's method on the walk resampled to each rate.
fn paper_counts(rec: &pns_station::recording::Recording, rates: &[f64]) -> Vec<usize> {
    rates
        .iter()
        .map(|rate| {
            let a: Vec<[f64; 3]> = resample(&rec.samples, *rate)
                .iter()
                .map(|s| s.a_g)
                .collect();
            paper_steps(
                &a,
                PaperDetector::DEFAULT_WINDOW,
                PaperDetector::DEFAULT_THRESHOLD_G2,
            )
            .len()
        })
        .collect()
}

fn pct(got: usize, truth: u64) -> f64 {
    100.0 * (got as f64 - truth as f64) / truth as f64
}

fn main() {
    let data = std::env::var_os("PNS_DATA_DIR").map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data"),
        PathBuf::from,
    );
    let rates = [25.0, 50.0, 100.0];
    println!(
        "| walk | rate in | true | paper 25 Hz | paper 50 Hz | paper 100 Hz | default | default err | default, input at 25 Hz | at 50 Hz | at 100 Hz |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    // Per column: the absolute errors of the truth files' walks, and of every walk.
    let mut abs = vec![Vec::new(); 2 * rates.len() + 1];
    let mut all = vec![Vec::new(); 2 * rates.len() + 1];
    let mut outside = Vec::new();
    let mut counted = Vec::new();
    for w in walks(&data) {
        let rec = match load(&w.file, None, w.sensor) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("skipping: {e}");
                continue;
            }
        };
        let mut note = |k: usize, e: f64, what: String| {
            all[k].push(e.abs());
            if w.listed {
                abs[k].push(e.abs());
                if e.abs() > 3.0 && k >= rates.len() {
                    outside.push(format!("{} {what} {e:+.1} %", w.label));
                }
            }
        };
        let mut cells = Vec::new();
        for (k, n) in paper_counts(&rec, &rates).into_iter().enumerate() {
            let e = pct(n, w.truth);
            note(k, e, "paper".into());
            cells.push(format!("{n} ({e:+.1} %)"));
        }
        let n = default_steps(&rec.samples, StepParams::default()).len();
        let e = pct(n, w.truth);
        note(rates.len(), e, "as recorded".into());
        // The same walk as a slower or faster unit would have recorded it.
        let mut at = Vec::new();
        let mut default = vec![n];
        for (k, rate) in rates.iter().enumerate() {
            let m = default_steps(&resample(&rec.samples, *rate), StepParams::default()).len();
            let e = pct(m, w.truth);
            note(rates.len() + 1 + k, e, format!("at {rate} Hz"));
            at.push(format!("{m} ({e:+.1} %)"));
            default.push(m);
        }
        println!(
            "| {} | {:.0} Hz | {} | {} | {n} | {e:+.1} % | {} |",
            w.label,
            median_rate_hz(&rec.samples),
            w.truth,
            cells.join(" | "),
            at.join(" | ")
        );
        counted.push(Counted {
            label: w.label.clone(),
            truth: w.truth,
            listed: w.listed,
            default,
            switches: switches(&w.file),
        });
    }
    summary(&abs, &all, &outside);
    checked_table(&counted, &rates);
}

/// The mean absolute errors per column and the walks outside ±3 %.
fn summary(abs: &[Vec<f64>], all: &[Vec<f64>], outside: &[String]) {
    let mean = |v: &Vec<f64>| v.iter().sum::<f64>() / v.len().max(1) as f64;
    for (what, v) in [
        ("the truth files' walks", abs),
        ("every walk, the feet too", all),
    ] {
        println!(
            "| **mean absolute error, {what}** | | | {:.1} % | {:.1} % | {:.1} % | | {:.2} % | {:.2} % | {:.2} % | {:.2} % |",
            mean(&v[0]),
            mean(&v[1]),
            mean(&v[2]),
            mean(&v[3]),
            mean(&v[4]),
            mean(&v[5]),
            mean(&v[6])
        );
    }
    println!();
    println!(
        "truth-file walks outside ±3 % with the default method: {}",
        if outside.is_empty() {
            "none".to_owned()
        } else {
            outside.join("; ")
        }
    );
}

/// The walk's foot switches checked, when a `stepcounter.csv.gz` is beside it.
fn switches(walk: &Path) -> Option<SwitchCheck> {
    switches_beside(walk).unwrap_or_else(|e| {
        eprintln!("{e}");
        None
    })
}

/// The default method against the truth as the feet allow it: each walk's foot switches
/// checked for bounces, scuffs and missed landings (`algo::switches`); a walk with no switch file
/// keeps its listed count.
fn checked_table(counted: &[Counted], rates: &[f64]) {
    println!();
    println!(
        "| walk | listed | switch bounces | scuffs | missed landings | checked | default | err, listed | err, checked | at 25 Hz | at 50 Hz | at 100 Hz |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    let mut abs = vec![Vec::new(); rates.len() + 1];
    let mut outside = Vec::new();
    for c in counted.iter().filter(|c| c.listed) {
        let truth = c.switches.map_or(c.truth, |s| s.checked() as u64);
        let errs: Vec<f64> = c.default.iter().map(|n| pct(*n, truth)).collect();
        for (k, e) in errs.iter().enumerate() {
            abs[k].push(e.abs());
            if e.abs() > 3.0 {
                outside.push(format!("{} {e:+.1} %", c.label));
            }
        }
        let (b, sc, m) = c
            .switches
            .map_or(("–".into(), "–".into(), "–".into()), |s| {
                (
                    s.bounces.to_string(),
                    s.scuffs.to_string(),
                    s.missed.to_string(),
                )
            });
        let at: Vec<String> = errs[1..].iter().map(|e| format!("{e:+.1} %")).collect();
        println!(
            "| {} | {} | {b} | {sc} | {m} | {truth} | {} | {:+.1} % | {:+.1} % | {} |",
            c.label,
            c.truth,
            c.default[0],
            pct(c.default[0], c.truth),
            errs[0],
            at.join(" | ")
        );
    }
    let mean = |v: &Vec<f64>| v.iter().sum::<f64>() / v.len().max(1) as f64;
    println!(
        "| **mean absolute error against the checked truth** | | | | | | | | {:.2} % | {:.2} % | {:.2} % | {:.2} % |",
        mean(&abs[0]),
        mean(&abs[1]),
        mean(&abs[2]),
        mean(&abs[3])
    );
    println!();
    println!(
        "truth-file walks outside ±3 % of the checked truth: {}",
        if outside.is_empty() {
            "none".to_owned()
        } else {
            outside.join("; ")
        }
    );
}
