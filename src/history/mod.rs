//! Days kept: a compact summary of each resident's local day — steps, distance, minutes per
//! activity level, minutes per room, the night's room changes and bathroom visits, when they
//! got up and went to bed, their alerts and how fast each was answered — one file a day
//! (`DIR/YYYY-MM-DD.json`), for trends across weeks and months.
//!
//! A summary is made from the day report ([`crate::report::DayReport`]) of the day, the one the
//! window exports and `pns-station report` writes: the same figures, from the same code. The
//! live station writes yesterday's once its day is over, and `pns-station days LOGS… --out
//! DIR` rebuilds any that are missing from the logs ([`build`]); both go through
//! [`build::build_missing`], so a summary the station wrote and one rebuilt are the same.
//!
//! A file is written atomically (a crash leaves the old one or the new one, never half), and
//! one that cannot be read is named and rebuilt, the others kept ([`load_dir`]).

pub mod build;
pub mod norms;
pub mod synthetic;
pub mod trend;

use crate::report::rooms::Stay;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::days::Hours;
use crate::model::alerts::AlertKind;
use crate::report::DayReport;

/// The version of the day file this program writes and reads.
pub const VERSION: u32 = 1;

/// The night, for its room changes and bathroom visits: 22:00–07:00 on the site's clock
/// (a care home's night shift, and the hours its residents are meant to sleep).
pub const NIGHT: Hours = Hours {
    from_min: 22 * 60,
    to_min: 7 * 60,
};

/// A stay shorter than this is not a visit, s (a doorway crossed, a position that touched a
/// room on its way past).
pub const VISIT_MIN_S: f64 = 60.0;

/// Getting up: the first minute from 04:00 (local) whose next [`UP_WINDOW_MIN`] minutes hold at
/// least [`UP_STEPS`] steps — a morning's walk to breakfast or the bathroom and back to the
/// room, not one trip to the toilet at night (about 30 steps each way in a care home).
pub const UP_STEPS: u64 = 100;
/// The window of [`UP_STEPS`], min.
pub const UP_WINDOW_MIN: usize = 60;
/// The earliest time of day that is getting up rather than a night visit, min after midnight.
pub const UP_FROM_MIN: usize = 4 * 60;
/// Going to bed: the last step of the day, when it is at or after 16:00 (a care home's
/// residents may lie down for the night after an early supper) and the rest of the day (at
/// least [`BED_STILL_MIN`] minutes, nine in ten of them heard) has none.
pub const BED_FROM_MIN: usize = 16 * 60;
/// The stillness that makes the last step of the evening going to bed, min.
pub const BED_STILL_MIN: usize = 20;

/// One resident's day.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DaySummary {
    /// Node id.
    pub wearer: u16,
    /// Name.
    pub name: String,
    /// Minutes with a record from the unit.
    pub heard_min: u32,
    /// Steps.
    pub steps: u64,
    /// Distance, m (to 0.1 m).
    pub distance_m: f64,
    /// Minutes sitting (or lying), walking, running, by the wearer's cut points.
    pub minutes: [u32; 3],
    /// Minutes in each room (to 0.1 min), most first; "outside" when in none, "unknown, near
    /// X" when a silent beacon could not tell.
    pub rooms: Vec<(String, f64)>,
    /// Stays in a bathroom of at least [`VISIT_MIN_S`].
    pub bathroom_visits: u32,
    /// Those that began at night ([`NIGHT`]).
    pub night_bathroom_visits: u32,
    /// Minutes in a bathroom (to 0.1 min).
    pub bathroom_min: f64,
    /// Room changes at night (stays of at least [`VISIT_MIN_S`] begun then, after the first).
    pub night_room_changes: u32,
    /// Minutes with steps at night: out of bed.
    pub night_active_min: u32,
    /// When they got up, Unix s ([`UP_STEPS`]); `None`: not that day, or not heard.
    pub up_s: Option<f64>,
    /// When they went to bed, Unix s ([`BED_FROM_MIN`]); `None`: after midnight, or not heard.
    pub bed_s: Option<f64>,
    /// Alerts raised about them that day.
    pub alerts: u32,
    /// Of those, falls.
    pub falls: u32,
    /// Of those, acknowledged.
    pub acknowledged: u32,
    /// How long the acknowledged ones waited, s: median and longest.
    pub response_median_s: Option<f64>,
    /// The longest.
    pub response_max_s: Option<f64>,
}

/// A day's file: the day and every resident's summary.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DayFile {
    /// [`VERSION`].
    pub v: u32,
    /// The site's local date, YYYY-MM-DD.
    pub date: String,
    /// The site's time zone.
    pub timezone: String,
    /// Local midnight starting the day, Unix s.
    pub day_start_s: f64,
    /// Minutes of the day the logs cover (a day the station was off for is short).
    pub covered_min: u32,
    /// Each resident's summary, by node id.
    pub residents: Vec<DaySummary>,
}

