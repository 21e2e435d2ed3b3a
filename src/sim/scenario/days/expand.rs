//! Expanding a template day into many (the rules are in the module's words, [`super`]).

use super::plan::{Timed, timeline_from, walk};
use super::{ANCHOR_S, Days, MIN_REST_S, OUTING_M, Vary, stream};
use crate::rng::Rng;
use crate::sim::scenario::{Activity, Scenario, Wearer};

/// A day, s.
pub const DAY_S: f64 = 86_400.0;
/// What a day's stream is drawn for ([`stream`]).
const DAY_DRAWS: u64 = 1;

/// What an item of the template is to the variation.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Kind {
    /// Sit, lie, unit off; anchored to the clock or not.
    Rest { anchored: bool },
    /// A walk somewhere.
    Trip,
    /// A walk for its own sake, back to its start.
    Outing,
    /// Walking or running in place.
    Exercise,
    /// A fall or near-miss, kept as it is.
    Other,
}

/// Which shift moves a rest's end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Shift {
    Wake,
    Bed,
    Own,
}

/// A wearer's template day, read once.
pub(super) struct Template<'a> {
    items: &'a [Activity],
    timed: Vec<Timed>,
    kinds: Vec<Kind>,
    shifts: Vec<Shift>,
    stride_m: f64,
    /// The usual day's steps over the expected steps of its outings and exercise (how much
    /// harder the outings must fall for the day to fall by a share).
    pub(super) leverage: f64,
    /// The share of the usual day's steps its trips take (the least a slowdown reaches).
    pub(super) trips_share: f64,
}

fn is_rest(a: &Activity) -> bool {
    matches!(
        a,
        Activity::Sit { .. } | Activity::Lie { .. } | Activity::TakeOff { .. }
    )
}

fn is_night(a: &Activity) -> bool {
    matches!(a, Activity::Lie { .. } | Activity::TakeOff { .. })
}

fn rest_s(a: &Activity) -> f64 {
    match a {
        Activity::Sit { s } | Activity::Lie { s } | Activity::TakeOff { s } => *s,
        _ => 0.0,
    }
}

fn with_s(a: &Activity, s: f64) -> Activity {
    match a {
        Activity::Sit { .. } => Activity::Sit { s },
        Activity::Lie { .. } => Activity::Lie { s },
        Activity::TakeOff { .. } => Activity::TakeOff { s },
        Activity::WalkInPlace { .. } => Activity::WalkInPlace { s },
        Activity::RunInPlace { .. } => Activity::RunInPlace { s },
        other => other.clone(),
    }
}

