//! Synthetic months for measuring the rules of [`super::norms`] (its test and
//! `examples/norms_tradeoff`): three residents whose days vary as residents' do — steps by a
//! tenth, getting up by 20 minutes, a night visit one night in four — with, when asked, a
//! scripted slowdown and new night visits.

use super::{DayFile, DaySummary};

fn resident(wearer: u16, steps: f64, up_min: f64, visits: u32) -> DaySummary {
    DaySummary {
        wearer,
        name: format!("Resident {wearer}"),
        heard_min: 1440,
        steps: steps.max(0.0) as u64,
        distance_m: 0.0,
        minutes: [1400, 40, 0],
        rooms: vec![("Room".into(), 1000.0), ("Lounge".into(), 440.0)],
        bathroom_visits: visits,
        night_bathroom_visits: visits,
        bathroom_min: 20.0 + 6.0 * f64::from(visits),
        night_room_changes: 2 * visits,
        night_active_min: 4 * visits,
        up_s: Some(up_min * 60.0),
        bed_s: None,
        alerts: 0,
        falls: 0,
        acknowledged: 0,
        response_median_s: None,
        response_max_s: None,
    }
}

/// A month of three residents whose days vary (steps by 10 %, getting up by 20 min, a
/// night visit one night in four): the first slows down from day 15 to 60 % of their
/// steps over a week, the second gets up at night from day 18, the third stays as they
/// are.
#[must_use]
pub fn month(seed: u64, changed: bool) -> Vec<DayFile> {
    month_varying(seed, changed, 0.1)
}

/// [`month`] with steps that vary from day to day by `steps_cv` (their coefficient of
/// variation: 0.1 in [`month`]; a fifth to a third is what studies of older people's
/// step counts report).
#[must_use]
pub fn month_varying(seed: u64, changed: bool, steps_cv: f64) -> Vec<DayFile> {
    let mut rng = crate::rng::Rng::new(seed);
    (0..30)
        .map(|d| {
            let day_start_s = f64::from(d) * 86_400.0;
            let mut day_start = |wearer: u16, share: f64, extra: u32| {
                let steps = 2000.0 * share * (1.0 + steps_cv * rng.normal());
                let up = 7.0 * 60.0 + 20.0 * rng.normal();
                let visits = u32::from(rng.chance(0.25)) + extra;
                let mut r = resident(wearer, steps, up, visits);
                r.up_s = r.up_s.map(|u| u + day_start_s);
                r
            };
            let slow = if changed && d >= 14 {
                1.0 - 0.4 * (f64::from(d - 13) / 7.0).min(1.0)
            } else {
                1.0
            };
            let nights = if changed && d >= 17 { 2 } else { 0 };
            DayFile {
                v: super::VERSION,
                date: format!("2026-03-{:02}", d + 1),
                timezone: "UTC".into(),
                day_start_s,
                covered_min: 1440,
                residents: vec![
                    day_start(1, slow, 0),
                    day_start(2, 1.0, nights),
                    day_start(3, 1.0, 0),
                ],
            }
        })
        .collect()
}
