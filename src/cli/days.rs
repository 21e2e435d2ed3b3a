//! `pns-station days LOG... --out DIR [--site FILE] [--settings FILE]`: the summary of each
//! resident's day ([`crate::history`]), one file a day in `DIR`, for every day of the logs
//! that is over and not there yet ([`crate::history::build::build_missing`], the function
//! the live station runs at the end of each day). Prints one JSON object: the files written,
//! the days kept, what could not be done, and the changes from each resident's own normal
//! over every day the folder keeps ([`crate::history::norms`]).

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::history::build::{Sources, build_missing};

/// `days`.
pub fn run(
    logs: &[PathBuf],
    out: &Path,
    site: Option<&Path>,
    settings: Option<&Path>,
) -> anyhow::Result<()> {
    anyhow::ensure!(!logs.is_empty(), "give at least one log");
    let settings = settings.map_or_else(
        || crate::config::config_dir().join("wearers.ron"),
        Path::to_path_buf,
    );
    let started = std::time::Instant::now();
    let built = build_missing(
        &Sources {
            logs,
            site,
            settings: &settings,
        },
        out,
        // Every day that is over by now.
        jiff::Timestamp::now().as_millisecond() as f64 / 1000.0,
    )?;
    for p in &built.problems {
        eprintln!("pns-station: {p}");
    }
    // Each resident against their own normal, over every day the folder keeps.
    let (kept, unreadable) = crate::history::load_dir(out);
    for p in &unreadable {
        eprintln!("pns-station: {p}");
    }
    let changes = crate::history::norms::changes(&kept, &built.norms.unwrap_or_default());
    super::print_line(format_args!(
        "{}",
        json!({
            "out": out.display().to_string(),
            "written": built.written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "kept": built.kept,
            "problems": built.problems,
            "days": kept.len(),
            "changes": changes,
            "seconds": (started.elapsed().as_secs_f64() * 100.0).round() / 100.0,
        })
    ))?;
    Ok(())
}
