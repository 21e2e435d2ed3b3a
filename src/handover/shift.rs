//! A shift: its hours on the site's wall clock ("22:00-07:00"), and the stretch of time one
//! shift covers, which crosses midnight (and, twice a year, a clock change: the night of
//! 22:00–07:00 is then 8 or 10 hours long).

use crate::days::{Hours, Zone};

/// A shift's hours, minutes after local midnight by the wall clock; it ends on the next day
/// when `to_min` is not after `from_min`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shift {
    /// Its start, minutes after midnight (0..1440).
    pub from_min: u16,
    /// Its end, minutes after midnight (0..1440).
    pub to_min: u16,
}

/// How long after a shift's end its handover is still the one a caregiver opening the
/// window wants (the morning's reading of the night), s.
pub const READ_AFTER_S: f64 = 3.0 * 3600.0;

impl Default for Shift {
    /// The night shift, 22:00–07:00 ([`crate::history::NIGHT`]).
    fn default() -> Self {
        Self::NIGHT
    }
}

impl Shift {
    /// The night shift, 22:00–07:00: the night of the days kept.
    pub const NIGHT: Self = Self {
        from_min: crate::history::NIGHT.from_min,
        to_min: crate::history::NIGHT.to_min,
    };

    /// Parses "22:00-07:00" (also with an en dash or spaces, "22:00 – 07:00").
    ///
    /// # Errors
    /// Not two times of day, or the same time twice: in words.
    pub fn parse(text: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "{:?} is not a shift: type its start and end as HH:MM-HH:MM, like 22:00-07:00",
                text.trim()
            )
        };
        let (a, b) = text.split_once(['-', '–']).ok_or_else(bad)?;
        let minute = |t: &str| -> Result<u16, String> {
            let (h, m) = t.trim().split_once(':').ok_or_else(bad)?;
            let (h, m): (u16, u16) = (
                h.trim().parse().map_err(|_| bad())?,
                m.trim().parse().map_err(|_| bad())?,
            );
            if h < 24 && m < 60 {
                Ok(h * 60 + m)
            } else {
                Err(bad())
            }
        };
        let shift = Self {
            from_min: minute(a)?,
            to_min: minute(b)?,
        };
        if shift.from_min == shift.to_min {
            return Err(format!(
                "{:?}: a shift's start and end must differ",
                text.trim()
            ));
        }
        Ok(shift)
    }

    /// Its hours, as the alert rules keep hours.
    #[must_use]
    pub fn hours(self) -> Hours {
        Hours {
            from_min: self.from_min,
            to_min: self.to_min,
        }
    }

    /// Whether it runs past midnight into the next day.
    #[must_use]
    pub fn overnight(self) -> bool {
        self.to_min <= self.from_min
    }

    /// "22:00-07:00" (what [`Self::parse`] reads).
    #[must_use]
    pub fn label(self) -> String {
        let hm = |m: u16| format!("{:02}:{:02}", m / 60, m % 60);
        format!("{}-{}", hm(self.from_min), hm(self.to_min))
    }

    /// "22:00", its start.
    #[must_use]
    pub fn from_label(self) -> String {
        format!("{:02}:{:02}", self.from_min / 60, self.from_min % 60)
    }

    /// "07:00", its end.
    #[must_use]
    pub fn to_label(self) -> String {
        format!("{:02}:{:02}", self.to_min / 60, self.to_min % 60)
    }

    /// The shift that starts on the local day holding `day_s`: its start and end, Unix s (the
    /// wall-clock hours, so 07:00 is 07:00 after a clock change).
    #[must_use]
    pub fn window(self, zone: &Zone, day_s: f64) -> (f64, f64) {
        self.hours().window_of_day(zone.day_start(day_s), zone)
    }

    /// The rest of the day: from this shift's end to its start (07:00–22:00 for the night).
    #[must_use]
    pub fn other(self) -> Self {
        Self {
            from_min: self.to_min,
            to_min: self.from_min,
        }
    }

    /// Of this shift and [`Self::other`], the one a caregiver opening the handover at `t_s`
    /// hands over or reads: the one going on [`READ_AFTER_S`] before (with the night,
    /// 22:00–07:00, the night's until 10:00, read in the morning, then the day's so far, and
    /// the day's until 01:00).
    #[must_use]
    pub fn to_hand_over(self, zone: &Zone, t_s: f64) -> Self {
        let t = t_s - READ_AFTER_S;
        let (from, to) = self.window(zone, self.start_day_latest(zone, t));
        if from <= t && t < to {
            self
        } else {
            self.other()
        }
    }

    /// The local day (its midnight, Unix s) the shift that ends on the day holding `day_s`
    /// starts on: the day before for a night shift, the same day for a day shift. A caregiver
    /// reading the morning's handover wants last night's.
    #[must_use]
    pub fn start_day_ending_on(self, zone: &Zone, day_s: f64) -> f64 {
        let day = zone.day_start(day_s);
        if self.overnight() {
            zone.day_start_after(day, -1)
        } else {
            day
        }
    }

    /// The local day the latest shift begun by `t_s` starts on (the one going on, or the
    /// one that ended last if none is): a live station's "last shift".
    #[must_use]
    pub fn start_day_latest(self, zone: &Zone, t_s: f64) -> f64 {
        let today = zone.day_start(t_s);
        if self.window(zone, today).0 <= t_s {
            today
        } else {
            zone.day_start_after(today, -1)
        }
    }
}

