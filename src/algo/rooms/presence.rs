//! Which room a wearer is in over time, from their positions and how sure each is.
//!
//! A wearer's room changes when the presence is sure enough they have left it, and how sure
//! depends on how sure the position is ([`Presence::push_sure`]): a position `d` past the edge
//! whose estimate has the spread σ (the filter's own, floored by [`TREMBLE_M`]) is out with
//! probability p = Φ(d/σ). Two positions in a row each out with at least [`LEVEL`] change the
//! room at once; otherwise each position held out with at least [`HOLD`] adds logit(p) to the
//! log-odds of having left for each second held (one look at most: a still wearer's repeated
//! position is not new evidence), and [`SURE`] (19 to 1) changes it. The new room is shown
//! from when the position crossed: a sure estimate well past a doorway changes room within a
//! second, an uncertain one just past it waits, and a position trembling across a doorway
//! never collects enough. A track without a spread is taken as [`UNKNOWN_SPREAD_M`] sure.
//!
//! **A silent beacon moves nobody** ([`Told`], [`Presence::push_told`]). Where the nearest
//! beacon to a position is silent (off, or its battery flat: nothing from it for
//! [`SILENT_AFTER_S`]), the position rests on the far beacons and on dead reckoning alone.
//! The far beacons' ranges are metres wide and their offsets a few dB off (3 dB is half as far
//! again at 13 m), so the estimate can drift into the next room with a spread that does not
//! show it. There, a room change the position would make is shown as *unknown, near* the room
//! it points to ([`Visit::known`] false): never as a room the beacons did not tell. An unsure
//! estimate is told only if all of it is: no place within its spread has the silent beacon for
//! its nearest ([`Told::at`]). The room a wearer was surely in holds while the position stays
//! in it (asleep in bed when the beacon fell silent, or lying on the floor: an estimate that
//! drifts is no reason to doubt the room); once the position walks on, at a walking pace
//! ([`WALKING_M_PER_S`]), more than [`MOVED_UNTOLD_M`] from where the beacons last told it,
//! the wearer may go next door unseen, and the stay is unknown near the room. An unknown stay
//! becomes known again where a beacon that hears tells it.

use super::{Room, room_at};
use crate::algo::fusion::normal_cdf;

/// The least uncertainty of a position, per axis, m: a corrected estimate trembles by about
/// this much even when its particles agree, and the unit sits on a body a torso wide.
pub const TREMBLE_M: f64 = 0.25;
/// How a stay in no known room is named, before the room it is near (reports and the
/// history read it back by this prefix).
pub const UNKNOWN_NEAR: &str = "unknown, near ";
/// The spread taken for a track that gives none (plain dead reckoning), m.
pub const UNKNOWN_SPREAD_M: f64 = 1.0;
/// How sure the presence must be that a wearer has left a room before it shows the next:
/// log-odds of 19 to 1.
pub const SURE: f64 = 2.944_438_979_166_44;
/// A position counts as evidence of having left only when it is out with at least this
/// probability (nearer the edge than that, the incumbent room holds).
pub const HOLD: f64 = 0.6;
/// How likely out two positions in a row must each be for the room to change at once: twice
/// as likely out as in (positions nearer the edge wait for [`SURE`]).
pub const LEVEL: f64 = 2.0 / 3.0;
/// The time over which a position's errors decorrelate: a position held this long is one
/// independent look, s.
pub const LOOK_S: f64 = 1.0;
/// How far a position the beacons do not tell may move from where they last told it, at
/// least, before its room is unknown, m: a still wearer's estimate trembles by less.
pub const MOVED_UNTOLD_M: f64 = 1.0;
/// The least speed of a position between two points that is walking, m/s: a slow walker
/// goes 0.4–0.5 m/s; a still wearer's estimate drifts at a few centimetres a second at most,
/// and a correction's jump comes with the reading, not at a pace.
pub const WALKING_M_PER_S: f64 = 0.2;
/// The most one look can say (p ≤ 0.999): no single position is surer than that.
const MOST: f64 = 6.906_754_778_648_554;

