//! `simulate --out-dir DIR`: a scenario of many days written as the station's recorder writes
//! a live site's, one log a day: a new file at each UTC midnight, named
//! `pns-YYYYMMDD-HHMMSS.mmm.pnslog` by its start, each with its truth (`LOG.truth.json`, the
//! truth of that day alone, times from the log's start) and its site (`LOG.site.ron`: the site
//! and wearers, without the schedules) beside it. One day is held at a time.

use std::path::{Path, PathBuf};

use anyhow::{Context as _, bail};

use crate::record::{LogHeader, VERSION, write_record};
use crate::sim::network::Simulation;
use crate::sim::scenario::Scenario;

/// A day's log being made: its start (scenario s, and its bytes).
struct Day {
    start_s: f64,
    log: Vec<u8>,
}

impl Day {
    fn new(header: &LogHeader, start_unix_s: i64, start_s: f64) -> Self {
        let mut h = header.clone();
        h.start_unix_us = (start_unix_s as f64 * 1e6 + start_s * 1e6).round() as i64;
        Self {
            start_s,
            log: h.to_bytes(),
        }
    }
}

/// Refuses a folder that already holds session logs (a replay of it would mix the runs);
/// makes it if missing.
fn prepare(dir: &Path) -> anyhow::Result<()> {
    if dir.exists() {
        if !dir.is_dir() {
            bail!("--out-dir {}: not a folder", dir.display());
        }
        let logs = std::fs::read_dir(dir)
            .with_context(|| format!("cannot read the folder {}", dir.display()))?
            .filter_map(Result::ok)
            .filter(|e| {
                let n = e.file_name().to_string_lossy().into_owned();
                n.ends_with(".pnslog") || n.ends_with(".pnslog.gz")
            })
            .count();
        if logs > 0 {
            bail!(
                "--out-dir {}: the folder already holds {logs} session logs: give a new or \
                 empty folder (a replay of it would mix them with these)",
                dir.display()
            );
        }
    }
    crate::files::private_dir_all(dir)
        .with_context(|| format!("cannot make the folder {}", dir.display()))
}

/// The site beside each day's log: the scenario's site and wearers (their names, units and
/// settings, where each starts), as the site editor saves a site: without their schedules
/// (the month's would be repeated in every day's file; the scenario holds them), one day long.
fn site_of(scenario: &Scenario) -> anyhow::Result<String> {
    let mut site = scenario.clone();
    site.duration_s = crate::sim::scenario::days::DAY_S.min(scenario.duration_s);
    for w in &mut site.wearers {
        w.schedule.clear();
    }
    ron::ser::to_string_pretty(&site, ron::ser::PrettyConfig::default()).context("site")
}

/// `--out-dir DIR`: the scenario, one log a day in `dir`.
pub fn to_dir(scenario: Scenario, dir: &Path) -> anyhow::Result<()> {
    prepare(dir)?;
    let name = scenario.name.clone();
    let site_text = site_of(&scenario)?;
    let header = LogHeader {
        version: VERSION,
        mode: crate::protocol::xbee::ApiMode::from_ap(scenario.api_mode).unwrap_or_default(),
        start_unix_us: scenario.start_unix_s * 1_000_000,
        source: format!("simulation {} seed {}", scenario.name, scenario.seed),
    };
    let start_unix_s = scenario.start_unix_s;
    let duration_s = scenario.duration_s;
    // The next UTC midnight, scenario s.
    let first_midnight = (start_unix_s.div_euclid(86_400) + 1) * 86_400 - start_unix_s;
    let mut midnight = first_midnight as f64;
    let mut sim = Simulation::new(scenario);
    let mut day = Day::new(&header, start_unix_s, 0.0);
    let mut written: Vec<(PathBuf, usize)> = Vec::new();
    // The slices of `simulate --out`: one record per 100 ms of serial traffic, stamped when
    // its last byte arrived; a record stamped after midnight is the next day's.
    let slice_s = 0.1;
    let mut t = 0.0;
    while !sim.is_done() {
        t += slice_s;
        if t >= midnight && midnight < duration_s {
            sim.run_until(midnight);
            let truth = sim.take_truth_until(midnight);
            written.push(write_day(dir, start_unix_s, &day, &truth, &site_text)?);
            day = Day::new(&header, start_unix_s, midnight);
            midnight += 86_400.0;
        }
        sim.run_until(t);
        let bytes = sim.take_wire();
        if !bytes.is_empty() {
            let at_us = (sim.time_s() * 1e6).round() - (day.start_s * 1e6).round();
            write_record(&mut day.log, at_us.max(0.0) as u64, &bytes);
        }
    }
    let end = sim.time_s();
    let truth = sim.take_truth_until(end);
    written.push(write_day(dir, start_unix_s, &day, &truth, &site_text)?);
    super::super::print_line(serde_json::json!({
        "scenario": name,
        "dir": dir.display().to_string(),
        "logs": written.iter().map(|(p, _)| p.display().to_string()).collect::<Vec<_>>(),
        "log_bytes": written.iter().map(|(_, n)| n).sum::<usize>(),
    }))
}

/// Writes a day's log with its truth and site beside it (the log last); returns its path and
/// size.
fn write_day(
    dir: &Path,
    start_unix_s: i64,
    day: &Day,
    truth: &crate::sim::truth::Truth,
    site_text: &str,
) -> anyhow::Result<(PathBuf, usize)> {
    let start_us = (start_unix_s as f64 * 1e6 + day.start_s * 1e6).round() as i64;
    let log = dir.join(format!(
        "{}.pnslog",
        crate::record::writer::file_stem(start_us)
    ));
    let json = serde_json::to_vec(truth).context("truth")?;
    super::write_together(&[
        (&super::site_path(&log), site_text.as_bytes()),
        (&super::truth_path(&log), &json),
        (&log, &day.log),
    ])?;
    Ok((log, day.log.len()))
}