impl std::str::FromStr for Shift {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Self::parse(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shift_is_typed_as_two_times_and_anything_else_is_refused_in_words() {
        assert_eq!(Shift::parse("22:00-07:00"), Ok(Shift::NIGHT));
        assert_eq!(Shift::parse(" 22:00 – 7:00 "), Ok(Shift::NIGHT));
        let day = Shift::parse("07:00-15:30").expect("day shift");
        assert_eq!((day.from_min, day.to_min), (420, 930));
        assert!(!day.overnight() && Shift::NIGHT.overnight());
        assert_eq!(day.label(), "07:00-15:30");
        assert_eq!(Shift::parse(&day.label()), Ok(day));
        for bad in [
            "",
            "22:00",
            "22-07",
            "25:00-07:00",
            "22:60-07:00",
            "22:00-07:00-08:00",
            "a:b-c:d",
            "22:00-",
        ] {
            let e = Shift::parse(bad).expect_err(bad);
            assert!(e.contains("HH:MM-HH:MM"), "{bad}: {e}");
        }
        let e = Shift::parse("07:00-07:00").expect_err("same");
        assert!(e.contains("must differ"), "{e}");
    }

    #[test]
    fn a_night_across_a_clock_change_is_eight_or_ten_hours_of_wall_clock() {
        let berlin = Zone::named("Europe/Berlin").expect("zone");
        let hours = |date: &str| {
            let (a, b) = Shift::NIGHT.window(&berlin, berlin.parse_day(date).expect("date"));
            assert_eq!(
                (berlin.hm(a), berlin.hm(b)),
                ("22:00".into(), "07:00".into())
            );
            (b - a) / 3600.0
        };
        // The clocks go forward on 2026-03-29 (a 23-hour day), back on 2026-10-25 (25 hours).
        assert!((hours("2026-03-28") - 8.0).abs() < 1e-9);
        assert!((hours("2026-10-24") - 10.0).abs() < 1e-9);
        assert!((hours("2026-06-10") - 9.0).abs() < 1e-9);
        // The night that ends on the 29th's morning starts on the 28th; at 23:00 on the 28th
        // the latest shift is the one going on, at 08:00 on the 29th the one just over.
        let d29 = berlin.parse_day("2026-03-29").expect("date");
        let d28 = berlin.parse_day("2026-03-28").expect("date");
        assert!((Shift::NIGHT.start_day_ending_on(&berlin, d29 + 3600.0) - d28).abs() < 1e-9);
        let at = |d: f64, m: u32| berlin.at_minute(d, m);
        assert!((Shift::NIGHT.start_day_latest(&berlin, at(d28, 23 * 60)) - d28).abs() < 1e-9);
        assert!((Shift::NIGHT.start_day_latest(&berlin, at(d29, 8 * 60)) - d28).abs() < 1e-9);
        let day = Shift::parse("07:00-15:00").expect("day");
        assert!((day.start_day_ending_on(&berlin, d29 + 3600.0) - d29).abs() < 1e-9);
    }
}
