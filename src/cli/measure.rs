//! `steps`, `counts`, `compass-fit` and `track`: the algorithms run on a recording, one JSON
//! object on standard output.

use std::path::Path;

use anyhow::{Context as _, bail};
use serde_json::json;

use crate::algo::counts::{CutPoints, minute_counts};
use crate::algo::heading::{self, CompassMode, Compensation};
use crate::algo::resample::resample;
use crate::algo::steps::{StepDetector, StepParams, default_steps, paper_steps};
use crate::algo::stride::DEFAULT_STRIDE_M;
use crate::algo::track::{DeadReckoner, Position};
use crate::config::calibration::{calibration, swing_pairs};
use crate::recording::{Units, load};

/// Step-detection method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Method {
    /// The paper's eq. (2): moving average of ax²+ay²+az² over W samples crossing Th.
    Paper,
    /// Our rate- and placement-independent detector.
    Default,
}

/// `pns-station steps`.
pub fn steps(
    file: &Path,
    method: Method,
    rate_hz: f64,
    window: usize,
    threshold_g2: f64,
    units: Option<Units>,
) -> anyhow::Result<()> {
    if !(1.0..=1000.0).contains(&rate_hz) {
        bail!("--rate must be between 1 and 1000 Hz, got {rate_hz}");
    }
    if window == 0 || window > 1000 {
        bail!("--window must be between 1 and 1000 samples, got {window}");
    }
    if !(threshold_g2 > 0.0 && threshold_g2.is_finite()) {
        bail!("--threshold must be a positive number of g², got {threshold_g2}");
    }
    let rec = load(file, units, None)?;
    let (times, name): (Vec<f64>, &str) = match method {
        Method::Paper => {
            let fixed = resample(&rec.samples, rate_hz);
            let a: Vec<[f64; 3]> = fixed.iter().map(|s| s.a_g).collect();
            let idx = paper_steps(&a, window, threshold_g2);
            (idx.iter().map(|&i| fixed[i].t_s).collect(), "paper")
        }
        Method::Default => (
            default_steps(&rec.samples, StepParams::default()),
            "default",
        ),
    };
    let rounded: Vec<f64> = times
        .iter()
        .map(|t| (t * 1000.0).round() / 1000.0)
        .collect();
    super::print_line(format_args!(
        "{}",
        json!({"steps": times.len(), "step_times_s": rounded, "method": name, "rate_hz": rate_hz})
    ))?;
    Ok(())
}

/// `pns-station counts`.
pub fn counts(file: &Path, rate_hz: f64, units: Option<Units>) -> anyhow::Result<()> {
    if !(1.0..=1000.0).contains(&rate_hz) {
        bail!("--rate must be between 1 and 1000 Hz, got {rate_hz}");
    }
    let rec = load(file, units, None)?;
    let fixed = resample(&rec.samples, rate_hz);
    let cuts = CutPoints::default();
    let minutes: Vec<_> = minute_counts(&fixed)
        .into_iter()
        .map(|m| json!({"minute": m.minute, "counts": m.counts, "level": cuts.level(m.counts).name()}))
        .collect();
    super::print_line(format_args!(
        "{}",
        json!({"minutes": minutes, "rate_hz": rate_hz})
    ))?;
    Ok(())
}

/// What `counts` counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum CountsMethod {
    /// The unit's own counts per minute (the paper's eq. 1), with its levels.
    Unit,
    /// ActiGraph-compatible counts per epoch (the open agcounts method).
    Actigraph,
}

/// `pns-station counts --method actigraph`: counts per epoch on each axis with ActiGraph's
/// names (axis 1 the file's y, axis 2 its x, axis 3 its z) and the vector magnitude; each
/// epoch's start in the recording's own time. A rate the method does not take (30 to 100 Hz
/// in tens) is first resampled to 30 Hz, and said.
pub fn actigraph_counts(file: &Path, epoch_s: u32, units: Option<Units>) -> anyhow::Result<()> {
    use crate::algo::actigraph::{axis_counts, supported_rate};
    if !(1..=3600).contains(&epoch_s) {
        bail!("--epoch must be 1 to 3600 s, got {epoch_s}");
    }
    let rec = load(file, units, None)?;
    let n = rec.samples.len();
    let span = rec.samples[n - 1].t_s - rec.samples[0].t_s;
    let measured = (n - 1) as f64 / span.max(1e-9);
    let (rate, samples, resampled) = match supported_rate(measured) {
        Some(r) => (r, rec.samples.clone(), false),
        None => (30, resample(&rec.samples, 30.0), true),
    };
    let axis = |k: usize| -> Vec<f64> { samples.iter().map(|s| s.a_g[k]).collect() };
    let counts = |k: usize| axis_counts(&axis(k), rate, epoch_s).unwrap_or_default();
    let (x, y, z) = (counts(0), counts(1), counts(2));
    let per_epoch: Vec<_> = (0..x.len().min(y.len()).min(z.len()))
        .map(|i| {
            let (a1, a2, a3) = (f64::from(y[i]), f64::from(x[i]), f64::from(z[i]));
            json!({
                "start_s": rec.start_s + f64::from(epoch_s) * i as f64,
                "axis1": y[i],
                "axis2": x[i],
                "axis3": z[i],
                "vm": ((a1 * a1 + a2 * a2 + a3 * a3).sqrt() * 100.0).round() / 100.0,
            })
        })
        .collect();
    let mut out = json!({
        "epochs": per_epoch,
        "epoch_s": epoch_s,
        "rate_hz": rate,
        "method": "actigraph",
    });
    if resampled {
        out["resampled_from_hz"] = json!((measured * 10.0).round() / 10.0);
    }
    super::print_line(format_args!("{out}"))?;
    Ok(())
}

