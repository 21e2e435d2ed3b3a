//! Which parts of the floor a radio survey has not reached: the floor (the site's rooms, else
//! its floor plan) in cells of the radio map's ([`CELL_M`]), each surveyed when a reading was
//! taken within [`REACH_M`] of it — by this survey, or by the one the site holds already
//! (where its map has something to say). The rest is what a survey walk should go through
//! next: drawn on the editor's map and named by room.
//!
//! Why [`REACH_M`]: the radio map smooths each beacon's residuals over at most 2 m
//! ([`crate::model::survey_map`]'s largest scale); beyond that a reading says nothing of a
//! spot, and the position there rests on the model and the walls alone.

use crate::model::survey_map::CELL_M;
use crate::sim::scenario::Scenario;

/// How near a reading must have been taken for a spot to count as surveyed, m.
pub const REACH_M: f64 = 2.0;

/// The most cells looked at (a site of 500 m × 500 m at 0.5 m).
const MAX_CELLS: usize = 1_000_000;

/// The floor's cells and which of them no reading reached.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Coverage {
    /// The centre of cell (0, 0): east, north, m.
    pub origin: (f64, f64),
    /// Cells east and north.
    pub size: (usize, usize),
    /// Each cell, row by row from the south-west: `None` off the floor, `Some(true)` not
    /// surveyed.
    pub cells: Vec<Option<bool>>,
    /// Each room's cells not surveyed, and all its cells.
    pub rooms: Vec<(String, usize, usize)>,
}

impl Coverage {
    /// The floor's cells not surveyed, and all of them.
    #[must_use]
    pub fn counts(&self) -> (usize, usize) {
        let floor = self.cells.iter().filter(|c| c.is_some()).count();
        let open = self.cells.iter().filter(|c| **c == Some(true)).count();
        (open, floor)
    }

    /// In words: "Not surveyed: 38 % of the floor — Room 3 (all of it), Garden (80 %)", or
    /// "The whole floor is surveyed".
    #[must_use]
    pub fn words(&self) -> String {
        let (open, floor) = self.counts();
        if floor == 0 {
            return "No floor to survey: draw the rooms, or place a floor plan".into();
        }
        if open == 0 {
            return "The whole floor is surveyed (a reading within 2 m of every spot)".into();
        }
        let mut rooms: Vec<&(String, usize, usize)> =
            self.rooms.iter().filter(|r| r.1 > 0 && r.2 > 0).collect();
        rooms.sort_by(|a, b| (b.1 * a.2).cmp(&(a.1 * b.2)).then(a.0.cmp(&b.0)));
        let named: Vec<String> = rooms
            .iter()
            .take(6)
            .map(|(name, o, all)| {
                if o == all {
                    format!("{name} (all of it)")
                } else {
                    format!("{name} ({:.0} %)", 100.0 * *o as f64 / *all as f64)
                }
            })
            .collect();
        // Never "100 %" once a spot is surveyed, nor "0 %" while one is not.
        let share = if open == floor {
            100.0
        } else {
            (100.0 * open as f64 / floor as f64).clamp(1.0, 99.0)
        };
        let more = match rooms.len().saturating_sub(named.len()) {
            0 => String::new(),
            n => format!(" and {n} more"),
        };
        if named.is_empty() {
            format!("Not surveyed: {share:.0} % of the floor")
        } else {
            format!(
                "Not surveyed: {share:.0} % of the floor — {}{more}",
                named.join(", ")
            )
        }
    }
}

/// The floor's extent: its rooms' (else its floor plan's, `plan_px` its image's size).
fn extent(site: &Scenario, plan_px: Option<(f64, f64)>) -> Option<[f64; 4]> {
    let s = &site.site;
    let mut b = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut add = |(x, y): (f64, f64)| {
        b = [b[0].min(x), b[1].min(y), b[2].max(x), b[3].max(y)];
    };
    if s.rooms.is_empty() {
        let (f, px) = (s.floor_plan.as_ref()?, plan_px?);
        add(f.origin);
        add((
            f.origin.0 + px.0 * f.m_per_px,
            f.origin.1 + px.1 * f.m_per_px,
        ));
    } else {
        s.rooms
            .iter()
            .flat_map(|r| &r.polygon)
            .copied()
            .for_each(add);
    }
    (b[0] < b[2] && b[1] < b[3]).then_some(b)
}

/// Where readings were taken before: the cells where the site's survey map says something.
fn held_points(site: &Scenario) -> Vec<(f64, f64)> {
    let Some(map) = site.site.survey.as_ref().and_then(|s| s.map.as_ref()) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for b in &map.beacons {
        for (j, row) in b.rows.iter().enumerate() {
            for (i, v) in row.split_whitespace().enumerate() {
                if v.parse::<i16>().is_ok_and(|v| v != 0) {
                    out.push((
                        map.origin_m[0] + i as f64 * map.cell_m,
                        map.origin_m[1] + j as f64 * map.cell_m,
                    ));
                }
            }
        }
    }
    out
}

