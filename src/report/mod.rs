//! The day report: per wearer, one day's steps, distance, minutes per activity level, active
//! minutes, the longest inactive stretch and the alerts; counts/min per minute as CSV; and a
//! PNG chart of the day ([`chart`]). Computed from a [`Station`] that has seen the day (live
//! or replayed), so the command line and the GUI give the same report.
//!
//! Definitions, per local day of the site (its `timezone`, else the system's; a day the
//! clocks change has 23 or 25 hours, and the minutes file has that many rows):
//! * **active minutes**: minutes at the walking or running level (the wearer's cut points);
//! * **longest inactive stretch**: the longest run of consecutive minutes, within the wearer's
//!   inactivity hours (07:00–22:00 by default, so a night's sleep does not count), as the
//!   inactivity alert measures it: every minute under the wearer's inactivity counts (35
//!   counts/min by default) and without steps (with that alert off, at the resting level); a
//!   minute the station never received ends a run.

pub mod chart;
pub mod rooms;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use crate::algo::counts::Level;
use crate::days::Zone;
use crate::model::Station;
use crate::model::alerts::Alert;

/// Minutes in a day without a clock change (the chart's width).
pub const DAY_MIN: usize = 1440;

/// One minute of a wearer's day.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MinuteRow {
    /// Counts/min.
    pub counts: u32,
    /// Steps.
    pub steps: u16,
    /// Level by the wearer's cut points.
    pub level: Level,
}

/// A wearer's day.
#[derive(Clone, Debug, PartialEq)]
pub struct WearerDay {
    /// Node id.
    pub id: u16,
    /// Name.
    pub name: String,
    /// Steps.
    pub steps: u64,
    /// Distance, m.
    pub distance_m: f64,
    /// Minutes at sitting, walking, running.
    pub minutes: [u32; 3],
    /// Minutes walking or running.
    pub active_min: u32,
    /// The longest inactive stretch: its length, min, and start, Unix s.
    pub longest_inactive: Option<(u32, f64)>,
    /// Alerts raised about the wearer that day.
    pub alerts: usize,
    /// Each minute of the day (`None`: nothing received).
    pub by_minute: Vec<Option<MinuteRow>>,
}

/// One day's report.
#[derive(Clone, Debug, PartialEq)]
pub struct DayReport {
    /// Local midnight starting the day, Unix s.
    pub day_start_s: f64,
    /// The next local midnight, Unix s (23, 24 or 25 hours later).
    pub day_end_s: f64,
    /// The site's clock the day is read on.
    pub zone: Zone,
    /// Wearers, by node id.
    pub wearers: Vec<WearerDay>,
    /// Alerts raised that day (about wearers and beacons), with the name of whom they concern.
    pub alerts: Vec<(String, Alert)>,
    /// The parts of the day the source covers, Unix s (each log from its start to its last
    /// record; a live day until now): a minute outside them was not recorded, which is not
    /// the same as nothing received from a wearer while the station listened.
    pub covered_s: Vec<(f64, f64)>,
    /// Each wearer's stays in the site's rooms ([`Self::with_rooms`]).
    pub stays: Vec<rooms::Stay>,
    /// Whether the site has rooms (the report then has their files).
    pub has_rooms: bool,
}

impl DayReport {
    /// The report of the site's local day holding `t_s`.
    #[must_use]
    pub fn of(st: &Station, t_s: f64) -> Self {
        let zone = st.zone().clone();
        let day_start_s = zone.day_start(t_s);
        let end = zone.next_day_start(day_start_s);
        let first_min = (day_start_s / 60.0).floor() as i64;
        let day_min = ((end - day_start_s) / 60.0).round() as i64;
        let wearers = st
            .wearers
            .values()
            .map(|w| {
                let by_minute: Vec<Option<MinuteRow>> = (0..day_min)
                    .map(|i| {
                        w.minutes.get(&(first_min + i)).map(|m| MinuteRow {
                            counts: m.counts,
                            steps: m.steps,
                            level: w.config.cut_points.level(m.counts),
                        })
                    })
                    .collect();
                let minutes = w.minutes_per_level(day_start_s, end);
                let hours = w.config.alerts.inactivity_hours;
                WearerDay {
                    id: w.config.id,
                    name: w.config.name.clone(),
                    steps: w.steps_between(day_start_s, end),
                    distance_m: w.distance_between_m(day_start_s, end),
                    minutes,
                    active_min: minutes[1] + minutes[2],
                    longest_inactive: longest_inactive(
                        &by_minute,
                        day_start_s,
                        |t| hours.contains(t, &zone),
                        w.config.alerts.inactive_counts,
                    ),
                    alerts: st
                        .alerts
                        .all()
                        .filter(|a| {
                            a.subject.wearer() == Some(w.config.id)
                                && (day_start_s..end).contains(&a.raised_s)
                        })
                        .count(),
                    by_minute,
                }
            })
            .collect();
        let alerts = st
            .alerts
            .all()
            .filter(|a| (day_start_s..end).contains(&a.raised_s))
            .map(|a| (st.name_of(a.subject), a.clone()))
            .collect();
        Self {
            day_start_s,
            day_end_s: end,
            zone,
            wearers,
            alerts,
            covered_s: vec![(day_start_s, st.now_s.clamp(day_start_s, end))],
            stays: Vec::new(),
            has_rooms: false,
        }
    }

