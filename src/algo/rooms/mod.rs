//! Rooms and presence: which room of a site a position is in ([`room_at`]), and which room a
//! wearer is in over time ([`presence`]), with hysteresis so that a wearer standing in a
//! doorway does not flicker between two rooms.
//!
//! A room is a simple polygon on the map (east, north, m). Rooms may nest (a bathroom inside
//! a bedroom): a position is in the smallest room that holds it.

use serde::{Deserialize, Serialize};

use crate::days::Hours;

pub mod presence;

pub use presence::{
    HOLD, LEVEL, LOOK_S, PlacedBeacon, Presence, SILENT_AFTER_S, SURE, SureTrack, TREMBLE_M, Told,
    UNKNOWN_SPREAD_M, Visit, presence_of, presence_of_sure, presence_of_told,
};

/// What a room is, for the rules that apply to it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RoomKind {
    /// A room like any other.
    #[default]
    Room,
    /// A bathroom (a long stay is a worry).
    Bathroom,
    /// An exit door's zone (entering it at night is a worry).
    Exit,
    /// A garden, outside the building but on the site.
    Garden,
    /// Out of bounds.
    OutOfBounds,
}

impl RoomKind {
    /// Every kind, in the order offered.
    pub const ALL: [Self; 5] = [
        Self::Room,
        Self::Bathroom,
        Self::Exit,
        Self::Garden,
        Self::OutOfBounds,
    ];

    /// The kind in words.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            RoomKind::Room => "room",
            RoomKind::Bathroom => "bathroom",
            RoomKind::Exit => "exit",
            RoomKind::Garden => "garden",
            RoomKind::OutOfBounds => "out of bounds",
        }
    }
}

/// A room of a site.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Room {
    /// Its name ("Lounge").
    pub name: String,
    /// What it is.
    #[serde(default)]
    pub kind: RoomKind,
    /// Its outline, (east, north) m, in order around it (the last point joins the first).
    pub polygon: Vec<(f64, f64)>,
    /// What raises an alert about it (none: it only names where people are).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub rules: Vec<ZoneRule>,
}

/// A rule of a room or zone: a condition, the hours it applies in, and whom it applies to.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ZoneRule {
    /// The condition.
    pub when: ZoneWhen,
    /// When it applies, on the site's clock (all day unless said).
    #[serde(default = "all_day")]
    pub hours: Hours,
    /// The wearers (node ids) it applies to; empty: everyone.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wearers: Vec<u16>,
}

fn all_day() -> Hours {
    Hours::ALL_DAY
}

impl ZoneRule {
    /// Whether it applies to this wearer.
    #[must_use]
    pub fn applies_to(&self, wearer: u16) -> bool {
        self.wearers.is_empty() || self.wearers.contains(&wearer)
    }

    /// Why it cannot be used, if it cannot.
    #[must_use]
    pub fn problem(&self) -> Option<String> {
        let h = self.hours;
        if h.from_min >= 1440 || h.to_min >= 1440 {
            return Some(format!("hours {}: past midnight", h.label()));
        }
        match self.when {
            ZoneWhen::StayedOver { min } | ZoneWhen::Empty { min } | ZoneWhen::StillFor { min }
                if min == 0 =>
            {
                Some(format!("{}: zero minutes", self.when.label()))
            }
            _ => None,
        }
    }
}

/// What a zone rule looks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ZoneWhen {
    /// A wearer comes in (an exit door at night, out of bounds); cleared when they leave.
    Entered,
    /// A wearer goes out (the building, the garden); cleared when they come back.
    Left,
    /// A wearer has been in for longer than this (a bathroom); cleared when they leave.
    StayedOver {
        /// Minutes.
        min: u32,
    },
    /// No wearer the rule applies to has been in for this long; cleared when one comes.
    Empty {
        /// Minutes.
        min: u32,
    },
    /// A wearer in it has not moved for this long (no step, every minute quieter than their
    /// inactivity level): a possible collapse, fallen or not; cleared when they move or leave.
    StillFor {
        /// Minutes.
        min: u32,
    },
}

impl ZoneWhen {
    /// The condition in words ("in for over 30 min").
    #[must_use]
    pub fn label(self) -> String {
        match self {
            Self::Entered => "entered".into(),
            Self::Left => "left".into(),
            Self::StayedOver { min } => format!("in for over {min} min"),
            Self::Empty { min } => format!("nobody in for {min} min"),
            Self::StillFor { min } => format!("not moving for {min} min"),
        }
    }
}

