//! A resident's night against their own normal: tonight's bathroom visits and minutes up, each
//! against the usual range of the nights of the days kept before it — the median and spread of
//! the last [`Norms::window_days`] (once [`Norms::learn_days`] are kept; a day mostly not heard
//! left out), as [`crate::history::norms`] reckons a resident's normal. A day file's night
//! figures are of its own midnight to 07:00 and 22:00 to midnight (two nights' halves): a night
//! a day, so their usual value is a night's.
//!
//! Tonight is *unusual* when it departs by [`UNUSUAL_Z`] or more, worse being more: visits are
//! counts, mostly none, so theirs is the Poisson tail at the resident's usual rate (at least
//! [`MIN_VISIT_RATE`]); minutes up are the spread's multiple, the spread at least
//! [`UP_FLOOR_MIN`] minutes. One night is not a change (the days kept say when one is): it is
//! something for the next shift to know.

use crate::history::DayFile;
use crate::history::norms::{MIN_VISIT_RATE, Norms, median, poisson_z};

/// A night this far out (in spreads, or the normal law's z of its Poisson tail) is unusual: by
/// chance one night in 40 for a resident whose nights vary as a normal law would.
pub const UNUSUAL_Z: f64 = 2.0;

/// The least spread of minutes up at night, min (a night up a little longer is not news).
pub const UP_FLOOR_MIN: f64 = 5.0;

/// Tonight's figures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Tonight {
    /// Bathroom visits begun in the shift.
    pub bathroom_visits: u32,
    /// Minutes with steps.
    pub up_min: u32,
}

/// One figure against its usual range.
#[derive(Clone, Debug, PartialEq)]
pub struct Figure {
    /// What ("bathroom visits", "minutes up").
    pub what: &'static str,
    /// Tonight's.
    pub tonight: f64,
    /// The usual (median of the nights kept).
    pub usual: f64,
    /// The usual range: the usual less and plus a spread (not under 0).
    pub low: f64,
    /// Its top.
    pub high: f64,
    /// Tonight departs by [`UNUSUAL_Z`] or more, more than usual.
    pub unusual: bool,
}

/// A resident's night against their normal.
#[derive(Clone, Debug, PartialEq)]
pub enum Normal {
    /// Too few days kept to know it yet: how many there are, and how many it takes.
    Learning {
        /// Days kept (heard enough).
        days: usize,
        /// Days it takes ([`Norms::learn_days`]).
        need: usize,
    },
    /// Each figure against its usual range, over this many days.
    Known {
        /// Days the range is of.
        days: usize,
        /// The figures.
        figures: Vec<Figure>,
    },
    /// Not a night shift: the days kept know the resident's nights only.
    NightOnly,
}

impl Normal {
    /// The figures out of their usual range.
    #[must_use]
    pub fn unusual(&self) -> Vec<&Figure> {
        match self {
            Self::Known { figures, .. } => figures.iter().filter(|f| f.unusual).collect(),
            _ => Vec::new(),
        }
    }
}

/// Resident `wearer`'s night starting on `date` (YYYY-MM-DD) against the days kept before it.
#[must_use]
pub fn against(
    wearer: u16,
    tonight: Tonight,
    date: &str,
    days: &[DayFile],
    norms: &Norms,
) -> Normal {
    let mut before: Vec<&crate::history::DaySummary> = days
        .iter()
        .filter(|d| d.date.as_str() < date)
        .filter_map(|d| d.residents.iter().find(|r| r.wearer == wearer))
        .collect();
    if before.len() > norms.window_days {
        before.drain(..before.len() - norms.window_days);
    }
    // A day mostly not heard (the unit left off) says nothing of the resident.
    let usual_heard = median(
        &mut before
            .iter()
            .map(|s| f64::from(s.heard_min))
            .collect::<Vec<_>>(),
    );
    before.retain(|s| f64::from(s.heard_min) >= 0.75 * usual_heard);
    if before.len() < norms.learn_days.max(1) {
        return Normal::Learning {
            days: before.len(),
            need: norms.learn_days.max(1),
        };
    }
    let visits: Vec<f64> = before
        .iter()
        .map(|s| f64::from(s.night_bathroom_visits))
        .collect();
    let up: Vec<f64> = before
        .iter()
        .map(|s| f64::from(s.night_active_min))
        .collect();
    let visits_fig = {
        let (m, sd) = usual(&visits, 0.5);
        let rate = (visits.iter().sum::<f64>() / visits.len() as f64).max(MIN_VISIT_RATE);
        let x = f64::from(tonight.bathroom_visits);
        figure("bathroom visits", x, m, sd, poisson_z(x, rate))
    };
    let up_fig = {
        let m0 = median(&mut up.clone());
        let (m, sd) = usual(&up, UP_FLOOR_MIN.max(0.2 * m0));
        let x = f64::from(tonight.up_min);
        figure("minutes up", x, m, sd, (x - m) / sd)
    };
    Normal::Known {
        days: before.len(),
        figures: vec![visits_fig, up_fig],
    }
}

