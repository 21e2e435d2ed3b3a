//! The station's own files: where they live, the site, the wearers' settings (versioned, read
//! as raw serde types and validated against one table of [`ranges`]), a compass calibration.
//! A file that does not parse is reported with its path, line:column and reason, and left as
//! it is; the settings held before it stay.

pub mod calibration;
pub mod ranges;
pub mod site_doc;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::model::{Station, WearerConfig};

/// The settings file's format version.
pub const VERSION: u32 = 1;

/// The folder for the station's own files (`$XDG_CONFIG_HOME/pns-station`).
#[must_use]
pub fn config_dir() -> PathBuf {
    std::env::var_os("XDG_CONFIG_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".config")))
        .unwrap_or_else(|| PathBuf::from("."))
        .join("pns-station")
}

/// The user's cache folder for the program: `$XDG_CACHE_HOME/pns-station`, or
/// `~/.cache/pns-station` (what can be made again: the embedded assets written out).
#[must_use]
pub fn cache_dir() -> PathBuf {
    std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .filter(|p| p.is_absolute())
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(std::env::temp_dir)
        .join("pns-station")
}

/// The real site for a serial port from its file (`site.ron` in the config folder: the format
/// of a scenario file; its site — beacons, floor plan, rotation — and wearers are used), or an
/// empty station that learns wearers and beacons as they speak. Returns a note when the file
/// is unusable.
#[must_use]
pub fn site_station_from(path: &Path) -> (Station, Option<String>) {
    if !path.exists() {
        return (Station::unconfigured(), None);
    }
    match crate::sim::scenario::Scenario::load(path) {
        Ok(s) => (crate::sim::scenario::station_for(&s), None),
        Err(e) => (
            Station::unconfigured(),
            Some(format!("Site not loaded: {e}")),
        ),
    }
}

/// The wearers' settings file as written: `(version: 1, wearers: [...])`, or (version 1, as
/// the first releases wrote it) the bare list `[...]`.
#[derive(serde::Deserialize)]
struct RawSettings {
    #[serde(default = "version_one")]
    version: u32,
    wearers: Vec<WearerConfig>,
}

fn version_one() -> u32 {
    1
}

#[derive(serde::Serialize)]
struct SettingsOut<'a> {
    version: u32,
    wearers: Vec<&'a WearerConfig>,
}

pub use crate::ron_text::ron_error;

/// Checks one wearer's settings against the table of ranges.
pub fn check_wearer(c: &WearerConfig) -> Result<(), String> {
    ranges::STRIDE_M.check(c.stride_m)?;
    ranges::THRESHOLD_G2.check(c.threshold_g2)?;
    ranges::WINDOW.check(f64::from(c.window))?;
    if let crate::algo::heading::Compensation::PaperA(a) = c.compensation {
        ranges::COMP_A_DEG.check(a)?;
    }
    ranges::CUT_POINT
        .check(f64::from(c.cut_points.walking))
        .map_err(|e| format!("walking {e}"))?;
    ranges::CUT_POINT
        .check(f64::from(c.cut_points.running))
        .map_err(|e| format!("running {e}"))?;
    if !c.cut_points.is_valid() {
        return Err(format!(
            "cut points {} and {}: whole counts/min, walking above 0 and below running",
            c.cut_points.walking, c.cut_points.running
        ));
    }
    if !(c.start.0.is_finite() && c.start.1.is_finite()) {
        return Err("the start position is not a finite number".into());
    }
    if c.name.trim().is_empty() {
        return Err("the name is empty".into());
    }
    Ok(())
}

/// Parses a settings file's text: every wearer, validated; the error names the line and
/// column (of the file, or of the wearer whose values are out of range).
pub fn parse_settings(text: &str, path: &Path) -> Result<Vec<WearerConfig>, String> {
    let at = |e: ron::error::SpannedError| ron_error(path, text, &e);
    if let Some((line, col, token)) = crate::ron_text::first_non_finite(text) {
        return Err(format!(
            "{}:{line}:{col}: {token} is not a finite number",
            path.display()
        ));
    }
    let wearers = if text.trim_start().starts_with('[') {
        ron::from_str::<Vec<WearerConfig>>(text).map_err(at)?
    } else {
        let raw: RawSettings = ron::from_str(text).map_err(at)?;
        if raw.version != VERSION {
            return Err(format!(
                "{}: version {} is not one this program reads (it reads {VERSION})",
                path.display(),
                raw.version
            ));
        }
        raw.wearers
    };
    for c in &wearers {
        check_wearer(c).map_err(|e| format!("{}: wearer {}: {e}", path.display(), c.id))?;
    }
    Ok(wearers)
}

