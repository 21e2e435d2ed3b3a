//! The days kept (`pns-station days`, and the live station's builder): a summary per resident
//! per day, the same as the day report's figures, built once and kept, rebuilt when missing or
//! damaged, and the same whether the command or the station's own builder made it.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn days(logs: &Path, out: &Path) -> serde_json::Value {
    let out = crate::util::station_command()
        .arg("days")
        .arg(logs)
        .arg("--out")
        .arg(out)
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

fn resident<'a>(day: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    day["residents"]
        .as_array()
        .expect("residents")
        .iter()
        .find(|r| r["name"] == name)
        .unwrap_or_else(|| panic!("no {name} in {day}"))
}

/// The care-home day's summaries: what the scenario did (Mrs Kim to the bathroom at 03:00,
/// where she falls; up for breakfast at 07:13; Mr Park's twenty minutes in the garden), and
/// each resident's steps and rooms as the day report has them.
#[test]
fn the_care_home_day_is_kept_as_the_day_report_has_it() {
    let _children = crate::util::children();
    let dir = std::env::temp_dir().join(format!("pns-days-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let log = root().join("sample-logs/care-home-day.pnslog.gz");
    let first = days(&log, &dir.join("days"));
    let file = dir.join("days/2026-03-02.json");
    assert_eq!(first["written"][0], file.display().to_string(), "{first}");
    let text = std::fs::read_to_string(&file).expect("day file");
    let day: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(day["date"], "2026-03-02");
    assert_eq!(day["covered_min"], 1440);
    let kim = resident(&day, "Mrs Kim");
    assert_eq!(kim["night_bathroom_visits"], 1, "{kim}");
    assert_eq!(kim["falls"], 1, "{kim}");
    let up = kim["up_s"].as_f64().expect("up");
    let at = |hh: f64, mm: f64| 1_772_409_600.0 + hh * 3600.0 + mm * 60.0;
    assert!((at(7.0, 0.0)..at(7.0, 30.0)).contains(&up), "{kim}");
    let park = resident(&day, "Mr Park");
    let garden = park["rooms"]
        .as_array()
        .expect("rooms")
        .iter()
        .find(|r| r[0] == "Garden")
        .and_then(|r| r[1].as_f64())
        .expect("garden");
    assert!((19.0..25.0).contains(&garden), "{park}");
    assert_eq!(park["night_bathroom_visits"], 0, "{park}");
    // The day report of the same logs says the same steps.
    let report_dir = dir.join("report");
    let out = crate::util::station_command()
        .arg("report")
        .arg(&log)
        .arg("--out")
        .arg(&report_dir)
        .output()
        .expect("report");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    for w in report["wearers"].as_array().expect("wearers") {
        let name = w["name"].as_str().expect("name");
        assert_eq!(resident(&day, name)["steps"], w["steps"], "{name}");
        assert_eq!(
            resident(&day, name)["distance_m"],
            w["distance_m"],
            "{name}"
        );
    }
    // Again: kept, not written.
    let again = days(&log, &dir.join("days"));
    assert_eq!(
        again["written"].as_array().map(Vec::len),
        Some(0),
        "{again}"
    );
    assert_eq!(again["kept"][0], "2026-03-02", "{again}");
    assert_eq!(std::fs::read_to_string(&file).expect("kept"), text);
    // Damaged: named, with its line, and built again the same.
    std::fs::write(&file, "{\"v\":1,\n\"date\": oops").expect("damage");
    let mended = days(&log, &dir.join("days"));
    let problem = mended["problems"][0].as_str().expect("problem");
    assert!(problem.contains("2026-03-02.json: line 2"), "{problem}");
    assert_eq!(std::fs::read_to_string(&file).expect("rebuilt"), text);
    // Missing: built again the same.
    std::fs::remove_file(&file).expect("remove");
    days(&log, &dir.join("days"));
    assert_eq!(std::fs::read_to_string(&file).expect("rebuilt"), text);
    // The live station's builder, on a folder of its logs, writes the very same file.
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs).expect("logs");
    let bytes = pns_station::files::read_maybe_gz(&log).expect("log");
    std::fs::write(logs.join("pns-20260302-000000.000.pnslog"), bytes).expect("copy");
    let built = pns_station::station::days::build_days(
        &logs,
        &dir.join("no-site.ron"),
        &dir.join("wearers.ron"),
        (0.0, at(48.0, 0.0)),
    )
    .expect("built");
    assert_eq!(built.written.len(), 1, "{built:?}");
    assert_eq!(
        std::fs::read_to_string(logs.join("days/2026-03-02.json")).expect("live"),
        text
    );
    let _ = std::fs::remove_dir_all(&dir);
}
