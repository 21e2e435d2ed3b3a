//! How soon a change from a resident's own normal is seen, against how many false ones an
//! ordinary month raises, as the thresholds move (`src/history/norms.rs`): on synthetic months
//! (`pns_station::history::synthetic`), a slowdown to 60 % of the steps over a week from day
//! 15 and night visits from day 18; the steady months the same days without them.
//!
//! `cargo run --release --example norms_tradeoff`; with folders of days kept
//! (`pns-station days LOGS --out DIR`), the changes each threshold finds in them, by resident.

use pns_station::history::norms::{Norms, Rule, changes};
use pns_station::history::synthetic::month_varying;

const SEEDS: u64 = 40;

/// The day of the month of the first change of `rule` about `wearer` on day `from` or later
/// (one before is a false change, and does not hide the change that comes).
fn first(
    found: &[pns_station::history::norms::Change],
    wearer: u16,
    rule: Rule,
    from: u32,
) -> Option<u32> {
    found
        .iter()
        .filter(|c| c.wearer == wearer && c.rule == rule)
        .filter_map(|c| c.date[8..].parse().ok())
        .find(|&d| d >= from)
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

/// The changes in folders of kept days, by threshold.
fn folders(dirs: &[String]) {
    for dir in dirs {
        let (days, problems) = pns_station::history::load_dir(std::path::Path::new(dir));
        for p in problems {
            eprintln!("{p}");
        }
        for (z_run, z_run_steps) in [(1.5, 1.5), (1.5, 1.0), (1.0, 1.0)] {
            let norms = Norms {
                z_run,
                z_run_steps,
                ..Norms::default()
            };
            let found: Vec<String> = changes(&days, &norms)
                .iter()
                .map(|c| format!("{} {} {:?}", c.date, c.name, c.rule))
                .collect();
            println!(
                "{dir} z_run {z_run}, steps {z_run_steps}: {} — {}",
                found.len(),
                found.join("; ")
            );
        }
    }
}

fn main() {
    let dirs: Vec<String> = std::env::args().skip(1).collect();
    if !dirs.is_empty() {
        folders(&dirs);
        return;
    }
    println!(
        "steps cv | z_run | z_run_steps | z_day | slowdown seen: median day after start, within 3 days, missed | nights: median | false per resident-month (of them fewer steps)"
    );
    for cv in [0.1, 0.2, 0.3] {
        for (z_run, z_run_steps, z_day) in [
            (1.0, 1.0, 3.5),
            (1.25, 1.25, 3.5),
            (1.5, 1.5, 3.5),
            (1.5, 1.25, 3.5),
            (1.5, 1.0, 3.5),
            (1.5, 1.0, 2.5),
            (2.0, 2.0, 3.5),
        ] {
            let norms = Norms {
                z_run,
                z_run_steps,
                z_day,
                ..Norms::default()
            };
            let (mut slow, mut nights, mut missed, mut false_changes, mut false_steps) =
                (Vec::new(), Vec::new(), 0, 0_usize, 0_usize);
            for seed in 1..=SEEDS {
                let found = changes(&month_varying(seed, true, cv), &norms);
                match first(&found, 1, Rule::FewerSteps, 15) {
                    Some(d) => slow.push(f64::from(d - 15)),
                    None => missed += 1,
                }
                if let Some(d) = first(&found, 2, Rule::MoreNightVisits, 18) {
                    nights.push(f64::from(d - 18));
                }
                let steady = changes(&month_varying(seed, false, cv), &norms);
                for c in found.iter().filter(|c| c.wearer == 3).chain(&steady) {
                    false_changes += 1;
                    false_steps += usize::from(c.rule == Rule::FewerSteps);
                }
            }
            let within = slow.iter().filter(|&&d| d <= 3.0).count();
            // Each seed: a steady month of three residents and the changed month's third.
            let resident_months = SEEDS as f64 * 4.0;
            println!(
                "{cv:.1} | {z_run:.2} | {z_run_steps:.2} | {z_day:.1} | {:.1}, {within} of {SEEDS}, {missed} | {:.1} | {:.2} ({:.2})",
                median(&mut slow),
                median(&mut nights),
                false_changes as f64 / resident_months,
                false_steps as f64 / resident_months
            );
        }
    }
}
