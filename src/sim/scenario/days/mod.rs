//! Scenarios of many days: each wearer's `schedule` is one day, midnight to midnight (the
//! template), repeated for `days.count` days with seeded day-to-day variation and the scripted
//! changes of the file. The days are expanded into one plain schedule when the file is read
//! ([`super::Scenario::from_ron`]), so the simulation, the truth and everything downstream run
//! as for one long day.
//!
//! ```ron
//! Scenario(
//!     name: "care-home-month",
//!     duration_s: 86400.0, // one day: the template each schedule describes
//!     days: Some(Days(
//!         count: 30,
//!         vary: Vary(wake_min: 20.0, bed_min: 25.0),
//!         residents: [Resident(wearer: 4, bathroom: [(36.0, 13.0), (1.5, 13.0)], night_visit: 0.15)],
//!         changes: [
//!             Slowdown(wearer: 2, from_day: 15, over_days: 7, to: 0.6),
//!             NightVisits(wearer: 4, from_day: 18, per_night: (2, 3)),
//!             Fall(wearer: 1, day: 9, at: "03:10", kind: fall_sideways, lie_s: 720.0),
//!         ],
//!     )),
//!     ...
//! )
//! ```
//!
//! Days are numbered from 1 (day 1 is the first). Day `d` of the template begins
//! `(d − 1) × 86400` s after `start_unix_s`, so a template written midnight to midnight should
//! start at a local midnight of the site. Each day's randomness is drawn from its own stream
//! (the scenario's seed, the wearer and the day), and a change only thins or adds to the draws
//! of the days it touches: a month with a change and the same month without it (the same
//! seed) are the same days, item for item, except where and after the change acts.
//!
//! How a template is read (the rules the variation follows):
//! * the day's first item, when it is `Lie` or `TakeOff`, is the night's end: its end is the
//!   **wake-up**; the day's last item, `Lie` or `TakeOff`, is the night's start (its start is
//!   the **bedtime**) and is stretched or cut to end at midnight;
//! * a `Sit`, `Lie` or `TakeOff` of [`ANCHOR_S`] or more is **anchored to the clock**: a care
//!   home runs to the clock (meals served at set times, the lounge's programme), so such a rest
//!   ends at its template time give or take `rest_min`, and absorbs what came before it (a
//!   later wake-up, an extra lap) — it is the next rest that gets shorter, not the whole day
//!   that slides;
//! * the items from the wake-up to the first anchored rest (washing, dressing) move with the
//!   wake-up; those from the last anchored rest before the bedtime to the bedtime (the evening
//!   wash) move with the bedtime;
//! * a `Walk` that ends where it began and covers at least [`OUTING_M`] is an **outing** (a
//!   walk for its own sake: laps of the corridor, a turn of the garden): it may be skipped, a
//!   lap longer or shorter, or done again later that day; every other walk is a **trip** (to a
//!   meal, to bed) that a day needs, and is kept;
//! * `WalkInPlace` and `RunInPlace` are **exercise**: their length varies, and a run of them
//!   (one session) is skipped as a whole, as an outing is;
//! * `Move` items (falls, near-misses) are kept as they are, every day.

use serde::{Deserialize, Serialize};

use crate::sim::moves::Move;

mod checks;
mod expand;
mod nights;
mod plan;

pub use expand::{DAY_S, expand};
pub use plan::{PlannedDay, Timed, by_day, timeline};

/// The most days a scenario may hold (a quarter of a year: weeks of trends, a few minutes a
/// simulated month).
pub const MAX_DAYS: u32 = 92;
/// The most items and waypoints the days of a scenario expand to, all wearers together (the
/// care home's month is under 10,000): a bigger file is refused rather than expanded into
/// gigabytes.
pub const MAX_EXPANDED: usize = 2_000_000;
/// A rest this long or longer (s) is anchored to the clock (45 min: a meal, a nap, the
/// lounge's morning; the short sits between two walks of a routine are not).
pub const ANCHOR_S: f64 = 2700.0;
/// A walk back to its start this long or longer (m) is an outing, not a trip.
pub const OUTING_M: f64 = 20.0;
/// The night, seconds of the day: from 23:00 to 06:00 the next morning (night visits fall in
/// it).
pub const NIGHT_S: (f64, f64) = (23.0 * 3600.0, 6.0 * 3600.0);
/// The shortest a rest item becomes when the variation squeezes it, s.
pub const MIN_REST_S: f64 = 60.0;

