//! Days and clock times in the site's own time zone. Inside (logs, journals, the model) every
//! time is Unix seconds, UTC; a person sees and types the site's local time, and a day is the
//! site's local day (23 or 25 hours on the days the clocks change).

use jiff::civil::{Date, DateTime};
use jiff::tz::TimeZone;
use jiff::{Timestamp, ToSpan};

/// Seconds in a day without a clock change.
pub const DAY_S: f64 = 86_400.0;

/// A site's time zone: the IANA zone named in its site file, else the system's. Cheap to clone.
#[derive(Clone, Debug)]
pub struct Zone {
    tz: TimeZone,
    name: String,
}

impl Default for Zone {
    /// UTC: a model made without a site (tests, tools) does not depend on the machine's zone.
    fn default() -> Self {
        Self::utc()
    }
}

impl PartialEq for Zone {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name
    }
}

impl Zone {
    /// UTC.
    #[must_use]
    pub fn utc() -> Self {
        Self {
            tz: TimeZone::UTC,
            name: "UTC".into(),
        }
    }

    /// The system's zone (`TZ`, else `/etc/localtime`); UTC when it cannot be found.
    #[must_use]
    pub fn system() -> Self {
        let tz = TimeZone::try_system().unwrap_or(TimeZone::UTC);
        let name = tz.iana_name().unwrap_or("local").to_owned();
        Self { tz, name }
    }

    /// The IANA zone of this name ("Asia/Seoul", "Europe/Berlin", "UTC").
    ///
    /// # Errors
    /// The name is not in the time zone database.
    pub fn named(name: &str) -> Result<Self, String> {
        let tz = TimeZone::get(name.trim())
            .map_err(|_| format!("unknown time zone {name:?} (an IANA name like Asia/Seoul)"))?;
        Ok(Self {
            tz,
            name: name.trim().to_owned(),
        })
    }

    /// A site file's `timezone` (none: the system's), with what was wrong with it.
    #[must_use]
    pub fn of_site(name: Option<&str>) -> (Self, Option<String>) {
        match name {
            None => (Self::system(), None),
            Some(n) => match Self::named(n) {
                Ok(z) => (z, None),
                Err(e) => (
                    Self::system(),
                    Some(format!("{e}: the system's zone is used")),
                ),
            },
        }
    }

    /// The zone's name ("Asia/Seoul").
    #[must_use]
    pub fn name(&self) -> &str {
        &self.name
    }

    fn timestamp(t_unix_s: f64) -> Timestamp {
        Timestamp::from_second(t_unix_s.floor() as i64).unwrap_or(Timestamp::UNIX_EPOCH)
    }

    fn civil(&self, t_unix_s: f64) -> DateTime {
        self.tz.to_datetime(Self::timestamp(t_unix_s))
    }

    /// The first instant of a local date, Unix s.
    fn start_of(&self, date: Date) -> f64 {
        self.tz
            .to_timestamp(DateTime::from(date))
            .map_or(0.0, |t| t.as_second() as f64)
    }

    /// The start (local midnight) of the local day holding `t_unix_s`, Unix s.
    #[must_use]
    pub fn day_start(&self, t_unix_s: f64) -> f64 {
        let start = self.start_of(self.civil(t_unix_s).date());
        // Keep the fraction of a second out of it, as the UTC day did.
        if start > t_unix_s {
            start - DAY_S
        } else {
            start
        }
    }

    /// The start of the local day after the one holding `t_unix_s`, Unix s.
    #[must_use]
    pub fn next_day_start(&self, t_unix_s: f64) -> f64 {
        let date = self.civil(t_unix_s).date();
        date.tomorrow()
            .map_or(self.day_start(t_unix_s) + DAY_S, |d| self.start_of(d))
    }

    /// The start of the local day `days` after (or before) the one holding `t_unix_s`.
    #[must_use]
    pub fn day_start_after(&self, t_unix_s: f64, days: i32) -> f64 {
        let date = self.civil(t_unix_s).date();
        date.checked_add(days.days())
            .map_or(self.day_start(t_unix_s) + f64::from(days) * DAY_S, |d| {
                self.start_of(d)
            })
    }

    /// The instant of `minute` minutes after local midnight on the local day holding
    /// `day_s`, Unix s: a wall-clock time, so 07:00 is 07:00 on the days the clocks change
    /// (a time the change skips is taken as the time after it).
    #[must_use]
    pub fn at_minute(&self, day_s: f64, minute: u32) -> f64 {
        if minute >= 1440 {
            return self.next_day_start(day_s) + f64::from(minute - 1440) * 60.0;
        }
        let date = self.civil(day_s).date();
        let (h, m) = ((minute / 60) as i8, (minute % 60) as i8);
        self.tz
            .to_timestamp(date.at(h, m, 0, 0))
            .map_or(day_s + f64::from(minute) * 60.0, |t| t.as_second() as f64)
    }