impl<'a> Template<'a> {
    /// Reads a wearer's schedule as a template day; what keeps it from repeating is named.
    pub(super) fn of(w: &'a Wearer, vary: &Vary) -> Result<Self, String> {
        let who = format!("days: wearer {} ({})", w.id, w.name);
        let items = w.schedule.as_slice();
        let Some(last) = items.len().checked_sub(1) else {
            return Err(format!(
                "{who}: the schedule is empty: there is no day to repeat"
            ));
        };
        let timed = timeline_from(w.stride_m, w.start, 0.0, items);
        let end = timed[last].to;
        if (end.0 - w.start.0).hypot(end.1 - w.start.1) > 0.05 {
            return Err(format!(
                "{who}: the day ends at ({:.1}, {:.1}), not where it begins ({:.1}, {:.1}): a \
                 day repeated must end where the next begins",
                end.0, end.1, w.start.0, w.start.1
            ));
        }
        let before_last = timed[last].start_s;
        if before_last > DAY_S - MIN_REST_S {
            return Err(format!(
                "{who}: the items before the last take {:.1} h: a day's schedule must fit in 24 h \
                 (its last item is stretched or cut to end at midnight)",
                before_last / 3600.0
            ));
        }
        let kinds: Vec<Kind> = items
            .iter()
            .zip(&timed)
            .map(|(a, t)| match a {
                a if is_rest(a) => Kind::Rest {
                    anchored: rest_s(a) >= ANCHOR_S,
                },
                Activity::Walk { .. } => {
                    let back = (t.to.0 - t.from.0).hypot(t.to.1 - t.from.1) < 0.01;
                    if back && t.walked_m >= OUTING_M {
                        Kind::Outing
                    } else {
                        Kind::Trip
                    }
                }
                Activity::WalkInPlace { .. } | Activity::RunInPlace { .. } => Kind::Exercise,
                _ => Kind::Other,
            })
            .collect();
        let shifts = shifts_of(items, &kinds);
        let (mut all, mut free) = (0.0, 0.0);
        for ((a, t), k) in items.iter().zip(&timed).zip(&kinds) {
            all += t.steps;
            free += match (k, a) {
                (Kind::Outing, Activity::Walk { laps, .. }) => {
                    let more = if *laps == 1 { vary.laps } else { 0.0 };
                    t.steps * (1.0 - vary.skip) * (1.0 + more / f64::from(*laps))
                }
                (Kind::Exercise, _) => t.steps * (1.0 - vary.skip),
                _ => 0.0,
            };
        }
        let fixed = all
            - items
                .iter()
                .zip(&timed)
                .zip(&kinds)
                .filter(|(_, k)| matches!(k, Kind::Outing | Kind::Exercise))
                .map(|((_, t), _)| t.steps)
                .sum::<f64>();
        let usual = fixed + free;
        Ok(Self {
            items,
            timed,
            kinds,
            shifts,
            stride_m: w.stride_m,
            leverage: if free > 0.0 {
                usual / free
            } else {
                f64::INFINITY
            },
            trips_share: if usual > 0.0 { fixed / usual } else { 1.0 },
        })
    }

    /// How far the outings and exercise fall (their share kept) for the day to fall to the
    /// share `f` of its usual steps.
    fn kept(&self, f: f64) -> f64 {
        if f >= 1.0 {
            1.0
        } else {
            (1.0 - (1.0 - f) * self.leverage).max(0.0)
        }
    }
}

/// Which rests move with the wake-up, which with the bedtime, which on their own.
fn shifts_of(items: &[Activity], kinds: &[Kind]) -> Vec<Shift> {
    let n = items.len();
    let mut shifts = vec![Shift::Own; n];
    let anchored = |i: usize| kinds[i] == Kind::Rest { anchored: true };
    if is_night(&items[0]) {
        shifts[0] = Shift::Wake;
        for (i, s) in shifts.iter_mut().enumerate().skip(1) {
            if anchored(i) {
                break;
            }
            *s = Shift::Wake;
        }
    }
    if n > 1 && is_night(&items[n - 1]) {
        let from = (1..n - 1).rev().find(|&i| anchored(i)).unwrap_or(1);
        for s in &mut shifts[from..n - 1] {
            *s = Shift::Bed;
        }
    }
    shifts
}

/// One day's draws for each template item: skip, laps, rounding, again, host, a normal.
type Draws = [f64; 6];

/// A normal deviate cut at ±2.5.
fn cut_normal(rng: &mut Rng) -> f64 {
    rng.normal().clamp(-2.5, 2.5)
}

/// Everything a wearer's day is built from: its template, variation, steps share and draws.
struct DayPlan<'t> {
    t: &'t Template<'t>,
    vary: Vary,
    /// The outings' and exercise's share kept (the slowdown).
    kept: f64,
    wake_s: f64,
    bed_s: f64,
    draws: Vec<Draws>,
}

