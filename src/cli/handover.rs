//! `pns-station handover LOG... [--date YYYY-MM-DD] [--shift 22:00-07:00] [--out DIR]
//! [--site FILE] [--settings FILE] [--days DIR]`: the shift handover of session logs
//! ([`crate::handover`]) as a printable HTML page, `handover-DATE.html` (DATE: the day the
//! shift starts). Each local day the shift touches is replayed as `report` replays a day (its
//! own session, the site, the settings, the acknowledgements, the corrected tracks). Without
//! `--date`, the latest shift that ends by the logs' end. Prints one JSON object: the file, the
//! shift, and each resident's figures.

use std::path::{Path, PathBuf};

use serde_json::json;

use crate::app::handover::{day_part_or_beside, days_dir_of, days_of};
use crate::handover::{Handover, Shift};
use crate::model::alerts::FallCause;

/// The handover's arguments.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The logs (.pnslog or .pnslog.gz), or folders of them (a month of daily files)
    #[arg(required = true)]
    pub logs: Vec<PathBuf>,
    /// The day the shift starts, YYYY-MM-DD (the site's local day; default: the latest shift
    /// that ends by the logs' end)
    #[arg(long)]
    pub date: Option<String>,
    /// The shift's hours, HH:MM-HH:MM on the site's clock
    #[arg(long, default_value = "22:00-07:00")]
    pub shift: String,
    /// Folder for the HTML page
    #[arg(long, default_value = ".")]
    pub out: PathBuf,
    /// The site and wearers (a scenario file); a simulated log finds its own
    #[arg(long)]
    pub site: Option<PathBuf>,
    /// The wearers' settings (default: wearers.ron in the config folder, as the window's)
    #[arg(long)]
    pub settings: Option<PathBuf>,
    /// The days kept, for each resident's normal (default: `days` beside the first log)
    #[arg(long)]
    pub days: Option<PathBuf>,
}

/// `handover`.
pub fn run(a: &Args) -> anyhow::Result<()> {
    let shift = Shift::parse(&a.shift).map_err(|e| anyhow::anyhow!("--shift: {e}"))?;
    let log = super::report::open_logs(&a.logs, a.site.as_deref())?;
    let zone = log.replay.station().zone().clone();
    let norms = log.replay.station().norms.unwrap_or_default();
    let held = log.replay.days();
    let (t0, t1) = log.replay.span_s();
    drop(log);
    let start = if let Some(d) = &a.date {
        zone.parse_day(d)
            .map_err(|e| anyhow::anyhow!("--date {d:?}: expected YYYY-MM-DD ({e})"))?
    } else {
        latest_shift(shift, &zone, (t0, t1))
    };
    let (from, to) = shift.window(&zone, start);
    let days = days_of(&zone, from, to);
    anyhow::ensure!(
        days.iter().any(|&d| {
            let end = zone.next_day_start(d);
            held.iter().any(|h| h.0 < end && h.1 >= d)
        }),
        "the logs hold nothing of the shift {} on {} (they run from {} to {})",
        shift.label(),
        zone.date(start),
        zone.date_hm(t0),
        zone.date_hm(t1)
    );
    let settings = a
        .settings
        .clone()
        .unwrap_or_else(|| crate::config::config_dir().join("wearers.ron"));
    let mut parts = Vec::new();
    for d in days {
        // A day the logs given do not hold may be in the folder's other logs.
        if let Some(p) = day_part_or_beside(&a.logs, a.site.as_deref(), &settings, &zone, d)
            .map_err(|e| anyhow::anyhow!(e))?
        {
            parts.push(p);
        }
    }
    let days_dir = a.days.clone().unwrap_or_else(|| days_dir_of(&a.logs[0]));
    let (kept, problems) = crate::history::load_dir(&days_dir);
    for p in problems {
        eprintln!("pns-station: {p}");
    }
    let h = Handover::of(&parts, shift, &zone, start, &kept, &norms);
    let file = h
        .write(&a.out)
        .map_err(|e| anyhow::anyhow!("cannot write the handover to {}: {e}", a.out.display()))?;
    super::print_line(format_args!("{}", summary(&h, &file)))?;
    Ok(())
}

/// The day the latest shift that ends by the logs' end starts on, else the first shift they
/// touch.
fn latest_shift(shift: Shift, zone: &crate::days::Zone, (t0, t1): (f64, f64)) -> f64 {
    let last = shift.start_day_ending_on(zone, t1);
    let last = if shift.window(zone, last).1 <= t1 + 1.0 {
        last
    } else {
        zone.day_start_after(last, -1)
    };
    if shift.window(zone, last).1 > t0 {
        last
    } else {
        shift.start_day_latest(zone, t0)
    }
}

/// The JSON printed.
fn summary(h: &Handover, file: &Path) -> serde_json::Value {
    let residents: Vec<_> = h
        .residents
        .iter()
        .map(|r| {
            let found = |c: FallCause| r.falls.iter().filter(|f| f.found() == c).count();
            json!({
                "id": r.id,
                "name": r.name,
                "heard_min": r.heard_min,
                "steps": r.steps,
                "up_min": r.up_min,
                "times_up": r.ups.len(),
                "bathroom_visits": r.bathroom.len(),
                // As the page counts them: by what the caregiver who came found.
                "falls": found(FallCause::Fall),
                "near_misses": found(FallCause::NearMiss),
                "false_alarms": found(FallCause::FalseAlarm),
                "alerts": r.alerts.len(),
                "unusual": r.normal.unusual().iter().map(|f| f.what).collect::<Vec<_>>(),
            })
        })
        .collect();
    json!({
        "date": h.date,
        "shift": h.shift.label(),
        "timezone": h.zone.name(),
        "from": h.zone.iso(h.from_s),
        "to": h.zone.iso(h.to_s),
        "file": file.display().to_string(),
        "residents": residents,
        "open_at_end": h.site.open_at_end.len(),
        "beacons_silent": h.site.beacons_silent.len(),
        "not_recorded_min": h.site.not_recorded_min(),
    })
}