    /// Seconds from local midnight to `t_unix_s` on its local day.
    #[must_use]
    pub fn seconds_of_day(&self, t_unix_s: f64) -> f64 {
        t_unix_s - self.day_start(t_unix_s)
    }

    /// "14:05:09", local.
    #[must_use]
    pub fn hms(&self, t_unix_s: f64) -> String {
        let d = self.civil(t_unix_s);
        format!("{:02}:{:02}:{:02}", d.hour(), d.minute(), d.second())
    }

    /// "14:05", local.
    #[must_use]
    pub fn hm(&self, t_unix_s: f64) -> String {
        let d = self.civil(t_unix_s);
        format!("{:02}:{:02}", d.hour(), d.minute())
    }

    /// "2026-03-02", the local date.
    #[must_use]
    pub fn date(&self, t_unix_s: f64) -> String {
        let d = self.civil(t_unix_s).date();
        format!("{:04}-{:02}-{:02}", d.year(), d.month(), d.day())
    }

    /// "2026-03-02 14:05", local.
    #[must_use]
    pub fn date_hm(&self, t_unix_s: f64) -> String {
        format!("{} {}", self.date(t_unix_s), self.hm(t_unix_s))
    }

    /// The zone's abbreviation at that time ("KST", "CEST"; "UTC").
    #[must_use]
    pub fn abbreviation(&self, t_unix_s: f64) -> String {
        self.tz
            .to_offset_info(Self::timestamp(t_unix_s))
            .abbreviation()
            .to_owned()
    }

    /// "+09:00": the offset from UTC at that time.
    #[must_use]
    pub fn offset_label(&self, t_unix_s: f64) -> String {
        let s = self.tz.to_offset(Self::timestamp(t_unix_s)).seconds();
        let sign = if s < 0 { '-' } else { '+' };
        let s = s.unsigned_abs();
        format!("{sign}{:02}:{:02}", s / 3600, s / 60 % 60)
    }

    /// "2026-03-02T14:05:00+09:00": a local time a spreadsheet and a program both read.
    #[must_use]
    pub fn iso(&self, t_unix_s: f64) -> String {
        let d = self.civil(t_unix_s);
        format!(
            "{}T{:02}:{:02}:{:02}{}",
            self.date(t_unix_s),
            d.hour(),
            d.minute(),
            d.second(),
            self.offset_label(t_unix_s)
        )
    }

    /// The Unix time of a local date and time of day ("2026-03-02", seconds after midnight).
    ///
    /// # Errors
    /// The date is not `YYYY-MM-DD`.
    pub fn parse_day(&self, date: &str) -> Result<f64, String> {
        let d: Date = date
            .trim()
            .parse()
            .map_err(|_| format!("{date:?} is not a date (YYYY-MM-DD)"))?;
        Ok(self.start_of(d))
    }
}

/// The start (00:00 UTC) of the UTC day holding `t_unix_s`, Unix s: for what keeps UTC inside
/// (a log's file names).
#[must_use]
pub fn utc_day_start(t_unix_s: f64) -> f64 {
    (t_unix_s / DAY_S).floor() * DAY_S
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_seoul_day_starts_at_15_utc_and_a_berlin_day_can_be_23_hours() {
        let seoul = Zone::named("Asia/Seoul").expect("zone");
        // 2026-03-02 00:34 KST = 2026-03-01 15:34 UTC.
        let t = 1_772_379_240.0;
        assert_eq!(seoul.hm(t), "00:34");
        assert_eq!(seoul.date(t), "2026-03-02");
        assert_eq!(seoul.day_start(t) as i64, 1_772_377_200);
        assert_eq!(seoul.abbreviation(t), "KST");
        assert_eq!(seoul.iso(t), "2026-03-02T00:34:00+09:00");
        let berlin = Zone::named("Europe/Berlin").expect("zone");
        // 2026-03-29: the clocks go forward at 02:00.
        let day = berlin.parse_day("2026-03-29").expect("date");
        assert_eq!((berlin.next_day_start(day + 1.0) - day) as i64, 23 * 3600);
        assert_eq!(berlin.hm(berlin.at_minute(day, 7 * 60)), "07:00");
        assert_eq!((berlin.at_minute(day, 7 * 60) - day) as i64, 6 * 3600);
        assert!(Zone::named("Mars/Olympus").is_err());
        assert_eq!(Zone::utc().day_start(86_400.0 * 3.5) as i64, 86_400 * 3);
        assert_eq!(utc_day_start(86_400.0 * 3.5) as i64, 86_400 * 3);
    }
}