    /// The same report, saying the source covers `from`..`to` (Unix s) of the day.
    #[must_use]
    pub fn covering(self, from: f64, to: f64) -> Self {
        self.covering_all(&[(from, to)])
    }

    /// The same, for a source of several parts (a folder of logs, with the hours between
    /// them not recorded).
    #[must_use]
    pub fn covering_all(mut self, parts: &[(f64, f64)]) -> Self {
        let (a, b) = (self.day_start_s, self.day_end_s);
        self.covered_s = parts
            .iter()
            .map(|&(from, to)| (from.clamp(a, b), to.clamp(a, b).max(from.clamp(a, b))))
            .filter(|(from, to)| to > from)
            .collect();
        self
    }

    /// Whether the minute starting at `t_s` lies in what the source covers.
    #[must_use]
    pub fn recorded(&self, t_s: f64) -> bool {
        self.covered_s
            .iter()
            .any(|&(from, to)| t_s + 60.0 > from && t_s < to)
    }

    /// The day, "2026-03-02".
    #[must_use]
    pub fn date(&self) -> String {
        self.zone.date(self.day_start_s)
    }

    /// Minutes in the day (1440, or 1380 / 1500 on the days the clocks change).
    #[must_use]
    pub fn minutes_in_day(&self) -> usize {
        ((self.day_end_s - self.day_start_s) / 60.0).round() as usize
    }

    /// "14:05", local.
    #[must_use]
    pub fn hm(&self, t_s: f64) -> String {
        self.zone.hm(t_s)
    }

    /// One row per wearer.
    #[must_use]
    pub fn wearers_csv(&self) -> String {
        let mut out = String::from(
            "id,name,steps,distance_m,sitting_min,walking_min,running_min,active_min,\
             longest_inactive_min,longest_inactive_from,alerts\n",
        );
        for w in &self.wearers {
            let (len, from) = w
                .longest_inactive
                .map_or((String::new(), String::new()), |(n, t)| {
                    (n.to_string(), self.hm(t))
                });
            let _ = writeln!(
                out,
                "{},{},{},{:.1},{},{},{},{},{},{},{}",
                w.id,
                csv_field(&w.name),
                w.steps,
                w.distance_m,
                w.minutes[0],
                w.minutes[1],
                w.minutes[2],
                w.active_min,
                len,
                from,
                w.alerts
            );
        }
        out
    }

    /// One row per minute of the day: the local time (with its offset from UTC, so the hour
    /// the clocks go back is not ambiguous), then each wearer's counts, steps and level
    /// (empty where nothing was received, or the source does not cover the minute).
    #[must_use]
    pub fn minutes_csv(&self) -> String {
        let mut out = String::from("time");
        for w in &self.wearers {
            for what in ["counts", "steps", "level"] {
                out.push(',');
                out.push_str(&csv_field(&format!("{} {what}", w.name)));
            }
        }
        out.push('\n');
        for i in 0..self.minutes_in_day() {
            let t = self.day_start_s + i as f64 * 60.0;
            let _ = write!(out, "{}", self.zone.iso(t));
            for w in &self.wearers {
                match w.by_minute[i] {
                    Some(m) => {
                        let _ = write!(out, ",{},{},{}", m.counts, m.steps, m.level.name());
                    }
                    None => out.push_str(",,,"),
                }
            }
            out.push('\n');
        }
        out
    }

    /// One row per alert raised that day.
    #[must_use]
    pub fn alerts_csv(&self) -> String {
        let mut out = String::from("raised,who,kind,cleared,acknowledged,detail\n");
        let stamp = |t: Option<f64>| t.map_or_else(String::new, |t| self.zone.iso(t));
        for (who, a) in &self.alerts {
            let _ = writeln!(
                out,
                "{},{},{},{},{},{}",
                stamp(Some(a.raised_s)),
                csv_field(who),
                a.kind.label(),
                stamp(a.cleared_s),
                stamp(a.acked_s),
                csv_field(&a.detail)
            );
        }
        out
    }

    /// One row per fall that day: when and where, how hard, how long the wearer lay, and how
    /// fast someone came (`response_s`: from the station hearing of it to a caregiver's
    /// acknowledgement; `since_fall_s`: from the impact).
    #[must_use]
    pub fn falls_csv(&self) -> String {
        let mut out = String::from(
            "fell,who,place,impact_g,tilt_deg,lay_s,moved_again,reminders,escalated,acknowledged,\
             response_s,since_fall_s,by,cause\n",
        );
        let stamp = |t: Option<f64>| t.map_or_else(String::new, |t| self.zone.iso(t));
        for (who, a) in self.alerts.iter().filter(|(_, a)| a.fall.is_some()) {
            let Some(f) = &a.fall else { continue };
            let secs = |t: Option<f64>, from: f64| {
                t.map_or_else(String::new, |t| format!("{:.0}", (t - from).max(0.0)))
            };
            let _ = writeln!(
                out,
                "{},{},{},{:.2},{:.0},{:.0},{},{},{},{},{},{},{},{}",
                stamp(Some(a.raised_s)),
                csv_field(who),
                csv_field(f.place.as_deref().unwrap_or_default()),
                f.impact_g,
                f.tilt_deg,
                f.still_s,
                stamp(f.moved_again_s),
                f.reminders,
                stamp(f.escalated_s),
                stamp(a.acked_s),
                secs(a.acked_s, f.heard_s),
                secs(a.acked_s, a.raised_s),
                csv_field(&f.by),
                f.cause.map_or("", crate::model::alerts::FallCause::label),
            );
        }
        out
    }

