//! The real site: its beacons on a map, the floor plan, walls, rooms and zones, the radio
//! survey, the time zone — as the site editor writes it and the station reads it
//! (`site.ron`). The simulator's scenarios use these types for their sites; nothing here
//! knows of the simulator.
//!
//! [`station_of`] turns a site and its wearers' settings into the station's model.

use serde::{Deserialize, Serialize};

use crate::model::{BeaconConfig, Station, WearerConfig, survey};

/// The site: beacons on a map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Site {
    /// Map rotation: degrees clockwise from magnetic north to the map's up.
    #[serde(default)]
    pub rotation_deg: f64,
    /// A floor plan image in `assets/`, and its scale.
    #[serde(default)]
    pub floor_plan: Option<FloorPlan>,
    /// The beacons.
    pub beacons: Vec<Beacon>,
    /// The site's walls, for the drift correction (a person does not walk through them).
    #[serde(default)]
    pub walls: Option<survey::WallsSpec>,
    /// Walls drawn as polylines, (east, north) m: joined with `walls` for the drift
    /// correction.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wall_lines: Vec<Vec<(f64, f64)>>,
    /// The site's rooms and zones: where each wearer is, in words.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rooms: Vec<crate::algo::rooms::Room>,
    /// The site's radio from a survey (`pns-station radio-fit`): the drift correction's model
    /// of it, with each beacon's own offset. (Not the simulator's radio: that is `radio`.)
    #[serde(default)]
    pub survey: Option<survey::RadioSurvey>,
    /// The site's radio survey as a file of its own (`radio-fit`'s output), relative to the
    /// site file: read when the site is, in place of `survey` (a survey of the site made on
    /// the spot replaces one shipped with it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub survey_file: Option<String>,
    /// Believe only frames encrypted on their last hop (receive option 0x20): a guard
    /// against forged messages, for a network with encryption on (`EE` = 1).
    #[serde(default)]
    pub require_encrypted: bool,
    /// The site's time zone, an IANA name (`timezone: "Asia/Seoul"`): every time shown, typed
    /// and reported is on its clock. None: the system's zone.
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        serialize_with = "plain_string",
        deserialize_with = "some_string"
    )]
    pub timezone: Option<String>,
    /// Who may acknowledge an alert from a viewer through the broker (`docs/mqtt.md`): the
    /// names viewers acknowledge as. With none, an acknowledgement from a viewer is refused
    /// (the station's own screen acknowledges as ever).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub caregivers: Vec<String>,
    /// A fall alert nobody has acknowledged is raised again this often, minutes (0: once).
    #[serde(
        default = "fall_remind_min",
        skip_serializing_if = "is_fall_remind_min"
    )]
    pub fall_remind_min: u32,
    /// A fall alert nobody has acknowledged is escalated after this long, minutes (0: never).
    #[serde(
        default = "fall_escalate_min",
        skip_serializing_if = "is_fall_escalate_min"
    )]
    pub fall_escalate_min: u32,
    /// The thresholds for a resident's changes from their own normal: the learning phase,
    /// the window and the departures that are a change (`docs/alerts.md`; `None`: the
    /// defaults, [`crate::history::norms::Norms::default`]). Written
    /// `norms: Some((learn_days: 21))`; a field left out keeps its default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub norms: Option<crate::history::norms::Norms>,
}

fn fall_remind_min() -> u32 {
    crate::model::alerts::StationRules::default().fall_remind_min
}
fn fall_escalate_min() -> u32 {
    crate::model::alerts::StationRules::default().fall_escalate_min
}
#[allow(clippy::trivially_copy_pass_by_ref)] // the signature serde's `skip_serializing_if` calls
fn is_fall_remind_min(v: &u32) -> bool {
    *v == fall_remind_min()
}
#[allow(clippy::trivially_copy_pass_by_ref)] // the signature serde's `skip_serializing_if` calls
fn is_fall_escalate_min(v: &u32) -> bool {
    *v == fall_escalate_min()
}

/// An optional text written as the text itself (`timezone: "UTC"`, not `Some("UTC")`).
#[allow(clippy::ref_option)] // the signature serde's `serialize_with` calls
fn plain_string<S: serde::Serializer>(v: &Option<String>, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(v.as_deref().unwrap_or_default())
}

fn some_string<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<String>, D::Error> {
    String::deserialize(d).map(Some)
}

/// A floor-plan image placed on the map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorPlan {
    /// Image path, relative to `assets/`.
    pub image: String,
    /// Metres per image pixel.
    pub m_per_px: f64,
    /// Map position of the image's bottom-left corner, (east, north) m.
    #[serde(default)]
    pub origin: (f64, f64),
}

