//! Each resident against their own normal: for each kept day, each figure a care team watches
//! ([`Rule`]) is set against the same resident's usual range — the median and spread of the
//! days before it ([`Norms::window_days`], once [`Norms::learn_days`] of them are kept) — and a
//! departure that holds is a *change* ([`Change`]).
//!
//! **Why robust, and why three days.** A resident's days vary: a skipped outing, a late
//! breakfast, a night with a bathroom visit. The usual value is the median of the window and
//! its spread 1.4826 × the median absolute deviation (the standard deviation, were the days
//! normal; one odd day moves neither), floored by a least spread per figure ([`Rule::floor`]).
//! A drift needs two days in three at least [`Norms::z_clear`] out: one odd day does not
//! make one. Night visits are counts, mostly none: theirs is the Poisson tail of the count at the
//! resident's usual rate (at least [`MIN_VISIT_RATE`]), given as the z of a normal law with
//! that tail. A day's departure z is signed so that worse is positive. A change is raised when
//! the mean z of the last [`RUN_DAYS`] days reaches [`Norms::z_run`] (a drift the days agree
//! on: 1.5, a chance of 5 in 1,000 a day for days that vary as a normal law would, which over
//! a month's learnt days is about one false change in twenty resident-months a rule), for
//! fewer steps [`Norms::z_run_steps`] (1.0: a slowdown is the decline most worth hearing
//! early — walking less comes before falls and admissions — and it comes as a slide of a few
//! percent a day that no single day shows, so this rule spends most of the false-change budget:
//! about one in four resident-months, and all five rules together under one in two), or two
//! days in a row reach [`Norms::z_day`] (a sudden change that holds: 3.5; one odd day — an
//! exercise session skipped, a long bath — is not a change). Days that departed (their own
//! z and the day before's at least [`Norms::z_clear`], or within an open change) are kept out
//! of later days' usual range: a slow decline must not widen the range it is measured against.
//! A change is raised once, and the same again only after the figure has been back within its
//! usual range and [`Norms::window_days`] have passed (the team has heard; the new normal is
//! being learnt).
//!
//! Measured on synthetic months (the test in `norms_tests.rs`: days varying by a tenth of the steps, 20 min
//! of getting up, a night visit one night in four): new night visits are seen within 0–2 days
//! of their start; a slowdown to 60 % over a week within 5 days, a median of 3 (14 of 20
//! months within 3); 34 false changes in 80 resident-months, two at most in one. Other ways
//! to gather the days' evidence (Page's CUSUM, a scan over 1–5 days, a test matched to a
//! ramp, each standardised for the usual value's own uncertainty) were tried against this
//! rule on the same months at the same false-change rate (`scripts/norms-detectors.py`): none
//! saw the slowdown within three days in more of them.

use super::{DayFile, DaySummary};

/// Days whose mean departure makes a drift.
pub const RUN_DAYS: usize = 3;

/// The least usual rate of night visits, a night (one in ten nights: a resident never seen
/// up at night is not certain never to be).
pub const MIN_VISIT_RATE: f64 = 0.1;

