//! The rules a scenario's `days` block must follow, each broken one named with its field.

use super::expand::{DAY_S, Template};
use super::{Change, Days, MAX_DAYS, Resident, Vary};
use crate::sim::scenario::{Activity, Scenario};

impl Vary {
    /// The variation's rules; `what` names where it is in the file.
    fn check(&self, what: &str) -> Result<(), String> {
        for (name, v) in [
            ("wake_min", self.wake_min),
            ("bed_min", self.bed_min),
            ("rest_min", self.rest_min),
        ] {
            if !(0.0..=180.0).contains(&v) {
                return Err(format!("{what}: {name} {v} must be in 0..=180 minutes"));
            }
        }
        for (name, v) in [
            ("skip", self.skip),
            ("laps", self.laps),
            ("again", self.again),
            ("exercise", self.exercise),
        ] {
            if !(0.0..=1.0).contains(&v) {
                return Err(format!("{what}: {name} {v} must be in 0..=1"));
            }
        }
        if self.laps > 0.5 {
            return Err(format!(
                "{what}: laps {} must be at most 0.5 (a lap more and a lap fewer each have it)",
                self.laps
            ));
        }
        Ok(())
    }
}

/// A stay's minutes, (least, most).
fn check_stay(what: &str, (a, b): (f64, f64)) -> Result<(), String> {
    if !(a > 0.0 && a <= b && b <= 180.0) {
        return Err(format!(
            "{what}: stay_min ({a}, {b}) must be (least, most) minutes with 0 < least <= most \
             <= 180"
        ));
    }
    Ok(())
}

impl Resident {
    fn check(&self, s: &Scenario) -> Result<(), String> {
        let what = format!("days: residents: wearer {}", self.wearer);
        if !s.wearers.iter().any(|w| w.id == self.wearer) {
            return Err(format!("{what} is not one of the scenario's wearers"));
        }
        let extent = crate::limits::SITE_EXTENT_M;
        let near = |p: &(f64, f64)| p.0.abs() <= extent && p.1.abs() <= extent;
        if self.bathroom.is_empty() || !self.bathroom.iter().all(near) {
            return Err(format!(
                "{what}: bathroom needs one or more waypoints (east, north), each a finite number \
                 within {extent} m of the map's origin"
            ));
        }
        if !(0.0..=1.0).contains(&self.night_visit) {
            return Err(format!(
                "{what}: night_visit {} must be a chance, in 0..=1",
                self.night_visit
            ));
        }
        check_stay(&what, self.stay_min)?;
        if let Some(v) = &self.vary {
            v.check(&format!("{what}: vary"))?;
        }
        Ok(())
    }
}

impl Days {
    /// Every rule of the block, against the scenario it is in; the first broken one is named.
    pub(super) fn check(&self, s: &Scenario) -> Result<(), String> {
        if !(1..=MAX_DAYS).contains(&self.count) {
            return Err(format!(
                "days: count {} must be in 1..={MAX_DAYS}",
                self.count
            ));
        }
        if (s.duration_s - DAY_S).abs() > 1e-9 {
            return Err(format!(
                "days: duration_s {} must be 86400: with days, each schedule is one day, and the \
                 scenario lasts days.count of them",
                s.duration_s
            ));
        }
        self.vary.check("days: vary")?;
        let size: usize = s
            .wearers
            .iter()
            .flat_map(|w| &w.schedule)
            .map(|a| match a {
                Activity::Walk { path, .. } => 1 + path.len(),
                _ => 1,
            })
            .sum();
        let expanded = size.saturating_mul(self.count as usize);
        if expanded > super::MAX_EXPANDED {
            return Err(format!(
                "days: count {} times the schedules' {size} items and waypoints is {expanded}: \
                 the days may hold at most {}",
                self.count,
                super::MAX_EXPANDED
            ));
        }
        for (i, r) in self.residents.iter().enumerate() {
            r.check(s)?;
            if self.residents[..i].iter().any(|o| o.wearer == r.wearer) {
                return Err(format!(
                    "days: residents: wearer {} is given twice",
                    r.wearer
                ));
            }
        }
        for (i, c) in self.changes.iter().enumerate() {
            self.check_change(s, c)?;
            let same = |o: &Change| {
                std::mem::discriminant(o) == std::mem::discriminant(c)
                    && o.wearer() == c.wearer()
                    && !matches!(c, Change::Fall { .. })
            };
            if self.changes[..i].iter().any(same) {
                return Err(format!(
                    "days: changes: two {} of wearer {}: give one",
                    change_name(c),
                    c.wearer()
                ));
            }
        }
        Ok(())
    }