/// The many days of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Days {
    /// How many days (1 to [`MAX_DAYS`]).
    pub count: u32,
    /// How every wearer's days vary (a resident's own in [`Resident::vary`]).
    #[serde(default)]
    pub vary: Vary,
    /// Each wearer's way to the bathroom at night and how often they take it.
    #[serde(default)]
    pub residents: Vec<Resident>,
    /// The scripted changes and one-off events, in any order.
    #[serde(default)]
    pub changes: Vec<Change>,
}

/// How a wearer's days differ from each other. Each figure is what elderly residents' days
/// vary by: a care home's day is structured by its meals and rounds, so the times that vary
/// most are the ones a resident chooses (getting up, going to bed) and their own walks.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Vary {
    /// Standard deviation of the wake-up time, minutes (cut at 2.5 of it). 20: residents
    /// woken by the morning round still get up over an hour or so (±50 min at the cut), the
    /// time one chooses varying more than the meals the home sets.
    pub wake_min: f64,
    /// Standard deviation of the bedtime, minutes (cut at 2.5 of it). 25: a programme on the
    /// television, a visitor, tiredness.
    pub bed_min: f64,
    /// Standard deviation of the end of each other rest, minutes. 5: meals are served at set
    /// times and residents come to the table within minutes of them.
    pub rest_min: f64,
    /// Chance an outing (or an exercise session) is skipped on a day. 0.1: rain, a visitor,
    /// a tired day, about one day in ten.
    pub skip: f64,
    /// Chance an outing of laps goes one lap more, and (with two laps or more) the same chance
    /// it goes one lap fewer. 0.2.
    pub laps: f64,
    /// Chance an outing is done once more later that day (in a long rest that starts where
    /// the outing does). 0.05.
    pub again: f64,
    /// Standard deviation of an exercise session's length, as a share of it. 0.15.
    pub exercise: f64,
}

impl Default for Vary {
    fn default() -> Self {
        Self {
            wake_min: 20.0,
            bed_min: 25.0,
            rest_min: 5.0,
            skip: 0.1,
            laps: 0.2,
            again: 0.05,
            exercise: 0.15,
        }
    }
}

/// A wearer's nights: the way to the bathroom and how often they go.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Resident {
    /// The wearer's id.
    pub wearer: u16,
    /// The way from bed to the bathroom, waypoints (east, north) in metres, the last in the
    /// bathroom; the way back is the same reversed, to where the wearer lay.
    pub bathroom: Vec<(f64, f64)>,
    /// Chance of one visit to the bathroom on a night (23:00–06:00), at a time drawn across
    /// it. Getting up once a night to void (nocturia) is common in old age, so a resident's
    /// usual nights may hold one; two or more every night is what a change looks like.
    #[serde(default)]
    pub night_visit: f64,
    /// How long a visit stays in the bathroom, minutes: drawn between the two (default 3 to 8).
    #[serde(default = "default_stay")]
    pub stay_min: (f64, f64),
    /// This wearer's own variation instead of the scenario's.
    #[serde(default)]
    pub vary: Option<Vary>,
}

fn default_stay() -> (f64, f64) {
    (3.0, 8.0)
}

