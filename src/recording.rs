//! Accelerometer recordings from files: our CSV (`t_s,ax,ay,az[,heading1_deg[,heading2_deg]]`,
//! g or m/s²; the ActiGraph raw export and the BROAD trials' `t_s,acc_x_ms2,…`), the two Oxford step-counter formats and the gaitmap foot-IMU format, plain or
//! gzip-compressed (recognised by content, not by name).
//!
//! Errors say what is wrong and where: `FILE:LINE: message`.

use std::path::{Path, PathBuf};

use crate::algo::{STANDARD_GRAVITY, Sample};
use anyhow::{Context as _, bail};

/// The gaitmap example's sample rate, Hz.
const GAITMAP_RATE_HZ: f64 = 204.8;

/// Acceleration units of a CSV file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Units {
    /// Standard gravities.
    G,
    /// Metres per second squared (converted with 9.80665 m/s² per g).
    Ms2,
}

/// The layout a file was recognised as.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// Header `t_s,ax,ay,az` and optionally `heading1_deg`, `heading2_deg` (or the ActiGraph
    /// raw export's `t_unix_s,x_g,y_g,z_g`).
    Csv,
    /// Oxford validation set: `timestamp_ns, ax, ay, az, app, truth, hw` (m/s², no header).
    OxfordValidation,
    /// Oxford optimisation subset: `timestamp_ns, 3, ax, ay, az` (m/s², no header).
    OxfordOptimisation,
    /// gaitmap: two header rows (sensor, axis), 204.8 Hz, m/s²; the left sensor by default.
    Gaitmap,
}

/// A loaded recording.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Samples in g, time in s from the first sample.
    pub samples: Vec<Sample>,
    /// Compass headings per sample, degrees (CSV with heading columns only).
    pub headings: Vec<[Option<f64>; 2]>,
    /// Step times the file itself records as ground truth (Oxford validation), s.
    pub truth_step_times_s: Vec<f64>,
    /// The first sample's time in the file's own clock, s (Unix time for a `t_unix_s`
    /// file): the samples' times are from it.
    pub start_s: f64,
}