/// The median and spread (1.4826 × the median absolute deviation, at least `floor`).
fn usual(values: &[f64], floor: f64) -> (f64, f64) {
    let m = median(&mut values.to_vec());
    let mad = median(&mut values.iter().map(|x| (x - m).abs()).collect::<Vec<_>>());
    (m, (1.4826 * mad).max(floor))
}

fn figure(what: &'static str, x: f64, m: f64, sd: f64, z: f64) -> Figure {
    Figure {
        what,
        tonight: x,
        usual: m,
        low: (m - sd).max(0.0),
        high: m + sd,
        unusual: z >= UNUSUAL_Z,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn days(n: u32, visits: impl Fn(u32) -> u32) -> Vec<DayFile> {
        (0..n)
            .map(|d| DayFile {
                v: crate::history::VERSION,
                date: format!("2026-02-{:02}", d + 1),
                timezone: "UTC".into(),
                day_start_s: f64::from(d) * 86_400.0,
                covered_min: 1440,
                residents: vec![crate::history::DaySummary {
                    wearer: 1,
                    name: "김영희".into(),
                    heard_min: 1440,
                    steps: 2000,
                    distance_m: 1200.0,
                    minutes: [1400, 40, 0],
                    rooms: Vec::new(),
                    bathroom_visits: 3,
                    night_bathroom_visits: visits(d),
                    bathroom_min: 20.0,
                    night_room_changes: 0,
                    night_active_min: 2 * visits(d),
                    up_s: None,
                    bed_s: None,
                    alerts: 0,
                    falls: 0,
                    acknowledged: 0,
                    response_median_s: None,
                    response_max_s: None,
                }],
            })
            .collect()
    }

    #[test]
    fn a_resident_who_never_gets_up_at_night_up_three_times_is_unusual_once_known() {
        let norms = Norms::default();
        let tonight = Tonight {
            bathroom_visits: 3,
            up_min: 25,
        };
        // Too few days: still learning, saying how many.
        let few = against(1, tonight, "2026-03-01", &days(5, |_| 0), &norms);
        assert_eq!(few, Normal::Learning { days: 5, need: 14 });
        // Only days before the night count.
        let later = against(1, tonight, "2026-02-06", &days(20, |_| 0), &norms);
        assert_eq!(later, Normal::Learning { days: 5, need: 14 });
        // Twenty nights without a visit: three visits and 25 minutes up are out of range.
        let known = against(1, tonight, "2026-03-01", &days(20, |_| 0), &norms);
        let unusual = known.unusual();
        assert_eq!(unusual.len(), 2, "{known:?}");
        assert_eq!(unusual[0].what, "bathroom visits");
        assert!((unusual[0].usual - 0.0).abs() < 1e-9 && (unusual[0].high - 0.5).abs() < 1e-9);
        // One who is up most nights: one visit and a few minutes is their normal.
        let usual_night = Tonight {
            bathroom_visits: 1,
            up_min: 2,
        };
        let often = against(
            1,
            usual_night,
            "2026-03-01",
            &days(20, |d| u32::from(d % 3 != 0)),
            &norms,
        );
        assert!(often.unusual().is_empty(), "{often:?}");
        assert!(matches!(often, Normal::Known { days: 20, .. }));
    }
}