impl Room {
    /// Why the room cannot be used, if it cannot: fewer than three corners, a corner not a
    /// number, no area.
    #[must_use]
    pub fn problem(&self) -> Option<String> {
        if self.name.trim().is_empty() {
            return Some("a room without a name".into());
        }
        if self.polygon.len() < 3 {
            return Some(format!(
                "room {:?}: {} corner(s); a room needs at least three",
                self.name,
                self.polygon.len()
            ));
        }
        if self
            .polygon
            .iter()
            .any(|(e, n)| !e.is_finite() || !n.is_finite())
        {
            return Some(format!("room {:?}: a corner is not a number", self.name));
        }
        if self.area_m2() < 0.01 {
            return Some(format!("room {:?}: its corners enclose no area", self.name));
        }
        self.rules
            .iter()
            .find_map(ZoneRule::problem)
            .map(|p| format!("room {:?}: a rule {p}", self.name))
    }

    /// The area, m².
    #[must_use]
    pub fn area_m2(&self) -> f64 {
        let p = &self.polygon;
        let mut twice = 0.0;
        for i in 0..p.len() {
            let (a, b) = (p[i], p[(i + 1) % p.len()]);
            twice += a.0 * b.1 - b.0 * a.1;
        }
        (twice / 2.0).abs()
    }

    /// Whether `(east, north)` is inside (even-odd rule; a point on the edge may fall
    /// either way).
    #[must_use]
    pub fn contains(&self, east: f64, north: f64) -> bool {
        let corners = &self.polygon;
        let mut inside = false;
        let mut prev = corners.len().wrapping_sub(1);
        for (here, &now) in corners.iter().enumerate() {
            let before = corners[prev];
            if (now.1 > north) != (before.1 > north) {
                let crossing = now.0 + (north - now.1) * (before.0 - now.0) / (before.1 - now.1);
                if east < crossing {
                    inside = !inside;
                }
            }
            prev = here;
        }
        inside
    }

    /// The distance from `(east, north)` to the room's outline, m.
    #[must_use]
    pub fn distance_to_edge_m(&self, east: f64, north: f64) -> f64 {
        let p = &self.polygon;
        (0..p.len())
            .map(|i| segment_distance((east, north), p[i], p[(i + 1) % p.len()]))
            .fold(f64::INFINITY, f64::min)
    }

    /// The middle of the room's corners (where its name is written).
    #[must_use]
    pub fn middle(&self) -> (f64, f64) {
        let n = self.polygon.len().max(1) as f64;
        let (e, no) = self
            .polygon
            .iter()
            .fold((0.0, 0.0), |(a, b), (e, n)| (a + e, b + n));
        (e / n, no / n)
    }
}