/// The floor of `site` and which of it readings taken at `at` (and the site's own survey)
/// did not reach. `plan_px`: the floor plan image's size, when known.
#[must_use]
pub fn coverage(
    site: &Scenario,
    at: impl IntoIterator<Item = (f64, f64)>,
    plan_px: Option<(f64, f64)>,
) -> Coverage {
    let Some([x0, y0, x1, y1]) = extent(site, plan_px) else {
        return Coverage::default();
    };
    let cols = ((x1 - x0) / CELL_M).ceil().max(1.0) as usize;
    let rows = ((y1 - y0) / CELL_M).ceil().max(1.0) as usize;
    if cols.saturating_mul(rows) > MAX_CELLS {
        return Coverage::default();
    }
    let origin = (x0 + CELL_M / 2.0, y0 + CELL_M / 2.0);
    let centre = |i: usize, j: usize| (origin.0 + i as f64 * CELL_M, origin.1 + j as f64 * CELL_M);
    let rooms = &site.site.rooms;
    let room_of = |(x, y): (f64, f64)| rooms.iter().position(|r| r.contains(x, y));
    let mut cells: Vec<Option<bool>> = (0..rows)
        .flat_map(|j| (0..cols).map(move |i| (i, j)))
        .map(|(i, j)| (rooms.is_empty() || room_of(centre(i, j)).is_some()).then_some(true))
        .collect();
    // Each reading marks the cells within reach (readings at one spot mark them once).
    let reach = (REACH_M / CELL_M).ceil() as isize;
    let mut seen = std::collections::HashSet::new();
    for (x, y) in at.into_iter().chain(held_points(site)) {
        if !x.is_finite() || !y.is_finite() {
            continue;
        }
        let ci = ((x - origin.0) / CELL_M).round() as isize;
        let cj = ((y - origin.1) / CELL_M).round() as isize;
        if !seen.insert((ci, cj)) {
            continue;
        }
        for dj in -reach..=reach {
            for di in -reach..=reach {
                let (i, j) = (ci + di, cj + dj);
                if i < 0 || j < 0 || i as usize >= cols || j as usize >= rows {
                    continue;
                }
                let (cx, cy) = centre(i as usize, j as usize);
                if (cx - x).hypot(cy - y) <= REACH_M {
                    let c = &mut cells[j as usize * cols + i as usize];
                    if c.is_some() {
                        *c = Some(false);
                    }
                }
            }
        }
    }
    let mut by_room: Vec<(String, usize, usize)> =
        rooms.iter().map(|r| (r.name.clone(), 0, 0)).collect();
    for j in 0..rows {
        for i in 0..cols {
            let Some(open) = cells[j * cols + i] else {
                continue;
            };
            if let Some(k) = room_of(centre(i, j)) {
                by_room[k].2 += 1;
                by_room[k].1 += usize::from(open);
            }
        }
    }
    Coverage {
        origin,
        size: (cols, rows),
        cells,
        rooms: by_room,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::rooms::tests::square;
    use crate::config::site_doc::survey::Survey;
    use crate::model::{BeaconConfig, Station};

    /// Two rooms of 10 m × 6 m side by side.
    fn site() -> Scenario {
        let mut s = crate::config::site_doc::empty_site("test");
        s.site.rooms = vec![
            square("West", 0.0, 0.0, 10.0, 6.0),
            square("East", 10.0, 0.0, 20.0, 6.0),
        ];
        s
    }

    #[test]
    fn a_walk_places_its_readings_between_waypoints_and_covers_what_it_passed() {
        let mut st = Station::new(
            vec![BeaconConfig {
                id: 101,
                name: "B".into(),
                address: 0,
                east_m: 5.0,
                north_m: 3.0,
            }],
            Vec::new(),
            0.0,
        );
        let hear = |st: &mut Station, t: f64, s: &mut Survey| {
            st.beacons
                .get_mut(&101)
                .expect("beacon")
                .rssi
                .insert(7, (-60, t));
            s.take(st);
        };
        let mut s = Survey::default();
        s.start_walk(7, Some(&st));
        // Before the first waypoint: not placed.
        hear(&mut st, 99.0, &mut s);
        assert_eq!(s.waypoint((1.0, 3.0), 100.0), 0);
        for k in 1..10 {
            hear(&mut st, 100.0 + f64::from(k), &mut s);
        }
        assert_eq!(s.waypoint((9.0, 3.0), 110.0), 9);
        let xs: Vec<f64> = s.taken.iter().map(|t| t.at.0).collect();
        // Steady along the way: 1.8 m at 101 s, 8.2 m at 109 s.
        assert!(
            (xs[0] - 1.8).abs() < 1e-9 && (xs[8] - 8.2).abs() < 1e-9,
            "{xs:?}"
        );
        assert!(s.taken.iter().all(|t| (t.at.1 - 3.0).abs() < 1e-9));
        s.end_walk();
        let empty = coverage(&site(), std::iter::empty(), None);
        assert_eq!(empty.counts().0, empty.counts().1);
        assert!(
            empty.words().starts_with("Not surveyed: 100 %"),
            "{}",
            empty.words()
        );
        let c = coverage(&site(), s.taken.iter().map(|t| t.at), None);
        let (open, floor) = c.counts();
        assert_eq!(floor, 2 * 20 * 12);
        assert!(open < floor && open > floor / 2, "{open} of {floor}");
        let words = c.words();
        assert!(words.contains("East (all of it)"), "{words}");
        assert!(words.contains("West ("), "{words}");
        // A walk through both rooms' middles, and along their sides, covers the floor.
        let all: Vec<(f64, f64)> = (0..=40)
            .flat_map(|i| [1.5, 4.5].map(|y| (f64::from(i) * 0.5, y)))
            .collect();
        assert_eq!(coverage(&site(), all, None).counts().0, 0);
    }
}
