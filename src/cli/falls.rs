//! `pns-station falls FILE`: the fall detector ([`crate::algo::falls`]) on a recording, as
//! JSON: `{"rate_hz": R, "seconds": S, "falls": [{"t_s", "impact_g", "tilt_deg",
//! "descent_mps", "still_s"}]}`.

use std::path::Path;

use crate::algo::Sample;

/// A recording's layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum FallsFormat {
    /// Recognised from the content: the program's recording formats, or the waist-worn
    /// layout of `sisfall`.
    Auto,
    /// The program's recording formats (`t_s,ax,ay,az` CSV, Oxford, gaitmap, ActiGraph raw).
    Csv,
    /// Nine comma-separated integers a line, ending with `;`: ADXL345 x, y, z (±16 g, 13
    /// bits), ITG3200 gyroscope x, y, z, MMA8451Q x, y, z; 200 Hz. The ADXL345 is used.
    Sisfall,
}

/// The waist-worn (`sisfall`) layout's rate, Hz.
const SISFALL_HZ: f64 = 200.0;
/// ADXL345 at ±16 g in 13 bits: g per count.
const ADXL345_G_PER_COUNT: f64 = 32.0 / 8192.0;

/// Whether a text is in the waist-worn (`sisfall`) layout: most of its first data lines nine
/// integers and a `;` (one cut short does not hide the layout).
fn looks_sisfall(text: &str) -> bool {
    let first: Vec<&str> = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .take(5)
        .collect();
    let good = first
        .iter()
        .filter(|l| {
            l.ends_with(';')
                && l.trim_end_matches(';')
                    .split(',')
                    .filter(|c| c.trim().parse::<i64>().is_ok())
                    .count()
                    == 9
        })
        .count();
    good > 0 && 2 * good > first.len()
}

/// The samples of a waist-worn (`sisfall`) recording, and the lines that were not nine
/// integers (each named `FILE:LINE: why`; the good lines around them are kept).
struct Waist {
    samples: Vec<Sample>,
    bad: Vec<String>,
}

/// Parses the waist-worn (`sisfall`) layout. A line that is not nine integers is skipped and
/// named (a recording cut short mid-line keeps what was recorded); a time is the line's
/// place among the good ones, at 200 Hz.
fn parse_sisfall(path: &Path, text: &str) -> Waist {
    let mut out = Waist {
        samples: Vec::new(),
        bad: Vec::new(),
    };
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let nums: Option<Vec<i64>> = line
            .trim_end_matches(';')
            .split(',')
            .map(|c| c.trim().parse().ok())
            .collect();
        match nums {
            Some(v) if v.len() == 9 => out.samples.push(Sample {
                t_s: out.samples.len() as f64 / SISFALL_HZ,
                a_g: [v[0], v[1], v[2]].map(|c| c as f64 * ADXL345_G_PER_COUNT),
            }),
            _ => out.bad.push(format!(
                "{}:{}: not nine comma-separated integers ending with ';'",
                path.display(),
                n + 1
            )),
        }
    }
    out
}

/// Runs the detector on `file` and prints the JSON.
pub fn run(file: &Path, format: FallsFormat) -> anyhow::Result<()> {
    let v = falls_json(file, format)?;
    println!("{v}");
    Ok(())
}

/// The JSON `falls` prints.
pub fn falls_json(file: &Path, format: FallsFormat) -> anyhow::Result<serde_json::Value> {
    let text = crate::recording::read_text(file)?;
    let sisfall = match format {
        FallsFormat::Sisfall => true,
        FallsFormat::Csv => false,
        FallsFormat::Auto => looks_sisfall(&text),
    };
    let (samples, bad) = if sisfall {
        let w = parse_sisfall(file, &text);
        (w.samples, w.bad)
    } else {
        (
            crate::recording::parse(&text, file, None, None)?.samples,
            Vec::new(),
        )
    };
    if let Some(first) = bad.first() {
        eprintln!(
            "{first} (skipped{})",
            if bad.len() > 1 {
                format!("; {} lines in all", bad.len())
            } else {
                String::new()
            }
        );
    }
    if samples.len() < 2 {
        anyhow::bail!("{}: fewer than two samples", file.display());
    }
    let seconds = samples[samples.len() - 1].t_s - samples[0].t_s;
    let rate_hz = (samples.len() - 1) as f64 / seconds.max(1e-9);
    let falls = crate::algo::falls::detect(&samples, crate::algo::falls::Params::default());
    Ok(serde_json::json!({
        "rate_hz": (rate_hz * 100.0).round() / 100.0,
        "seconds": (seconds * 1000.0).round() / 1000.0,
        "falls": falls,
        "skipped_lines": bad.len(),
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_waist_worn_layout_is_recognised_and_read_in_g() {
        let text = "17,-256,5,1,2,3,10,-2048,5;\n 0, 256, 0, 0,0,0, 0,0,0;\n";
        assert!(looks_sisfall(text));
        assert!(!looks_sisfall("t_s,ax,ay,az\n0,0,0,1\n"));
        let w = parse_sisfall(Path::new("f.txt"), text);
        let s = &w.samples;
        assert_eq!(s.len(), 2);
        assert!(w.bad.is_empty());
        assert!((s[0].a_g[1] + 1.0).abs() < 1e-12, "{:?}", s[0]);
        assert!((s[1].t_s - 0.005).abs() < 1e-12);
        let w = parse_sisfall(Path::new("f.txt"), "1,2,3;\n0,256,0,0,0,0,0,0,0;\n5,5");
        assert_eq!(w.samples.len(), 1, "the good line is kept");
        assert_eq!(w.bad.len(), 2);
        assert!(w.bad[0].starts_with("f.txt:1:"), "{:?}", w.bad);
        assert!(w.bad[1].starts_with("f.txt:3:"), "{:?}", w.bad);
    }
}