/// A file that could not be read or understood.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be opened or read.
    #[error("cannot read {path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why (shown in the message, so not chained as a source).
        cause: std::io::Error,
    },
    /// The content is wrong at a line.
    #[error("{path}:{line}: {message}")]
    Bad {
        /// The file.
        path: PathBuf,
        /// 1-based line number (0 = the file as a whole).
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Reads a file, gunzipping it when it starts with the gzip magic.
pub fn read_text(path: &Path) -> Result<String, LoadError> {
    let io = |cause| LoadError::Io {
        path: path.to_owned(),
        cause,
    };
    let bytes = crate::files::read_maybe_gz(path).map_err(io)?;
    String::from_utf8(bytes).map_err(|e| LoadError::Bad {
        path: path.to_owned(),
        line: 0,
        message: format!(
            "not text (invalid UTF-8 at byte {})",
            e.utf8_error().valid_up_to()
        ),
    })
}

/// Recognises the layout from the first line.
#[must_use]
pub fn recognise(first_line: &str) -> Option<Format> {
    let cols: Vec<&str> = first_line.split(',').map(str::trim).collect();
    if cols.first() == Some(&"sensor") {
        return Some(Format::Gaitmap);
    }
    if cols
        .first()
        .is_some_and(|c| c.eq_ignore_ascii_case("t_s") || c.eq_ignore_ascii_case("t_unix_s"))
    {
        return Some(Format::Csv);
    }
    let numeric = cols.iter().all(|c| c.parse::<f64>().is_ok());
    match (numeric, cols.len()) {
        (true, 7) => Some(Format::OxfordValidation),
        (true, 5) => Some(Format::OxfordOptimisation),
        _ => None,
    }
}

/// Loads a recording. `units` overrides unit recognition for [`Format::Csv`]; `sensor` picks
/// the gaitmap sensor (`left_sensor` when `None`).
pub fn load(
    path: &Path,
    units: Option<Units>,
    sensor: Option<&str>,
) -> Result<Recording, LoadError> {
    let text = read_text(path)?;
    parse(&text, path, units, sensor)
}

/// Parses a recording's text (see [`load`]).
#[allow(clippy::too_many_lines)] // one arm per file layout, each read top to bottom
pub fn parse(
    text: &str,
    path: &Path,
    units: Option<Units>,
    sensor: Option<&str>,
) -> Result<Recording, LoadError> {
    let bad = |line: usize, message: String| LoadError::Bad {
        path: path.to_owned(),
        line,
        message,
    };
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((_, first)) = lines.next() else {
        return Err(bad(0, "the file is empty".into()));
    };
    let format = recognise(first).ok_or_else(|| {
        bad(
            1,
            "unknown layout: expected a header `t_s,ax,ay,az`, an Oxford step-counter file or a gaitmap IMU file".into(),
        )
    })?;
    let num = |line: usize, field: &str, what: &str| -> Result<f64, LoadError> {
        field
            .trim()
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| bad(line, format!("{what} is not a number: {:?}", field.trim())))
    };
    let mut rec = Recording::default();
    let mut scale = 1.0 / STANDARD_GRAVITY;
    match format {
        Format::Csv => {
            let header: Vec<String> = first.split(',').map(|c| c.trim().to_lowercase()).collect();
            let want = ["t_s", "ax", "ay", "az"];
            // The ActiGraph raw exports of data: unix time, acceleration in g.
            let actigraph = ["t_unix_s", "x_g", "y_g", "z_g"];
            let is_actigraph = header.len() == 4 && header[..] == actigraph;
            if is_actigraph && units.is_none() {
                return parse(text, path, Some(Units::G), sensor);
            }
            // The BROAD trials: time, then acceleration in m/s² (gyroscope, magnetometer,
            // orientation and position after it).
            let broad = ["t_s", "acc_x_ms2", "acc_y_ms2", "acc_z_ms2"];
            let is_broad = header.len() >= 4 && header[..4] == broad;
            if is_broad && units.is_none() {
                return parse(text, path, Some(Units::Ms2), sensor);
            }
            if !is_actigraph && !is_broad && (header.len() < 4 || header[..4] != want) {
                return Err(bad(
                    1,
                    format!("header must start t_s,ax,ay,az; found {first:?}"),
                ));
            }
            let h1 = header.iter().position(|c| c == "heading1_deg");
            let h2 = header.iter().position(|c| c == "heading2_deg");
            for (i, l) in lines {
                let n = i + 1;
                let f: Vec<&str> = l.split(',').collect();
                if f.len() != header.len() {
                    return Err(bad(
                        n,
                        format!("{} fields, the header has {}", f.len(), header.len()),
                    ));
                }
                let t = num(n, f[0], "t_s")?;
                if let Some(prev) = rec.samples.last()
                    && t < prev.t_s
                {
                    return Err(bad(
                        n,
                        format!("time goes backwards ({t} after {})", prev.t_s),
                    ));
                }
                rec.samples.push(Sample {
                    t_s: t,
                    a_g: [
                        num(n, f[1], "ax")?,
                        num(n, f[2], "ay")?,
                        num(n, f[3], "az")?,
                    ],
                });
                if h1.is_some() || h2.is_some() {
                    let h = |k: Option<usize>, what| -> Result<Option<f64>, LoadError> {
                        match k {
                            None => Ok(None),
                            Some(k) if f[k].trim().is_empty() => Ok(None),
                            Some(k) => num(n, f[k], what).map(Some),
                        }
                    };
                    rec.headings
                        .push([h(h1, "heading1_deg")?, h(h2, "heading2_deg")?]);
                }
            }
            scale = match units {
                Some(Units::G) => 1.0,
                Some(Units::Ms2) => 1.0 / STANDARD_GRAVITY,
                None => {
                    // Gravity alone makes the median magnitude about 1 in g and 9.8 in m/s².
                    let mut mags: Vec<f64> = rec
                        .samples
                        .iter()
                        .map(|s| crate::algo::norm2(s.a_g).sqrt())
                        .collect();
                    let mid = mags.len() / 2;
                    if mags.is_empty() {
                        1.0
                    } else {
                        let (_, m, _) = mags.select_nth_unstable_by(mid, f64::total_cmp);
                        if *m > 4.0 {
                            1.0 / STANDARD_GRAVITY
                        } else {
                            1.0
                        }
                    }
                }
            };
        }
        Format::OxfordValidation | Format::OxfordOptimisation => {
            let (cols, ax) = if format == Format::OxfordValidation {
                (7, 1)
            } else {
                (5, 2)
            };
            let mut last_truth: Option<f64> = None;
            let mut t0 = None;
            for (i, l) in std::iter::once((0, first)).chain(lines) {
                let n = i + 1;
                let f: Vec<&str> = l.split(',').collect();
                if f.len() != cols {
                    return Err(bad(n, format!("{} fields, expected {cols}", f.len())));
                }
                let t_ns = num(n, f[0], "timestamp")?;
                let t0 = *t0.get_or_insert(t_ns);
                let t = (t_ns - t0) * 1e-9;
                let a = [
                    num(n, f[ax], "ax")?,
                    num(n, f[ax + 1], "ay")?,
                    num(n, f[ax + 2], "az")?,
                ];
                // The validation files start with an all-zero sample before the sensor runs.
                if a.iter().all(|v| v.abs() < f64::MIN_POSITIVE) {
                    continue;
                }
                if let Some(prev) = rec.samples.last()
                    && t < prev.t_s
                {
                    continue; // out-of-order timestamps from the phone: drop
                }
                rec.samples.push(Sample { t_s: t, a_g: a });
                if format == Format::OxfordValidation {
                    let truth = num(n, f[5], "truth steps")?;
                    if let Some(p) = last_truth {
                        for _ in 0..(truth - p).max(0.0) as usize {
                            rec.truth_step_times_s.push(t);
                        }
                    }
                    last_truth = Some(truth);
                }
            }
        }
        Format::Gaitmap => {
            let sensor = sensor.unwrap_or("left_sensor");
            let sensors: Vec<&str> = first.split(',').map(str::trim).collect();
            let Some((i2, axes_line)) = lines.next() else {
                return Err(bad(2, "the axis header row is missing".into()));
            };
            let axes: Vec<&str> = axes_line.split(',').map(str::trim).collect();
            let col = |axis: &str| {
                sensors
                    .iter()
                    .zip(&axes)
                    .position(|(s, a)| *s == sensor && *a == axis)
                    .ok_or_else(|| bad(i2 + 1, format!("no column {sensor}/{axis}")))
            };
            let cx = [col("acc_x")?, col("acc_y")?, col("acc_z")?];
            for (k, (i, l)) in lines.enumerate() {
                let n = i + 1;
                let f: Vec<&str> = l.split(',').collect();
                if f.len() != sensors.len() {
                    return Err(bad(
                        n,
                        format!("{} fields, expected {}", f.len(), sensors.len()),
                    ));
                }
                rec.samples.push(Sample {
                    t_s: k as f64 / GAITMAP_RATE_HZ,
                    a_g: [
                        num(n, f[cx[0]], "acc_x")?,
                        num(n, f[cx[1]], "acc_y")?,
                        num(n, f[cx[2]], "acc_z")?,
                    ],
                });
            }
        }
    }
    if rec.samples.len() < 2 {
        return Err(bad(0, "fewer than two samples".into()));
    }
    let t0 = rec.samples[0].t_s;
    rec.start_s = t0;
    for s in &mut rec.samples {
        s.t_s -= t0;
        for v in &mut s.a_g {
            *v *= scale;
        }
    }
    for t in &mut rec.truth_step_times_s {
        *t -= t0;
    }
    Ok(rec)
}