/// The distance from `point` to the segment `from`–`to`.
fn segment_distance(point: (f64, f64), from: (f64, f64), to: (f64, f64)) -> f64 {
    let (dx, dy) = (to.0 - from.0, to.1 - from.1);
    let len2 = dx * dx + dy * dy;
    let along = if len2 > 0.0 {
        (((point.0 - from.0) * dx + (point.1 - from.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let nearest = (from.0 + along * dx, from.1 + along * dy);
    (point.0 - nearest.0).hypot(point.1 - nearest.1)
}

/// The room a position is in, without hysteresis: the smallest room holding it (rooms may
/// nest), or `None` outside every room.
#[must_use]
pub fn room_at(rooms: &[Room], east: f64, north: f64) -> Option<usize> {
    rooms
        .iter()
        .enumerate()
        .filter(|(_, r)| r.contains(east, north))
        .min_by(|a, b| a.1.area_m2().total_cmp(&b.1.area_m2()))
        .map(|(i, _)| i)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::algo::fusion::normal_cdf;

    /// A square room from (x0, y0) to (x1, y1).
    pub(crate) fn square(name: &str, x0: f64, y0: f64, x1: f64, y1: f64) -> Room {
        Room {
            name: name.into(),
            kind: RoomKind::Room,
            polygon: vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1)],
            rules: Vec::new(),
        }
    }

    #[test]
    fn the_smallest_room_holding_a_point_is_its_room() {
        let rooms = [
            square("bedroom", 0.0, 0.0, 10.0, 10.0),
            square("bathroom", 7.0, 7.0, 10.0, 10.0),
        ];
        assert_eq!(room_at(&rooms, 2.0, 2.0), Some(0));
        assert_eq!(room_at(&rooms, 8.0, 8.0), Some(1));
        assert_eq!(room_at(&rooms, 12.0, 8.0), None);
        assert!((rooms[0].distance_to_edge_m(5.0, 3.0) - 3.0).abs() < 1e-9);
        assert!(rooms[0].problem().is_none());
        let two = Room {
            polygon: vec![(0.0, 0.0), (1.0, 1.0)],
            ..rooms[0].clone()
        };
        assert!(two.problem().expect("refused").contains("at least three"));
        let flat = Room {
            polygon: vec![(0.0, 0.0), (1.0, 1.0), (2.0, 2.0)],
            ..rooms[0].clone()
        };
        assert!(flat.problem().expect("refused").contains("no area"));
    }

    /// A wearer standing in a doorway, the position trembling across it, stays in one room;
    /// one who walks through goes into the next, from when they crossed.
    #[test]
    fn a_doorway_does_not_flicker_and_a_walk_through_moves() {
        let rooms = [
            square("lounge", 0.0, 0.0, 10.0, 10.0),
            square("corridor", 10.0, 0.0, 20.0, 10.0),
        ];
        let mut p = Presence::default();
        // In the lounge, then at the door (x = 10), trembling ±0.3 m for a minute.
        for k in 0..60 {
            p.push(&rooms, f64::from(k), 5.0, 5.0);
        }
        for k in 0..120 {
            let x = 10.0 + if k % 2 == 0 { 0.3 } else { -0.3 };
            p.push(&rooms, 60.0 + f64::from(k) * 0.5, x, 5.0);
        }
        assert_eq!(p.visits().len(), 1, "{:?}", p.visits());
        // Then through: a step a second to x = 15, and on.
        for k in 0..10 {
            p.push(&rooms, 121.0 + f64::from(k), 10.5 + f64::from(k) * 0.5, 5.0);
        }
        let v = p.visits();
        assert_eq!(v.len(), 2, "{v:?}");
        assert_eq!(v[1].room, Some(1));
        // The corridor from the first position past the door (10.5 m: out with 0.75 at the
        // unknown spread, 11.0 m with 0.91: two in a row, so shown at 122 s).
        assert!((v[1].from_s - 121.0).abs() < 1e-9, "{v:?}");
        assert!((v[1].shown_s - 122.0).abs() < 1e-9, "{v:?}");
        assert_eq!(p.at(100.0), Some(Some(0)));
        assert_eq!(p.at(125.0), Some(Some(1)));
        assert_eq!(p.at(1000.0), None, "not that far yet");
        // Short excursions out of every room do not count: one position far out (a jump of
        // the estimate), and positions on the fence (0.1 m out: 0.55).
        let mut q = presence_of(
            &rooms,
            &[
                (0.0, 15.0, 5.0),
                (10.0, 15.0, 5.0),
                (11.0, 15.0, 10.1),
                (14.0, 15.0, 10.1),
                (14.5, 15.0, 5.0),
                (20.0, 15.0, 5.0),
                (20.5, 25.0, 5.0),
                (21.0, 15.0, 5.0),
                (30.0, 15.0, 5.0),
            ],
        );
        assert_eq!(q.visits().len(), 1, "{:?}", q.visits());
        // Far out twice in a row does, from the first.
        q.push(&rooms, 51.0, 25.0, 5.0);
        q.push(&rooms, 51.5, 25.0, 5.0);
        let v = q.visits();
        assert_eq!(
            v.last().map(|v| (v.room, v.from_s, v.shown_s)),
            Some((None, 51.0, 51.5)),
            "{v:?}"
        );
    }

    /// How sure the estimate is decides how soon the room changes: the same walk through a
    /// door at 0.5 m/s, a point a step (0.5 s), shows the next room within a second of the
    /// crossing on a sure estimate, seconds later on an unsure one, and a position held on
    /// the fence just past the door only once the evidence has built up.
    #[test]
    fn a_sure_estimate_changes_room_sooner_than_an_unsure_one() {
        let rooms = [
            square("lounge", 0.0, 0.0, 10.0, 10.0),
            square("corridor", 10.0, 0.0, 20.0, 10.0),
        ];
        let walk = |spread: f64| {
            let mut p = Presence::default();
            for k in 0..60 {
                let t = f64::from(k) * 0.5;
                p.push_sure(&rooms, t, 10.0 + 0.5 * (t - 20.0), 5.0, spread);
            }
            let v = p.visits().last().copied().expect("visits");
            assert_eq!(v.room, Some(1), "{:?}", p.visits());
            v.shown_s - 20.0
        };
        let (sure, unsure) = (walk(0.2), walk(2.0));
        assert!(sure <= 1.0, "sure: shown {sure} s after the crossing");
        assert!(unsure >= sure + 1.0, "unsure: {unsure} s, sure {sure} s");
        // Held 0.2 m past the door with a spread of 1 m (out with 0.61: under the level,
        // over the hold): shown once the looks add up to 19 to 1.
        let mut p = Presence::default();
        p.push_sure(&rooms, 0.0, 5.0, 5.0, 1.0);
        for k in 0..40 {
            p.push_sure(&rooms, 10.0 + f64::from(k) * 0.5, 10.2, 5.0, 1.0);
        }
        let v = p.visits();
        assert_eq!(v.len(), 2, "{v:?}");
        let out = normal_cdf(0.2 / (0.5 + TREMBLE_M * TREMBLE_M).sqrt());
        assert!(out > HOLD && out < LEVEL, "{out}");
        let logit = (out / (1.0 - out)).ln();
        let want = 10.0 + SURE / logit;
        assert!((v[1].shown_s - want).abs() <= 0.6, "{v:?}: about {want}");
        assert!((v[1].from_s - 10.0).abs() < 1e-9, "{v:?}");
    }
}
