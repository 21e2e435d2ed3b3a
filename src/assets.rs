//! The files the program ships (`assets/`: the scenarios, the sample sites with their floor
//! plans, walls and surveys), found wherever the program is: a file of that name on disk
//! first (in the working folder's `assets/`, beside the executable, or in the XDG data
//! folders `~/.local/share/pns-station` and `/usr/share/pns-station`), else the copy embedded
//! in the binary, written once into the user's cache (`~/.cache/pns-station/assets-VERSION`) for
//! what wants a path. Never through the folder the program was built in: a binary copied
//! or installed anywhere has them all.

use std::path::{Path, PathBuf};

/// Every shipped file, by its name under `assets/`, embedded.
pub const EMBEDDED: &[(&str, &[u8])] = &[
    (
        "floorplans/care-home.png",
        include_bytes!("../assets/floorplans/care-home.png"),
    ),
    (
        "scenarios/alerts-day.ron",
        include_bytes!("../assets/scenarios/alerts-day.ron"),
    ),
    (
        "scenarios/care-home-day.ron",
        include_bytes!("../assets/scenarios/care-home-day.ron"),
    ),
    (
        "scenarios/care-home-month-steady.ron",
        include_bytes!("../assets/scenarios/care-home-month-steady.ron"),
    ),
    (
        "scenarios/care-home-month.ron",
        include_bytes!("../assets/scenarios/care-home-month.ron"),
    ),
    (
        "scenarios/falls.ron",
        include_bytes!("../assets/scenarios/falls.ron"),
    ),
    (
        "scenarios/quiet-day.ron",
        include_bytes!("../assets/scenarios/quiet-day.ron"),
    ),
    (
        "scenarios/square-walk.ron",
        include_bytes!("../assets/scenarios/square-walk.ron"),
    ),
    (
        "scenarios/stress.ron",
        include_bytes!("../assets/scenarios/stress.ron"),
    ),
    (
        "scenarios/zones-night.ron",
        include_bytes!("../assets/scenarios/zones-night.ron"),
    ),
    (
        "scenarios/zones-quiet-night.ron",
        include_bytes!("../assets/scenarios/zones-quiet-night.ron"),
    ),
    (
        "sites/ble-lab.ron",
        include_bytes!("../assets/sites/ble-lab.ron"),
    ),
    (
        "sites/tetam/LICENSE.md",
        include_bytes!("../assets/sites/tetam/LICENSE.md"),
    ),
    (
        "sites/tetam/README.md",
        include_bytes!("../assets/sites/tetam/README.md"),
    ),
    (
        "sites/tetam/floorplan.png",
        include_bytes!("../assets/sites/tetam/floorplan.png"),
    ),
    (
        "sites/tetam/survey.ron",
        include_bytes!("../assets/sites/tetam/survey.ron"),
    ),
    (
        "sites/tetam/walls_0.1.occ.gz",
        include_bytes!("../assets/sites/tetam/walls_0.1.occ.gz"),
    ),
    (
        "sounds/fall-alert.wav",
        crate::station::sound::FALL_ALERT_WAV,
    ),
];

/// The folders a shipped file is looked for in, in order: `assets/` in the working
/// folder, `assets/` and `../share/pns-station` beside the executable, then the XDG data
/// folders (`$XDG_DATA_HOME` or `~/.local/share`, then `$XDG_DATA_DIRS` or
/// `/usr/local/share:/usr/share`), each with `pns-station/`.
#[must_use]
pub fn roots() -> Vec<PathBuf> {
    let mut out = vec![PathBuf::from("assets")];
    if let Some(dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf))
    {
        out.push(dir.join("assets"));
        out.push(dir.join("../share/pns-station"));
    }
    let home = std::env::var_os("XDG_DATA_HOME")
        .map(PathBuf::from)
        .filter(|p| p.is_absolute())
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".local/share")));
    out.extend(home.map(|h| h.join("pns-station")));
    let dirs = std::env::var("XDG_DATA_DIRS")
        .ok()
        .filter(|d| !d.trim().is_empty())
        .unwrap_or_else(|| "/usr/local/share:/usr/share".into());
    out.extend(
        dirs.split(':')
            .filter(|d| Path::new(d).is_absolute())
            .map(|d| Path::new(d).join("pns-station")),
    );
    out
}

