//! Trends: a resident's figure day by day beside their own usual range, and which residents
//! have changed most — what the window's *Trends* shows ([`crate::ui`]).
//!
//! The figures a change is raised on ([`Rule`]) are shown against the very range the change
//! is measured against ([`norms::usual_ranges`]): what the chart shows and what the alert says
//! agree. The others (distance, active minutes, time to bed, minutes up at night) against the
//! median and spread of the same trailing window, once as many days as the learning phase are
//! kept.

use super::norms::{self, Change, Norms, Rule, Usual};
use super::{DayFile, DaySummary};

/// A figure of the day kept.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Figure {
    /// Steps.
    #[default]
    Steps,
    /// Distance walked, m.
    Distance,
    /// Minutes walking or running.
    Active,
    /// When they got up, minutes after midnight.
    Up,
    /// When they went to bed, minutes after midnight.
    Bed,
    /// Bathroom visits at night.
    NightVisits,
    /// Minutes in the bathroom.
    Bathroom,
    /// Minutes with steps at night.
    NightUp,
    /// Minutes out of their own room.
    OutOfRoom,
}

impl Figure {
    /// Every figure, in the order offered.
    pub const ALL: [Self; 9] = [
        Self::Steps,
        Self::Distance,
        Self::Active,
        Self::Up,
        Self::Bed,
        Self::NightVisits,
        Self::Bathroom,
        Self::NightUp,
        Self::OutOfRoom,
    ];

    /// In words, as offered.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::Steps => "Steps",
            Self::Distance => "Distance (m)",
            Self::Active => "Active minutes",
            Self::Up => "Up at",
            Self::Bed => "To bed at",
            Self::NightVisits => "Bathroom visits at night",
            Self::Bathroom => "Minutes in the bathroom",
            Self::NightUp => "Minutes up at night",
            Self::OutOfRoom => "Minutes out of their room",
        }
    }

    /// The rule a change of it is raised by, if any.
    #[must_use]
    pub fn rule(self) -> Option<Rule> {
        match self {
            Self::Steps => Some(Rule::FewerSteps),
            Self::Up => Some(Rule::LaterUp),
            Self::NightVisits => Some(Rule::MoreNightVisits),
            Self::Bathroom => Some(Rule::LongerInBathroom),
            Self::OutOfRoom => Some(Rule::LessOutOfRoom),
            Self::Distance | Self::Active | Self::Bed | Self::NightUp => None,
        }
    }

    /// A time of day (shown as HH:MM).
    #[must_use]
    pub fn is_clock(self) -> bool {
        matches!(self, Self::Up | Self::Bed)
    }

    /// A value in words: "1234", "07:42", "2".
    #[must_use]
    pub fn show(self, v: f64) -> String {
        if self.is_clock() {
            let m = v.round().max(0.0) as u32;
            format!("{:02}:{:02}", (m / 60) % 24, m % 60)
        } else if self == Self::Distance {
            format!("{v:.0} m")
        } else {
            format!("{v:.0}")
        }
    }

    /// The day's value of a figure no rule watches.
    fn value(self, s: &DaySummary, day: &DayFile) -> Option<f64> {
        match self {
            Self::Distance => Some(s.distance_m),
            Self::Active => Some(f64::from(s.minutes[1] + s.minutes[2])),
            Self::Bed => s.bed_s.map(|b| day.clock_min(b)),
            Self::NightUp => Some(f64::from(s.night_active_min)),
            Self::Steps => Some(s.steps as f64),
            Self::Up => s.up_s.map(|u| day.clock_min(u)),
            Self::NightVisits => Some(f64::from(s.night_bathroom_visits)),
            Self::Bathroom => Some(s.bathroom_min),
            Self::OutOfRoom => None,
        }
    }

    /// The least spread of a usual range of a figure no rule watches.
    fn floor(self, usual: f64) -> f64 {
        if self.is_clock() {
            15.0
        } else {
            (0.1 * usual.abs()).max(1.0)
        }
    }
}

