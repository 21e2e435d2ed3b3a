//! The site editor: a mode of the window in which the site file (floor plan, beacons, walls,
//! rooms and zones, wearers) is built on the map, with undo and redo, and saved validated and
//! atomically ([`SiteDoc`]). The live session goes on underneath; a saved site is taken up
//! by the next Connect. Its bar is [`super::editor_bar`], its lists
//! [`super::editor_lists`], its map [`super::editor_map`].

use std::collections::BTreeMap;

use crate::algo::rooms::RoomKind;
use crate::config::site_doc::SiteDoc;
use crate::model::Station;

/// What a click on the editor's map does.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tool {
    /// Click a beacon to select it, then click where it goes (or drag it).
    Move,
    /// Click to place a beacon.
    Beacon,
    /// Click the corners of a wall, then *Finish wall*.
    Wall,
    /// Click the corners of a room, then name it and *Finish room*.
    Room,
    /// Click two points a known distance apart, then type the distance.
    Scale,
    /// Click the point that is to be the site's (0, 0).
    Origin,
    /// Carry a unit to a point and click where you stand: its readings are taken there.
    Survey,
}

impl Tool {
    /// Every tool, in the order shown.
    pub const ALL: [Self; 7] = [
        Self::Move,
        Self::Beacon,
        Self::Wall,
        Self::Room,
        Self::Scale,
        Self::Origin,
        Self::Survey,
    ];

    /// Its button's label.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::Move => "Move",
            Self::Beacon => "Place beacon",
            Self::Wall => "Draw wall",
            Self::Room => "Draw room",
            Self::Scale => "Scale",
            Self::Origin => "Origin",
            Self::Survey => "Survey",
        }
    }

    /// What to do with it, in a line.
    #[must_use]
    pub fn hint(self) -> &'static str {
        match self {
            Self::Move => "Click a beacon, then click where it goes (or drag it).",
            Self::Beacon => "Click where a beacon is.",
            Self::Wall => "Click the wall's corners, then Finish wall.",
            Self::Room => "Click the room's corners, name it, then Finish room.",
            Self::Scale => "Click two points a known distance apart, then type the distance.",
            Self::Origin => "Click the point that is to be (0, 0).",
            Self::Survey => {
                "Choose the unit you carry, stand still and click where you stand; its readings \
                 are taken until the next point or Stop point."
            }
        }
    }
}

/// The site editor's state.
pub struct Editor {
    /// The site being edited.
    pub doc: SiteDoc,
    /// What a click does.
    pub tool: Tool,
    /// The points clicked for the wall, room or scale being drawn, (east, north) m.
    pub drawing: Vec<(f64, f64)>,
    /// The beacon selected with *Move*.
    pub selected: Option<u16>,
    /// A beacon the station hears that the site lacks, to be placed by the next click:
    /// its node id and address.
    pub placing: Option<(u16, Option<u64>)>,
    /// What the last action said, and whether it was a refusal.
    pub message: (String, bool),
    /// Fields being typed.
    pub fields: Fields,
    /// The map's last transform (tests click through it).
    pub transform: Option<egui_plot::PlotTransform>,
    /// Fit the map to the site on the next frame.
    pub fit: bool,
    /// The floor plan's texture, by image path (or why it could not be loaded).
    pub(super) texture: Option<(String, Result<egui::TextureHandle, String>)>,
    /// A beacon being dragged, and where to.
    pub(super) dragging: Option<(u16, (f64, f64))>,
    /// *Close editor* was pressed once with changes not saved.
    pub closing: bool,
    /// The radio survey being taken.
    pub survey: crate::config::site_doc::survey::Survey,
    /// The survey's unit (a wearer's node id), and a point clicked for it, not yet started.
    pub survey_unit: Option<u16>,
    /// A point clicked with *Survey*, to be started where the station is at hand.
    pub survey_click: Option<(f64, f64)>,
    /// The last fit of the survey.
    pub survey_fit: Option<crate::model::survey::RadioSurvey>,
    /// The occupancy grid's walls as an image, by the grid they show: the texture, its
    /// lower-left corner and its size, m (`None`: the grid could not be read).
    pub walls_texture: Option<(crate::model::survey::WallsSpec, Option<GridImage>)>,
    /// The floor not yet surveyed, by what it was worked out from, and drawn as an image.
    pub coverage: Option<super::editor_coverage::Shown>,
}

