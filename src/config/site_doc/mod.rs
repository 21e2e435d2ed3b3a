//! A site being edited ([`SiteDoc`]): the site file (the scenario format: the site's floor
//! plan, beacons, walls, rooms and zones, and its wearers), every change checked as it is
//! made, undo and redo, and a save that is validated, versioned and atomic, so that opening
//! the file again gives the very same site.

use std::path::{Path, PathBuf};

pub mod coverage;
mod items;
pub mod survey;

use crate::algo::rooms::Room;
use crate::sim::scenario::{Scenario, VERSION};
use crate::site::{Beacon, FloorPlan, Site};

/// Changes kept for undo.
const UNDO_DEPTH: usize = 200;

/// The file a survey taken in the editor is saved in, beside the site file.
pub const SURVEY_FILE: &str = "survey.ron";

/// Whether a survey file's name is one the editor writes ([`SURVEY_FILE`], or
/// `survey-CRC32.ron` for a survey that replaced another).
fn is_editors_survey(name: &str) -> bool {
    name == SURVEY_FILE
        || name
            .strip_prefix("survey-")
            .and_then(|r| r.strip_suffix(".ron"))
            .is_some_and(|h| h.len() == 8 && h.bytes().all(|b| b.is_ascii_hexdigit()))
}

/// The first node id given to a beacon placed in the editor (wearers count from 1).
pub const FIRST_BEACON_ID: u16 = 101;

/// A site file being edited.
#[derive(Clone, Debug)]
pub struct SiteDoc {
    /// Where it is saved.
    pub path: PathBuf,
    /// The site as it stands.
    site: Scenario,
    /// As it was before each change, the latest last.
    undo: Vec<Scenario>,
    /// Changes undone, the latest undone last.
    redo: Vec<Scenario>,
    /// As last saved or opened.
    saved: Scenario,
}

/// A new site: nothing on it yet.
#[must_use]
pub fn empty_site(name: &str) -> Scenario {
    Scenario {
        version: VERSION,
        name: name.to_owned(),
        duration_s: 86_400.0,
        seed: 0,
        start_unix_s: 1_772_409_600,
        rate_hz: 50.0,
        api_mode: 2,
        node: crate::sim::node::NodeSpec::default(),
        site: Site {
            rotation_deg: 0.0,
            floor_plan: None,
            beacons: Vec::new(),
            walls: None,
            wall_lines: Vec::new(),
            rooms: Vec::new(),
            survey: None,
            survey_file: None,
            require_encrypted: false,
            caregivers: Vec::new(),
            fall_remind_min: 2,
            fall_escalate_min: 5,
            norms: None,
            timezone: None,
        },
        radio: crate::sim::scenario::Radio::default(),
        wearers: Vec::new(),
        days: None,
        load_notes: Vec::new(),
    }
}

impl SiteDoc {
    /// The site file at `path`, or a new empty site there when there is none. An error
    /// (naming the file, line and problem) when the file is there but unusable: it is left
    /// as it is.
    pub fn open(path: &Path) -> Result<Self, String> {
        let site = if path.exists() {
            Scenario::load(path).map_err(|e| e.to_string())?
        } else {
            empty_site("site")
        };
        Ok(Self::of(path, site))
    }

    /// A site to edit, to be saved at `path`.
    #[must_use]
    pub fn of(path: &Path, site: Scenario) -> Self {
        Self {
            path: path.to_owned(),
            saved: site.clone(),
            site,
            undo: Vec::new(),
            redo: Vec::new(),
        }
    }

    /// The site as it stands.
    #[must_use]
    pub fn site(&self) -> &Scenario {
        &self.site
    }

    /// Whether there are changes not saved.
    #[must_use]
    pub fn dirty(&self) -> bool {
        self.site != self.saved
    }