/// A track's points (Unix s, east, north) and each one's spread, m (shorter or empty: not
/// known for the rest).
pub type SureTrack<'a> = (&'a [(f64, f64, f64)], &'a [f32]);

/// A stay: in a room (its index; `None`: outside every room) from a time to a time, Unix s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Visit {
    /// The room, or `None` outside every room.
    pub room: Option<usize>,
    /// When it began.
    pub from_s: f64,
    /// When it ended (the time of the last position, for the stay going on).
    pub to_s: f64,
    /// When it was first shown: once the presence was sure (after `from_s`, when the
    /// position crossed).
    pub shown_s: f64,
    /// The beacons told it. `false`: a beacon that would tell was silent (the position's
    /// nearest, or that of a place within its spread), and the room is only where the
    /// position points (shown as "unknown, near" it, counted in no room).
    pub known: bool,
}

impl Visit {
    /// The room, when the beacons told it: `Some(room)` (`Some(None)`: outside every room),
    /// `None` for an unknown stay.
    #[must_use]
    pub fn sure_room(&self) -> Option<Option<usize>> {
        self.known.then_some(self.room)
    }
}

/// Seconds without a word from a beacon after which it is taken as silent, s: its
/// BEACON_STATUS comes every 60 s and its relays more often, so two statuses lost in a row
/// (1 in 70 at the 12 % loss of the real recordings) with no relay between is not yet
/// silence; the "beacon silent" alert waits a little longer (180 s) before it calls a person.
pub const SILENT_AFTER_S: f64 = 150.0;

/// A beacon's place (east, north, m) and its silences (from, to; Unix s; an ongoing one ends
/// at infinity).
pub type PlacedBeacon = ((f64, f64), Vec<(f64, f64)>);

/// Where the site's beacons can tell the rooms apart, over time: a position is *told* unless
/// its nearest beacon, or that of a place within its estimate's spread, was silent then.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Told {
    /// Each beacon's position and silences.
    beacons: Vec<PlacedBeacon>,
    /// Some beacon was ever silent (else every position is told, at once).
    any: bool,
}

impl Told {
    /// From each beacon's position and silences.
    #[must_use]
    pub fn new(beacons: Vec<PlacedBeacon>) -> Self {
        let any = beacons.iter().any(|(_, s)| !s.is_empty());
        Self { beacons, any }
    }

    /// The position (east, north) at `t_s`, whose estimate spreads `spread_m` (the RMS
    /// distance of the filter's particles from it; 0 for a sure one), is told: no place
    /// within that spread of it has a silent beacon for its nearest (a site without beacons
    /// tells every position: dead reckoning is all it has). An unsure estimate beside a
    /// silent beacon's part of the floor may be in it: the beacons that hear cannot say.
    #[must_use]
    pub fn at(&self, t_s: f64, east: f64, north: f64, spread_m: f64) -> bool {
        let silent_now = |silent: &[(f64, f64)]| silent.iter().any(|&(a, b)| a <= t_s && t_s < b);
        if !self.any || !self.beacons.iter().any(|(_, s)| silent_now(s)) {
            return true;
        }
        let told_at = |east: f64, north: f64| {
            let nearest = self.beacons.iter().min_by(|a, b| {
                let d = |p: (f64, f64)| (p.0 - east).hypot(p.1 - north);
                d(a.0).total_cmp(&d(b.0))
            });
            nearest.is_none_or(|(_, silent)| !silent_now(silent))
        };
        if !spread_m.is_finite() {
            // Unsure without bound: any silent beacon may be the one that would tell.
            return false;
        }
        let r = spread_m.max(0.0);
        // The centre, and eight places around it at the spread.
        told_at(east, north)
            && (r == 0.0
                || (0..8).all(|k| {
                    let a = f64::from(k) * std::f64::consts::FRAC_PI_4;
                    told_at(east + r * a.cos(), north + r * a.sin())
                }))
    }
}

