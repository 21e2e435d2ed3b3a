//! Beacon-assisted drift correction measured on a simulated day: per wearer, the position
//! error of plain dead reckoning and of the corrected track against the simulator's truth,
//! hour by hour (75th percentile of the error sampled every second), and the radio model the
//! station fitted.
//!
//! `cargo run --release --example drift [-- SCENARIO.ron [SEED]]` (default: care-home-day and
//! its own seed)

use std::fmt::Write as _;
use std::path::PathBuf;

use pns_station::cli::simulate::simulate_to_log;
use pns_station::replay::Replay;
use pns_station::sim::scenario::Scenario;
use pns_station::sim::scenario::station_for;

fn main() {
    let path = std::env::args().nth(1).map_or_else(
        || PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/scenarios/care-home-day.ron"),
        PathBuf::from,
    );
    let mut sc = Scenario::load(&path).expect("scenario");
    if let Some(seed) = std::env::args().nth(2).and_then(|s| s.parse().ok()) {
        sc.seed = seed;
    }
    let (log, truth) = simulate_to_log(sc.clone());
    let t = std::time::Instant::now();
    let mut r = Replay::from_bytes(log, station_for(&sc)).expect("log");
    r.run_to_end();
    eprintln!("replayed in {:.2} s", t.elapsed().as_secs_f64());
    let st = r.station();
    let fusion = pns_station::model::fusion::FusionCache::of(st);
    println!(
        "radio: P0 {:.1} dBm, n {:.2}, sigma {:.1} dB ({} samples); scenario: P0 {:.1}, n {:.2}, shadowing {:.1}",
        st.radio.p0_dbm,
        st.radio.exponent,
        st.radio.sigma_db,
        st.radio_fit.samples(),
        sc.radio.rssi_at_1m_dbm,
        sc.radio.exponent,
        sc.radio.shadowing_db
    );
    let t0 = sc.start_unix_s as f64;
    let hours = (sc.duration_s / 3600.0).ceil() as usize;
    for w in st.wearers.values() {
        let Some(f) = fusion.get(w.config.id) else {
            continue;
        };
        let all_raw = truth.position_errors(w.config.id, &w.track, w.config.start, r.span_s().1);
        let all = truth.position_errors(w.config.id, &f.track, w.config.start, r.span_s().1);
        println!(
            "{}: corrected p50/p75/max/final {:.2}/{:.2}/{:.2}/{:.2} m, raw {:.1}/{:.1}/{:.1}/{:.1} m, walked {:.0} m, {} marks",
            w.config.name,
            all.map_or(f64::NAN, |e| e.p50_m),
            all.map_or(f64::NAN, |e| e.p75_m),
            all.map_or(f64::NAN, |e| e.max_m),
            all.map_or(f64::NAN, |e| e.final_m),
            all_raw.map_or(f64::NAN, |e| e.p50_m),
            all_raw.map_or(f64::NAN, |e| e.p75_m),
            all_raw.map_or(f64::NAN, |e| e.max_m),
            all_raw.map_or(f64::NAN, |e| e.final_m),
            all.map_or(f64::NAN, |e| e.walked_m),
            f.fixes.len()
        );
        let mut line = String::from("  hourly p75 corrected:");
        for h in 0..hours {
            let until = t0 + (h as f64 + 1.0) * 3600.0;
            let from = t0 + h as f64 * 3600.0;
            let e = errors_between(&truth, w.config.id, &f.track, w.config.start, from, until);
            let _ = write!(line, " {e:.1}");
        }
        println!("{line}");
    }
}

/// The 75th percentile of the corrected error sampled within [from, until).
fn errors_between(
    truth: &pns_station::sim::truth::Truth,
    id: u16,
    track: &[(f64, f64, f64)],
    start: (f64, f64),
    from: f64,
    until: f64,
) -> f64 {
    let t0 = truth.start_unix_s as f64;
    let pts: Vec<_> = truth.track.iter().filter(|p| p.wearer == id).collect();
    let mut errs = Vec::new();
    let mut t = from;
    while t < until {
        let tp = pts.iter().rev().find(|p| t0 + p.t_s <= t);
        let est = track
            .iter()
            .rev()
            .find(|p| p.0 <= t)
            .map_or(start, |p| (p.1, p.2));
        if let Some(tp) = tp {
            errs.push((est.0 - tp.east_m).hypot(est.1 - tp.north_m));
        }
        t += 30.0;
    }
    errs.sort_by(f64::total_cmp);
    errs.get(errs.len() * 3 / 4).copied().unwrap_or(f64::NAN)
}
