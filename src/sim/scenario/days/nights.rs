//! The nights' visits to the bathroom (a resident's usual ones, a [`Change::NightVisits`]) and
//! the scripted falls on the way there, put into the expanded schedule where the wearer lies.

use super::expand::DAY_S;
use super::plan::timeline_from;
use super::{Change, Days, MIN_REST_S, NIGHT_S, stream};
use crate::sim::moves::Move;
use crate::sim::scenario::{Activity, Wearer};

/// What a night's stream is drawn for ([`stream`]).
const USUAL: u64 = 2;
const CHANGED: u64 = 3;
/// The least time between two visits of a night, s.
const VISIT_GAP_S: f64 = 600.0;

/// What happens in the bathroom.
#[derive(Clone, Copy, Debug, PartialEq)]
enum There {
    /// A stay of so many seconds.
    Stay(f64),
    /// A fall, then so many seconds on the floor.
    Fall(Move, f64),
}

/// A visit to put in: when the wearer gets up (scenario s), what happens there, and whether
/// it must find its place (a scripted fall) or may be dropped.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Visit {
    at_s: f64,
    there: There,
    must: bool,
}

/// Night `n` (1-based: the one ending on day `n`'s morning), scenario s, within the days.
fn night_window(n: u32, count: u32) -> (f64, f64) {
    let midnight = f64::from(n - 1) * DAY_S;
    let from = (midnight - (DAY_S - NIGHT_S.0)).max(0.0);
    let to = (midnight + NIGHT_S.1).min(f64::from(count) * DAY_S);
    (from, to)
}

fn draw_stay(rng: &mut crate::rng::Rng, (a, b): (f64, f64)) -> f64 {
    60.0 * (a + (b - a) * rng.f64())
}

/// Every visit of a wearer's nights, in time order.
fn visits(w: &Wearer, days: &Days, seed: u64) -> Result<Vec<Visit>, String> {
    let mut out = Vec::new();
    let resident = days.resident(w.id);
    for n in 1..=days.count {
        let (from, to) = night_window(n, days.count);
        if let Some(r) = resident {
            let mut rng = stream(seed, w.id, n, USUAL);
            let (go, when, stay) = (rng.f64(), rng.f64(), draw_stay(&mut rng, r.stay_min));
            if go < r.night_visit && to > from {
                out.push(Visit {
                    at_s: from + when * (to - from),
                    there: There::Stay(stay),
                    must: false,
                });
            }
        }
        for c in &days.changes {
            let Change::NightVisits {
                wearer,
                from_day,
                per_night: (least, most),
                stay_min,
            } = c
            else {
                continue;
            };
            let Some(r) = resident.filter(|_| *wearer == w.id && n >= *from_day) else {
                continue;
            };
            let stay_min = stay_min.unwrap_or(r.stay_min);
            let start = if n == *from_day {
                f64::from(n - 1) * DAY_S
            } else {
                from
            };
            let mut rng = stream(seed, w.id, n, CHANGED);
            let k = least + rng.below(u64::from(most - least + 1)) as u32;
            // Spread across the night: each visit in its own part of it.
            let part = (to - start) / f64::from(k.max(1));
            for j in 0..k {
                let when = rng.f64();
                let stay = draw_stay(&mut rng, stay_min);
                out.push(Visit {
                    at_s: start + part * (f64::from(j) + 0.8 * when),
                    there: There::Stay(stay),
                    must: false,
                });
            }
        }
    }
    for c in &days.changes {
        if let Change::Fall {
            wearer,
            day,
            at,
            kind,
            lie_s,
        } = c
            && *wearer == w.id
        {
            let at = crate::days::parse_time_of_day(at)?;
            out.push(Visit {
                at_s: f64::from(day - 1) * DAY_S + at,
                there: There::Fall(*kind, *lie_s),
                must: true,
            });
        }
    }
    out.sort_by(|a, b| a.at_s.total_cmp(&b.at_s));
    Ok(out)
}

/// The expanded schedule `items` with the wearer's night visits and falls in it. A visit
/// takes its time out of the `Lie` it is in, so nothing after it moves: the schedule is timed
/// once.
pub(super) fn insert(
    w: &Wearer,
    days: &Days,
    seed: u64,
    items: Vec<Activity>,
) -> Result<Vec<Activity>, String> {
    let Some(way) = days.resident(w.id).map(|r| r.bathroom.clone()) else {
        return Ok(items);
    };
    let timed = timeline_from(w.stride_m, w.start, 0.0, &items);
    // The visits placed: the item each is in, when it begins, the trip and its length.
    let mut placed: Vec<(usize, f64, Vec<Activity>, f64)> = Vec::new();
    let mut free_from = f64::NEG_INFINITY;
    for v in visits(w, days, seed)? {
        let at_s = v.at_s.max(free_from);
        let i = timed
            .partition_point(|t| t.start_s <= at_s)
            .saturating_sub(1);
        let place = timed
            .get(i)
            .filter(|t| t.holds(at_s) && matches!(items[i], Activity::Lie { .. }))
            .and_then(|t| {
                let trip = trip(&way, t.from, v.there);
                let long = timeline_from(w.stride_m, t.from, at_s, &trip)
                    .last()
                    .map_or(0.0, |x| x.end_s - at_s);
                // (A visit before it in the same item ended before `free_from`.)
                let fits = t.end_s - at_s >= long + MIN_REST_S && at_s - t.start_s >= MIN_REST_S;
                fits.then_some((trip, long))
            });
        match place {
            Some((trip, long)) => {
                placed.push((i, at_s, trip, long));
                free_from = at_s + long + VISIT_GAP_S;
            }
            None if v.must => {
                let day = (v.at_s / DAY_S).floor() + 1.0;
                let sec = v.at_s.rem_euclid(DAY_S).round() as u32;
                let clock = format!("{:02}:{:02}", sec / 3600, sec / 60 % 60);
                return Err(format!(
                    "days: changes: Fall of wearer {} on day {day} at {clock}: the wearer is not \
                     lying in bed then (Lie, with time to walk to the bathroom and back): a \
                     scripted fall is on a night's way to the bathroom",
                    w.id
                ));
            }
            None => {}
        }
    }
    let mut out = Vec::with_capacity(items.len() + 4 * placed.len());
    let mut next = placed.into_iter().peekable();
    for (i, item) in items.into_iter().enumerate() {
        if next.peek().is_none_or(|p| p.0 != i) {
            out.push(item);
            continue;
        }
        let mut from = timed[i].start_s;
        while let Some((_, at_s, trip, long)) = next.next_if(|p| p.0 == i) {
            out.push(Activity::Lie { s: at_s - from });
            out.extend(trip);
            from = at_s + long;
        }
        out.push(Activity::Lie {
            s: timed[i].end_s - from,
        });
    }
    Ok(out)
}

/// The way from `bed` to the bathroom, what happens there, and the way back.
fn trip(way: &[(f64, f64)], bed: (f64, f64), there: There) -> Vec<Activity> {
    let mut back: Vec<(f64, f64)> = way.iter().rev().skip(1).copied().collect();
    back.push(bed);
    vec![
        Activity::Walk {
            path: way.to_vec(),
            laps: 1,
        },
        match there {
            There::Stay(s) => Activity::Sit { s },
            There::Fall(kind, s) => Activity::Move { kind, s },
        },
        Activity::Walk {
            path: back,
            laps: 1,
        },
    ]
}