fn tenth(x: f64) -> f64 {
    // (+ 0.0: an empty sum is −0.0, written "-0.0".)
    (x * 10.0).round() / 10.0 + 0.0
}

/// `f` of the zone of this name (`None`: not in the time zone database), each zone looked
/// up once a thread.
fn with_zone<R>(name: &str, f: impl FnOnce(Option<&crate::days::Zone>) -> R) -> R {
    type Zones = std::collections::HashMap<String, Option<crate::days::Zone>>;
    thread_local! {
        static ZONES: std::cell::RefCell<Zones> = std::cell::RefCell::default();
    }
    ZONES.with(|zones| {
        let mut zones = zones.borrow_mut();
        if !zones.contains_key(name) {
            zones.insert(name.to_owned(), crate::days::Zone::named(name).ok());
        }
        f(zones[name].as_ref())
    })
}

impl DayFile {
    /// The clock's minutes after this day's midnight at `t_unix_s`, in the day's own zone
    /// (07:00 is 420 on the days the clocks change too; in a zone not known, the minutes
    /// since its midnight).
    #[must_use]
    pub fn clock_min(&self, t_unix_s: f64) -> f64 {
        if self.timezone == "UTC" {
            return (t_unix_s - self.day_start_s) / 60.0;
        }
        with_zone(&self.timezone, |zone| match zone {
            Some(zone) => zone.clock_minutes(self.day_start_s, t_unix_s),
            None => (t_unix_s - self.day_start_s) / 60.0,
        })
    }

    /// The summary of a day report (with its rooms, if the site has them).
    #[must_use]
    pub fn of(report: &DayReport) -> Self {
        let covered: f64 = report
            .covered_s
            .iter()
            .map(|&(a, b)| (b.min(report.day_end_s) - a.max(report.day_start_s)).max(0.0))
            .sum();
        Self {
            v: VERSION,
            date: report.date(),
            timezone: report.zone.name().to_owned(),
            day_start_s: report.day_start_s,
            covered_min: (covered / 60.0).round() as u32,
            residents: report
                .wearers
                .iter()
                .map(|w| summary_of(report, w))
                .collect(),
        }
    }

    /// The file's name in a folder of days.
    #[must_use]
    pub fn file_name(date: &str) -> String {
        format!("{date}.json")
    }

    /// Writes it into `dir` (made if missing), atomically; its path.
    ///
    /// # Errors
    /// The folder or file cannot be written.
    pub fn write(&self, dir: &Path) -> std::io::Result<PathBuf> {
        std::fs::create_dir_all(dir)?;
        let path = dir.join(Self::file_name(&self.date));
        let mut text = serde_json::to_string(self).map_err(std::io::Error::other)?;
        text.push('\n');
        crate::files::write_set(
            dir,
            &[(Self::file_name(&self.date), text.into_bytes())],
            crate::files::write_synced,
        )?;
        Ok(path)
    }

    /// Reads a day's file.
    ///
    /// # Errors
    /// It cannot be read, is not a day file, or is of a newer version: in words, naming it.
    pub fn read(path: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
        let f: Self = serde_json::from_str(&text).map_err(|e| {
            format!(
                "{}: line {}, column {}: {e}",
                path.display(),
                e.line(),
                e.column()
            )
        })?;
        if f.v > VERSION {
            return Err(format!(
                "{}: a day file of version {} (this program reads {VERSION})",
                path.display(),
                f.v
            ));
        }
        // The date is the file's own name, YYYY-MM-DD (it orders and names the days).
        let stem = path
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or_default();
        let well_formed = f.date.len() == 10
            && f.date.bytes().enumerate().all(|(i, b)| {
                if i == 4 || i == 7 {
                    b == b'-'
                } else {
                    b.is_ascii_digit()
                }
            });
        if !well_formed || f.date != stem || !f.day_start_s.is_finite() {
            return Err(format!(
                "{}: its date {:?} is not YYYY-MM-DD, the file's name",
                path.display(),
                f.date
            ));
        }
        Ok(f)
    }
}

/// The day files of a folder, in date order, and each one that could not be read, in words
/// (a missing folder has none).
#[must_use]
pub fn load_dir(dir: &Path) -> (Vec<DayFile>, Vec<String>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return (Vec::new(), Vec::new());
    };
    let mut paths: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| is_day_file(p))
        .collect();
    paths.sort();
    let mut days = Vec::new();
    let mut problems = Vec::new();
    for p in paths {
        match DayFile::read(&p) {
            Ok(f) => days.push(f),
            Err(e) => problems.push(e),
        }
    }
    (days, problems)
}