/// Reads a headed CSV into rows of numbers, with `FILE:LINE:` errors.
pub fn numeric_csv(file: &Path, want: &[&[&str]]) -> anyhow::Result<(usize, Vec<Vec<f64>>)> {
    let text = read_text(file)?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines
        .next()
        .with_context(|| format!("{}: the file is empty", file.display()))?;
    let cols: Vec<String> = header.split(',').map(|c| c.trim().to_lowercase()).collect();
    let Some(layout) = want
        .iter()
        .position(|w| cols.iter().map(String::as_str).eq(w.iter().copied()))
    else {
        let options: Vec<String> = want.iter().map(|w| w.join(",")).collect();
        bail!(
            "{}:1: header must be one of {}; found {header:?}",
            file.display(),
            options.join(" or ")
        );
    };
    let mut rows = Vec::new();
    for (i, l) in lines {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != cols.len() {
            bail!(
                "{}:{}: {} fields, the header has {}",
                file.display(),
                i + 1,
                f.len(),
                cols.len()
            );
        }
        let mut row = Vec::with_capacity(f.len());
        for (k, v) in f.iter().enumerate() {
            let x: f64 = v
                .parse()
                .ok()
                .filter(|x: &f64| x.is_finite())
                .with_context(|| {
                    format!(
                        "{}:{}: {} is not a number: {v:?}",
                        file.display(),
                        i + 1,
                        cols[k]
                    )
                })?;
            row.push(x);
        }
        rows.push(row);
    }
    Ok((layout, rows))
}

