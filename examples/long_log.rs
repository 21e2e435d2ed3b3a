//! What a month-long log costs to look at: `replay --summary` and `report --day` of a log of
//! `--days` days (default 30) against the same of its first day alone, each in a process of
//! its own, its peak resident memory (`VmHWM`) and wall time measured side by side.
//!
//! The logs are the care-home day simulated day after day (each day its own seed), written
//! once into `--dir` (default `target/long-log`) and reused. Run with
//! `cargo run --release --example long_log [-- --days 30 --dir DIR]`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use pns_station::record::{LogHeader, VERSION, write_record};
use pns_station::sim::network::Simulation;
use pns_station::sim::scenario::Scenario;

/// Writes `days` days of the care-home day into one log.
fn write_days(scenario: &Scenario, days: u32, out: &Path) {
    let header = LogHeader {
        version: VERSION,
        mode: pns_station::protocol::xbee::ApiMode::from_ap(scenario.api_mode).unwrap_or_default(),
        start_unix_us: scenario.start_unix_s * 1_000_000,
        source: format!("simulation {} seed {}", scenario.name, scenario.seed),
    };
    let mut log = header.to_bytes();
    for d in 0..days {
        let mut day = scenario.clone();
        day.start_unix_s += i64::from(d) * 86_400;
        day.seed = scenario.seed.wrapping_add(u64::from(d));
        let mut sim = Simulation::new(day);
        let mut t = 0.0;
        while !sim.is_done() {
            t += 0.1;
            sim.run_until(t);
            let bytes = sim.take_wire();
            // The day's last instant is the next day's first: stamped just before it.
            let at = (f64::from(d) * 86_400.0 + sim.time_s().min(86_399.9)) * 1e6;
            if !bytes.is_empty() {
                write_record(&mut log, at.round() as u64, &bytes);
            }
        }
        eprintln!("long_log: day {} of {days} simulated", d + 1);
    }
    pns_station::record::write_atomically(out, &log).expect("write the log");
}

/// Runs the program's command line in a process of its own; its wall time, s, and peak
/// resident memory, MB.
fn measure(args: &[&str]) -> (f64, f64) {
    let t0 = Instant::now();
    let o = std::process::Command::new(std::env::current_exe().expect("exe"))
        .env("LONG_LOG_CHILD", "1")
        .args(args)
        .output()
        .expect("run");
    let secs = t0.elapsed().as_secs_f64();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{args:?}: {err}");
    let hwm = err
        .lines()
        .find_map(|l| l.strip_prefix("VmHWM-kB "))
        .and_then(|v| v.trim().parse::<f64>().ok())
        .expect("the child's VmHWM");
    (secs, hwm / 1024.0)
}

fn main() {
    if std::env::var_os("LONG_LOG_CHILD").is_some() {
        let code = pns_station::cli::main();
        let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
        let hwm = status
            .lines()
            .find_map(|l| l.strip_prefix("VmHWM:"))
            .map_or("0", |v| v.trim().trim_end_matches("kB").trim());
        eprintln!("VmHWM-kB {hwm}");
        std::process::exit(code);
    }
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let days: u32 = arg("--days").map_or(30, |d| d.parse().expect("--days N"));
    let dir = PathBuf::from(arg("--dir").unwrap_or_else(|| "target/long-log".into()));
    std::fs::create_dir_all(&dir).expect("dir");
    let scenario = Scenario::from_ron(pns_station::app::DEMO_SCENARIO, "care-home-day.ron")
        .expect("the care-home day");
    let one = dir.join("one-day.pnslog");
    let many = dir.join(format!("{days}-days.pnslog"));
    for (log, n) in [(&one, 1), (&many, days)] {
        if !log.exists() {
            write_days(&scenario, n, log);
        }
    }
    let zone = pns_station::days::Zone::utc();
    let first = zone.date(scenario.start_unix_s as f64);
    let last = zone.date(scenario.start_unix_s as f64 + f64::from(days - 1) * 86_400.0);
    let mut rows = Vec::new();
    for (name, log, day) in [
        ("1 day", &one, &first),
        (&format!("{days} days"), &many, &last),
    ] {
        let log = log.display().to_string();
        let out = dir.join("report").display().to_string();
        let summary = measure(&["replay", &log, "--summary"]);
        let report = measure(&["report", &log, "--day", day, "--out", &out]);
        let row = serde_json::json!({
            "log": name,
            "bytes": std::fs::metadata(&log).map_or(0, |m| m.len()),
            "replay_summary_s": (summary.0 * 100.0).round() / 100.0,
            "replay_summary_peak_mb": (summary.1 * 10.0).round() / 10.0,
            "report_day": day,
            "report_s": (report.0 * 100.0).round() / 100.0,
            "report_peak_mb": (report.1 * 10.0).round() / 10.0,
        });
        println!("{row}");
        rows.push((summary, report));
    }
    let ((s1, r1), (sn, rn)) = (rows[0], rows[1]);
    println!(
        "{}",
        serde_json::json!({
            "summary_peak_ratio": (sn.1 / s1.1 * 100.0).round() / 100.0,
            "report_peak_ratio": (rn.1 / r1.1 * 100.0).round() / 100.0,
            "report_time_ratio": (rn.0 / r1.0 * 100.0).round() / 100.0,
            "summary_time_ratio": (sn.0 / s1.0 * 100.0).round() / 100.0,
        })
    );
}