/// `YYYY-MM-DD.json`.
fn is_day_file(p: &Path) -> bool {
    p.file_name().and_then(|n| n.to_str()).is_some_and(|n| {
        n.len() == 15
            && Path::new(n).extension().is_some_and(|e| e == "json")
            && n[..10].bytes().enumerate().all(|(i, b)| {
                if i == 4 || i == 7 {
                    b == b'-'
                } else {
                    b.is_ascii_digit()
                }
            })
    })
}

/// A wearer's visits from their stays: a stay and an unknown one near the same room next to
/// it (a beacon that would tell fell silent, or was heard again, while the wearer was there)
/// are one visit, of the room's kind as the beacons told it.
fn visits_of(stays: &[&Stay]) -> Vec<Stay> {
    let base = |s: &Stay| -> String {
        s.room
            .strip_prefix(crate::algo::rooms::presence::UNKNOWN_NEAR)
            .unwrap_or(&s.room)
            .to_owned()
    };
    let mut out: Vec<Stay> = Vec::new();
    let mut last_unknown = false;
    for &s in stays {
        let unknown = s.kind == "unknown";
        let joins = last_unknown || unknown;
        last_unknown = unknown;
        match out.last_mut() {
            Some(v) if joins && base(v) == base(s) => {
                v.to_s = v.to_s.max(s.to_s);
                if v.kind == "unknown" {
                    v.kind.clone_from(&s.kind);
                    v.room.clone_from(&s.room);
                }
            }
            _ => out.push(s.clone()),
        }
    }
    out
}

fn summary_of(report: &DayReport, w: &crate::report::WearerDay) -> DaySummary {
    let zone = &report.zone;
    let stays: Vec<&Stay> = report.stays.iter().filter(|s| s.wearer == w.id).collect();
    let visits = visits_of(&stays);
    let long = |s: &&Stay| s.to_s - s.from_s >= VISIT_MIN_S;
    let at_night = |t: f64| NIGHT.contains(t, zone);
    let bath = visits.iter().filter(long).filter(|s| s.kind == "bathroom");
    let night_changes = visits
        .iter()
        .filter(long)
        .skip(1)
        .filter(|s| at_night(s.from_s))
        .count();
    let night_active = w
        .by_minute
        .iter()
        .enumerate()
        .filter(|(i, m)| {
            m.is_some_and(|m| m.steps > 0) && at_night(report.day_start_s + *i as f64 * 60.0 + 30.0)
        })
        .count();
    let mine: Vec<&crate::model::alerts::Alert> = report
        .alerts
        .iter()
        .map(|(_, a)| a)
        .filter(|a| a.subject.wearer() == Some(w.id))
        .collect();
    let mut waits: Vec<f64> = mine
        .iter()
        .filter_map(|a| a.acked_s.map(|k| (k - a.raised_s).max(0.0)))
        .collect();
    waits.sort_by(f64::total_cmp);
    DaySummary {
        wearer: w.id,
        name: w.name.clone(),
        heard_min: w.by_minute.iter().filter(|m| m.is_some()).count() as u32,
        steps: w.steps,
        distance_m: tenth(w.distance_m),
        minutes: w.minutes,
        rooms: report
            .room_minutes(w.id)
            .into_iter()
            .map(|(r, m)| (r, tenth(m)))
            .collect(),
        bathroom_visits: bath.clone().count() as u32,
        night_bathroom_visits: bath.filter(|s| at_night(s.from_s)).count() as u32,
        bathroom_min: tenth(
            stays
                .iter()
                .filter(|s| s.kind == "bathroom")
                .map(|s| s.minutes())
                .sum(),
        ),
        night_room_changes: night_changes as u32,
        night_active_min: night_active as u32,
        up_s: up_of(report.day_start_s, w),
        bed_s: bed_of(report.day_start_s, w),
        alerts: mine.len() as u32,
        falls: mine.iter().filter(|a| a.kind == AlertKind::Fall).count() as u32,
        acknowledged: waits.len() as u32,
        response_median_s: (!waits.is_empty()).then(|| tenth(waits[(waits.len() - 1) / 2])),
        response_max_s: waits.last().copied().map(tenth),
    }
}

/// Steps in each minute of the day (0 when nothing was heard).
fn steps_by_minute(w: &crate::report::WearerDay) -> Vec<u64> {
    w.by_minute
        .iter()
        .map(|m| m.map_or(0, |m| u64::from(m.steps)))
        .collect()
}

/// When the wearer got up ([`UP_STEPS`]), Unix s.
fn up_of(day_start_s: f64, w: &crate::report::WearerDay) -> Option<f64> {
    let steps = steps_by_minute(w);
    (UP_FROM_MIN..steps.len())
        .find(|&i| {
            steps[i] > 0
                && steps[i..(i + UP_WINDOW_MIN).min(steps.len())]
                    .iter()
                    .sum::<u64>()
                    >= UP_STEPS
        })
        .map(|i| day_start_s + i as f64 * 60.0)
}