impl DayPlan<'_> {
    /// The laps each outing walks today (0: skipped), and which rest hosts an outing again.
    fn outings(&self) -> (Vec<u32>, Vec<Option<usize>>) {
        let tpl = self.t;
        let n = tpl.items.len();
        let mut laps = vec![0u32; n];
        let mut host: Vec<Option<usize>> = vec![None; n];
        for (i, item) in tpl.items.iter().enumerate() {
            let Activity::Walk { laps: given, .. } = item else {
                continue;
            };
            if tpl.kinds[i] != Kind::Outing {
                laps[i] = *given;
                continue;
            }
            let [u_skip, u_laps, u_round, u_again, u_host, _] = self.draws[i];
            let mut today = f64::from(*given);
            if u_skip < self.vary.skip {
                today = 0.0;
            } else if u_laps < self.vary.laps {
                today += 1.0;
            } else if u_laps > 1.0 - self.vary.laps && today >= 2.0 {
                today -= 1.0;
            }
            laps[i] = (today * self.kept + u_round).floor() as u32;
            if u_again < self.vary.again * self.kept {
                let need = tpl.timed[i].end_s - tpl.timed[i].start_s + 1800.0;
                let from = tpl.timed[i].from;
                let hosts: Vec<usize> = (i + 1..n.saturating_sub(1))
                    .filter(|&j| {
                        let at = tpl.timed[j].from;
                        matches!(tpl.items[j], Activity::Sit { .. } | Activity::Lie { .. })
                            && tpl.shifts[j] == Shift::Own
                            && rest_s(&tpl.items[j]) >= need
                            && host[j].is_none()
                            && (at.0 - from.0).hypot(at.1 - from.1) < 0.01
                    })
                    .collect();
                if let Some(last) = hosts.len().checked_sub(1) {
                    let k = ((u_host * hosts.len() as f64) as usize).min(last);
                    host[hosts[k]] = Some(i);
                }
            }
        }
        (laps, host)
    }

    /// How long rest `i` lasts today when it begins at `clock` (scenario s) on the day that
    /// begins at `day_start`: to its end on the clock, moved by its shift and its own jitter
    /// (the last item: to midnight).
    fn rest_len(&self, i: usize, day_start: f64, clock: f64) -> f64 {
        let tpl = self.t;
        if i + 1 == tpl.items.len() {
            return (day_start + DAY_S - clock).max(MIN_REST_S);
        }
        let jitter = self.draws[i][5] * self.vary.rest_min * 60.0;
        let off = match tpl.shifts[i] {
            Shift::Wake if i == 0 => self.wake_s,
            Shift::Wake => self.wake_s + jitter,
            Shift::Bed => self.bed_s + jitter,
            Shift::Own => jitter,
        };
        let least = MIN_REST_S.min(rest_s(&tpl.items[i]));
        (day_start + tpl.timed[i].end_s + off - clock).max(least)
    }

    /// The day beginning at `day_start` (scenario s), from `clock`, into `out`; returns the
    /// clock at its end.
    fn build(&self, day_start: f64, mut clock: f64, out: &mut Vec<Activity>) -> f64 {
        let tpl = self.t;
        let (laps, host) = self.outings();
        let mut session_skipped = false;
        for (i, item) in tpl.items.iter().enumerate() {
            match tpl.kinds[i] {
                Kind::Rest { .. } => {
                    let len = self.rest_len(i, day_start, clock);
                    match host[i] {
                        Some(outing) => self.rest_with_outing(i, outing, len, out),
                        None => out.push(with_s(item, len)),
                    }
                    clock += len;
                }
                Kind::Outing => {
                    if let (Activity::Walk { path, .. }, today @ 1..) = (item, laps[i]) {
                        out.push(Activity::Walk {
                            path: path.clone(),
                            laps: today,
                        });
                        clock += walk(tpl.timed[i].from, path, today, tpl.stride_m).2;
                    }
                }
                Kind::Exercise => {
                    let [u_skip, .., normal] = self.draws[i];
                    if i == 0 || tpl.kinds[i - 1] != Kind::Exercise {
                        session_skipped = u_skip < self.vary.skip;
                    }
                    let secs = rest_of_exercise(item)
                        * (1.0 + self.vary.exercise * normal).clamp(0.5, 1.5)
                        * self.kept;
                    if !session_skipped && secs >= 1.0 {
                        out.push(with_s(item, secs));
                        clock += secs;
                    }
                }
                Kind::Trip | Kind::Other => {
                    out.push(item.clone());
                    clock += tpl.timed[i].end_s - tpl.timed[i].start_s;
                }
            }
        }
        let day_end = day_start + DAY_S;
        if tpl.items.last().is_some_and(|a| !is_rest(a)) && clock < day_end {
            out.push(Activity::Sit { s: day_end - clock });
            clock = day_end;
        }
        clock
    }

    /// Rest `at`, `len` s long, with outing `outing` done again in its middle (if it fits).
    fn rest_with_outing(&self, at: usize, outing: usize, len: f64, out: &mut Vec<Activity>) {
        let tpl = self.t;
        let (Activity::Walk { path, laps }, rest) = (&tpl.items[outing], &tpl.items[at]) else {
            return;
        };
        let walk_s = walk(tpl.timed[outing].from, path, *laps, tpl.stride_m).2;
        if len < walk_s + 2.0 * MIN_REST_S {
            out.push(with_s(rest, len));
            return;
        }
        let before = (len - walk_s) / 2.0;
        out.push(with_s(rest, before));
        out.push(tpl.items[outing].clone());
        out.push(with_s(rest, len - before - walk_s));
    }
}

