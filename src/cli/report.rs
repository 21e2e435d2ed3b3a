//! `pns-station report LOG... [--day YYYY-MM-DD] [--out DIR] [--site FILE]`: the day report
//! of one or more session logs (a day split over files, in any order), with a progress bar on
//! standard error when it is a terminal. Prints one JSON object naming the files written and
//! each wearer's figures.

use std::io::{IsTerminal as _, Write as _};
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use serde_json::json;

use crate::model::Station;
use crate::protocol::Decoder;
use crate::record::{Records, parse_header};
use crate::report::DayReport;
use crate::sim::scenario::Scenario;
use crate::sim::scenario::station_for;

/// A progress bar on standard error, drawn only when it is a terminal.
struct Progress {
    on: bool,
    total: usize,
    done: usize,
    shown: usize,
}

impl Progress {
    fn new(total: usize) -> Self {
        Self {
            on: std::io::stderr().is_terminal(),
            total: total.max(1),
            done: 0,
            shown: usize::MAX,
        }
    }

    fn advance(&mut self, bytes: usize, what: &str) {
        self.done += bytes;
        let pct = (self.done * 100 / self.total).min(100);
        if self.on && pct != self.shown {
            self.shown = pct;
            let bar = "#".repeat(pct / 4) + &" ".repeat(25 - pct / 4);
            let mut e = std::io::stderr().lock();
            let _ = write!(e, "\rreading [{bar}] {pct:3}% {what}");
            let _ = e.flush();
        }
    }

    fn finish(&self) {
        if self.on {
            eprintln!();
        }
    }
}

/// Feeds one log into `station` ([`crate::app::feed_log`]), saying how far it got and what
/// was damaged.
fn feed(
    bytes: &[u8],
    decoder: &mut Option<Decoder>,
    station: &mut Station,
    progress: &mut Progress,
    name: &str,
) -> anyhow::Result<()> {
    let skipped = crate::app::feed_log(bytes, decoder, station, |n| progress.advance(n, name))?;
    if skipped > 0 {
        eprintln!("pns-station: {name}: skipped {skipped} damaged bytes");
    }
    Ok(())
}

/// Parses "2026-03-02" into its local midnight on the site's clock, Unix s.
pub fn parse_day(s: &str, zone: &crate::days::Zone) -> anyhow::Result<f64> {
    zone.parse_day(s)
        .map_err(|e| anyhow::anyhow!("--day {s:?}: expected YYYY-MM-DD ({e})"))
}

/// A log read for the report: the wall-clock time of its first record (µs), its source, its
/// path and its bytes.
type LogRead = (i64, String, PathBuf, Vec<u8>);

/// Reads every log, ordered by the time of its first record.
fn read_logs(logs: &[PathBuf]) -> anyhow::Result<Vec<LogRead>> {
    // Read every log first: order them by start time, and know the total for the progress bar.
    let mut files = Vec::new();
    for p in logs {
        let bytes = crate::files::read_maybe_gz_within(
            p,
            crate::files::max_input(),
            Some((crate::record::MAGIC, "a session log")),
        )
        .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?;
        let (header, start) = parse_header(&bytes)
            .with_context(|| format!("{} is not a session log", p.display()))?;
        // Ordered by the wall-clock time of their first record (a log's header may start
        // before its first bytes arrived).
        let first_us = Records::new(&bytes, start).next().map_or(0, |r| r.t_us);
        files.push((
            header
                .start_unix_us
                .saturating_add(i64::try_from(first_us).unwrap_or(i64::MAX)),
            header.source.clone(),
            p.clone(),
            bytes,
        ));
    }
    files.sort_by_key(|f| f.0);
    Ok(files)
}

/// `report`.
pub fn run(
    logs: &[PathBuf],
    day: Option<&str>,
    out: &Path,
    site: Option<&Path>,
) -> anyhow::Result<()> {
    anyhow::ensure!(!logs.is_empty(), "give at least one log");
    let files = read_logs(logs)?;
    let scenario = match site {
        Some(p) => Some(Scenario::load(p)?),
        None => crate::app::scenario_of(&files[0].1).and_then(|p| Scenario::load(&p).ok()),
    };
    let mut station = scenario
        .as_ref()
        .map_or_else(Station::unconfigured, station_for);
    let mut decoder = None;
    let mut progress = Progress::new(files.iter().map(|f| f.3.len()).sum());
    for (_, _, path, bytes) in &files {
        let name = path
            .file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned());
        feed(bytes, &mut decoder, &mut station, &mut progress, &name)
            .with_context(|| format!("cannot read {}", path.display()))?;
        // Acknowledgements journaled beside the log.
        for (t, key) in
            crate::record::journal::acknowledgements(&crate::record::journal::read_beside(path))
        {
            station.alerts.acknowledge(key, t);
        }
    }
    progress.finish();
    let day_start = match day {
        Some(d) => parse_day(d, station.zone())?,
        None => files[0].0 as f64 / 1e6,
    };
    let fusion = crate::model::fusion::FusionCache::of(&station);
    let now = station.now_s;
    crate::model::alerts::zones::set_from_tracks(&mut station, &fusion, now);
    let report = DayReport::of(&station, day_start)
        .covering(files[0].0 as f64 / 1e6, station.now_s)
        .with_rooms(&station.rooms, |id| {
            fusion
                .get(id)
                .map(|f| f.track.as_slice())
                .or_else(|| station.wearers.get(&id).map(|w| w.track.as_slice()))
        });
    let written = report
        .write(out)
        .with_context(|| format!("cannot write the report to {}", out.display()))?;
    let wearers: Vec<_> = report
        .wearers
        .iter()
        .map(|w| {
            json!({
                "id": w.id,
                "name": w.name,
                "steps": w.steps,
                "distance_m": (w.distance_m * 10.0).round() / 10.0,
                "minutes": {"sitting": w.minutes[0], "walking": w.minutes[1], "running": w.minutes[2]},
                "active_min": w.active_min,
                "longest_inactive_min": w.longest_inactive.map(|l| l.0),
                "longest_inactive_from_unix_s": w.longest_inactive.map(|l| l.1),
                "alerts": w.alerts,
            })
        })
        .collect();
    super::print_line(format_args!(
        "{}",
        json!({
            "day": report.date(),
            "timezone": report.zone.name(),
            "files": written.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
            "wearers": wearers,
            "alerts": report.alerts.len(),
        })
    ))?;
    Ok(())
}