/// Reads an Oxford `stepcounter.csv` (`timestamp_ns, foot1_switch, foot2_switch`, no header,
/// plain or gzip) into each foot's closings (0→1 changes), s from the file's first line, each
/// with how long the switch had been open before it.
///
/// # Errors
/// The file cannot be read, or a line has other than three fields or a field that is not a
/// number, or its time runs backwards: the message names the file and line.
pub fn read_stepcounter(path: &Path) -> anyhow::Result<[Vec<crate::algo::switches::Landing>; 2]> {
    let text = read_text(path)?;
    let mut feet = [Vec::new(), Vec::new()];
    let mut last = [None::<bool>; 2];
    let mut opened = [f64::NEG_INFINITY; 2];
    let mut t0 = None;
    let mut previous = f64::NEG_INFINITY;
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        anyhow::ensure!(
            f.len() == 3,
            "{}:{}: {} fields, expected 3 (timestamp_ns, foot1_switch, foot2_switch)",
            path.display(),
            i + 1,
            f.len()
        );
        let num = |k: usize| {
            f[k].parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    anyhow::anyhow!("{}:{}: {:?} is not a number", path.display(), i + 1, f[k])
                })
        };
        let t_ns = num(0)?;
        let t = (t_ns - *t0.get_or_insert(t_ns)) * 1e-9;
        anyhow::ensure!(
            t >= previous,
            "{}:{}: the time runs backwards",
            path.display(),
            i + 1
        );
        previous = t;
        for foot in 0..2 {
            let closed = num(foot + 1)? >= 0.5;
            match (last[foot], closed) {
                (Some(false), true) => feet[foot].push(crate::algo::switches::Landing {
                    t_s: t,
                    open_s: t - opened[foot],
                }),
                (Some(true), false) => opened[foot] = t,
                _ => {}
            }
            last[foot] = Some(closed);
        }
    }
    Ok(feet)
}

/// One walk a truth file lists (`data/steps_truth.csv`, `steps_truth_more.csv`: `file,
/// placement, median_rate_hz, true_steps, …`, the file relative to the data folder).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TruthWalk {
    /// The recording, under the data folder.
    pub path: PathBuf,
    /// The file as the truth file names it.
    pub file: String,
    /// Where the phone was carried.
    pub placement: String,
    /// The true steps the truth file lists.
    pub listed: u64,
}

/// The walks both truth files of the data folder `data` list, in their order.
///
/// # Errors
/// A truth file cannot be read, or a line has fewer than four fields or a count that is not
/// a whole number: the message names the file and line.
pub fn truth_walks(data: &Path) -> anyhow::Result<Vec<TruthWalk>> {
    let mut out = Vec::new();
    for name in ["steps_truth.csv", "steps_truth_more.csv"] {
        let file = data.join(name);
        let text = std::fs::read_to_string(&file)
            .with_context(|| format!("{}: cannot be read", file.display()))?;
        for (i, line) in text.lines().enumerate().skip(1) {
            if line.trim().is_empty() {
                continue;
            }
            let f: Vec<&str> = line.split(',').map(str::trim).collect();
            let (Some(walk), Some(placement), Some(steps)) = (f.first(), f.get(1), f.get(3)) else {
                bail!(
                    "{}:{}: {} fields, expected 4 or more",
                    file.display(),
                    i + 1,
                    f.len()
                );
            };
            let listed = steps.parse().with_context(|| {
                format!(
                    "{}:{}: {steps:?} is not a step count",
                    file.display(),
                    i + 1
                )
            })?;
            out.push(TruthWalk {
                path: data.join(walk),
                file: (*walk).to_owned(),
                placement: (*placement).to_owned(),
                listed,
            });
        }
    }
    Ok(out)
}

/// The foot switches recorded beside the walk `walk` (`stepcounter.csv.gz` in its folder, the
/// Oxford optimisation walks), checked ([`crate::algo::switches::check`]); none when it has
/// none.
///
/// # Errors
/// The switch file cannot be read ([`read_stepcounter`]).
pub fn switches_beside(walk: &Path) -> anyhow::Result<Option<crate::algo::switches::SwitchCheck>> {
    let file = walk.with_file_name("stepcounter.csv.gz");
    if !file.exists() {
        return Ok(None);
    }
    let feet = read_stepcounter(&file)?;
    Ok(Some(crate::algo::switches::check([&feet[0], &feet[1]])))
}