/// The wearers' settings the user applied, and the file they are saved in.
#[derive(Clone, Debug, Default)]
pub struct WearerSettings {
    /// The file.
    pub path: PathBuf,
    /// By wearer id.
    pub wearers: BTreeMap<u16, WearerConfig>,
    /// Why the file could not be read, when it could not (shown in the GUI's status): it is
    /// left as it is until the next save, which first moves it aside.
    pub problem: Option<String>,
    /// Changes with every change of the settings (a cheap "did they change" for views).
    pub version: u64,
    /// The file's modification time when last read or written.
    seen: Option<std::time::SystemTime>,
}

impl WearerSettings {
    /// Reads `path` (none there: no settings yet).
    #[must_use]
    pub fn load(path: PathBuf) -> Self {
        let mut s = Self {
            path,
            ..Self::default()
        };
        s.reload();
        s
    }

    /// Reads the file again; when it cannot be read, the settings held stay and
    /// [`Self::problem`] says why (also on stderr).
    pub fn reload(&mut self) {
        self.seen = modified(&self.path);
        let text = match crate::files::read_text_capped(
            &self.path,
            crate::limits::SITE_FILE_MAX_BYTES,
            "a settings file",
        ) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                self.problem = None;
                return;
            }
            Err(e) => {
                self.report(format!("cannot read {}: {e}", self.path.display()));
                return;
            }
        };
        match parse_settings(&text, &self.path) {
            Ok(list) => {
                self.wearers = list.into_iter().map(|c| (c.id, c)).collect();
                self.problem = None;
                self.version += 1;
            }
            Err(e) => self.report(e),
        }
    }

    /// Reads the file again if it changed since it was last read or written (an editor, or
    /// another station program); when the settings changed, those held before.
    pub fn reload_if_changed(&mut self) -> Option<BTreeMap<u16, WearerConfig>> {
        if modified(&self.path) == self.seen {
            return None;
        }
        let (version, before) = (self.version, self.wearers.clone());
        self.reload();
        (self.version != version).then_some(before)
    }

    fn report(&mut self, why: String) {
        eprintln!("pns-station: wearer settings not loaded: {why}");
        self.problem = Some(why);
    }

    /// Sets one wearer's settings and saves the file (atomically). A file that could not be
    /// read is first renamed `*.broken-UNIXTIME`, so nothing it held is lost.
    pub fn set(&mut self, c: WearerConfig) -> std::io::Result<()> {
        // What another program or a hand wrote since the last look is taken in first (or,
        // when it does not parse, moved aside below), not overwritten.
        self.reload_if_changed();
        if self.problem.is_some() && !self.path.exists() {
            self.problem = None;
        }
        self.wearers.insert(c.id, c);
        self.version += 1;
        if self.problem.is_some() && self.path.exists() {
            let now = std::time::SystemTime::now()
                .duration_since(std::time::SystemTime::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs());
            let mut aside = self.path.clone().into_os_string();
            aside.push(format!(".broken-{now}"));
            let mut aside = PathBuf::from(aside);
            let mut n = 1;
            while aside.exists() {
                n += 1;
                let mut next = self.path.clone().into_os_string();
                next.push(format!(".broken-{now}-{n}"));
                aside = next.into();
            }
            std::fs::rename(&self.path, &aside)?;
            self.problem = None;
        }
        self.save_seen()
    }

    fn save(&self) -> std::io::Result<()> {
        let out = SettingsOut {
            version: VERSION,
            wearers: self.wearers.values().collect(),
        };
        let text = ron::ser::to_string_pretty(&out, ron::ser::PrettyConfig::default())
            .map_err(std::io::Error::other)?;
        if let Some(dir) = self.path.parent() {
            crate::files::private_dir_all(dir)?;
        }
        crate::record::write_atomically(&self.path, text.as_bytes())
    }

    /// Saves, and remembers the file as this program wrote it.
    fn save_seen(&mut self) -> std::io::Result<()> {
        self.save()?;
        self.seen = modified(&self.path);
        Ok(())
    }
}

fn modified(path: &Path) -> Option<std::time::SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_file_cut_short_says_so() {
        let path = std::path::Path::new("w.ron");
        let cut = "(\n version: 1,\n wearers: [\n (id: 1, name: \"Kim\"\n";
        let e = super::parse_settings(cut, path).expect_err("cut short");
        assert!(e.contains("ends before it is complete"), "{e}");
        let bad = "(\n version: 1,\n wearers: [ 7 ],\n)\n";
        let e = super::parse_settings(bad, path).expect_err("bad");
        assert!(!e.contains("ends before"), "{e}");
    }
}