/// A shipped file by its name under `assets/` ("scenarios/care-home-day.ron"): the first on
/// disk ([`roots`]), else the embedded copy (written to the cache on first use). `None` if
/// the program ships no such file, or a name that climbs out of the folder.
#[must_use]
pub fn find(name: &str) -> Option<PathBuf> {
    let rel = Path::new(name);
    if rel.is_absolute()
        || rel
            .components()
            .any(|c| matches!(c, std::path::Component::ParentDir))
    {
        return None;
    }
    roots()
        .into_iter()
        .map(|r| r.join(rel))
        .find(|p| p.is_file())
        .or_else(|| embedded_file(name))
}

/// The embedded copy of a shipped file, in the user's cache: every embedded file is written
/// there together (once, atomically), so that a file naming another beside it (a site its
/// survey) finds it. A cache that cannot be written falls back to the temporary folder.
fn embedded_file(name: &str) -> Option<PathBuf> {
    // Checked and written once a process (a site's station is made at every open).
    static ROOT: std::sync::OnceLock<Option<PathBuf>> = std::sync::OnceLock::new();
    if !EMBEDDED.iter().any(|(n, _)| *n == name) {
        return None;
    }
    let root = ROOT.get_or_init(|| {
        let version = env!("CARGO_PKG_VERSION");
        let caches = [
            crate::config::cache_dir().join(format!("assets-{version}")),
            std::env::temp_dir().join(format!("pns-station-assets-{version}")),
        ];
        caches.into_iter().find(|dir| {
            EMBEDDED.iter().all(|(n, bytes)| {
                let path = dir.join(n);
                std::fs::read(&path).is_ok_and(|have| have == *bytes)
                    || path.parent().is_some_and(|d| {
                        crate::files::private_dir_all(d).is_ok()
                            && crate::record::write_atomically(&path, bytes).is_ok()
                    })
            })
        })
    });
    root.as_ref().map(|r| r.join(name))
}

/// The names of the shipped files under `dir/` ending in `ext` (".ron"), on disk or
/// embedded, each once, sorted.
#[must_use]
pub fn names_in(dir: &str, ext: &str) -> Vec<String> {
    let mut names: std::collections::BTreeSet<String> = EMBEDDED
        .iter()
        .map(|(n, _)| *n)
        .filter(|n| {
            n.strip_prefix(dir)
                .and_then(|r| r.strip_prefix('/'))
                .is_some_and(|r| !r.contains('/') && r.ends_with(ext))
        })
        .map(str::to_owned)
        .collect();
    for root in roots() {
        let Ok(entries) = std::fs::read_dir(root.join(dir)) else {
            continue;
        };
        for e in entries.flatten() {
            let file = e.file_name().to_string_lossy().into_owned();
            if file.ends_with(ext) && e.path().is_file() {
                names.insert(format!("{dir}/{file}"));
            }
        }
    }
    names.into_iter().collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every file in `assets/` is embedded (a new one cannot be forgotten), byte for byte;
    /// but the desktop's icons (`assets/icons/`, installed into the icon theme, the window's
    /// own built in by `ui::window_icon`).
    #[test]
    fn every_shipped_file_is_embedded() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
        let mut on_disk = Vec::new();
        let mut stack = vec![root.clone()];
        while let Some(d) = stack.pop() {
            for e in std::fs::read_dir(&d).expect("assets").flatten() {
                let p = e.path();
                if p == root.join("icons") {
                    continue;
                }
                if p.is_dir() {
                    stack.push(p);
                } else {
                    let name = p
                        .strip_prefix(&root)
                        .expect("under")
                        .to_string_lossy()
                        .into_owned();
                    if name != "README.md" {
                        on_disk.push((name, std::fs::read(&p).expect("read")));
                    }
                }
            }
        }
        on_disk.sort();
        let embedded: Vec<(String, Vec<u8>)> = EMBEDDED
            .iter()
            .map(|(n, b)| ((*n).to_owned(), b.to_vec()))
            .collect();
        assert_eq!(on_disk.len(), embedded.len());
        assert!(
            on_disk == embedded,
            "assets/ and the embedded copies differ"
        );
        assert_eq!(find("../Cargo.toml"), None);
        assert_eq!(find("/etc/passwd"), None);
    }
}
