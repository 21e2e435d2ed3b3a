//! A radio survey taken in the site editor: an installer carries a unit to points and clicks
//! where they stand; every beacon's reading of that unit from then until the next point is
//! kept with the point. The readings (or a survey imported from CSV) are fitted with the
//! site's beacons ([`crate::model::survey::fit`]) into the calibration format `radio-fit`
//! writes, which the site then names.

use std::collections::BTreeMap;

use crate::model::Station;
use crate::model::survey::{RadioSurvey, SurveyBeacon, SurveyReading, fit, readings_of_csv};
use crate::sim::scenario::Scenario;

/// One reading: where the unit stood, which beacon heard it, at what level, when.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Taken {
    /// Where the unit was, (east, north) m.
    pub at: (f64, f64),
    /// The beacon's node id.
    pub beacon: u16,
    /// RSSI, dBm.
    pub rssi_dbm: f64,
    /// When, Unix s (0 for an imported reading).
    pub t_s: f64,
    /// The point it belongs to (readings of one point are compared in time).
    pub point: usize,
}

/// A survey being taken.
#[derive(Clone, Debug, Default)]
pub struct Survey {
    /// Every reading so far.
    pub taken: Vec<Taken>,
    /// The point being read now: where, and the unit (wearer) carried.
    pub current: Option<((f64, f64), u16)>,
    /// Points so far.
    pub points: usize,
    /// The time of the last reading taken from each beacon of the unit, Unix s.
    seen: BTreeMap<u16, f64>,
}

impl Survey {
    /// Starts a point where the unit `wearer` stands now; readings the station had before
    /// are not taken.
    pub fn start_point(&mut self, at: (f64, f64), wearer: u16, st: Option<&Station>) {
        self.seen = st
            .map(|st| {
                st.beacons
                    .iter()
                    .filter_map(|(id, b)| Some((*id, b.rssi.get(&wearer)?.1)))
                    .collect()
            })
            .unwrap_or_default();
        self.current = Some((at, wearer));
        self.points += 1;
    }

    /// Ends the point being read.
    pub fn stop(&mut self) {
        self.current = None;
    }

    /// Takes the readings of the unit the station has had since the last look.
    pub fn take(&mut self, st: &Station) {
        let Some((at, wearer)) = self.current else {
            return;
        };
        for (id, b) in &st.beacons {
            let Some(&(rssi, t)) = b.rssi.get(&wearer) else {
                continue;
            };
            if self.seen.get(id).is_some_and(|&s| s >= t) {
                continue;
            }
            self.seen.insert(*id, t);
            self.taken.push(Taken {
                at,
                beacon: *id,
                rssi_dbm: f64::from(rssi),
                t_s: t,
                point: self.points,
            });
        }
    }

    /// Readings at the point being read.
    #[must_use]
    pub fn at_current(&self) -> usize {
        if self.current.is_none() {
            return 0;
        }
        self.taken.iter().filter(|t| t.point == self.points).count()
    }

    /// Adds readings from CSV (`east_m,north_m,beacon,rssi_dbm`), each its own point;
    /// returns the lines left out, each named.
    pub fn import_csv(
        &mut self,
        text: &str,
        name: &str,
        site: &Scenario,
    ) -> Result<Vec<String>, String> {
        let beacons = survey_beacons(site, 1.0);
        let (readings, notes) = readings_of_csv(text, name, &beacons, 1.0)?;
        for r in readings {
            self.points += 1;
            self.taken.push(Taken {
                at: (r.unit_pos[0], r.unit_pos[1]),
                beacon: beacons[r.beacon].id,
                rssi_dbm: r.rssi_dbm,
                t_s: 0.0,
                point: self.points,
            });
        }
        Ok(notes)
    }

    /// Fits the site's radio to the readings, the unit carried `unit_height_m` above the
    /// floor; the reason when it cannot.
    pub fn fit(&self, site: &Scenario, unit_height_m: f64) -> Result<RadioSurvey, String> {
        let beacons = survey_beacons(site, unit_height_m);
        let readings: Vec<SurveyReading> = self
            .taken
            .iter()
            .filter_map(|t| {
                let i = beacons.iter().position(|b| b.id == t.beacon)?;
                Some(SurveyReading {
                    beacon: i,
                    beacon_pos: beacons[i].pos,
                    unit_pos: [t.at.0, t.at.1, unit_height_m],
                    rssi_dbm: t.rssi_dbm,
                    t_s: t.t_s,
                    session: t.point,
                })
            })
            .collect();
        let names: Vec<String> = beacons
            .iter()
            .map(|b| crate::sim::recorded::mac_of_address(b.address))
            .collect();
        let mut s = fit(&readings, &names).ok_or_else(|| {
            format!(
                "{} readings of placed beacons are too few to fit: at least 50, from three \
                 beacons, at points of different distances",
                readings.len()
            )
        })?;
        s.sources = vec![format!("site editor survey, {} points", self.points)];
        s.check()?;
        Ok(s)
    }
}

/// The site's beacons as a survey names them, each at its mounting height (the unit's when
/// not known).
#[must_use]
pub fn survey_beacons(site: &Scenario, unit_height_m: f64) -> Vec<SurveyBeacon> {
    site.site
        .beacons
        .iter()
        .map(|b| SurveyBeacon {
            id: b.id,
            address: b.address,
            pos: [b.east_m, b.north_m, b.height_m.unwrap_or(unit_height_m)],
        })
        .collect()
}
