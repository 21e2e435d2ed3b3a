//! Opening a log with the site it belongs to.

use std::path::{Path, PathBuf};

use crate::model::Station;
use crate::replay::Replay;
use crate::sim::scenario::Scenario;
use crate::sim::scenario::station_for;

/// Where the site of a log goes: `LOG.site.ron` (`X.site.ron` for `X.gz`).
#[must_use]
pub fn site_path(log: &Path) -> PathBuf {
    let base = if log.extension().is_some_and(|e| e == "gz") {
        log.with_extension("")
    } else {
        log.to_path_buf()
    };
    let mut s = base.into_os_string();
    s.push(".site.ron");
    s.into()
}

/// The scenario a simulated log names in its header ("simulation NAME seed N"), among the
/// shipped ones ([`crate::assets::find`]: on disk, else embedded).
#[must_use]
pub fn scenario_of(source: &str) -> Option<PathBuf> {
    let name = source
        .strip_prefix("simulation ")?
        .split_whitespace()
        .next()?;
    crate::assets::find(&format!("scenarios/{name}.ron"))
}

/// Opens a log with the site it belongs to: `site` (a scenario file) if given, else the
/// `LOG.site.ron` beside it, else the scenario its header names, else an unconfigured
/// station.
pub fn open_log(log: &Path, site: Option<&Path>) -> anyhow::Result<Replay> {
    open_logs(std::slice::from_ref(&log.to_path_buf()), site)
}

/// Opens logs as one replay ([`Replay::open_many`]: a month of daily logs, a day split over
/// files) with the site they belong to: `site` if given, else the site file beside the first
/// log given that has one, else the scenario the first log's header names, else an
/// unconfigured station.
pub fn open_logs(logs: &[PathBuf], site: Option<&Path>) -> anyhow::Result<Replay> {
    open_files(&logs_in(logs)?, site)
}

/// [`open_logs`] of log files, folders already read ([`logs_in`]).
pub(crate) fn open_files(logs: &[PathBuf], site: Option<&Path>) -> anyhow::Result<Replay> {
    let given = match site {
        Some(p) => Some(Scenario::load(p)?),
        None => match logs.iter().map(|l| site_path(l)).find(|p| p.is_file()) {
            Some(beside) => Some(Scenario::load(&beside)?),
            None => None,
        },
    };
    let initial = |header: &crate::record::LogHeader| {
        given
            .or_else(|| scenario_of(&header.source).and_then(|p| Scenario::load(&p).ok()))
            .map_or_else(Station::unconfigured, |s| station_for(&s))
    };
    Ok(Replay::open_many(logs, initial)?)
}

/// The logs named: a file as it is, a folder as the session logs in it (`*.pnslog`,
/// `*.pnslog.gz`: the recorder's daily files), in name order.
pub fn logs_in(paths: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for p in paths {
        if !p.is_dir() {
            out.push(p.clone());
            continue;
        }
        let mut found: Vec<PathBuf> = std::fs::read_dir(p)
            .map_err(|e| anyhow::anyhow!("cannot read the folder {}: {e}", p.display()))?
            .filter_map(|e| Some(e.ok()?.path()))
            .filter(|f| {
                let name = f.file_name().map(|n| n.to_string_lossy().into_owned());
                f.is_file()
                    && name.is_some_and(|n| n.ends_with(".pnslog") || n.ends_with(".pnslog.gz"))
            })
            .collect();
        anyhow::ensure!(
            !found.is_empty(),
            "the folder {} holds no session logs (*.pnslog, *.pnslog.gz)",
            p.display()
        );
        found.sort();
        // A log and its gzip beside it are one log (the plain one is read).
        let plain: std::collections::BTreeSet<PathBuf> = found
            .iter()
            .filter(|f| f.extension().is_some_and(|e| e == "pnslog"))
            .cloned()
            .collect();
        found.retain(|f| {
            f.extension().is_none_or(|e| e != "gz") || !plain.contains(&f.with_extension(""))
        });
        out.append(&mut found);
    }
    Ok(out)
}
