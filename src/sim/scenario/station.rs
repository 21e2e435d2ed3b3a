//! The station as the simulator's scenario configures it: its site (the real site type) and
//! its wearers' settings, so that a simulated log replays with what it was made with.

use super::Scenario;
use crate::algo::heading::{CompassMode, Compensation};
use crate::model::{Station, WearerConfig};

/// The station as configured for a scenario's site and wearers.
#[must_use]
pub fn station_for(s: &Scenario) -> Station {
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
    crate::site::station_of(&s.site, &s.name, wearers, &s.load_notes)
}