/// A resident's figure on each day kept (in the order of `days`), with its usual range.
#[must_use]
pub fn trend(days: &[DayFile], wearer: u16, figure: Figure, norms: &Norms) -> Vec<Usual> {
    if let Some(rule) = figure.rule() {
        return norms::usual_ranges(days, wearer, rule, norms);
    }
    let mut out: Vec<Usual> = Vec::new();
    let mut before: Vec<f64> = Vec::new();
    for d in days {
        let Some(s) = d.residents.iter().find(|s| s.wearer == wearer) else {
            continue;
        };
        let value = figure.value(s, d);
        let window = &before[before.len().saturating_sub(norms.window_days)..];
        let usual = (window.len() >= norms.learn_days).then(|| {
            let m = norms::median(&mut window.to_vec());
            let mut dev: Vec<f64> = window.iter().map(|x| (x - m).abs()).collect();
            (m, (1.4826 * norms::median(&mut dev)).max(figure.floor(m)))
        });
        out.push(Usual {
            date: d.date.clone(),
            day_start_s: d.day_start_s,
            value,
            usual,
            z: value.zip(usual).map(|(x, (m, sd))| (x - m) / sd),
        });
        before.extend(value);
    }
    out
}

/// How a resident stands against their own normal over the last days shown.
#[derive(Clone, Debug, PartialEq)]
pub struct Standing {
    /// Node id.
    pub wearer: u16,
    /// Name.
    pub name: String,
    /// Days kept of them.
    pub kept: usize,
    /// The changes raised about them within the days shown, newest first.
    pub changes: Vec<Change>,
    /// The figure furthest out on the last day shown that has one: how far (spreads, worse
    /// positive), the day's figure and the usual value.
    pub furthest: Option<(Rule, f64, f64, f64)>,
}

impl Standing {
    /// A line for the resident list: "2 changes · fewer steps: 1124 steps, usually 1294
    /// steps", "as usual", "learning: 5 of 14 days".
    #[must_use]
    pub fn words(&self, norms: &Norms) -> String {
        if self.kept < norms.learn_days {
            return format!("learning: {} of {} days", self.kept, norms.learn_days);
        }
        let changes = match self.changes.len() {
            0 => String::new(),
            1 => "1 change · ".to_owned(),
            n => format!("{n} changes · "),
        };
        match self.furthest {
            Some((rule, z, x, m)) if z >= norms.z_clear => format!(
                "{changes}{}: {}, usually {}",
                rule.label(),
                rule.show(x),
                rule.show(m)
            ),
            _ if changes.is_empty() => "as usual".to_owned(),
            _ => format!("{changes}now as usual"),
        }
    }
}

/// Each resident's standing over the last `span` days kept (the days in date order),
/// most changed first: most changes, then the figure furthest out, then by name.
#[must_use]
pub fn most_changed(days: &[DayFile], span: usize, norms: &Norms) -> Vec<Standing> {
    let shown = &days[days.len().saturating_sub(span)..];
    let first = shown.first().map(|d| d.date.as_str()).unwrap_or_default();
    let (ranges, found) = norms::usual_ranges_all(days, norms);
    let mut who: Vec<(u16, String, usize)> = Vec::new();
    for s in days.iter().flat_map(|d| &d.residents) {
        match who.iter_mut().find(|w| w.0 == s.wearer) {
            Some(w) => {
                w.1.clone_from(&s.name);
                w.2 += 1;
            }
            None => who.push((s.wearer, s.name.clone(), 1)),
        }
    }
    let mut out: Vec<Standing> = who
        .into_iter()
        .map(|(wearer, name, kept)| {
            let mut changes: Vec<Change> = found
                .iter()
                .filter(|c| c.wearer == wearer && c.date.as_str() >= first)
                .cloned()
                .collect();
            changes.reverse();
            // Against the range of every day kept before (not only those shown).
            let furthest = Rule::ALL
                .into_iter()
                .filter_map(|rule| {
                    let z = ranges
                        .get(&(wearer, rule))?
                        .iter()
                        .rev()
                        .take_while(|u| u.date.as_str() >= first)
                        .find_map(|u| Some((u.z?, u.value?, u.usual?.0)))?;
                    Some((rule, z.0, z.1, z.2))
                })
                .max_by(|a, b| a.1.total_cmp(&b.1));
            Standing {
                wearer,
                name,
                kept,
                changes,
                furthest,
            }
        })
        .collect();
    sort_most_changed(&mut out);
    out
}