/// `pns-station compass-fit`.
pub fn compass_fit(file: &Path) -> anyhow::Result<()> {
    let (pairs, dual) = swing_pairs(file)?;
    let fit = heading::fit(&pairs).with_context(|| file.display().to_string())?;
    let d = fit.deviation;
    super::print_line(format_args!(
        "{}",
        json!({
            "coefficients": {"a": d.a, "b": d.b, "c": d.c, "d": d.d, "e": d.e},
            "residual_max_deg": fit.residual_max_deg,
            "residual_rms_deg": fit.residual_rms_deg,
            "raw_max_deg": fit.raw_max_deg,
            "compass": if dual { "dual" } else { "single" },
            "pairs": pairs.len(),
        })
    ))?;
    Ok(())
}

/// `pns-station track`.
pub fn track(
    file: &Path,
    stride_m: Option<f64>,
    compass: CompassMode,
    comp_a_deg: Option<f64>,
    calibration_file: Option<&Path>,
    units: Option<Units>,
) -> anyhow::Result<()> {
    let stride = stride_m.unwrap_or(DEFAULT_STRIDE_M);
    if let Err(e) = crate::config::ranges::STRIDE_M.check(stride) {
        bail!("--stride: {e}");
    }
    let comp = match (comp_a_deg, calibration_file) {
        (Some(_), Some(_)) => bail!("give --comp-a or --calibration, not both"),
        (Some(a), None) => {
            if let Err(e) = crate::config::ranges::COMP_A_DEG.check(a) {
                bail!("--comp-a: {e}");
            }
            Compensation::PaperA(a)
        }
        (None, Some(f)) => Compensation::Fitted(calibration(f)?),
        (None, None) => Compensation::PaperA(match compass {
            CompassMode::Single => 10.2,
            CompassMode::Dual => 5.0,
        }),
    };
    let rec = load(file, units, None)?;
    if rec.headings.is_empty() {
        bail!(
            "{}:1: track needs a heading1_deg column (t_s,ax,ay,az,heading1_deg[,heading2_deg])",
            file.display()
        );
    }
    if compass == CompassMode::Dual && rec.headings.iter().all(|h| h[1].is_none()) {
        bail!(
            "{}:1: --compass dual needs a heading2_deg column",
            file.display()
        );
    }
    let mut det = StepDetector::new(StepParams::default());
    let mut dr = DeadReckoner::new(Position::default(), 0.0);
    let mut out = vec![json!([0.0, 0.0, 0.0])];
    let mut n = 0u64;
    // Headings at each input sample, to look up the heading at each step's time.
    let times: Vec<f64> = rec.samples.iter().map(|s| s.t_s).collect();
    let mut steps = Vec::new();
    for s in &rec.samples {
        steps.extend(det.push(*s));
    }
    // The end of the file ends a walk under way (its soft last steps count).
    steps.extend(det.finish());
    for t in steps {
        let i = times.partition_point(|x| *x < t).min(times.len() - 1);
        let [h1, h2] = rec.headings[i];
        let Some(h1) = h1 else { continue };
        let phi = heading::heading(h1, h2, compass, comp);
        let p = dr.step(stride, phi);
        n += 1;
        out.push(json!([
            (t * 1000.0).round() / 1000.0,
            round_cm(p.east_m),
            round_cm(p.north_m)
        ]));
    }
    super::print_line(format_args!(
        "{}",
        json!({"steps": n, "distance_m": round_cm(n as f64 * stride), "track": out})
    ))?;
    Ok(())
}

fn round_cm(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}
