//! Debugging aid for the step detector: for every walk of both truth files, writes to
//! `PNS_DUMP_DIR` (default `/tmp/steps_dump`) the detector's own 50 Hz input (as recorded and
//! resampled to 25, 50 and 100 Hz), the step times it detects, and the true step times (the
//! Oxford foot switches' landings, on the accelerometer's clock, or the validation files' own
//! truth column): `cargo run --release --example step_times`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use pns_station::algo::Sample;
use pns_station::algo::resample::{Resampler, resample};
use pns_station::algo::steps::{INTERNAL_RATE_HZ, StepParams, default_steps};
use pns_station::recording::{load, read_stepcounter, read_text, truth_walks};

/// The first field of a file's first line, ns.
fn first_ns(path: &Path) -> f64 {
    let text = read_text(path).expect("reads");
    text.lines()
        .next()
        .and_then(|l| l.split(',').next())
        .and_then(|v| v.trim().parse::<f64>().ok())
        .expect("a timestamp")
}

/// Writes the detector's 50 Hz input and its step times for `samples`, as recorded and
/// resampled to 25, 50 and 100 Hz, as `<name>.<variant>.in.csv` and `.steps.csv`.
fn dump(out: &Path, name: &str, rec: &[Sample]) {
    for (variant, rate) in [
        ("rec", None),
        ("25", Some(25.0)),
        ("50", Some(50.0)),
        ("100", Some(100.0)),
    ] {
        let samples = rate.map_or_else(|| rec.to_vec(), |r| resample(rec, r));
        let mut internal = String::new();
        let mut r = Resampler::new(INTERNAL_RATE_HZ);
        for s in &samples {
            r.push(*s, |o| {
                writeln!(internal, "{},{},{},{}", o.t_s, o.a_g[0], o.a_g[1], o.a_g[2]).ok();
            });
        }
        std::fs::write(out.join(format!("{name}.{variant}.in.csv")), internal).expect("write");
        let mut steps = String::new();
        for t in default_steps(&samples, StepParams::default()) {
            writeln!(steps, "{t}").ok();
        }
        std::fs::write(out.join(format!("{name}.{variant}.steps.csv")), steps).expect("write");
    }
}

fn main() {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data");
    let out = std::env::var_os("PNS_DUMP_DIR")
        .map_or_else(|| PathBuf::from("/tmp/steps_dump"), PathBuf::from);
    std::fs::create_dir_all(&out).expect("dump dir");
    for w in truth_walks(&data).unwrap_or_else(|e| panic!("{e:#}")) {
        let file = w.path;
        let name = if w.file.contains("optimisation_subset") {
            w.file.split('/').nth(2).unwrap_or("x").to_owned()
        } else {
            format!("validation_{}", w.placement)
        };
        let rec = load(&file, None, None).expect("loads");
        let mut truth = String::new();
        let switches = file.with_file_name("stepcounter.csv.gz");
        if switches.exists() {
            let offset = (first_ns(&switches) - first_ns(&file)) * 1e-9;
            let feet = read_stepcounter(&switches).expect("switches");
            for (foot, landings) in feet.iter().enumerate() {
                for l in landings {
                    writeln!(truth, "{},{foot},{}", l.t_s + offset, l.open_s).ok();
                }
            }
        } else {
            for t in &rec.truth_step_times_s {
                writeln!(truth, "{t},0,inf").ok();
            }
        }
        std::fs::write(out.join(format!("{name}.truth.csv")), truth).expect("write");
        dump(&out, &name, &rec.samples);
        println!("{name}: {} listed", w.listed);
    }
    // The gaitmap foot walk: 58 steps (28 left and 30 right strides labelled), each foot.
    for sensor in ["left_sensor", "right_sensor"] {
        let rec = load(
            &data.join("gaitmap_foot_example/imu_sample.csv.gz"),
            None,
            Some(sensor),
        )
        .expect("loads");
        dump(&out, &format!("foot_{sensor}"), &rec.samples);
    }
}