/// A scripted change of a wearer's days, or a one-off event.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Change {
    /// The wearer walks less: from `from_day` their day's steps fall evenly, over `over_days`
    /// days, to the share `to` of their usual day's, and stay there. The outings and exercise
    /// go first (fewer laps, more of them skipped, a shorter session), since the trips to
    /// meals and to bed remain; a share lower than the trips alone allow is refused. The pace
    /// is not slowed: the unit's firmware (the paper's detector) misses from a third to nearly
    /// all of the steps of the body model's slow gait (`docs/accuracy.md`, at the paper's
    /// threshold), so a slower pace would show the station a collapse of the steps, not a
    /// slowdown to the share asked for.
    Slowdown {
        /// The wearer's id.
        wearer: u16,
        /// The first day whose steps fall.
        from_day: u32,
        /// Days over which they fall (the share `to` is reached on the last of them).
        over_days: u32,
        /// The day's steps at the end, as a share of the usual day's (0 to 1).
        to: f64,
    },
    /// The wearer starts getting up at night: from `from_day`'s midnight, every night
    /// (23:00–06:00; the first night from its midnight) holds between `per_night.0` and
    /// `per_night.1` visits to the bathroom, spread across it (new-onset nocturia, a urinary
    /// infection, a heart failing: what a caregiver wants to hear of). A wearer's usual visits
    /// ([`Resident::night_visit`]) go on beside them.
    NightVisits {
        /// The wearer's id ([`Resident`] gives their way to the bathroom).
        wearer: u16,
        /// The first day (from its midnight).
        from_day: u32,
        /// The fewest and the most visits a night.
        per_night: (u32, u32),
        /// How long each stays in the bathroom, minutes (default: the resident's `stay_min`).
        #[serde(default)]
        stay_min: Option<(f64, f64)>,
    },
    /// A one-off fall on the way to the bathroom at night: on `day` at `at` (HH:MM, while the
    /// wearer lies in bed), the wearer walks to the bathroom, falls there (`kind`), stays as
    /// the fall left them for `lie_s` seconds, and walks back to bed.
    Fall {
        /// The wearer's id ([`Resident`] gives their way to the bathroom).
        wearer: u16,
        /// The day.
        day: u32,
        /// The time of day the wearer gets up, HH:MM or HH:MM:SS.
        at: String,
        /// Which fall (or near-miss).
        kind: Move,
        /// Seconds on the floor after it.
        lie_s: f64,
    },
}

impl Change {
    /// The wearer it changes.
    #[must_use]
    pub fn wearer(&self) -> u16 {
        match self {
            Self::Slowdown { wearer, .. }
            | Self::NightVisits { wearer, .. }
            | Self::Fall { wearer, .. } => *wearer,
        }
    }
}

impl Days {
    /// The share of a wearer's usual steps asked for on `day` (1-based): 1 before the
    /// wearer's [`Change::Slowdown`], falling evenly over its days to its share.
    #[must_use]
    pub fn step_share(&self, wearer: u16, day: u32) -> f64 {
        self.changes
            .iter()
            .find_map(|c| match c {
                Change::Slowdown {
                    wearer: w,
                    from_day,
                    over_days,
                    to,
                } if *w == wearer && day >= *from_day => {
                    let done = f64::from(day - from_day + 1) / f64::from((*over_days).max(1));
                    Some(1.0 - (1.0 - to) * done.min(1.0))
                }
                _ => None,
            })
            .unwrap_or(1.0)
    }

    /// The resident entry of a wearer, if any.
    #[must_use]
    pub fn resident(&self, wearer: u16) -> Option<&Resident> {
        self.residents.iter().find(|r| r.wearer == wearer)
    }

    /// The variation of a wearer's days.
    #[must_use]
    pub fn vary_of(&self, wearer: u16) -> Vary {
        self.resident(wearer)
            .and_then(|r| r.vary)
            .unwrap_or(self.vary)
    }
}

/// A generator for one wearer, one day and one purpose, from the scenario's seed: each its own
/// stream, so that what one day or one change draws leaves every other untouched.
#[must_use]
pub fn stream(seed: u64, wearer: u16, day: u32, purpose: u64) -> crate::rng::Rng {
    let key = (u64::from(wearer) << 40) ^ (u64::from(day) << 8) ^ purpose;
    let mut r = crate::rng::Rng::new(seed ^ key.wrapping_mul(0xD1B5_4A32_D192_ED03));
    r.next_u64();
    crate::rng::Rng::new(r.next_u64())
}
