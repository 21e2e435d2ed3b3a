//! A compass calibration file: the JSON `compass-fit` printed, or the CSV of its swing.

use std::path::Path;

use anyhow::Context as _;

use crate::algo::heading::{self, Deviation};
use crate::recording::{numeric_csv, read_text};

/// A calibration swing's (reading, true) pairs: one compass, or two combined by eq. (6).
/// Returns whether the file had two compasses.
pub fn swing_pairs(file: &Path) -> anyhow::Result<(Vec<(f64, f64)>, bool)> {
    let (layout, rows) = numeric_csv(
        file,
        &[
            &["measured_deg", "true_deg"],
            &["measured1_deg", "measured2_deg", "true_deg"],
        ],
    )?;
    let dual = layout == 1;
    let pairs = rows
        .iter()
        .map(|r| {
            if dual {
                (heading::dual(r[0], r[1]), r[2])
            } else {
                (r[0], r[1])
            }
        })
        .collect();
    Ok((pairs, dual))
}

/// Reads a calibration file: the JSON `compass-fit` printed, or its CSV input.
pub fn calibration(file: &Path) -> anyhow::Result<Deviation> {
    let text = read_text(file)?;
    if let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) {
        let c = &v["coefficients"];
        let get = |k: &str| {
            c[k].as_f64()
                .with_context(|| format!("{}: coefficients.{k} is missing", file.display()))
        };
        return Ok(Deviation {
            a: get("a")?,
            b: get("b")?,
            c: get("c")?,
            d: get("d")?,
            e: get("e")?,
        });
    }
    let (pairs, _) = swing_pairs(file)?;
    Ok(heading::fit(&pairs)
        .with_context(|| file.display().to_string())?
        .deviation)
}
