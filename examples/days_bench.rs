//! What a year of kept days costs: 20 residents, 365 day files — their size on disk, the time
//! to write them, and the time the folder takes to open (`pns_station::history::load_dir`,
//! what a trend view reads).
//!
//! `cargo run --release --example days_bench`: the care-home day's summaries are built from
//! `sample-logs/care-home-day.pnslog.gz` (as `pns-station days` builds them), and each day of
//! the year has twenty residents made from them, their figures varied.

use std::path::PathBuf;

use pns_station::history::build::{Sources, build_missing};
use pns_station::history::{DayFile, load_dir};

fn main() -> anyhow::Result<()> {
    let dir = std::env::temp_dir().join(format!("pns-days-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let log = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sample-logs/care-home-day.pnslog.gz");
    let t = std::time::Instant::now();
    let built = build_missing(
        &Sources {
            logs: &[log],
            site: None,
            settings: &dir.join("wearers.ron"),
        },
        &dir.join("template"),
        f64::INFINITY,
    )?;
    println!(
        "built a care-home day's summaries from its log in {:.2} s",
        t.elapsed().as_secs_f64()
    );
    let template = DayFile::read(
        built
            .written
            .first()
            .ok_or_else(|| anyhow::anyhow!("no day"))?,
    )
    .map_err(anyhow::Error::msg)?;
    let year = dir.join("year");
    let mut rng = pns_station::rng::Rng::new(7);
    let t = std::time::Instant::now();
    for d in 0..365 {
        let mut day = template.clone();
        day.day_start_s += f64::from(d) * 86_400.0;
        day.date = pns_station::days::Zone::utc().date(day.day_start_s);
        day.residents = (0..20u16)
            .map(|k| {
                let mut r = template.residents[usize::from(k) % template.residents.len()].clone();
                r.wearer = k + 1;
                r.name = format!("Resident {}", k + 1);
                let f = 1.0 + 0.2 * rng.normal();
                r.steps = (r.steps as f64 * f).max(0.0) as u64;
                r.distance_m = (r.distance_m * f * 10.0).round() / 10.0;
                r
            })
            .collect();
        day.write(&year)?;
    }
    let wrote = t.elapsed().as_secs_f64();
    let bytes: u64 = std::fs::read_dir(&year)?
        .filter_map(Result::ok)
        .filter_map(|e| e.metadata().ok())
        .map(|m| m.len())
        .sum();
    let mut opens = Vec::new();
    for _ in 0..5 {
        let t = std::time::Instant::now();
        let (days, problems) = load_dir(&year);
        opens.push(t.elapsed().as_secs_f64());
        assert_eq!((days.len(), problems.len()), (365, 0));
    }
    opens.sort_by(f64::total_cmp);
    println!(
        "a year of 20 residents: 365 files, {:.2} MB ({} bytes a resident-day), written in {wrote:.2} s; opened in {:.0} ms (median of 5, {:.0}–{:.0} ms)",
        bytes as f64 / 1e6,
        bytes / (365 * 20),
        opens[2] * 1000.0,
        opens[0] * 1000.0,
        opens[4] * 1000.0
    );
    trends(&year);
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

/// What the Trends window works out: the residents most changed over 90 days (on opening and
/// when the span changes), and one resident's chart (each frame it is drawn).
fn trends(year: &std::path::Path) {
    let (days, _) = load_dir(year);
    let norms = pns_station::history::norms::Norms::default();
    let mut standing = Vec::new();
    let mut chart = Vec::new();
    for _ in 0..5 {
        let t = std::time::Instant::now();
        let list = pns_station::history::trend::most_changed(&days, 90, &norms);
        standing.push(t.elapsed().as_secs_f64());
        assert_eq!(list.len(), 20);
        let t = std::time::Instant::now();
        let series = pns_station::history::trend::trend(
            &days,
            1,
            pns_station::history::trend::Figure::Steps,
            &norms,
        );
        chart.push(t.elapsed().as_secs_f64());
        assert_eq!(series.len(), 365);
    }
    standing.sort_by(f64::total_cmp);
    chart.sort_by(f64::total_cmp);
    println!(
        "trends of that year: the 20 residents most changed first in {:.0} ms, a resident's chart in {:.2} ms (medians of 5)",
        standing[2] * 1000.0,
        chart[2] * 1000.0
    );
}
