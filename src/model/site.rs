//! The station's configuration of a site, from a scenario (the simulator's sites) — so that a
//! simulated log replays with the beacons and wearers it was made with.

use super::{BeaconConfig, Station, WearerConfig, survey};
use crate::algo::heading::{CompassMode, Compensation};
use crate::sim::scenario::Scenario;

/// The station as configured for a scenario's site and wearers.
#[must_use]
pub fn station_for(s: &Scenario) -> Station {
    let beacons = s
        .site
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
    let wearers = s
        .wearers
        .iter()
        .map(|w| {
            let c = w.config;
            WearerConfig {
                id: w.id,
                name: w.name.clone(),
                address: w.address,
                stride_m: f64::from(c.stride_mm) / 1000.0,
                threshold_g2: f64::from(c.threshold_mg2) / 1000.0,
                window: c.window,
                compass: if c.compass_mode == 1 && w.compasses.len() == 2 {
                    CompassMode::Dual
                } else {
                    CompassMode::Single
                },
                compensation: Compensation::PaperA(f64::from(c.comp_a_ddeg) / 10.0),
                cut_points: crate::algo::counts::CutPoints::default(),
                start: w.start,
                alerts: w.alerts,
            }
        })
        .collect();
    let mut station = Station::new(beacons, wearers, s.site.rotation_deg);
    station.require_encrypted = s.site.require_encrypted;
    station.site_name.clone_from(&s.name);
    let (zone, problem) = crate::days::Zone::of_site(s.site.timezone.as_deref());
    station.set_zone(zone);
    station.site_problems.extend(problem);
    station.site_problems.extend(s.load_notes.iter().cloned());
    station.floor_plan = s.site.floor_plan.as_ref().map(|f| super::FloorPlan {
        image: f.image.clone(),
        m_per_px: f.m_per_px,
        origin: f.origin,
    });
    // The building's outline for the drift correction.
    station.site_bounds = floor_plan_bounds(s);
    let heights = s
        .site
        .beacons
        .iter()
        .filter_map(|b| Some((b.id, b.height_m?)))
        .collect();
    station.set_survey(s.site.survey.clone(), &heights);
    // A room that cannot be used is named; the others are kept.
    let mut rooms = Vec::new();
    for r in &s.site.rooms {
        match r.problem() {
            Some(p) => station.site_problems.push(format!("{p} (left out)")),
            None => rooms.push(r.clone()),
        }
    }
    station.rooms = std::sync::Arc::new(rooms);
    if let Some(spec) = &s.site.walls {
        match survey::Walls::load(spec) {
            Ok(w) => station.walls = Some(std::sync::Arc::new(w)),
            Err(e) => {
                let problem = format!("{e} (the drift correction goes on without walls)");
                eprintln!("pns-station: {problem}");
                station.site_problems.push(problem);
            }
        }
    }
    if !s.site.wall_lines.is_empty() {
        station.walls = survey::Walls::with_lines(station.walls.as_deref(), &s.site.wall_lines)
            .map(std::sync::Arc::new);
    }
    station
}

/// The building's outline: the floor plan's extent (min east, min north, max east, max
/// north, m), when its image can be found (only its header is read).
#[must_use]
pub fn floor_plan_bounds(s: &Scenario) -> Option<[f64; 4]> {
    s.site.floor_plan.as_ref().and_then(|f| {
        let (w, h) = image::image_dimensions(find_asset(&f.image)?).ok()?;
        Some([
            f.origin.0,
            f.origin.1,
            f.origin.0 + f64::from(w) * f.m_per_px,
            f.origin.1 + f64::from(h) * f.m_per_px,
        ])
    })
}

/// An asset (a floor-plan image): the path as given, else under `assets/` here, else beside
/// the program's sources.
#[must_use]
pub fn find_asset(image: &str) -> Option<std::path::PathBuf> {
    [
        std::path::PathBuf::from(image),
        std::path::PathBuf::from("assets").join(image),
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("assets")
            .join(image),
    ]
    .into_iter()
    .find(|p| p.is_file())
}