/// The chance of at least `k` events where `rate` are expected (Poisson), as the z of a normal
/// law with that upper tail (0 when `k` is no more than expected).
pub(crate) fn poisson_z(k: f64, rate: f64) -> f64 {
    let k = k.round().max(0.0) as u32;
    if f64::from(k) <= rate {
        return 0.0;
    }
    // P(X >= k) = 1 - sum_{j<k} e^-rate rate^j / j!
    let mut term = (-rate).exp();
    let mut below = 0.0;
    for j in 0..k {
        below += term;
        term *= rate / f64::from(j + 1);
    }
    let tail = (1.0 - below).max(1e-12);
    // The normal law's z with that tail, by bisection on its CDF.
    let (mut lo, mut hi) = (0.0_f64, 8.0_f64);
    for _ in 0..60 {
        let mid = f64::midpoint(lo, hi);
        if 1.0 - crate::algo::fusion::normal_cdf(mid) > tail {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// What is watched, each with which way is worse.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Rule {
    /// Fewer steps.
    FewerSteps,
    /// Up later in the morning.
    LaterUp,
    /// More bathroom visits at night.
    MoreNightVisits,
    /// Longer in the bathroom.
    LongerInBathroom,
    /// Less time out of their own room (the room they spend most of their days in).
    LessOutOfRoom,
}

impl Rule {
    /// Every rule.
    pub const ALL: [Self; 5] = [
        Self::FewerSteps,
        Self::LaterUp,
        Self::MoreNightVisits,
        Self::LongerInBathroom,
        Self::LessOutOfRoom,
    ];

    /// In words, for a change ("fewer steps").
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::FewerSteps => "fewer steps",
            Self::LaterUp => "up later",
            Self::MoreNightVisits => "more bathroom visits at night",
            Self::LongerInBathroom => "longer in the bathroom",
            Self::LessOutOfRoom => "less time out of their room",
        }
    }

    /// +1 when more is worse, −1 when less is.
    fn worse(self) -> f64 {
        match self {
            Self::FewerSteps | Self::LessOutOfRoom => -1.0,
            Self::LaterUp | Self::MoreNightVisits | Self::LongerInBathroom => 1.0,
        }
    }

    /// The least spread of its usual range, given the usual value: steps and time out of the
    /// room vary by a tenth from day to day at the least; getting up by a quarter of an hour
    /// (a breakfast); a night by one visit in two; the bathroom by five minutes.
    #[must_use]
    pub fn floor(self, usual: f64) -> f64 {
        match self {
            Self::FewerSteps | Self::LessOutOfRoom => (0.1 * usual.abs()).max(1.0),
            Self::LaterUp => 15.0,
            Self::MoreNightVisits => 0.5,
            Self::LongerInBathroom => 5.0,
        }
    }

    /// "1234 steps", "07:42", "2 visits", "35 min".
    #[must_use]
    pub fn show(self, v: f64) -> String {
        match self {
            Self::FewerSteps => format!("{v:.0} steps"),
            Self::LaterUp => {
                let m = v.round().max(0.0) as u32;
                format!("{:02}:{:02}", m / 60, m % 60)
            }
            Self::MoreNightVisits => format!("{v:.1} visits"),
            Self::LongerInBathroom | Self::LessOutOfRoom => format!("{v:.0} min"),
        }
    }
}

/// A site's thresholds (the defaults are [`Norms::default`]'s, with their reasons above).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Norms {
    /// Days kept before anything is compared (the learning phase).
    pub learn_days: usize,
    /// The usual range is of at most this many days before.
    pub window_days: usize,
    /// Mean departure of the last [`RUN_DAYS`] days that is a change (every rule but fewer
    /// steps).
    pub z_run: f64,
    /// Mean departure of the last [`RUN_DAYS`] days of fewer steps that is a change: lower
    /// than [`Norms::z_run`], a slowdown being the decline most worth hearing early.
    pub z_run_steps: f64,
    /// A departure two days in a row that is a change.
    pub z_day: f64,
    /// Departure under which a change is over (and may be raised again).
    pub z_clear: f64,
}

impl Default for Norms {
    fn default() -> Self {
        Self {
            learn_days: 14,
            window_days: 28,
            z_run: 1.5,
            z_run_steps: 1.0,
            z_day: 3.5,
            z_clear: 1.0,
        }
    }
}

impl Norms {
    /// The mean departure of the last [`RUN_DAYS`] days that is a change of `rule`.
    #[must_use]
    pub fn run_for(&self, rule: Rule) -> f64 {
        if rule == Rule::FewerSteps {
            self.z_run_steps
        } else {
            self.z_run
        }
    }

    /// Whether the thresholds make sense: a learning phase of 1 to 3650 days within the
    /// window, and departures finite and above zero.
    ///
    /// # Errors
    /// The first that does not, in words.
    pub fn check(&self) -> Result<(), String> {
        if !(1..=3650).contains(&self.learn_days) {
            return Err(format!(
                "learn_days {} must be in 1..=3650",
                self.learn_days
            ));
        }
        if !(self.learn_days..=3650).contains(&self.window_days) {
            return Err(format!(
                "window_days {} must be in learn_days..=3650 ({}..=3650)",
                self.window_days, self.learn_days
            ));
        }
        for (name, v) in [
            ("z_run", self.z_run),
            ("z_run_steps", self.z_run_steps),
            ("z_day", self.z_day),
            ("z_clear", self.z_clear),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 20.0) {
                return Err(format!("{name} {v} must be above 0 and at most 20"));
            }
        }
        Ok(())
    }
}

