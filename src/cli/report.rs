//! `pns-station report LOG... [--day YYYY-MM-DD] [--out DIR] [--site FILE] [--settings FILE]`:
//! the day report of session logs (one, a day split over files, or a month of daily logs, in
//! any order), written by the very function the window's *Export day report* calls, on a
//! session of the logs as the window opens them: the site beside the logs, the wearers'
//! settings, the acknowledgements made live and in review, the zone rules from the corrected
//! tracks — and beside it the handover of the night that ended on the day's morning
//! ([`crate::handover`]). Prints one JSON object naming the files written and each wearer's
//! figures.

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::app::{Feed, Log, Session};

/// Parses "2026-03-02" into its local midnight on the site's clock, Unix s.
pub fn parse_day(s: &str, zone: &crate::days::Zone) -> anyhow::Result<f64> {
    zone.parse_day(s)
        .map_err(|e| anyhow::anyhow!("--day {s:?}: expected YYYY-MM-DD ({e})"))
}

/// The logs opened as the window opens them ([`Log::open_many`]), saying what was damaged.
pub fn open_logs(logs: &[PathBuf], site: Option<&Path>) -> anyhow::Result<Log> {
    anyhow::ensure!(!logs.is_empty(), "give at least one log");
    let log = Log::open_many(logs, site)?;
    if log.replay.damage.0 > 0 {
        eprintln!(
            "pns-station: skipped {} damaged bytes of the logs",
            log.replay.damage.0
        );
    }
    Ok(log)
}

/// A session of a log as the window's, with the wearers' settings of `settings` (default:
/// `wearers.ron` in the config folder, as the window's) and the acknowledgements made in
/// review beside it.
pub fn session_of(log: Log, settings: Option<&Path>) -> Session {
    let settings = settings.map_or_else(
        || crate::config::config_dir().join("wearers.ron"),
        Path::to_path_buf,
    );
    Session::new(Feed::Log(Box::new(log)), settings)
}

/// `report`.
pub fn run(
    logs: &[PathBuf],
    day: Option<&str>,
    out: &Path,
    site: Option<&Path>,
    settings: Option<&Path>,
) -> anyhow::Result<()> {
    let mut l = open_logs(logs, site)?;
    let zone = l.replay.station().zone().clone();
    let days = l.replay.days();
    // The day asked for, or the first the logs hold; shown at its first record.
    let first = days.first().map_or(l.replay.span_s().0, |d| d.0);
    let day_start = match day {
        Some(d) => parse_day(d, &zone)?,
        None => zone.day_start(first),
    };
    let day_end = zone.next_day_start(day_start);
    let Some(&(at, _)) = days.iter().find(|d| d.0 >= day_start && d.0 < day_end) else {
        let (a, b) = l.replay.span_s();
        anyhow::bail!(
            "the logs hold nothing of {} (they run from {} to {})",
            zone.date(day_start),
            zone.date_hm(a),
            zone.date_hm(b)
        );
    };
    // Shown before the session starts, so that its corrected tracks start on that day.
    l.seek(at.max(day_start));
    if let Some(p) = l.replay.problem() {
        anyhow::bail!("{}: {p}", zone.date(day_start));
    }
    let mut session = session_of(l, settings);
    session.wait_for_tracks();
    // The report and the handover of the night before, as the window's export writes them.
    let (report, mut written, job) = session
        .write_day_report(out)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    // The report is written whatever becomes of the handover (said, not fatal).
    match job.map(|j| j.write(out)) {
        Some(Ok(Some(p))) => written.push(p),
        Some(Err(e)) => eprintln!("pns-station: {e}"),
        Some(Ok(None)) | None => {}
    }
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