fn rest_of_exercise(a: &Activity) -> f64 {
    match a {
        Activity::WalkInPlace { s } | Activity::RunInPlace { s } => *s,
        _ => 0.0,
    }
}

/// Joins rests of one kind that follow each other (a night across midnight, the sits either
/// side of a skipped outing): the simulation plays them the same.
fn merge(items: Vec<Activity>) -> Vec<Activity> {
    let mut out: Vec<Activity> = Vec::with_capacity(items.len());
    for a in items {
        match (out.last_mut(), &a) {
            (Some(Activity::Sit { s }), Activity::Sit { s: more })
            | (Some(Activity::Lie { s }), Activity::Lie { s: more })
            | (Some(Activity::TakeOff { s }), Activity::TakeOff { s: more }) => *s += more,
            _ => out.push(a),
        }
    }
    out
}

/// A wearer's days, one after the other, as one schedule (before the nights' visits).
pub(super) fn days_of(w: &Wearer, days: &Days, seed: u64) -> Result<Vec<Activity>, String> {
    if w.schedule.is_empty() {
        // A wearer without a day sits all month, as one without a day sits all day.
        return Ok(Vec::new());
    }
    let vary = days.vary_of(w.id);
    let t = Template::of(w, &vary)?;
    let mut out = Vec::new();
    let mut c = 0.0;
    for day in 1..=days.count {
        let mut rng = stream(seed, w.id, day, DAY_DRAWS);
        let wake_s = cut_normal(&mut rng) * vary.wake_min * 60.0;
        let bed_s = cut_normal(&mut rng) * vary.bed_min * 60.0;
        let draws = t
            .items
            .iter()
            .map(|_| {
                [
                    rng.f64(),
                    rng.f64(),
                    rng.f64(),
                    rng.f64(),
                    rng.f64(),
                    rng.normal(),
                ]
            })
            .collect();
        let plan = DayPlan {
            t: &t,
            vary,
            kept: t.kept(days.step_share(w.id, day)),
            wake_s,
            bed_s,
            draws,
        };
        c = plan.build(f64::from(day - 1) * DAY_S, c, &mut out);
    }
    Ok(merge(out))
}

/// A scenario with its days expanded into plain schedules (itself when it has none): the
/// duration becomes the days', each wearer's unit is charged once a day unless the wearer
/// says otherwise (`charged_every_h`), and the nights' visits and falls are in place.
pub fn expand(s: &Scenario) -> Result<Scenario, String> {
    let Some(days) = &s.days else {
        return Ok(s.clone());
    };
    days.check(s)?;
    let mut out = s.clone();
    out.duration_s = f64::from(days.count) * DAY_S;
    for w in &mut out.wearers {
        let items = days_of(w, days, s.seed)?;
        w.schedule = super::nights::insert(w, days, s.seed, items)?;
        if w.charged_every_h.is_none() {
            w.charged_every_h = Some(24.0);
        }
    }
    Ok(out)
}