/// A fixed beacon.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Beacon {
    /// PNS node id.
    pub id: u16,
    /// Name shown on the map.
    pub name: String,
    /// 64-bit XBee address.
    pub address: u64,
    /// Position, m east on the map.
    pub east_m: f64,
    /// Position, m north on the map.
    pub north_m: f64,
    /// Mounting height above the floor, m (unknown: the unit's own height).
    #[serde(default)]
    pub height_m: Option<f64>,
    /// Mains powered (else on battery).
    #[serde(default = "yes")]
    pub mains: bool,
    /// Battery voltage, mV.
    #[serde(default = "default_beacon_mv")]
    pub battery_mv: u16,
    /// Switched off from this time on, s (to test "beacon silent").
    #[serde(default)]
    pub off_from_s: Option<f64>,
    /// Switched on again at this time, s (`None`: off for good).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub off_until_s: Option<f64>,
}

impl Beacon {
    /// Whether the simulation has it switched off at `t_s`.
    #[must_use]
    pub fn off_at(&self, t_s: f64) -> bool {
        self.off_from_s.is_some_and(|off| t_s >= off) && self.off_until_s.is_none_or(|on| t_s < on)
    }
}

fn yes() -> bool {
    true
}
fn default_beacon_mv() -> u16 {
    3300
}

/// The station as configured for `site`, named `name`, with these wearers; `notes` are what
/// could not be used when the site was read (said in the status line).
#[must_use]
pub fn station_of(
    site: &Site,
    name: &str,
    wearers: Vec<WearerConfig>,
    notes: &[String],
) -> Station {
    let beacons = site
        .beacons
        .iter()
        .map(|b| BeaconConfig {
            id: b.id,
            name: b.name.clone(),
            address: b.address,
            east_m: b.east_m,
            north_m: b.north_m,
        })
        .collect();
    let mut station = Station::new(beacons, wearers, site.rotation_deg);
    station.require_encrypted = site.require_encrypted;
    station.caregivers.clone_from(&site.caregivers);
    station.alerts.rules.fall_remind_min = site.fall_remind_min;
    station.alerts.rules.fall_escalate_min = site.fall_escalate_min;
    station.norms = site.norms;
    name.clone_into(&mut station.site_name);
    let (zone, problem) = crate::days::Zone::of_site(site.timezone.as_deref());
    station.set_zone(zone);
    station.site_problems.extend(problem);
    station.site_problems.extend(notes.iter().cloned());
    station.floor_plan = site.floor_plan.as_ref().map(|f| crate::model::FloorPlan {
        image: f.image.clone(),
        m_per_px: f.m_per_px,
        origin: f.origin,
    });
    // The building's outline for the drift correction.
    station.site_bounds = floor_plan_bounds(site);
    let heights = site
        .beacons
        .iter()
        .filter_map(|b| Some((b.id, b.height_m?)))
        .collect();
    station.set_survey(site.survey.clone(), &heights);
    // A room that cannot be used is named; the others are kept.
    let mut rooms = Vec::new();
    for r in &site.rooms {
        match r.problem() {
            Some(p) => station.site_problems.push(format!("{p} (left out)")),
            None => rooms.push(r.clone()),
        }
    }
    station.rooms = std::sync::Arc::new(rooms);
    if let Some(spec) = &site.walls {
        match survey::Walls::load(spec) {
            Ok(w) => station.walls = Some(std::sync::Arc::new(w)),
            Err(e) => {
                let problem = format!("{e} (the drift correction goes on without walls)");
                eprintln!("pns-station: {problem}");
                station.site_problems.push(problem);
            }
        }
    }
    if !site.wall_lines.is_empty() {
        station.walls = survey::Walls::with_lines(station.walls.as_deref(), &site.wall_lines)
            .map(std::sync::Arc::new);
    }
    station
}

/// The building's outline: the floor plan's extent (min east, min north, max east, max
/// north, m), when its image can be found (only its header is read).
#[must_use]
pub fn floor_plan_bounds(site: &Site) -> Option<[f64; 4]> {
    site.floor_plan.as_ref().and_then(|f| {
        let (w, h) = image::image_dimensions(find_asset(&f.image)?).ok()?;
        Some([
            f.origin.0,
            f.origin.1,
            f.origin.0 + f64::from(w) * f.m_per_px,
            f.origin.1 + f64::from(h) * f.m_per_px,
        ])
    })
}

/// An asset (a floor-plan image, walls, a survey): the path as given, else the shipped file
/// of that name ([`crate::assets::find`]).
#[must_use]
pub fn find_asset(image: &str) -> Option<std::path::PathBuf> {
    let given = std::path::PathBuf::from(image);
    if given.is_file() {
        return Some(given);
    }
    crate::assets::find(image)
}

/// The MAC-48 inside an EUI-64 made from one (`FF FE` in its middle), else the EUI-64
/// itself, as hex: the name a survey gives a beacon.
#[must_use]
pub fn mac_of_address(address: u64) -> String {
    if (address >> 24) & 0xFFFF == 0xFFFE {
        format!("{:012x}", ((address >> 40) << 24) | (address & 0xFF_FFFF))
    } else {
        format!("{address:016x}")
    }
}