/// Which room a wearer is in, fed their positions in time order.
#[derive(Clone, Debug, PartialEq)]
pub struct Presence {
    /// How likely out two positions in a row must each be for the room to change at once
    /// ([`LEVEL`]).
    level: f64,
    visits: Vec<Visit>,
    /// A room the position has been in since a time, not yet sure enough to count: the room,
    /// since when, the log-odds gathered, and its last position's time and log-odds.
    candidate: Option<Candidate>,
    /// Where the beacons last told the stay going on (east, north).
    told_at: Option<(f64, f64)>,
    /// The last position taken (Unix s, east, north).
    last: Option<(f64, f64, f64)>,
}

impl Default for Presence {
    fn default() -> Self {
        Self::with_level(LEVEL)
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Candidate {
    room: Option<usize>,
    since_s: f64,
    evidence: f64,
    last_s: f64,
    last_logit: f64,
}

impl Presence {
    /// A presence that changes room at once when two positions in a row are each out with
    /// at least probability `level` (above [`HOLD`], below 1; [`LEVEL`] by default).
    #[must_use]
    pub fn with_level(level: f64) -> Self {
        Self {
            level: level.clamp(HOLD, 0.999),
            visits: Vec::new(),
            candidate: None,
            told_at: None,
            last: None,
        }
    }

    /// Takes the position at `t_s` of a track that says nothing of its spread.
    pub fn push(&mut self, rooms: &[Room], t_s: f64, east: f64, north: f64) {
        self.push_sure(rooms, t_s, east, north, UNKNOWN_SPREAD_M);
    }

    /// Takes the position at `t_s`, whose estimate's spread (the RMS distance of the
    /// filter's particles from it, m) is `spread_m`; 0 for a true position.
    pub fn push_sure(&mut self, rooms: &[Room], t_s: f64, east: f64, north: f64, spread_m: f64) {
        self.push_told(rooms, t_s, east, north, spread_m, true);
    }

    /// [`Self::push_sure`] of a position the beacons may not tell (`told` false, from
    /// [`Told::at`]): a room change it makes is to an unknown stay near the new room, and a
    /// walk on in the room it was surely in makes that room unknown (near it).
    pub fn push_told(
        &mut self,
        rooms: &[Room],
        t_s: f64,
        east: f64,
        north: f64,
        spread_m: f64,
        told: bool,
    ) {
        let here = room_at(rooms, east, north);
        let walking = self.walked_to(t_s, east, north, told);
        let Some(last) = self.visits.last_mut() else {
            self.visits.push(Visit {
                room: here,
                from_s: t_s,
                to_s: t_s,
                shown_s: t_s,
                known: told,
            });
            return;
        };
        last.to_s = last.to_s.max(t_s);
        let current = last.room;
        if here == current {
            self.candidate = None;
            // Untold, the room holds while the position stays where the beacons last told it
            // (a wearer asleep when the beacon fell silent is still in bed, one on the floor
            // still there however the estimate drifts); walked on from there, the wearer may
            // have gone on to the next room unseen, and the stay is unknown near it.
            let moved = !told
                && walking
                && last.known
                && self
                    .told_at
                    .is_none_or(|(e, n)| (e - east).hypot(n - north) > MOVED_UNTOLD_M);
            if (told && !last.known) || moved {
                // The beacons tell again, and the room is the one it was near; or not.
                last.to_s = t_s;
                self.visits.push(Visit {
                    room: here,
                    from_s: t_s,
                    to_s: t_s,
                    shown_s: t_s,
                    known: told,
                });
            }
            return;
        }
        // How far the position is on the new side of the line between the two: out of the
        // room left, or into a room nested in it, or into a room from outside every room.
        let past = match (current, here) {
            (Some(c), Some(h)) if rooms[c].contains(east, north) => {
                rooms[h].distance_to_edge_m(east, north)
            }
            (Some(c), _) => rooms[c].distance_to_edge_m(east, north),
            (None, Some(h)) => rooms[h].distance_to_edge_m(east, north),
            (None, None) => return,
        };
        // Per axis: the spread is the particles' RMS distance in two dimensions.
        let sigma = (spread_m.max(0.0).powi(2) / 2.0 + TREMBLE_M * TREMBLE_M).sqrt();
        let p = normal_cdf(past / sigma);
        let logit = if p >= HOLD {
            (p / (1.0 - p)).ln().min(MOST)
        } else {
            0.0
        };
        let mut c = match self.candidate {
            Some(c) if c.room == here => c,
            _ => Candidate {
                room: here,
                since_s: t_s,
                evidence: 0.0,
                last_s: t_s,
                last_logit: logit,
            },
        };
        // The position held since the last one: that long a look at the last one's odds, one
        // look at most (a still wearer's position repeated a minute on is not a minute of
        // independent looks: the fading that put it there has not changed).
        c.evidence += c.last_logit * ((t_s - c.last_s).max(0.0) / LOOK_S).min(1.0);
        // Two positions in a row each sure on its own (not one jump of the estimate).
        let lq = (self.level / (1.0 - self.level)).ln();
        let both_sure = t_s > c.last_s && c.last_logit >= lq && logit >= lq;
        c.last_s = t_s;
        c.last_logit = logit;
        if c.evidence >= SURE || both_sure {
            last.to_s = c.since_s;
            self.visits.push(Visit {
                room: here,
                from_s: c.since_s,
                to_s: t_s,
                shown_s: t_s,
                known: told,
            });
            self.candidate = None;
        } else {
            self.candidate = Some(c);
        }
    }

    /// Notes the position at `t_s` (and where the beacons told it, if they did): whether it
    /// moved there from the last one at a walker's pace.
    fn walked_to(&mut self, t_s: f64, east: f64, north: f64, told: bool) -> bool {
        if told {
            self.told_at = Some((east, north));
        }
        let walking = self.last.is_some_and(|(t0, e0, n0)| {
            let dt = t_s - t0;
            dt > 0.0 && (east - e0).hypot(north - n0) >= WALKING_M_PER_S * dt
        });
        self.last = Some((t_s, east, north));
        walking
    }

    /// The stays so far, in time order (the last goes on).
    #[must_use]
    pub fn visits(&self) -> &[Visit] {
        &self.visits
    }

    /// The room now, and since when.
    #[must_use]
    pub fn current(&self) -> Option<&Visit> {
        self.visits.last()
    }

    /// The room at `t_s` (the stay holding it), if the positions reach that far.
    #[must_use]
    pub fn at(&self, t_s: f64) -> Option<Option<usize>> {
        let i = self.visits.partition_point(|v| v.from_s <= t_s);
        let v = self.visits.get(i.checked_sub(1)?)?;
        (t_s <= v.to_s).then_some(v.room)
    }
}

/// The stays along a track of (Unix s, east, north) points in time order.
#[must_use]
pub fn presence_of(rooms: &[Room], track: &[(f64, f64, f64)]) -> Presence {
    presence_of_sure(rooms, track, &[])
}

/// [`presence_of`] with each point's spread, m (a point without one is taken as
/// [`UNKNOWN_SPREAD_M`] sure).
#[must_use]
pub fn presence_of_sure(rooms: &[Room], track: &[(f64, f64, f64)], spread: &[f32]) -> Presence {
    presence_of_told(rooms, (track, spread), &Told::default())
}

/// [`presence_of_sure`] where the beacons' silences are known: no room changes on a
/// position a silent beacon would have told ([`Told::at`]).
#[must_use]
pub fn presence_of_told(rooms: &[Room], (track, spread): SureTrack<'_>, told: &Told) -> Presence {
    let mut p = Presence::default();
    for (i, &(t, e, n)) in track.iter().enumerate() {
        let s = spread.get(i).map_or(UNKNOWN_SPREAD_M, |s| f64::from(*s));
        p.push_told(rooms, t, e, n, s, told.at(t, e, n, s));
    }
    p
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::rooms::tests::square;

    /// Two rooms, a beacon in each; the west one silent from 100 s to 500 s.
    fn site() -> ([Room; 2], Told) {
        let rooms = [
            square("west", 0.0, 0.0, 10.0, 10.0),
            square("east", 10.0, 0.0, 20.0, 10.0),
        ];
        let told = Told::new(vec![
            ((5.0, 5.0), vec![(100.0, 500.0)]),
            ((15.0, 5.0), Vec::new()),
        ]);
        (rooms, told)
    }

    #[test]
    fn a_position_is_told_unless_its_nearest_beacon_is_silent() {
        let (_, told) = site();
        assert!(told.at(50.0, 2.0, 5.0, 0.0), "before the silence");
        assert!(!told.at(100.0, 2.0, 5.0, 0.0), "from its start");
        assert!(!told.at(499.0, 9.9, 5.0, 0.0));
        assert!(told.at(499.0, 10.1, 5.0, 0.0), "nearer the east beacon");
        assert!(
            !told.at(499.0, 10.4, 5.0, 0.5),
            "unsure enough to be nearer the west one"
        );
        assert!(told.at(499.0, 11.0, 5.0, 0.5), "sure enough not to be");
        assert!(!told.at(499.0, 14.0, 5.0, f64::NAN), "unsure without bound");
        assert!(
            told.at(600.0, 14.0, 5.0, f64::INFINITY),
            "nothing silent then"
        );
        assert!(told.at(500.0, 2.0, 5.0, 0.0), "heard again");
        assert!(
            Told::default().at(200.0, 2.0, 5.0, 3.0),
            "no beacons: dead reckoning tells"
        );
    }

    /// The site's beacons moved beside the wall: the west one (9, 5), silent from 100 s to
    /// 500 s, and the east one (19, 5).
    fn told_by_the_wall() -> Told {
        Told::new(vec![
            ((9.0, 5.0), vec![(100.0, 500.0)]),
            ((19.0, 5.0), Vec::new()),
        ])
    }

    /// Each stay's room, and whether the beacons told it.
    fn rooms_of(p: &Presence) -> Vec<(Option<usize>, bool)> {
        p.visits().iter().map(|v| (v.room, v.known)).collect()
    }

    /// The estimate of a wearer lying in the west room drifts east, past the wall, while the
    /// west beacon (beside the wall) is silent: the room is unknown near the east, never the
    /// east; told again, the east is known from then. The same drift with the beacon heard
    /// changes room as ever.
    #[test]
    fn a_silent_beacon_moves_nobody_into_the_next_room() {
        let (rooms, _) = site();
        let told = told_by_the_wall();
        let drift = |t: f64| {
            if t < 150.0 {
                5.0
            } else {
                (5.0 + (t - 150.0) * 0.1).min(12.0)
            }
        };
        let mut silent = Presence::default();
        for k in 0..200 {
            let t = f64::from(k) * 2.0;
            let e = drift(t);
            silent.push_told(&rooms, t, e, 5.0, 0.3, told.at(t, e, 5.0, 0.3));
        }
        // A drift (0.1 m/s) is not a walk: the west room holds until the position is past
        // the wall, and there it is unknown near the east.
        let v = silent.visits();
        assert_eq!(v.len(), 2, "{v:?}");
        assert_eq!(
            (v[1].room, v[1].known),
            (Some(1), false),
            "unknown, near east"
        );
        assert_eq!(v[1].sure_room(), None);
        assert_eq!(v[0].sure_room(), Some(Some(0)));
        // The beacon heard again at 500 s: the east room is told, and known from then.
        silent.push_told(
            &rooms,
            502.0,
            12.0,
            5.0,
            0.3,
            told.at(502.0, 12.0, 5.0, 0.3),
        );
        let v = silent.visits();
        assert_eq!(v.len(), 3, "{v:?}");
        assert_eq!((v[2].room, v[2].known, v[2].from_s), (Some(1), true, 502.0));
        // Heard all along, the same drift changes room to the east, known.
        let mut heard = Presence::default();
        for k in 0..200 {
            let t = f64::from(k) * 2.0;
            heard.push_sure(&rooms, t, drift(t), 5.0, 0.3);
        }
        assert_eq!(rooms_of(&heard), [(Some(0), true), (Some(1), true)]);
        // A position in the room it was surely in is that room, told or not, while it stays
        // where the beacons last told it (trembling by less than a metre).
        let mut stayed = Presence::default();
        for (t, e) in [(0.0, 5.0), (200.0, 5.5), (300.0, 4.6)] {
            stayed.push_told(&rooms, t, e, 5.0, 0.3, told.at(t, e, 5.0, 0.3));
        }
        assert_eq!(rooms_of(&stayed), [(Some(0), true)]);
        // Walking on in it, untold, the wearer may have gone next door unseen: unknown near
        // it, from the place two metres on; known again where a beacon that hears tells it.
        let mut walked = Presence::default();
        for (t, e) in [(0.0, 5.0), (200.0, 6.0), (202.0, 7.0), (600.0, 7.0)] {
            walked.push_told(&rooms, t, e, 5.0, 0.3, told.at(t, e, 5.0, 0.3));
        }
        assert_eq!(
            rooms_of(&walked),
            [(Some(0), true), (Some(0), false), (Some(0), true)]
        );
        assert!((walked.visits()[1].from_s - 202.0).abs() < 1e-9);
        // A wearer lying still while the estimate drifts 3 m over ten minutes keeps the room.
        let mut lying = Presence::default();
        for k in 0..=60 {
            let (t, e) = (f64::from(k) * 10.0, 5.0 + f64::from(k) * 0.05);
            lying.push_told(&rooms, t, e, 5.0, 0.3, told.at(t, e, 5.0, 0.3));
        }
        assert_eq!(rooms_of(&lying), [(Some(0), true)]);
    }

    /// Drifting back while still silent is unknown too (near the west): only a beacon that
    /// hears tells a room.
    #[test]
    fn a_drift_back_while_silent_is_unknown_too() {
        let (rooms, _) = site();
        let told = told_by_the_wall();
        let mut b = Presence::default();
        for (t, e) in [
            (0.0, 5.0),
            (200.0, 12.0),
            (202.0, 12.0),
            (300.0, 5.0),
            (302.0, 5.0),
        ] {
            b.push_told(&rooms, t, e, 5.0, 0.3, told.at(t, e, 5.0, 0.3));
        }
        assert_eq!(
            rooms_of(&b),
            [(Some(0), true), (Some(1), false), (Some(0), false)]
        );
    }

    /// An unsure estimate beside a silent beacon's part of the floor is not told, though its
    /// nearest beacon hears: the wearer may be on the silent one's side.
    #[test]
    fn an_unsure_estimate_near_a_silent_beacons_floor_is_not_told() {
        let (rooms, told) = site();
        // The west beacon (5, 5) silent from 100 s; the east one (15, 5) hears. At 11 m east
        // the east beacon is nearest; within 1.5 m of it the west one is, at 9.5 m.
        assert!(told.at(200.0, 11.0, 5.0, 0.5));
        assert!(!told.at(200.0, 11.0, 5.0, 1.5));
        // A walk from the east room into the west one, with beacons where the centre of
        // the last positions has the hearing one nearest: with the west beacon at (5, 5)
        // silent and a hearing one at (13, 5), 9.5 m east is nearest the hearing beacon
        // (a known room change by the centre alone), but within 1.5 m of it the silent one is.
        let told = Told::new(vec![
            ((5.0, 5.0), vec![(100.0, 500.0)]),
            ((13.0, 5.0), Vec::new()),
        ]);
        assert!(told.at(200.0, 9.5, 5.0, 0.0));
        assert!(!told.at(200.0, 9.5, 5.0, 1.5));
        let mut p = Presence::default();
        for (t, e) in [
            (0.0, 12.0),
            (200.0, 11.0),
            (202.0, 9.6),
            (203.0, 9.5),
            (204.0, 9.5),
        ] {
            p.push_told(&rooms, t, e, 5.0, 1.5, told.at(t, e, 5.0, 1.5));
        }
        let v: Vec<_> = p.visits().iter().map(|v| (v.room, v.known)).collect();
        assert_eq!(v.last(), Some(&(Some(0), false)), "{v:?}");
        assert!(!v.contains(&(Some(0), true)), "{v:?}");
    }
}
