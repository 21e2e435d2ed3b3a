//! A schedule on the clock, estimated as the simulator will play it: what the expansion of
//! days anchors its items by, and what tests read a schedule's days from without simulating.

use crate::sim::body::Motion;
use crate::sim::scenario::{Activity, Wearer};

/// One item of a schedule on the clock. A walk is timed at the ordinary cadence (a step every
/// 1/1.8 s, the next item starting with the step that ends the path); the simulation's own
/// jitter of each step's length averages out, so a day drifts by well under a second.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Timed {
    /// When the item starts, scenario s.
    pub start_s: f64,
    /// When it ends, scenario s.
    pub end_s: f64,
    /// Where the wearer is when it starts (east, north), m.
    pub from: (f64, f64),
    /// Where it ends, m.
    pub to: (f64, f64),
    /// Steps taken in it (a walk's, or in place at the cadence).
    pub steps: f64,
    /// Metres walked along a path.
    pub walked_m: f64,
}

impl Timed {
    /// Whether the item holds scenario time `t_s`.
    #[must_use]
    pub fn holds(&self, t_s: f64) -> bool {
        (self.start_s..self.end_s).contains(&t_s)
    }
}

/// A walk from `from` along `path`, `laps` times: its length (m), steps, duration (s) and
/// where it ends.
#[must_use]
pub fn walk(
    from: (f64, f64),
    path: &[(f64, f64)],
    laps: u32,
    stride_m: f64,
) -> (f64, f64, f64, (f64, f64)) {
    let mut at = from;
    let mut len = 0.0;
    for _ in 0..laps {
        for &p in path {
            len += (p.0 - at.0).hypot(p.1 - at.1);
            at = p;
        }
    }
    // A step begins at once and each moves a stride: the path ends with its ceil(L / stride)th
    // step, when the next item begins.
    let steps = (len / stride_m - 1e-9).ceil().max(1.0);
    let dur = (steps - 1.0) / Motion::Walking.cadence_hz();
    (len, steps, dur, at)
}

/// A wearer's schedule on the clock from scenario time 0 and the wearer's start, one
/// [`Timed`] for each item.
#[must_use]
pub fn timeline(w: &Wearer, schedule: &[Activity]) -> Vec<Timed> {
    timeline_from(w.stride_m, w.start, 0.0, schedule)
}

/// [`timeline`] from time `t0` and position `at`.
#[must_use]
pub fn timeline_from(
    stride_m: f64,
    mut at: (f64, f64),
    t0: f64,
    schedule: &[Activity],
) -> Vec<Timed> {
    let mut t = t0;
    let mut out = Vec::with_capacity(schedule.len());
    for a in schedule {
        let (dur, steps, walked, to) = match a {
            Activity::Sit { s } | Activity::Lie { s } | Activity::TakeOff { s } => {
                (*s, 0.0, 0.0, at)
            }
            Activity::WalkInPlace { s } => (*s, s * Motion::Walking.cadence_hz(), 0.0, at),
            Activity::RunInPlace { s } => (*s, s * Motion::Running.cadence_hz(), 0.0, at),
            Activity::Move { kind, s } => (kind.duration_s() + s, 0.0, 0.0, at),
            Activity::Walk { path, laps } => {
                let (len, steps, dur, end) = walk(at, path, *laps, stride_m);
                (dur, steps, len, end)
            }
        };
        out.push(Timed {
            start_s: t,
            end_s: t + dur,
            from: at,
            to,
            steps,
            walked_m: walked,
        });
        t += dur;
        at = to;
    }
    out
}

/// What a wearer's schedule does on one day, read from its estimate on the clock
/// ([`timeline`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlannedDay {
    /// When the wearer got up, s of the day: the end of the last lying (`Lie`, `TakeOff`)
    /// that ends before 11:00 (a night's visits come before it).
    pub wake_s: Option<f64>,
    /// When the wearer went to bed, s of the day: the start of the last lying that starts
    /// between 18:00 and 23:00.
    pub bed_s: Option<f64>,
    /// Steps of the items that start that day.
    pub steps: f64,
    /// Metres walked along paths in them.
    pub walked_m: f64,
    /// Walks from where the wearer sleeps (`start`) into the bathroom (`in_bathroom`) that
    /// start in the night ending on this day's morning (23:00 the day before to 06:00).
    pub night_visits: u32,
}

/// A wearer's schedule, day by day for `count` days from scenario time 0.
#[must_use]
pub fn by_day(
    w: &Wearer,
    schedule: &[Activity],
    in_bathroom: impl Fn((f64, f64)) -> bool,
    count: u32,
) -> Vec<PlannedDay> {
    let timed = timeline(w, schedule);
    let day_s = super::DAY_S;
    let at_bed = |p: (f64, f64)| (p.0 - w.start.0).hypot(p.1 - w.start.1) < 0.01;
    (0..count)
        .map(|d| {
            let d0 = f64::from(d) * day_s;
            let lying = |a: &Activity| matches!(a, Activity::Lie { .. } | Activity::TakeOff { .. });
            let items = || timed.iter().zip(schedule);
            let of_day = |t: &Timed| (d0..d0 + day_s).contains(&t.start_s);
            let night = (d0 - (day_s - super::NIGHT_S.0), d0 + super::NIGHT_S.1);
            PlannedDay {
                wake_s: items()
                    .filter(|(t, a)| lying(a) && (d0..d0 + 11.0 * 3600.0).contains(&t.end_s))
                    .map(|(t, _)| t.end_s - d0)
                    .next_back(),
                bed_s: items()
                    .filter(|(t, a)| {
                        lying(a) && (d0 + 18.0 * 3600.0..d0 + 23.0 * 3600.0).contains(&t.start_s)
                    })
                    .map(|(t, _)| t.start_s - d0)
                    .next_back(),
                steps: items()
                    .filter(|(t, _)| of_day(t))
                    .map(|(t, _)| t.steps)
                    .sum(),
                walked_m: items()
                    .filter(|(t, _)| of_day(t))
                    .map(|(t, _)| t.walked_m)
                    .sum(),
                night_visits: items()
                    .filter(|(t, a)| {
                        matches!(a, Activity::Walk { .. })
                            && (night.0..night.1).contains(&t.start_s)
                            && at_bed(t.from)
                            && in_bathroom(t.to)
                    })
                    .count() as u32,
            }
        })
        .collect()
}