/// When the wearer went to bed ([`BED_FROM_MIN`]): the end of the minute of the day's last
/// step, Unix s.
fn bed_of(day_start_s: f64, w: &crate::report::WearerDay) -> Option<f64> {
    let steps = steps_by_minute(w);
    let last = steps.iter().rposition(|&s| s > 0)?;
    // The rest of the day heard and still (a unit not heard is not a wearer in bed).
    let rest = &w.by_minute[last + 1..];
    let heard = rest.iter().filter(|m| m.is_some()).count();
    (last >= BED_FROM_MIN && rest.len() >= BED_STILL_MIN && heard * 10 >= rest.len() * 9)
        .then(|| day_start_s + (last + 1) as f64 * 60.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::algo::counts::Level;
    use crate::report::{MinuteRow, WearerDay};

    /// A bathroom stay that turns unknown (the beacon fell silent) and known again is one
    /// visit; a stay unknown near another room, or the corridor between, is not joined.
    #[test]
    fn a_stay_and_its_unknown_part_are_one_visit() {
        let stay = |room: &str, kind: &str, from_s: f64, to_s: f64| Stay {
            wearer: 1,
            room: room.into(),
            kind: kind.into(),
            from_s,
            to_s,
        };
        let stays = [
            stay("Corridor", "room", 0.0, 100.0),
            stay("Bathroom", "bathroom", 100.0, 400.0),
            stay("unknown, near Bathroom", "unknown", 400.0, 700.0),
            stay("Bathroom", "bathroom", 700.0, 900.0),
            stay("Corridor", "room", 900.0, 950.0),
            stay("unknown, near Room 1", "unknown", 950.0, 1000.0),
            stay("Bathroom", "bathroom", 1000.0, 1200.0),
        ];
        let refs: Vec<&Stay> = stays.iter().collect();
        let v = visits_of(&refs);
        let names: Vec<(&str, &str, f64, f64)> = v
            .iter()
            .map(|s| (s.room.as_str(), s.kind.as_str(), s.from_s, s.to_s))
            .collect();
        assert_eq!(
            names,
            [
                ("Corridor", "room", 0.0, 100.0),
                ("Bathroom", "bathroom", 100.0, 900.0),
                ("Corridor", "room", 900.0, 950.0),
                ("unknown, near Room 1", "unknown", 950.0, 1000.0),
                ("Bathroom", "bathroom", 1000.0, 1200.0),
            ]
        );
    }

    /// A day of minutes: `steps` at the given minutes, heard all day.
    fn day(steps: &[(usize, u16)]) -> WearerDay {
        let mut by_minute: Vec<Option<MinuteRow>> = vec![
            Some(MinuteRow {
                counts: 10,
                steps: 0,
                level: Level::Sitting,
            });
            1440
        ];
        for &(m, s) in steps {
            by_minute[m] = Some(MinuteRow {
                counts: 900,
                steps: s,
                level: Level::Walking,
            });
        }
        WearerDay {
            id: 1,
            name: "Mrs Kim".into(),
            steps: steps.iter().map(|s| u64::from(s.1)).sum(),
            distance_m: 0.0,
            minutes: [0; 3],
            active_min: 0,
            longest_inactive: None,
            alerts: 0,
            by_minute,
        }
    }

    #[test]
    fn a_night_visit_is_not_getting_up_and_the_last_walk_of_the_evening_is_bed() {
        // 02:10 to the toilet and back (30 steps each way); 07:05 to breakfast; 21:30 to bed.
        let w = day(&[
            (130, 30),
            (134, 30),
            (425, 60),
            (426, 70),
            (700, 40),
            (1290, 50),
        ]);
        assert_eq!(up_of(0.0, &w), Some(425.0 * 60.0));
        assert_eq!(bed_of(0.0, &w), Some(1291.0 * 60.0));
        // A walk at 23:55 is not bed (the rest of the day is too short to tell); nor is a
        // unit not heard all evening.
        let late = day(&[(425, 120), (1435, 20)]);
        assert_eq!(bed_of(0.0, &late), None);
        let mut off = day(&[(425, 120), (1000, 20)]);
        for m in &mut off.by_minute[1100..] {
            *m = None;
        }
        assert_eq!(bed_of(0.0, &off), None);
        // A day in bed: never up.
        assert_eq!(up_of(0.0, &day(&[(200, 30)])), None);
    }

    #[test]
    fn only_day_files_are_day_files() {
        assert!(is_day_file(Path::new("/x/2026-03-02.json")));
        for name in [
            "2026-3-02.json",
            "2026-03-02.json.tmp",
            ".2026-03-02.json.1.tmp",
            "notes.json",
        ] {
            assert!(!is_day_file(Path::new(name)), "{name}");
        }
    }
}