    /// Whether a change can be undone, or redone.
    #[must_use]
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Whether an undone change can be made again.
    #[must_use]
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }

    /// Makes a change: `f` on a copy of the site; kept (and undoable) only when it says yes.
    pub fn edit(
        &mut self,
        f: impl FnOnce(&mut Scenario) -> Result<(), String>,
    ) -> Result<(), String> {
        let mut next = self.site.clone();
        f(&mut next)?;
        if next == self.site {
            return Ok(());
        }
        self.undo.push(std::mem::replace(&mut self.site, next));
        if self.undo.len() > UNDO_DEPTH {
            self.undo.remove(0);
        }
        self.redo.clear();
        Ok(())
    }

    /// Undoes the last change; false when there is none.
    pub fn undo(&mut self) -> bool {
        let Some(before) = self.undo.pop() else {
            return false;
        };
        self.redo.push(std::mem::replace(&mut self.site, before));
        true
    }

    /// Makes the last undone change again; false when there is none.
    pub fn redo(&mut self) -> bool {
        let Some(after) = self.redo.pop() else {
            return false;
        };
        self.undo.push(std::mem::replace(&mut self.site, after));
        true
    }

    /// Why the site cannot be saved, if it cannot: the site file's own rules, and rooms the
    /// station could not use.
    #[must_use]
    pub fn problem(&self) -> Option<String> {
        let s = &self.site;
        if let Some(p) = s.site.rooms.iter().find_map(Room::problem) {
            return Some(p);
        }
        if let Some(f) = &s.site.floor_plan
            && !(f.m_per_px.is_finite() && f.m_per_px > 0.0)
        {
            return Some("the floor plan has no scale".into());
        }
        let mut ids = std::collections::HashSet::new();
        if let Some(w) = s
            .wearers
            .iter()
            .find(|w| !ids.insert(w.name.trim().to_lowercase()))
        {
            return Some(format!("two wearers are named {:?}", w.name));
        }
        s.validate().err()
    }

    /// Saves the site, validated, versioned and atomically (a crash leaves the old file or
    /// the new one, never half of one); refused with the reason when it is not valid.
    pub fn save(&mut self) -> Result<(), String> {
        if let Some(p) = self.problem() {
            return Err(format!("not saved: {p}"));
        }
        self.site.version = VERSION;
        // The survey first, under a name of its own when the file named holds another one:
        // a crash before the site's rename leaves the old site with its old survey, after
        // it the new site with the new one, never a new site with an old survey.
        let replaced = self.write_survey()?;
        // A survey of its own file is named, not copied in.
        let mut written = self.site.clone();
        if let Some((_, new)) = &replaced {
            written.site.survey_file = Some(new.clone());
        }
        if written.site.survey_file.is_some() {
            written.site.survey = None;
        }
        let text = ron::ser::to_string_pretty(&written, ron::ser::PrettyConfig::default())
            .map_err(|e| format!("not saved: {e}"))?;
        let head = "// The site of a pns-station: its floor plan, beacons, walls, rooms and \
                    wearers, as the site editor saved it.\n";
        if let Some(dir) = self.path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir)
                .map_err(|e| format!("not saved: cannot make {}: {e}", dir.display()))?;
        }
        crate::record::write_atomically(&self.path, format!("{head}{text}\n").as_bytes())
            .map_err(|e| format!("not saved: cannot write {}: {e}", self.path.display()))?;
        let dir = self.path.parent().unwrap_or(Path::new("."));
        crate::files::sync_dir(dir);
        // The survey the old site named goes once nothing names it (only one the editor
        // wrote: a survey of the user's own is left as it is).
        if let Some((old, new)) = replaced {
            if is_editors_survey(&old) {
                let _ = std::fs::remove_file(dir.join(old));
            }
            self.site.site.survey_file = Some(new);
        }
        self.saved = self.site.clone();
        Ok(())
    }

    /// Names the site (files and topics are named after it).
    pub fn set_name(&mut self, name: &str) -> Result<(), String> {
        if name.trim().is_empty() {
            return Err("a site needs a name".into());
        }
        self.edit(|s| {
            name.trim().clone_into(&mut s.name);
            Ok(())
        })
    }

    /// Sets the site's time zone, an IANA name ("Europe/London"; empty: the system's).
    pub fn set_timezone(&mut self, zone: &str) -> Result<(), String> {
        let zone = zone.trim();
        if !zone.is_empty() {
            crate::days::Zone::named(zone)?;
        }
        self.edit(|s| {
            s.site.timezone = (!zone.is_empty()).then(|| zone.to_owned());
            Ok(())
        })
    }

    /// Writes the site's survey to the file it names, when that file does not hold it
    /// already (a survey taken in the editor; a shipped one is left as it is). When that
    /// file holds another survey, the new one goes to a file of its own,
    /// `survey-CRC32.ron`: returns (the old name, the new name).
    fn write_survey(&self) -> Result<Option<(String, String)>, String> {
        let (Some(file), Some(survey)) = (&self.site.site.survey_file, &self.site.site.survey)
        else {
            return Ok(None);
        };
        let dir = self.path.parent().unwrap_or(Path::new("."));
        let at = dir.join(file);
        if crate::model::survey::RadioSurvey::load(&at).ok().as_ref() == Some(survey) {
            return Ok(None);
        }
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("not saved: cannot make {}: {e}", dir.display()))?;
        let text = survey.to_ron();
        let (name, replaced) = if at.exists() {
            let mut crc = flate2::Crc::new();
            crc.update(text.as_bytes());
            let new = format!("survey-{:08x}.ron", crc.sum());
            (new.clone(), Some((file.clone(), new)))
        } else {
            (file.clone(), None)
        };
        let to = dir.join(&name);
        crate::record::write_atomically(&to, text.as_bytes())
            .map_err(|e| format!("not saved: cannot write {}: {e}", to.display()))?;
        crate::files::sync_dir(dir);
        Ok(replaced)
    }

    // ---- the floor plan

    /// Puts a floor-plan image on the site (its scale kept, or 0.05 m a pixel for a first).
    pub fn set_floor_plan(&mut self, image: &str) -> Result<(), String> {
        if image.trim().is_empty() {
            return Err("no image named".into());
        }
        self.edit(|s| {
            let (m_per_px, origin) = s
                .site
                .floor_plan
                .as_ref()
                .map_or((0.05, (0.0, 0.0)), |f| (f.m_per_px, f.origin));
            s.site.floor_plan = Some(FloorPlan {
                image: image.trim().to_owned(),
                m_per_px,
                origin,
            });
            Ok(())
        })
    }

    /// Sets the scale so that the two map points `a` and `b` (as the plan is drawn now) are
    /// `metres` apart; the plan's lower-left corner stays where it is, and so does everything
    /// on it relative to the plan.
    pub fn scale_by_points(
        &mut self,
        a: (f64, f64),
        b: (f64, f64),
        metres: f64,
    ) -> Result<(), String> {
        let now = (b.0 - a.0).hypot(b.1 - a.1);
        if !(metres.is_finite() && metres > 0.0) {
            return Err(format!("a distance of {metres} m: give one above zero"));
        }
        if now < 1e-6 {
            return Err("the two points are the same: click two points apart".into());
        }
        self.rescale(metres / now)
    }

    /// Sets the plan's metres per pixel.
    pub fn set_m_per_px(&mut self, m_per_px: f64) -> Result<(), String> {
        if !(m_per_px.is_finite() && m_per_px > 0.0) {
            return Err(format!(
                "a scale of {m_per_px} m a pixel: give one above zero"
            ));
        }
        let now = self
            .site
            .site
            .floor_plan
            .as_ref()
            .map(|f| f.m_per_px)
            .ok_or("no floor plan")?;
        self.rescale(m_per_px / now)
    }

    /// Why the map may not move under what is on it now, if it may not: an occupancy grid
    /// keeps coordinates of its own.
    fn fixed_by_grid(&self) -> Result<(), String> {
        match &self.site.site.walls {
            Some(w) => Err(format!(
                "the walls from {} have coordinates of their own: set the scale and origin \
                 before taking walls from a grid",
                w.file
            )),
            None => Ok(()),
        }
    }

    /// Scales the plan by `k` about its lower-left corner, with what is on it.
    fn rescale(&mut self, k: f64) -> Result<(), String> {
        if !(k.is_finite() && k > 0.0) {
            return Err("that scale is not a number".into());
        }
        self.fixed_by_grid()?;
        self.edit(|s| {
            let f = s
                .site
                .floor_plan
                .as_mut()
                .ok_or("load a floor plan first")?;
            let o = f.origin;
            f.m_per_px *= k;
            map_points(s, |(e, n)| (o.0 + (e - o.0) * k, o.1 + (n - o.1) * k));
            Ok(())
        })
    }

    /// Makes the map point `p` the site's origin (0, 0): the plan and everything on it move.
    pub fn set_origin_at(&mut self, p: (f64, f64)) -> Result<(), String> {
        if !(p.0.is_finite() && p.1.is_finite()) {
            return Err("that point is not a number".into());
        }
        self.fixed_by_grid()?;
        self.edit(|s| {
            if let Some(f) = s.site.floor_plan.as_mut() {
                f.origin = (f.origin.0 - p.0, f.origin.1 - p.1);
            }
            map_points(s, |(e, n)| (e - p.0, n - p.1));
            Ok(())
        })
    }

    /// Sets the map's rotation from north, degrees (the compass headings are turned by it).
    pub fn set_rotation(&mut self, deg: f64) -> Result<(), String> {
        if !(deg.is_finite() && (-360.0..=360.0).contains(&deg)) {
            return Err(format!("{deg}°: give −360 to 360"));
        }
        self.edit(|s| {
            s.site.rotation_deg = deg;
            Ok(())
        })
    }

    /// Takes the site's radio from a survey file (`radio-fit`'s output, or the editor's
    /// survey), named relative to the site file; it is read now, so one that cannot be used
    /// is refused with the reason.
    pub fn set_survey_file(&mut self, file: &str) -> Result<(), String> {
        let dir = self.path.parent().unwrap_or(Path::new("."));
        let survey = crate::model::survey::RadioSurvey::load(&dir.join(file.trim()))?;
        self.edit(|s| {
            s.site.survey_file = Some(file.trim().to_owned());
            s.site.survey = Some(survey);
            Ok(())
        })
    }

    /// Takes a fitted survey as the site's, named `survey.ron` beside the site file: written
    /// there when the site is saved (so an undo takes it back like any other change).
    pub fn use_survey(&mut self, survey: &crate::model::survey::RadioSurvey) -> Result<(), String> {
        survey.check()?;
        self.edit(|s| {
            s.site.survey = Some(survey.clone());
            s.site.survey_file = Some(SURVEY_FILE.to_owned());
            Ok(())
        })
    }

    /// Sets a beacon's mounting height above the floor, m (`None`: not known).
    pub fn set_beacon_height(&mut self, id: u16, height_m: Option<f64>) -> Result<(), String> {
        if let Some(h) = height_m
            && !(h.is_finite() && (0.0..=20.0).contains(&h))
        {
            return Err(format!("a height of {h} m: give 0 to 20"));
        }
        self.edit(|s| {
            beacon_mut(s, id)?.height_m = height_m;
            Ok(())
        })
    }

    // ---- beacons

    /// Places a beacon at `p`: with this address (a beacon the station heard) or a new one.
    /// Returns its node id.
    pub fn add_beacon(
        &mut self,
        p: (f64, f64),
        address: Option<u64>,
        id: Option<u16>,
    ) -> Result<u16, String> {
        let s = &self.site;
        let used = |i: u16| {
            s.site.beacons.iter().any(|b| b.id == i) || s.wearers.iter().any(|w| w.id == i)
        };
        let id = match id {
            Some(i) if used(i) => return Err(format!("node id {i} is used already")),
            Some(i) => i,
            None => (FIRST_BEACON_ID..u16::MAX)
                .find(|&i| !used(i))
                .ok_or("no node id left")?,
        };
        let address = address.unwrap_or(0x0013_A200_0000_0000 | u64::from(id));
        if s.site.beacons.iter().any(|b| b.address == address) {
            return Err(format!(
                "a beacon with address {address:016X} is placed already"
            ));
        }
        self.edit(|s| {
            s.site.beacons.push(Beacon {
                id,
                name: format!("Beacon {id}"),
                address,
                east_m: p.0,
                north_m: p.1,
                height_m: None,
                mains: true,
                battery_mv: 3300,
                off_from_s: None,
                off_until_s: None,
            });
            Ok(())
        })?;
        Ok(id)
    }

    /// Moves a beacon.
    pub fn move_beacon(&mut self, id: u16, p: (f64, f64)) -> Result<(), String> {
        self.edit(|s| {
            let b = beacon_mut(s, id)?;
            (b.east_m, b.north_m) = p;
            Ok(())
        })
    }

    /// Renames a beacon.
    pub fn rename_beacon(&mut self, id: u16, name: &str) -> Result<(), String> {
        if name.trim().is_empty() {
            return Err("a beacon needs a name".into());
        }
        self.edit(|s| {
            name.trim().clone_into(&mut beacon_mut(s, id)?.name);
            Ok(())
        })
    }

    /// Sets a beacon's address (16 hex digits).
    pub fn set_beacon_address(&mut self, id: u16, hex: &str) -> Result<(), String> {
        let address = parse_address(hex)?;
        if self
            .site
            .site
            .beacons
            .iter()
            .any(|b| b.address == address && b.id != id)
        {
            return Err(format!("another beacon has address {address:016X}"));
        }
        self.edit(|s| {
            beacon_mut(s, id)?.address = address;
            Ok(())
        })
    }

    /// Deletes a beacon.
    pub fn delete_beacon(&mut self, id: u16) -> Result<(), String> {
        self.edit(|s| {
            let n = s.site.beacons.len();
            s.site.beacons.retain(|b| b.id != id);
            if s.site.beacons.len() == n {
                return Err(format!("no beacon {id}"));
            }
            Ok(())
        })
    }
}