/// An occupancy grid drawn as an image.
pub struct GridImage {
    /// The texture.
    pub texture: egui::TextureHandle,
    /// Its lower-left corner, m.
    pub origin: (f64, f64),
    /// Its size, m.
    pub size_m: (f64, f64),
}

/// The editor's text fields.
#[derive(Default)]
pub struct Fields {
    /// The site's name.
    pub name: String,
    /// The site's time zone.
    pub timezone: String,
    /// The floor plan's image.
    pub plan: String,
    /// Metres per pixel.
    pub m_per_px: String,
    /// Rotation to north, degrees.
    pub rotation: String,
    /// The distance between the two scale points, m.
    pub distance: String,
    /// An occupancy grid for the walls, and the value of its walkable cells.
    pub grid: String,
    /// The walkable cells' value in the grid (0 or 1).
    pub grid_walkable: u8,
    /// The room being drawn: name and kind.
    pub room_name: String,
    /// The room being drawn: kind.
    pub room_kind: RoomKind,
    /// A point typed for the tool: "east, north".
    pub at: String,
    /// A new wearer: name and address.
    pub wearer_name: String,
    /// A new wearer's address.
    pub wearer_address: String,
    /// Names, addresses and strides as typed, by node id.
    pub beacon_names: BTreeMap<u16, String>,
    /// Beacon addresses as typed.
    pub beacon_addresses: BTreeMap<u16, String>,
    /// Wearer names as typed.
    pub wearer_names: BTreeMap<u16, String>,
    /// Wearer strides as typed, m.
    pub wearer_strides: BTreeMap<u16, String>,
    /// Room names as typed, by place in the list.
    pub room_names: BTreeMap<usize, String>,
    /// Beacon heights as typed, m (empty: not known).
    pub beacon_heights: BTreeMap<u16, String>,
    /// The radio survey's file, relative to the site file.
    pub survey: String,
    /// A survey's readings to import, CSV.
    pub survey_csv: String,
    /// A new zone rule: its condition (0 entered, 1 left, 2 stayed over, 3 empty for).
    pub rule_when: usize,
    /// A new zone rule: minutes (stayed over, empty for).
    pub rule_min: String,
    /// A new zone rule: from and to, HH:MM (both empty: all day).
    pub rule_from: String,
    /// A new zone rule: to, HH:MM.
    pub rule_to: String,
    /// A new zone rule: the wearers' node ids (empty: everyone).
    pub rule_wearers: String,
}

impl Editor {
    /// The editor on a site file.
    #[must_use]
    pub fn new(doc: SiteDoc) -> Self {
        let mut e = Self {
            doc,
            tool: Tool::Move,
            drawing: Vec::new(),
            selected: None,
            placing: None,
            message: (String::new(), false),
            fields: Fields {
                room_name: String::new(),
                grid_walkable: 1,
                ..Fields::default()
            },
            transform: None,
            fit: true,
            texture: None,
            dragging: None,
            walls_texture: None,
            closing: false,
            survey: crate::config::site_doc::survey::Survey::default(),
            survey_unit: None,
            survey_click: None,
            survey_fit: None,
            coverage: None,
        };
        e.refill();
        if !e.doc.site().load_notes.is_empty() {
            e.message = (e.doc.site().load_notes.join("; "), true);
        }
        e
    }

