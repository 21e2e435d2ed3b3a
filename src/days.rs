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

    /// The clock's minutes from the local midnight starting the day of `day_s` to `t_unix_s`:
    /// 07:00 is 420 on the days the clocks change too, 00:30 the day after 1470.
    #[must_use]
    pub fn clock_minutes(&self, day_s: f64, t_unix_s: f64) -> f64 {
        let from = self.civil(self.day_start(day_s));
        let to = self.civil(t_unix_s);
        to.duration_since(from).as_secs_f64() / 60.0 + (t_unix_s - t_unix_s.floor()) / 60.0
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

/// Hours of the day when a rule applies, minutes since local midnight by the wall clock (on
/// the day the clocks change, 07:00 is still 07:00).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Hours {
    /// Start, minutes after midnight (0..1440).
    pub from_min: u16,
    /// End, minutes after midnight (0..1440); equal to `from_min` for all day.
    pub to_min: u16,
}

impl Hours {
    /// All day.
    pub const ALL_DAY: Self = Self {
        from_min: 0,
        to_min: 0,
    };
    /// The day hours, 07:00–22:00.
    pub const DAY: Self = Self {
        from_min: 7 * 60,
        to_min: 22 * 60,
    };

    /// Whether these are all day.
    #[must_use]
    pub fn all_day(self) -> bool {
        self.from_min % 1440 == self.to_min % 1440
    }

    /// Whether time `t_s` (Unix seconds) falls within the hours, read on the site's clock.
    #[must_use]
    pub fn contains(self, t_s: f64, zone: &Zone) -> bool {
        self.window_at(t_s, zone).is_some()
    }

    /// The window of these hours that contains `t_s`: its start and end, Unix seconds.
    #[must_use]
    pub fn window_at(self, t_s: f64, zone: &Zone) -> Option<(f64, f64)> {
        if self.all_day() {
            return Some((f64::NEG_INFINITY, f64::INFINITY));
        }
        let day = zone.day_start(t_s);
        [zone.day_start_after(day, -1), day]
            .into_iter()
            .map(|d| self.window_of_day(d, zone))
            .find(|&(a, b)| a <= t_s && t_s < b)
    }

    /// The window that starts on the local day starting at `day_s`: wall-clock times, so a
    /// window ends at its hour on the days the clocks change.
    #[must_use]
    pub fn window_of_day(self, day_s: f64, zone: &Zone) -> (f64, f64) {
        let from = zone.at_minute(day_s, u32::from(self.from_min));
        let mut to = zone.at_minute(day_s, u32::from(self.to_min));
        if to <= from {
            to = zone.at_minute(zone.next_day_start(day_s), u32::from(self.to_min));
        }
        (from, to)
    }

    /// The first time a condition that has held since `since_s` has held for `need_s` within
    /// one window of these hours (counting from the window's start at the earliest), if that is
    /// no later than `until_s`.
    #[must_use]
    pub fn due(self, since_s: f64, need_s: f64, until_s: f64, zone: &Zone) -> Option<f64> {
        if self.all_day() {
            let due = since_s + need_s;
            return (due <= until_s).then_some(due);
        }
        let mut day = zone.day_start_after(since_s, -1);
        while day <= until_s {
            let (a, b) = self.window_of_day(day, zone);
            let due = a.max(since_s) + need_s;
            if due <= b && b > since_s {
                return (due <= until_s).then_some(due);
            }
            day = zone.next_day_start(day);
        }
        None
    }

    /// "07:00–22:00", or "all day".
    #[must_use]
    pub fn label(self) -> String {
        if self.all_day() {
            return "all day".into();
        }
        let hm = |m: u16| format!("{:02}:{:02}", m / 60, m % 60);
        format!("{}–{}", hm(self.from_min), hm(self.to_min))
    }
}

/// Parses a time of day typed as `HH:MM` or `HH:MM:SS` (24-hour) into seconds after
/// midnight.
///
/// # Errors
/// Anything else, in words.
pub fn parse_time_of_day(text: &str) -> Result<f64, String> {
    let parts: Vec<&str> = text.trim().split(':').collect();
    let nums: Option<Vec<u32>> = parts.iter().map(|p| p.trim().parse().ok()).collect();
    match nums.as_deref() {
        Some([h, m]) if *h < 24 && *m < 60 => Ok(f64::from(h * 3600 + m * 60)),
        Some([h, m, s]) if *h < 24 && *m < 60 && *s < 60 => Ok(f64::from(h * 3600 + m * 60 + s)),
        _ => Err(format!(
            "{:?}: type a time as HH:MM or HH:MM:SS",
            text.trim()
        )),
    }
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
        // Up at 07:00 that day is 420 minutes after its midnight by the clock (six hours
        // after it by the watch), and 00:30 after it 1470; in October's 25-hour day too.
        let up = berlin.at_minute(day, 7 * 60);
        assert!((up - day - 6.0 * 3600.0).abs() < 1e-9);
        assert!((berlin.clock_minutes(day, up) - 420.0).abs() < 1e-9);
        let late = berlin.at_minute(day, 24 * 60 + 30);
        assert!((berlin.clock_minutes(day, late) - 1470.0).abs() < 1e-9);
        let autumn = berlin.parse_day("2026-10-25").expect("date");
        let up = berlin.at_minute(autumn, 7 * 60);
        assert!((up - autumn - 8.0 * 3600.0).abs() < 1e-9);
        assert!((berlin.clock_minutes(autumn, up + 30.0) - 420.5).abs() < 1e-9);
        assert_eq!((berlin.at_minute(day, 7 * 60) - day) as i64, 6 * 3600);
        assert!(Zone::named("Mars/Olympus").is_err());
        assert_eq!(Zone::utc().day_start(86_400.0 * 3.5) as i64, 86_400 * 3);
        assert_eq!(utc_day_start(86_400.0 * 3.5) as i64, 86_400 * 3);
    }
}