/// A resident's figure departing from their normal.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Change {
    /// Node id.
    pub wearer: u16,
    /// Name.
    pub name: String,
    /// The day it was seen on, YYYY-MM-DD.
    pub date: String,
    /// Which figure.
    pub rule: Rule,
    /// The figure: that day's, or the mean of the last [`RUN_DAYS`] for a drift.
    pub value: f64,
    /// The usual value (median of the window) and its spread.
    pub usual: f64,
    /// The spread.
    pub spread: f64,
    /// The departure, in spreads (worse positive).
    pub z: f64,
    /// In words: "fewer steps: 1240 steps (3-day mean), usually 2050 (1850–2250)".
    pub text: String,
}

/// A day's figure for a rule on `day` (`None`: not known that day — not up, or no room of
/// their own yet).
fn figure(rule: Rule, s: &DaySummary, day: &DayFile, own_room: Option<&str>) -> Option<f64> {
    match rule {
        Rule::FewerSteps => Some(s.steps as f64),
        // The clock's minutes after the day's midnight (07:00 is 420 on the days the clocks
        // change too).
        Rule::LaterUp => s.up_s.map(|up| day.clock_min(up)),
        Rule::MoreNightVisits => Some(f64::from(s.night_bathroom_visits)),
        Rule::LongerInBathroom => Some(s.bathroom_min),
        Rule::LessOutOfRoom => {
            let own = own_room?;
            let all: f64 = s.rooms.iter().map(|r| r.1).sum();
            let in_own: f64 = s.rooms.iter().filter(|r| r.0 == own).map(|r| r.1).sum();
            Some(all - in_own)
        }
    }
}

/// The median (NaN of none).
pub(crate) fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n == 0 {
        return f64::NAN;
    }
    if n % 2 == 1 {
        v[n / 2]
    } else {
        f64::midpoint(v[n / 2 - 1], v[n / 2])
    }
}

/// The usual value and spread of some days' figures.
fn usual(rule: Rule, values: &[f64]) -> (f64, f64) {
    let mut v = values.to_vec();
    let m = median(&mut v);
    let mut dev: Vec<f64> = values.iter().map(|x| (x - m).abs()).collect();
    let mad = median(&mut dev);
    (m, (1.4826 * mad).max(rule.floor(m)))
}

/// One resident's days, in date order: (date, the day's file, the resident's summary).
type Series<'a> = Vec<(&'a str, &'a DayFile, &'a DaySummary)>;

/// The changes over kept days (in date order), each raised on the day it is seen.
#[must_use]
pub fn changes(days: &[DayFile], norms: &Norms) -> Vec<Change> {
    let mut out = Vec::new();
    for series in by_resident(days).values() {
        for rule in Rule::ALL {
            resident_changes(series, rule, norms, &mut out);
        }
    }
    out.sort_by(|a, b| a.date.cmp(&b.date).then(a.wearer.cmp(&b.wearer)));
    out
}

/// Each resident's days, in the order kept.
fn by_resident(days: &[DayFile]) -> std::collections::BTreeMap<u16, Series<'_>> {
    let mut by: std::collections::BTreeMap<u16, Series<'_>> = std::collections::BTreeMap::new();
    for d in days {
        for s in &d.residents {
            by.entry(s.wearer)
                .or_default()
                .push((d.date.as_str(), d, s));
        }
    }
    by
}

/// A resident's figure on one kept day against their usual range then: the very range a
/// change is raised against ([`changes`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Usual {
    /// The day, YYYY-MM-DD.
    pub date: String,
    /// Its local midnight, Unix s.
    pub day_start_s: f64,
    /// That day's figure (`None`: not known that day).
    pub value: Option<f64>,
    /// The usual value and its spread (`None`: still learning, or the day not fairly heard).
    pub usual: Option<(f64, f64)>,
    /// The day's departure, in spreads, worse positive.
    pub z: Option<f64>,
}