    /// The fields anew from the site (after an undo, a redo, a change).
    pub fn refill(&mut self) {
        let s = self.doc.site();
        let f = &mut self.fields;
        if let Some(p) = &s.site.floor_plan {
            f.plan.clone_from(&p.image);
            f.m_per_px = format!("{}", p.m_per_px);
        }
        f.rotation = format!("{}", s.site.rotation_deg);
        f.name.clone_from(&s.name);
        f.timezone = s.site.timezone.clone().unwrap_or_default();
        f.survey = s.site.survey_file.clone().unwrap_or_default();
        if let Some(w) = &s.site.walls {
            f.grid.clone_from(&w.file);
            f.grid_walkable = w.walkable_cell;
        }
        f.beacon_heights = s
            .site
            .beacons
            .iter()
            .map(|b| {
                (
                    b.id,
                    b.height_m.map_or_else(String::new, |h| format!("{h}")),
                )
            })
            .collect();
        f.beacon_names = s
            .site
            .beacons
            .iter()
            .map(|b| (b.id, b.name.clone()))
            .collect();
        f.beacon_addresses = s
            .site
            .beacons
            .iter()
            .map(|b| (b.id, format!("{:016X}", b.address)))
            .collect();
        f.wearer_names = s.wearers.iter().map(|w| (w.id, w.name.clone())).collect();
        f.wearer_strides = s
            .wearers
            .iter()
            .map(|w| (w.id, format!("{:.2}", w.stride_m)))
            .collect();
        f.room_names = s
            .site
            .rooms
            .iter()
            .enumerate()
            .map(|(i, r)| (i, r.name.clone()))
            .collect();
    }

    /// Says how an action went: a refusal in red, else what was done.
    pub fn said(&mut self, r: Result<String, String>) {
        self.closing = false;
        self.message = match r {
            Ok(m) => (m, false),
            Err(m) => (m, true),
        };
        self.refill();
    }

    /// Switches tool (what was being drawn is dropped).
    pub fn use_tool(&mut self, t: Tool) {
        if self.tool != t {
            self.drawing.clear();
            self.placing = None;
        }
        self.tool = t;
        self.message = (t.hint().to_owned(), false);
    }

    /// A click (or a typed point) on the map at `p`, (east, north) m.
    pub fn click(&mut self, p: (f64, f64)) {
        let r = match self.tool {
            Tool::Move => {
                if let Some(id) = self.beacon_near(p, 1.0) {
                    self.selected = Some(id);
                    Ok(format!("Beacon {id} selected: click where it goes."))
                } else if let Some(id) = self.selected.take() {
                    // Moved once: a later click on the map selects again first.
                    self.doc
                        .move_beacon(id, p)
                        .map(|()| format!("Beacon {id} moved to {:.2}, {:.2}.", p.0, p.1))
                } else {
                    return;
                }
            }
            Tool::Beacon => {
                let (id, address) = self
                    .placing
                    .take()
                    .map_or((None, None), |(i, a)| (Some(i), a));
                self.doc
                    .add_beacon(p, address, id)
                    .map(|id| format!("Beacon {id} placed at {:.2}, {:.2}.", p.0, p.1))
            }
            Tool::Wall | Tool::Room => {
                self.drawing.push(p);
                Ok(format!("{} corner(s).", self.drawing.len()))
            }
            Tool::Scale => {
                if self.drawing.len() == 2 {
                    self.drawing.clear();
                }
                self.drawing.push(p);
                Ok(if self.drawing.len() == 2 {
                    "Now type the distance between the two points, and Set scale.".into()
                } else {
                    "Now click the second point.".into()
                })
            }
            Tool::Origin => self.doc.set_origin_at(p).map(|()| {
                self.survey_moved();
                "That point is now (0, 0).".to_owned()
            }),
            Tool::Survey => {
                self.survey_click = Some(p);
                return;
            }
        };
        self.said(r);
    }

