//! Opening a log with the site it belongs to.

use std::path::{Path, PathBuf};

use crate::model::Station;
use crate::protocol::Decoder;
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

/// The scenario a simulated log names in its header ("simulation NAME seed N"), looked up in
/// `assets/scenarios/` here and beside the program's sources.
#[must_use]
pub fn scenario_of(source: &str) -> Option<PathBuf> {
    let name = source
        .strip_prefix("simulation ")?
        .split_whitespace()
        .next()?;
    let file = format!("{name}.ron");
    [
        PathBuf::from("assets/scenarios").join(&file),
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets/scenarios")
            .join(&file),
    ]
    .into_iter()
    .find(|p| p.exists())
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

/// Feeds one log's records into `station` in one pass (no checkpoints: a report, a day of
/// several logs). The decoder carries on from the log before (a frame cut by a log's
/// rotation is still whole), unless the API mode changed. `progress` is told each stretch of
/// the log's bytes read; returns the damaged bytes skipped.
pub fn feed_log(
    bytes: &[u8],
    decoder: &mut Option<Decoder>,
    station: &mut Station,
    mut progress: impl FnMut(usize),
) -> Result<usize, crate::record::LogError> {
    let (header, start) = crate::record::parse_header(bytes)?;
    let decoder = match decoder {
        Some(d) if d.mode() == header.mode => d,
        _ => decoder.insert(Decoder::new(header.mode)),
    };
    let t0 = header.start_unix_us as f64 / 1e6;
    let mut last = start;
    let mut records = crate::record::Records::new(bytes, start);
    for r in records.by_ref() {
        station.ingest(decoder, t0 + r.t_us as f64 / 1e6, r.bytes);
        let end = r.offset + crate::record::RECORD_HEADER + r.bytes.len();
        progress(end.saturating_sub(last));
        last = end;
    }
    progress(bytes.len().saturating_sub(last));
    Ok(records.skipped_bytes)
}
