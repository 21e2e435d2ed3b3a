//! A radio survey taken in the site editor: an installer carries a unit to points and clicks
//! where they stand; every beacon's reading of that unit from then until the next point is
//! kept with the point. Or they walk a path ([`Walk`]), clicking each waypoint as they reach
//! it: a reading between two waypoints is placed between them by its time, as a steady walk
//! would have it, and the walk is one session of the survey (its radio map is scored by
//! leaving each walk out). The readings (or a survey imported from CSV) are fitted with the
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
    /// The path being walked, if one is.
    pub walk: Option<Walk>,
    /// The time of the last reading taken from each beacon of the unit, Unix s.
    seen: BTreeMap<u16, f64>,
}

/// A path being walked with a unit: the waypoints clicked, each where and when the installer
/// reached it, and the readings since the last one, placed once the next is clicked.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Walk {
    /// The unit carried (a wearer's node id).
    pub wearer: u16,
    /// The survey's session the walk's readings belong to.
    pub session: usize,
    /// Each waypoint: where, (east, north) m, and when it was reached, Unix s.
    pub waypoints: Vec<((f64, f64), f64)>,
    /// Readings since the last waypoint: beacon, RSSI dBm, when.
    pub waiting: Vec<(u16, f64, f64)>,
}

impl Survey {
    /// Starts a point where the unit `wearer` stands now; readings the station had before
    /// are not taken.
    pub fn start_point(&mut self, at: (f64, f64), wearer: u16, st: Option<&Station>) {
        self.walk = None;
        self.seen = Self::heard_before(wearer, st);
        self.current = Some((at, wearer));
        self.points += 1;
    }

    /// Starts walking a path with the unit `wearer`: the first waypoint clicked starts it.
    pub fn start_walk(&mut self, wearer: u16, st: Option<&Station>) {
        self.current = None;
        self.seen = Self::heard_before(wearer, st);
        self.points += 1;
        self.walk = Some(Walk {
            wearer,
            session: self.points,
            ..Walk::default()
        });
    }

    /// The installer reached `at` at `now_s` (the station's clock): the readings since the
    /// last waypoint are placed between it and this one by their time. Readings before the
    /// first waypoint are not placed (where the unit was is not known). Returns how many
    /// were placed.
    pub fn waypoint(&mut self, at: (f64, f64), now_s: f64) -> usize {
        let Some(w) = &mut self.walk else {
            return 0;
        };
        let waiting = std::mem::take(&mut w.waiting);
        let mut placed = 0;
        if let Some(&(from, t0)) = w.waypoints.last() {
            let span = now_s - t0;
            for (beacon, rssi_dbm, t) in waiting {
                if t < t0 || t > now_s {
                    continue;
                }
                let f = if span > 0.0 { (t - t0) / span } else { 1.0 };
                self.taken.push(Taken {
                    at: (from.0 + f * (at.0 - from.0), from.1 + f * (at.1 - from.1)),
                    beacon,
                    rssi_dbm,
                    t_s: t,
                    point: w.session,
                });
                placed += 1;
            }
        }
        w.waypoints.push((at, now_s));
        placed
    }

    /// Ends the walk (readings after its last waypoint are not placed).
    pub fn end_walk(&mut self) {
        self.walk = None;
    }

    /// Readings placed on the walk so far.
    #[must_use]
    pub fn walk_placed(&self) -> usize {
        self.walk.as_ref().map_or(0, |w| {
            self.taken.iter().filter(|t| t.point == w.session).count()
        })
    }

    /// The last reading each beacon had of `wearer`, Unix s (those are not taken again).
    fn heard_before(wearer: u16, st: Option<&Station>) -> BTreeMap<u16, f64> {
        st.map(|st| {
            st.beacons
                .iter()
                .filter_map(|(id, b)| Some((*id, b.rssi.get(&wearer)?.1)))
                .collect()
        })
        .unwrap_or_default()
    }

    /// Ends the point being read.
    pub fn stop(&mut self) {
        self.current = None;
    }

    /// Takes the readings of the unit the station has had since the last look.
    pub fn take(&mut self, st: &Station) {
        let wearer = match (&self.walk, self.current) {
            (Some(w), _) => w.wearer,
            (None, Some((_, wearer))) => wearer,
            (None, None) => return,
        };
        for (id, b) in &st.beacons {
            let Some(&(rssi, t)) = b.rssi.get(&wearer) else {
                continue;
            };
            if self.seen.get(id).is_some_and(|&s| s >= t) {
                continue;
            }
            self.seen.insert(*id, t);
            if let Some(w) = &mut self.walk {
                w.waiting.push((*id, f64::from(rssi), t));
            } else if let Some((at, _)) = self.current {
                self.taken.push(Taken {
                    at,
                    beacon: *id,
                    rssi_dbm: f64::from(rssi),
                    t_s: t,
                    point: self.points,
                });
            }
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