/// A 64-bit address from hex ("0013A20040A10065", "0x…", spaces and colons allowed).
pub fn parse_address(hex: &str) -> Result<u64, String> {
    let digits: String = hex
        .trim()
        .trim_start_matches("0x")
        .trim_start_matches("0X")
        .chars()
        .filter(|c| !matches!(c, ' ' | ':' | '-'))
        .collect();
    if digits.is_empty() || digits.len() > 16 {
        return Err(format!("address {hex:?}: give up to 16 hex digits"));
    }
    u64::from_str_radix(&digits, 16).map_err(|_| format!("address {hex:?}: not hex digits"))
}

fn beacon_mut(s: &mut Scenario, id: u16) -> Result<&mut Beacon, String> {
    s.site
        .beacons
        .iter_mut()
        .find(|b| b.id == id)
        .ok_or_else(|| format!("no beacon {id}"))
}

/// Moves every point on the site (beacons, walls, rooms, wearers' starts) by `f`.
fn map_points(s: &mut Scenario, f: impl Fn((f64, f64)) -> (f64, f64)) {
    for b in &mut s.site.beacons {
        (b.east_m, b.north_m) = f((b.east_m, b.north_m));
    }
    for p in s.site.wall_lines.iter_mut().flatten() {
        *p = f(*p);
    }
    for p in s.site.rooms.iter_mut().flat_map(|r| r.polygon.iter_mut()) {
        *p = f(*p);
    }
    for w in &mut s.wearers {
        w.start = f(w.start);
    }
}