/// A resident's figure for `rule` on each day kept, with the usual range it was measured
/// against (the days that departed kept out of it, as for the changes).
#[must_use]
pub fn usual_ranges(days: &[DayFile], wearer: u16, rule: Rule, norms: &Norms) -> Vec<Usual> {
    by_resident(days)
        .get(&wearer)
        .map(|series| series_usual(series, rule, norms, &mut Vec::new()))
        .unwrap_or_default()
}

/// Each resident's figures against their usual ranges, by resident and rule.
pub type Ranges = std::collections::BTreeMap<(u16, Rule), Vec<Usual>>;

/// Every resident's figures against their usual ranges, by resident and rule, and the
/// changes (as [`changes`] gives them): one pass over the days.
#[must_use]
pub fn usual_ranges_all(days: &[DayFile], norms: &Norms) -> (Ranges, Vec<Change>) {
    let mut out = std::collections::BTreeMap::new();
    let mut found = Vec::new();
    for (wearer, series) in &by_resident(days) {
        for rule in Rule::ALL {
            out.insert(
                (*wearer, rule),
                series_usual(series, rule, norms, &mut found),
            );
        }
    }
    found.sort_by(|a, b| a.date.cmp(&b.date).then(a.wearer.cmp(&b.wearer)));
    (out, found)
}

/// One resident's days against their usual range for `rule`; their changes into `found`.
fn series_usual(
    series: &Series<'_>,
    rule: Rule,
    norms: &Norms,
    found: &mut Vec<Change>,
) -> Vec<Usual> {
    let departures = resident_changes(series, rule, norms, found);
    // The days' own figures, their own room that of all the days kept.
    let own = own_room(series);
    series
        .iter()
        .zip(departures)
        .map(|(&(date, day, s), d)| Usual {
            date: date.to_owned(),
            day_start_s: day.day_start_s,
            value: figure(rule, s, day, own.as_deref()),
            usual: d.as_ref().map(|d| (d.m, d.sd)),
            z: d.map(|d| d.z),
        })
        .collect()
}

/// The room a resident spends most of their days in, over some days.
fn own_room(days: &[(&str, &DayFile, &DaySummary)]) -> Option<String> {
    let mut by: Vec<(String, f64)> = Vec::new();
    for (_, _, s) in days {
        for (r, m) in &s.rooms {
            match by.iter_mut().find(|b| b.0 == *r) {
                Some(b) => b.1 += m,
                None => by.push((r.clone(), *m)),
            }
        }
    }
    by.into_iter()
        .filter(|b| b.0 != "outside" && !b.0.starts_with("unknown"))
        .max_by(|a, b| a.1.total_cmp(&b.1))
        .map(|b| b.0)
}

/// Day `i`'s figure against the usual range of the days before it that had not departed.
#[derive(Clone, Copy, Debug)]
struct Departure {
    x: f64,
    m: f64,
    sd: f64,
    z: f64,
    /// The usual rate of night visits (for their run).
    rate: f64,
}

fn departure(
    series: &Series<'_>,
    i: usize,
    rule: Rule,
    norms: &Norms,
    departed: &[bool],
) -> Option<Departure> {
    let kept: Vec<usize> = (0..i)
        .rev()
        .filter(|&k| !departed[k])
        .take(norms.window_days)
        .collect();
    if kept.len() < norms.learn_days {
        return None;
    }
    // A day mostly not heard (the unit left off) says nothing of the resident.
    let usual_heard = median(
        &mut kept
            .iter()
            .map(|&k| f64::from(series[k].2.heard_min))
            .collect::<Vec<_>>(),
    );
    let fair = |k: usize| f64::from(series[k].2.heard_min) >= 0.75 * usual_heard;
    let own = own_room(&kept.iter().map(|&k| series[k]).collect::<Vec<_>>());
    let value = |k: usize| {
        let (_, day, s) = series[k];
        figure(rule, s, day, own.as_deref())
    };
    let base: Vec<f64> = kept
        .iter()
        .filter(|&&k| fair(k))
        .filter_map(|&k| value(k))
        .collect();
    if base.len() < norms.learn_days {
        return None;
    }
    let x = value(i).filter(|_| fair(i))?;
    let (m, sd) = usual(rule, &base);
    let rate = (base.iter().sum::<f64>() / base.len() as f64).max(MIN_VISIT_RATE);
    let z = match rule {
        // Visits are counts, mostly none: their departure is the Poisson tail of the
        // night's count at the resident's usual rate, as the normal law's z.
        Rule::MoreNightVisits => poisson_z(x, rate),
        _ => rule.worse() * (x - m) / sd,
    };
    Some(Departure { x, m, sd, z, rate })
}