    /// Writes the CSV files (three, one of falls when there were any, and two of rooms when
    /// the site has rooms) and the PNG
    /// chart into `dir` (created), as one set ([`crate::files::write_set`]: an older report
    /// of the day stays whole if this one cannot be written); returns their paths.
    pub fn write(&self, dir: &Path) -> std::io::Result<Vec<PathBuf>> {
        self.write_with(dir, crate::files::write_synced)
    }

    /// [`Self::write`] with `write` writing each file (a test's failing disk).
    pub fn write_with(
        &self,
        dir: &Path,
        write: impl FnMut(&Path, &[u8]) -> std::io::Result<()>,
    ) -> std::io::Result<Vec<PathBuf>> {
        crate::files::private_dir_all(dir)?;
        let base = format!("report-{}", self.date());
        let mut files = vec![
            (format!("{base}-wearers.csv"), with_bom(&self.wearers_csv())),
            (format!("{base}-minutes.csv"), with_bom(&self.minutes_csv())),
            (format!("{base}-alerts.csv"), with_bom(&self.alerts_csv())),
            (
                format!("{base}.png"),
                chart::png(self).map_err(std::io::Error::other)?,
            ),
        ];
        if self.alerts.iter().any(|(_, a)| a.fall.is_some()) {
            files.push((format!("{base}-falls.csv"), with_bom(&self.falls_csv())));
        }
        if self.has_rooms {
            files.push((format!("{base}-rooms.csv"), with_bom(&self.stays_csv())));
            files.push((
                format!("{base}-room-minutes.csv"),
                with_bom(&self.room_minutes_csv()),
            ));
        }
        crate::files::write_set(dir, &files, write)
    }
}

/// A CSV file's bytes: UTF-8 after a byte-order mark, which is how a spreadsheet (Excel,
/// `LibreOffice`) knows the file is UTF-8 and shows 김영희 rather than mojibake.
fn with_bom(csv: &str) -> Vec<u8> {
    let mut out = Vec::with_capacity(csv.len() + 3);
    out.extend_from_slice("\u{feff}".as_bytes());
    out.extend_from_slice(csv.as_bytes());
    out
}

/// A CSV field, quoted when it holds a comma, a quote or a line break.
#[must_use]
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// The longest run of received minutes without steps, each under `under_counts` counts/min
/// (the inactivity alert's rule; 0: that alert is off, and the resting level is taken),
/// whose minutes all fall within `applies`: length in minutes and start time.
fn longest_inactive(
    by_minute: &[Option<MinuteRow>],
    day_start_s: f64,
    applies: impl Fn(f64) -> bool,
    under_counts: u32,
) -> Option<(u32, f64)> {
    let quiet = |m: &MinuteRow| {
        m.steps == 0
            && if under_counts > 0 {
                m.counts < under_counts
            } else {
                m.level == Level::Sitting
            }
    };
    let mut best: Option<(u32, f64)> = None;
    let mut run: Option<(u32, f64)> = None;
    for (i, m) in by_minute.iter().enumerate() {
        let t = day_start_s + i as f64 * 60.0;
        let inactive = applies(t) && m.is_some_and(|m| quiet(&m));
        run = if inactive {
            Some(run.map_or((1, t), |(n, from)| (n + 1, from)))
        } else {
            None
        };
        if let Some(r) = run
            && best.is_none_or(|b| r.0 > b.0)
        {
            best = Some(r);
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::{Level, MinuteRow, longest_inactive};

    /// The longest inactive stretch is the inactivity alert's: a resting minute over the
    /// alert's counts, or a minute with a step, ends it; a minute not received too.
    #[test]
    fn the_longest_inactive_stretch_is_measured_as_the_alert_measures_it() {
        let row = |counts, steps| {
            Some(MinuteRow {
                counts,
                steps,
                level: Level::Sitting,
            })
        };
        let mut minutes = vec![row(10, 0); 30];
        minutes[10] = row(60, 0); // resting, but over 35 counts/min
        minutes[20] = row(5, 1);
        minutes[25] = None;
        let always = |_| true;
        assert_eq!(longest_inactive(&minutes, 0.0, always, 35), Some((10, 0.0)));
        // The alert off: every resting minute without steps counts.
        assert_eq!(longest_inactive(&minutes, 0.0, always, 0), Some((20, 0.0)));
        // Out of the alert's hours: nothing.
        assert_eq!(longest_inactive(&minutes, 0.0, |_| false, 35), None);
    }
}