    fn check_day(&self, what: &str, field: &str, day: u32) -> Result<(), String> {
        if (1..=self.count).contains(&day) {
            Ok(())
        } else {
            Err(format!(
                "{what}: {field} {day} must be one of the days, 1..={}",
                self.count
            ))
        }
    }

    fn check_change(&self, s: &Scenario, c: &Change) -> Result<(), String> {
        let what = format!("days: changes: {} of wearer {}", change_name(c), c.wearer());
        let Some(w) = s.wearers.iter().find(|w| w.id == c.wearer()) else {
            return Err(format!("{what}: no such wearer in the scenario"));
        };
        let needs_way = || {
            self.resident(w.id).map(|_| ()).ok_or_else(|| {
                format!(
                    "{what}: the wearer has no way to the bathroom: add \
                     residents: [Resident(wearer: {}, bathroom: [...])]",
                    w.id
                )
            })
        };
        match c {
            Change::Slowdown {
                from_day,
                over_days,
                to,
                ..
            } => {
                self.check_day(&what, "from_day", *from_day)?;
                if !(1..=MAX_DAYS).contains(over_days) {
                    return Err(format!(
                        "{what}: over_days {over_days} must be in 1..={MAX_DAYS}"
                    ));
                }
                if !(*to > 0.0 && *to <= 1.0) {
                    return Err(format!(
                        "{what}: to {to} must be a share of the usual day's steps, in (0, 1]"
                    ));
                }
                let t = Template::of(w, &self.vary_of(w.id))?;
                if 1.0 - (1.0 - to) * t.leverage < 0.0 {
                    return Err(format!(
                        "{what}: to {to} is fewer steps than the day's trips alone (to meals, to \
                         bed) take: the least share is {:.2}",
                        (t.trips_share * 100.0).ceil() / 100.0
                    ));
                }
            }
            Change::NightVisits {
                from_day,
                per_night: (least, most),
                stay_min,
                ..
            } => {
                self.check_day(&what, "from_day", *from_day)?;
                if !(1 <= *least && least <= most && *most <= 6) {
                    return Err(format!(
                        "{what}: per_night ({least}, {most}) must be (fewest, most) visits with 1 \
                         <= fewest <= most <= 6"
                    ));
                }
                if let Some(stay) = stay_min {
                    check_stay(&what, *stay)?;
                }
                needs_way()?;
                let lies = |a: Option<&Activity>| matches!(a, Some(Activity::Lie { .. }));
                if !lies(w.schedule.first()) && !lies(w.schedule.last()) {
                    return Err(format!(
                        "{what}: the wearer's nights are not Lie (the day's first or last item): \
                         a wearer with the unit off (TakeOff) cannot be seen getting up"
                    ));
                }
            }
            Change::Fall { day, at, lie_s, .. } => {
                self.check_day(&what, "day", *day)?;
                crate::days::parse_time_of_day(at).map_err(|e| format!("{what}: at {e}"))?;
                if !(0.0..=DAY_S).contains(lie_s) {
                    return Err(format!("{what}: lie_s {lie_s} must be in 0..=86400"));
                }
                needs_way()?;
            }
        }
        Ok(())
    }
}

fn change_name(c: &Change) -> &'static str {
    match c {
        Change::Slowdown { .. } => "Slowdown",
        Change::NightVisits { .. } => "NightVisits",
        Change::Fall { .. } => "Fall",
    }
}