    /// The beacon nearest `p` within `within_m`.
    #[must_use]
    pub fn beacon_near(&self, p: (f64, f64), within_m: f64) -> Option<u16> {
        self.doc
            .site()
            .site
            .beacons
            .iter()
            .map(|b| (b.id, (b.east_m - p.0).hypot(b.north_m - p.1)))
            .filter(|(_, d)| *d <= within_m)
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(id, _)| id)
    }

    /// Finishes the wall or room being drawn.
    pub fn finish(&mut self) {
        let points = std::mem::take(&mut self.drawing);
        let r = match self.tool {
            Tool::Wall => self
                .doc
                .add_wall(points.clone())
                .map(|()| "Wall added.".to_owned()),
            Tool::Room => {
                let name = self.fields.room_name.trim().to_owned();
                let kind = self.fields.room_kind;
                self.doc
                    .add_room(&name, kind, points.clone())
                    .map(|()| format!("Room {name:?} added."))
            }
            _ => return,
        };
        if r.is_err() {
            // Keep the corners, so one more can be added.
            self.drawing = points;
        } else if self.tool == Tool::Room {
            self.fields.room_name.clear();
        }
        self.said(r);
    }

    /// Sets the scale from the two points clicked and the distance typed.
    pub fn set_scale(&mut self) {
        let r = match (self.drawing.as_slice(), parse_number(&self.fields.distance)) {
            (&[a, b], Ok(d)) => self
                .doc
                .scale_by_points(a, b, d)
                .map(|()| format!("Scale set: those points are {d} m apart.")),
            (&[_, _], Err(e)) => Err(format!("distance: {e}")),
            _ => Err("click two points first".into()),
        };
        if r.is_ok() {
            self.drawing.clear();
            self.fit = true;
            self.survey_moved();
        }
        self.said(r);
    }

    /// The map moved under the survey: its points are no longer where they were taken.
    pub(super) fn survey_moved(&mut self) {
        self.survey = crate::config::site_doc::survey::Survey::default();
        self.survey_fit = None;
    }

    /// Undoes the last change.
    pub fn undo(&mut self) {
        let done = self.doc.undo();
        self.said(Ok(if done { "Undone." } else { "Nothing to undo." }.into()));
    }

    /// Makes the last undone change again.
    pub fn redo(&mut self) {
        let done = self.doc.redo();
        self.said(Ok(if done { "Redone." } else { "Nothing to redo." }.into()));
    }

    /// Saves the site.
    pub fn save(&mut self) {
        let path = self.doc.path.display().to_string();
        let r = self.doc.save().map(|()| format!("Saved to {path}."));
        self.said(r);
    }
}

/// A number typed in a field.
pub fn parse_number(text: &str) -> Result<f64, String> {
    text.trim()
        .replace(',', ".")
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| format!("{:?} is not a number", text.trim()))
}

/// "east, north" typed in a field.
pub fn parse_point(text: &str) -> Result<(f64, f64), String> {
    let parts: Vec<&str> = text
        .split([',', ';', ' '])
        .filter(|s| !s.is_empty())
        .collect();
    match parts.as_slice() {
        [e, n] => Ok((parse_number(e)?, parse_number(n)?)),
        _ => Err(format!(
            "{:?}: type east, north in metres (3.5, 7)",
            text.trim()
        )),
    }
}

/// The editor's lists: the floor plan, beacons (and those heard but not placed), walls, rooms
/// and wearers, each editable.
pub fn lists_ui(ui: &mut egui::Ui, e: &mut Editor, heard: Option<&Station>) {
    egui::ScrollArea::vertical().show(ui, |ui| {
        // The survey first while one is being taken: it is what the installer looks at.
        let surveying = e.tool == Tool::Survey;
        if surveying {
            super::editor_survey::survey_ui(ui, e, heard);
        }
        super::editor_lists::plan_ui(ui, e);
        super::editor_lists::beacons_ui(ui, e, heard);
        super::editor_lists::walls_rooms_ui(ui, e);
        super::editor_lists::wearers_ui(ui, e);
        if !surveying {
            super::editor_survey::survey_ui(ui, e, heard);
        }
    });
}