/// The changes of one resident's figure, into `out`; and each day's departure (`None`: still
/// learning, or not fairly heard).
fn resident_changes(
    series: &Series<'_>,
    rule: Rule,
    norms: &Norms,
    out: &mut Vec<Change>,
) -> Vec<Option<Departure>> {
    // Days that departed from the usual (their own and the day before both at least
    // `z_clear` out, or within an open change) are kept out of later days' usual range: a
    // slow decline must not widen the range it is measured against.
    let mut departed = vec![false; series.len()];
    let mut zs: Vec<(usize, f64, f64)> = Vec::new();
    let mut open = false;
    // The last change raised, by index: the same is not raised again within the window (the
    // team has heard; the new normal is being learnt).
    let mut raised: Option<usize> = None;
    let mut each = vec![None; series.len()];
    for i in 0..series.len() {
        let Some(d) = departure(series, i, rule, norms, &departed) else {
            continue;
        };
        each[i] = Some(d);
        let Departure { x, m, sd, z, rate } = d;
        let prev = zs.last().filter(|p| p.0 + 1 == i).map(|p| p.1);
        zs.push((i, z, x));
        if z >= norms.z_clear && (open || prev.is_some_and(|p| p >= norms.z_clear)) {
            departed[i] = true;
            departed[i - 1] |= prev.is_some();
        }
        let last: Vec<&(usize, f64, f64)> = zs.iter().rev().take(RUN_DAYS).collect();
        let run = last.len() == RUN_DAYS && last.iter().all(|r| r.0 + RUN_DAYS > i);
        let run_z = if rule == Rule::MoreNightVisits {
            poisson_z(
                last.iter().map(|r| r.2).sum::<f64>(),
                rate * last.len() as f64,
            ) / (last.len() as f64).sqrt()
        } else {
            last.iter().map(|r| r.1).sum::<f64>() / last.len() as f64
        };
        let run_x = last.iter().map(|r| r.2).sum::<f64>() / last.len() as f64;
        if open {
            open = z >= norms.z_clear;
            continue;
        }
        if raised.is_some_and(|r| i < r.saturating_add(norms.window_days)) {
            continue;
        }
        // A drift is days that agree: most of them out, not one odd day pulling the mean.
        let agree = last.iter().filter(|r| r.1 >= norms.z_clear).count() * 3 >= RUN_DAYS * 2;
        let (value, z_shown, what) = if run && agree && run_z >= norms.run_for(rule) {
            (run_x, run_z, format!(" ({RUN_DAYS}-day mean)"))
        } else if z >= norms.z_day && prev.is_some_and(|p| p >= norms.z_day) {
            (x, z, String::new())
        } else {
            continue;
        };
        open = true;
        raised = Some(i);
        departed[i] = true;
        let day = &series[i];
        out.push(Change {
            wearer: day.2.wearer,
            name: day.2.name.clone(),
            date: day.0.to_owned(),
            rule,
            value,
            usual: m,
            spread: sd,
            z: z_shown,
            text: format!(
                "{}: {}{what}, usually {} ({}–{})",
                rule.label(),
                rule.show(value),
                rule.show(m),
                rule.show((m - sd).max(0.0))
                    .split(' ')
                    .next()
                    .unwrap_or_default(),
                rule.show(m + sd).split(' ').next().unwrap_or_default()
            ),
        });
    }
    each
}

#[cfg(test)]
#[path = "norms_tests.rs"]
mod tests;