/// Most changes first, then the figure furthest out, then by name.
pub fn sort_most_changed(out: &mut [Standing]) {
    out.sort_by(|a, b| {
        b.changes
            .len()
            .cmp(&a.changes.len())
            .then_with(|| {
                let z = |s: &Standing| s.furthest.map_or(f64::NEG_INFINITY, |f| f.1);
                z(b).total_cmp(&z(a))
            })
            .then_with(|| a.name.cmp(&b.name))
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn day(d: u32, steps: [u64; 2], up_min: f64) -> DayFile {
        let day_start_s = f64::from(d) * 86_400.0;
        let resident = |wearer: u16, steps: u64| DaySummary {
            wearer,
            name: format!("Resident {wearer}"),
            heard_min: 1440,
            steps,
            distance_m: steps as f64 * 0.5,
            minutes: [1400, 40, 0],
            rooms: vec![("Room".into(), 1200.0), ("Lounge".into(), 240.0)],
            bathroom_visits: 3,
            night_bathroom_visits: 0,
            bathroom_min: 15.0,
            night_room_changes: 0,
            night_active_min: 0,
            up_s: Some(day_start_s + up_min * 60.0),
            bed_s: None,
            alerts: 0,
            falls: 0,
            acknowledged: 0,
            response_median_s: None,
            response_max_s: None,
        };
        DayFile {
            v: super::super::VERSION,
            date: format!("2026-03-{:02}", d + 1),
            timezone: "UTC".into(),
            day_start_s,
            covered_min: 1440,
            residents: vec![resident(1, steps[0]), resident(2, steps[1])],
        }
    }

    /// Twenty days: resident 2 walks half as much on the last four.
    fn days() -> Vec<DayFile> {
        (0..20)
            .map(|d| {
                let wiggle = u64::from((d * 37) % 13) * 20;
                let second = if d >= 16 { 1000 } else { 2000 } + wiggle;
                day(d, [2000 + wiggle, second], 420.0 + f64::from(d % 3) * 10.0)
            })
            .collect()
    }

    #[test]
    fn a_range_is_shown_once_learnt_and_agrees_with_the_changes() {
        let norms = Norms::default();
        let all = days();
        let steps = trend(&all, 2, Figure::Steps, &norms);
        assert_eq!(steps.len(), 20);
        assert!(steps[..14].iter().all(|u| u.usual.is_none()));
        let (m, sd) = steps[16].usual.expect("learnt");
        assert!((2000.0..2300.0).contains(&m) && sd >= 200.0, "{m} {sd}");
        assert!(steps[16].z.expect("z") > 3.5);
        // A figure no rule watches has its range from the same window.
        let distance = trend(&all, 1, Figure::Distance, &norms);
        let (m, _) = distance[15].usual.expect("learnt");
        assert!((1000.0..1150.0).contains(&m), "{m}");
        assert_eq!(Figure::Up.show(435.0), "07:15");
    }

    #[test]
    fn the_resident_who_changed_is_listed_first() {
        let norms = Norms::default();
        let all = days();
        let list = most_changed(&all, 7, &norms);
        assert_eq!(list[0].wearer, 2, "{list:?}");
        assert_eq!(list[0].changes[0].rule, Rule::FewerSteps);
        // Resident 2's last day: 1000 steps and a wiggle, against about 2000.
        let words = list[0].words(&norms);
        assert!(words.starts_with("1 change · fewer steps: 1"), "{words}");
        assert!(words.contains(" steps, usually 2"), "{words}");
        assert_eq!(list[1].words(&norms), "as usual");
        // Within the learning phase, they are learning.
        let young = most_changed(&all[..5], 7, &norms);
        assert_eq!(young[0].words(&norms), "learning: 5 of 14 days");
    }

    #[test]
    fn up_at_is_the_clocks_time_on_the_days_the_clocks_change() {
        // Berlin's 2026-03-29 has 23 hours: up at 07:00 is six hours after its midnight.
        let zone = crate::days::Zone::named("Europe/Berlin").expect("zone");
        let mut all: Vec<DayFile> = (0..20).map(|d| day(d, [2000, 2000], 420.0)).collect();
        for (i, d) in all.iter_mut().enumerate() {
            let date = format!("2026-03-{:02}", 10 + i);
            d.day_start_s = zone.parse_day(&date).expect("date");
            d.date = date;
            d.timezone = "Europe/Berlin".into();
            for r in &mut d.residents {
                r.up_s = Some(zone.at_minute(d.day_start_s, 7 * 60));
            }
        }
        let up = trend(&all, 1, Figure::Up, &Norms::default());
        assert_eq!(up[19].date, "2026-03-29");
        assert!(up.iter().all(|u| u.value == Some(420.0)), "{up:?}");
        assert_eq!(Figure::Up.show(up[19].value.expect("up")), "07:00");
        // A zone the database does not know: the minutes since the day's own midnight.
        let mut odd = all[19].clone();
        odd.timezone = "Nowhere/Else".into();
        let t = odd.day_start_s + 6.0 * 3600.0;
        assert!((odd.clock_min(t) - 360.0).abs() < 1e-9);
    }
}
