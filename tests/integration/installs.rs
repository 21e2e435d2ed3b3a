//! The program as installed anywhere: run from an empty folder outside the project, with no
//! data folders of its own, it still finds what it ships (the scenarios, the sample sites,
//! their floor plans and surveys: embedded); `simulate --out` writes the site beside the
//! log, so the log opens with its wearers and map wherever it goes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The program, run in `dir` with every XDG folder inside it (nothing of this machine's).
fn station_in(dir: &Path) -> Command {
    let mut c = crate::util::station_command();
    c.current_dir(dir)
        .env("HOME", dir.join("home"))
        .env("XDG_CONFIG_HOME", dir.join("config"))
        .env("XDG_CACHE_HOME", dir.join("cache"))
        .env("XDG_DATA_HOME", dir.join("data"))
        .env("XDG_DATA_DIRS", dir.join("none"));
    c
}

fn run(c: &mut Command) -> serde_json::Value {
    let _children = crate::util::children();
    let o = c.output().expect("run");
    assert!(
        o.status.success(),
        "{:?}: {}",
        c,
        String::from_utf8_lossy(&o.stderr)
    );
    let out = String::from_utf8_lossy(&o.stdout);
    serde_json::from_str(out.lines().last().unwrap_or_default()).expect("JSON")
}

#[test]
fn from_an_empty_folder_the_shipped_sites_are_found_and_a_simulated_log_carries_its_site() {
    let dir = std::env::temp_dir().join(format!("pns-installs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    // The user's own scenario, somewhere of their own.
    let mine = dir.join("my-walk.ron");
    std::fs::write(
        &mine,
        std::fs::read_to_string(root().join("assets/scenarios/square-walk.ron"))
            .expect("scenario")
            .replace("\"Test walker\"", "\"Mrs Oh\""),
    )
    .expect("write");
    let v = run(station_in(&dir)
        .args(["simulate", "--scenario", "my-walk.ron", "--out"])
        .arg("walk.pnslog"));
    let site = PathBuf::from(v["site"].as_str().expect("the site written"));
    assert!(dir.join(&site).is_file() || site.is_file(), "{v}");
    // Moved away from the scenario, the log still knows its wearer.
    let away = dir.join("elsewhere");
    std::fs::create_dir_all(&away).expect("dir");
    for f in ["walk.pnslog", "walk.pnslog.site.ron"] {
        std::fs::rename(dir.join(f), away.join(f)).expect("move");
    }
    std::fs::remove_file(&mine).expect("scenario gone");
    let s = run(station_in(&dir).args(["replay", "elsewhere/walk.pnslog", "--summary"]));
    assert_eq!(s["wearers"][0]["name"], "Mrs Oh", "{s}");
    // The shipped sample day, with nothing beside it: its site is the shipped scenario
    // (embedded), rooms and floor plan and all.
    std::fs::copy(
        root().join("sample-logs/care-home-day.pnslog.gz"),
        dir.join("day.pnslog.gz"),
    )
    .expect("copy");
    let s = run(station_in(&dir).args(["replay", "day.pnslog.gz", "--summary"]));
    let names: Vec<&str> = s["wearers"]
        .as_array()
        .expect("wearers")
        .iter()
        .filter_map(|w| w["name"].as_str())
        .collect();
    assert_eq!(names, ["Mrs Kim", "Mr Park", "Mrs Lee", "Mr Choi"], "{s}");
    let r = run(station_in(&dir).args(["report", "day.pnslog.gz", "--out", "report"]));
    let files: Vec<&str> = r["files"]
        .as_array()
        .expect("files")
        .iter()
        .filter_map(|f| f.as_str())
        .collect();
    assert!(files.iter().any(|f| f.ends_with("-rooms.csv")), "{r}");
    // A recorded walk finds the shipped room it was recorded in (its survey beside its
    // site, both embedded).
    let data = root().join("data/ble_tracks");
    let v = run(station_in(&dir)
        .arg("simulate")
        .arg("--recorded-track")
        .arg(data.join("trk/straight_04_all_sensors.mbd.gz"))
        .arg("--devices")
        .arg(data.join("cnf/tetam.dev"))
        .args(["--out", "walk-real.pnslog", "--seed", "2"]));
    assert_eq!(v["surveyed"], true, "{v}");
    // Nothing was looked for in the project's folders: the shipped files came from the
    // binary, into the cache.
    assert!(dir.join("cache/pns-station").is_dir());
}

/// The desktop entry, the window's app id and the icons agree: the entry's `StartupWMClass` is
/// the window's app id, its Icon names the hicolor icons, each PNG is as big as its folder
/// says, and the window's own icon decodes.
#[test]
fn the_desktop_entry_the_window_and_the_icons_share_one_name() {
    let entry = std::fs::read_to_string(root().join("packaging/pns-station.desktop"))
        .expect("the desktop entry");
    let key = |k: &str| {
        entry
            .lines()
            .find_map(|l| l.strip_prefix(&format!("{k}=")))
            .unwrap_or_else(|| panic!("no {k} in the desktop entry"))
            .to_owned()
    };
    assert_eq!(key("StartupWMClass"), pns_station::ui::APP_ID);
    assert_eq!(key("Exec").split(' ').next(), Some("pns-station"));
    let icon = key("Icon");
    for size in [16u32, 24, 32, 48, 64, 128, 256] {
        let path = root().join(format!(
            "assets/icons/hicolor/{size}x{size}/apps/{icon}.png"
        ));
        let img = image::open(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert_eq!(
            (img.width(), img.height()),
            (size, size),
            "{}",
            path.display()
        );
    }
    let svg = root().join(format!("assets/icons/hicolor/scalable/apps/{icon}.svg"));
    assert!(std::fs::read_to_string(&svg).expect("svg").contains("<svg"));
    let w = pns_station::ui::window_icon();
    assert_eq!((w.width, w.height), (128, 128));
    assert_eq!(w.rgba.len(), 128 * 128 * 4);
    // Opaque in the middle, clear in the corners (a rounded tile).
    assert_eq!(w.rgba[(64 * 128 + 64) * 4 + 3], 255);
    assert_eq!(w.rgba[3], 0);
}

/// From a folder with no `assets/`, a shipped scenario is simulated by its name; a name that
/// is neither a file nor a shipped scenario says which are shipped.
#[test]
fn a_shipped_scenario_is_simulated_by_its_name_from_anywhere() {
    let dir = std::env::temp_dir().join(format!("pns-by-name-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let v =
        run(station_in(&dir).args(["simulate", "--scenario", "square-walk", "--out", "w.pnslog"]));
    assert_eq!(v["scenario"], "square-walk", "{v}");
    assert!(dir.join("w.pnslog").is_file() && dir.join("w.pnslog.site.ron").is_file());
    let _children = crate::util::children();
    let o = station_in(&dir)
        .args(["simulate", "--scenario", "no-such-day", "--out", "x.pnslog"])
        .output()
        .expect("run");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("\"no-such-day\"") && err.contains("care-home-day"),
        "{err}"
    );
    assert!(!dir.join("x.pnslog").exists());
    let _ = std::fs::remove_dir_all(&dir);
}
