//! The layering of the sources, checked on their text: the core builds without the GUI, the
//! algorithms are pure, and only `main.rs` and the command line itself use the command line.
//! Comments are left out (a doc may name a layer it does not use).

use std::path::{Path, PathBuf};

fn src() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// Every `.rs` file under `dir`, with its lines that are not comments.
fn code_of(dir: &Path) -> Vec<(PathBuf, Vec<(usize, String)>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("read src").flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let text = std::fs::read_to_string(&p).expect("read");
                let lines = text
                    .lines()
                    .enumerate()
                    .filter(|(_, l)| !l.trim_start().starts_with("//"))
                    .map(|(i, l)| (i + 1, l.to_owned()))
                    .collect();
                out.push((p, lines));
            }
        }
    }
    assert!(!out.is_empty(), "no sources under {}", dir.display());
    out
}

fn offenders(dirs: &[&str], words: &[&str]) -> Vec<String> {
    let mut found = Vec::new();
    for d in dirs {
        for (file, lines) in code_of(&src().join(d)) {
            for (n, line) in lines {
                if let Some(w) = words.iter().find(|w| line.contains(**w)) {
                    found.push(format!("{}:{n}: {w}: {}", file.display(), line.trim()));
                }
            }
        }
    }
    found
}

#[test]
fn the_core_uses_no_gui() {
    let found = offenders(
        &[
            "app", "config", "model", "algo", "protocol", "replay", "record", "link", "sim",
            "mqtt", "station", "site",
        ],
        &["egui", "eframe", "crate::ui"],
    );
    assert!(
        found.is_empty(),
        "the core reaches for the GUI:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_window_reaches_the_link_only_through_the_core() {
    let found = offenders(&["ui"], &["crate::link"]);
    assert!(
        found.is_empty(),
        "the GUI reaches for the link:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_model_knows_neither_the_simulator_nor_the_config_files() {
    let found = offenders(&["model", "site"], &["crate::sim", "crate::config"]);
    assert!(
        found.is_empty(),
        "the model reaches for the simulator or the config files:\n{}",
        found.join("\n")
    );
}

#[test]
fn only_main_and_the_command_line_use_the_command_line() {
    let dirs = [
        "app", "config", "model", "algo", "protocol", "replay", "record", "link", "sim", "ui",
        "report", "mqtt",
    ];
    let found = offenders(&dirs, &["crate::cli"]);
    assert!(found.is_empty(), "reaches into cli:\n{}", found.join("\n"));
}

#[test]
fn the_algorithms_are_pure() {
    let found = offenders(
        &["algo"],
        &[
            "std::fs",
            "File::",
            "Instant",
            "SystemTime",
            "crate::model",
            "crate::app",
            "std::thread",
        ],
    );
    assert!(
        found.is_empty(),
        "the algorithms do I/O or reach up:\n{}",
        found.join("\n")
    );
}

#[test]
fn no_source_file_is_over_600_lines() {
    let long: Vec<String> = code_of(&src())
        .into_iter()
        .filter_map(|(p, _)| {
            let n = std::fs::read_to_string(&p).expect("read").lines().count();
            (n > 600).then(|| format!("{}: {n} lines", p.display()))
        })
        .collect();
    assert!(long.is_empty(), "split these:\n{}", long.join("\n"));
}
