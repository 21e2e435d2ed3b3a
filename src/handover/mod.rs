//! The shift handover: for one shift (22:00–07:00 by default, on the site's wall clock), what
//! the next shift needs to know of each resident — when they were up and where they went,
//! their bathroom visits, their falls and other alerts with who acknowledged them and how fast
//! (or that nobody has), and what was unusual against their own normal — and of the site: the
//! alerts still open at the shift's end, the beacons that went silent, the minutes not
//! recorded.
//!
//! A shift crosses midnight, so it is made of the day reports ([`DayReport`]) of the local
//! days it touches ([`Part`]), each from a station that has seen its day (live, or replayed
//! with its corrected tracks), joined: the minutes of the shift, the rooms' stays (a stay cut
//! at midnight by the day reports is one stay again), the alerts as the latest station knows
//! them (an alert raised at 23:50 and acknowledged at 00:10 is acknowledged). The figures are
//! the day report's and the days kept's own rules ([`crate::history`]: a bathroom visit is a
//! stay of at least [`VISIT_MIN_S`] in a bathroom, begun in the shift), so the handover and the
//! day summary count the same visits. Pure data, rendered as plain text ([`Handover::text`],
//! the GUI's lines) and as a printable HTML page ([`html`]).

pub mod html;
pub mod normal;
pub mod shift;
mod text;

use std::collections::BTreeMap;

use crate::days::Zone;
use crate::history::{DayFile, VISIT_MIN_S};
use crate::model::alerts::{Alert, AlertKind, FallCause};
use crate::report::DayReport;
use crate::report::rooms::Stay;

pub use normal::Normal;
pub use shift::Shift;
pub use text::{Line, Section, duration};

/// Minutes without a step that end a time up (a pause at the basin is not back in bed).
pub const UP_GAP_MIN: usize = 5;

/// Stays of one room this close either side of midnight are one stay, s (a day report's
/// stays end at its last track point, the next day's begin at its first).
pub const MIDNIGHT_GAP_S: f64 = 60.0;

/// A stay elsewhere shorter than this, begun as a new day's track starts, between two stays in
/// one room, is not a move, s (one in a bathroom is kept: it may be a visit).
pub const MIDNIGHT_BLIP_S: f64 = 180.0;

/// One local day's share of a shift: its day report (with its rooms) and every alert the
/// station at the end of that day knows of, with whom each concerns (those raised the day
/// before too, and acknowledgements made after the day's alerts were raised).
#[derive(Clone, Debug)]
pub struct Part {
    /// The day's report.
    pub report: DayReport,
    /// The alerts known at its end.
    pub alerts: Vec<(String, Alert)>,
}

impl Part {
    /// A day report whose own alerts are all that is known.
    #[must_use]
    pub fn of_report(report: DayReport) -> Self {
        let alerts = report.alerts.clone();
        Self { report, alerts }
    }
}

/// A time the resident was up: minutes with steps, a pause of under [`UP_GAP_MIN`] kept in.
#[derive(Clone, Debug, PartialEq)]
pub struct Up {
    /// From the start of its first minute with steps, Unix s.
    pub from_s: f64,
    /// To the end of its last, Unix s.
    pub to_s: f64,
    /// Steps.
    pub steps: u64,
    /// The rooms they went into meanwhile (stays of at least [`VISIT_MIN_S`] begun then).
    pub rooms: Vec<String>,
}

/// An alert as the handover tells it.
#[derive(Clone, Debug, PartialEq)]
pub struct AlertLine {
    /// Kind.
    pub kind: AlertKind,
    /// Whom it concerns ("Mrs Kim", "beacon Lounge").
    pub who: String,
    /// When raised, Unix s.
    pub raised_s: f64,
    /// When its condition ended, Unix s.
    pub cleared_s: Option<f64>,
    /// When acknowledged, Unix s.
    pub acked_s: Option<f64>,
    /// Who acknowledged it, when the station knows (a fall's answer, the name the window
    /// was acknowledging as, a viewer's): `None` otherwise — never made up.
    pub by: Option<String>,
    /// What a fall was, as the caregiver who acknowledged it said.
    pub cause: Option<FallCause>,
    /// Where (a fall's place, "in Bathroom").
    pub place: Option<String>,
    /// What was seen, in words.
    pub detail: String,
}

impl AlertLine {
    /// What a fall was found to be by the caregiver who came: a fall until they say
    /// otherwise (the page and the command's JSON count by it).
    #[must_use]
    pub fn found(&self) -> FallCause {
        self.cause.unwrap_or(FallCause::Fall)
    }

    fn of(who: &str, a: &Alert) -> Self {
        let fall = a.fall.as_ref();
        Self {
            kind: a.kind,
            who: who.to_owned(),
            raised_s: a.raised_s,
            cleared_s: a.cleared_s,
            acked_s: a.acked_s,
            by: fall
                .map(|f| f.by.trim())
                .filter(|b| !b.is_empty())
                .or(Some(a.acked_by.trim()).filter(|b| !b.is_empty()))
                .map(str::to_owned),
            cause: fall.and_then(|f| f.cause),
            place: fall.and_then(|f| f.place.clone()),
            detail: a.detail.clone(),
        }
    }

    /// Whether nobody had acknowledged it by `t_s`.
    #[must_use]
    pub fn open_at(&self, t_s: f64) -> bool {
        self.raised_s < t_s && self.acked_s.is_none_or(|k| k > t_s)
    }
}

/// One resident's shift.
#[derive(Clone, Debug, PartialEq)]
pub struct ResidentShift {
    /// Node id.
    pub id: u16,
    /// Name, as given (shown as it is, escaped in HTML).
    pub name: String,
    /// Minutes of the shift with a record from their unit.
    pub heard_min: u32,
    /// Steps in the shift.
    pub steps: u64,
    /// Minutes with steps in the shift: out of bed (the days kept's `night_active_min`).
    pub up_min: u32,
    /// The times they were up.
    pub ups: Vec<Up>,
    /// Where they were as the shift began (or as it was first recorded): room and since when.
    pub first_room: Option<(String, f64)>,
    /// The stays of at least [`VISIT_MIN_S`] begun in the shift after the first: room, from,
    /// minutes.
    pub moves: Vec<(String, f64, f64)>,
    /// Bathroom visits begun in the shift: from, minutes.
    pub bathroom: Vec<(f64, f64)>,
    /// Falls.
    pub falls: Vec<AlertLine>,
    /// Their other alerts raised in the shift.
    pub alerts: Vec<AlertLine>,
    /// Against their normal.
    pub normal: Normal,
}

/// The site's shift.
#[derive(Clone, Debug, PartialEq)]
pub struct SiteShift {
    /// Residents.
    pub residents: usize,
    /// Alerts nobody had acknowledged at the shift's end (raised in it or before).
    pub open_at_end: Vec<AlertLine>,
    /// Beacons silent in the shift.
    pub beacons_silent: Vec<AlertLine>,
    /// The site's other alerts raised in the shift (the receiver, the recording).
    pub alerts: Vec<AlertLine>,
    /// The stretches of the shift not recorded (the station off, no log), Unix s.
    pub not_recorded: Vec<(f64, f64)>,
}

impl SiteShift {
    /// Minutes of the shift not recorded.
    #[must_use]
    pub fn not_recorded_min(&self) -> u32 {
        let s: f64 = self.not_recorded.iter().map(|(a, b)| b - a).sum();
        (s / 60.0).round() as u32
    }
}

/// A shift's handover.
#[derive(Clone, Debug, PartialEq)]
pub struct Handover {
    /// The shift's hours.
    pub shift: Shift,
    /// The date it starts on, YYYY-MM-DD.
    pub date: String,
    /// Its start and end, Unix s.
    pub from_s: f64,
    /// Its end.
    pub to_s: f64,
    /// What it tells of ends here: its end, or now for a shift going on ([`Self::so_far`]).
    pub until_s: f64,
    /// The site's clock.
    pub zone: Zone,
    /// Each resident, by node id.
    pub residents: Vec<ResidentShift>,
    /// The site.
    pub site: SiteShift,
}

/// The minutes of the shift, the stays and the alerts of the parts, joined.
struct Joined {
    /// By wearer: name, and each recorded minute of the shift (its start, steps).
    minutes: BTreeMap<u16, (String, BTreeMap<i64, u16>)>,
    stays: Vec<Stay>,
    alerts: Vec<(String, Alert)>,
    covered: Vec<(f64, f64)>,
}

fn join(parts: &[Part], from_s: f64, to_s: f64) -> Joined {
    let mut minutes: BTreeMap<u16, (String, BTreeMap<i64, u16>)> = BTreeMap::new();
    let mut stays: Vec<Stay> = Vec::new();
    let mut alerts: BTreeMap<crate::model::alerts::AlertKey, (String, Alert)> = BTreeMap::new();
    let mut covered = Vec::new();
    for p in parts {
        let r = &p.report;
        for w in &r.wearers {
            let entry = minutes
                .entry(w.id)
                .or_insert_with(|| (w.name.clone(), BTreeMap::new()));
            for (i, m) in w.by_minute.iter().enumerate() {
                let t = r.day_start_s + i as f64 * 60.0;
                if let Some(m) = m
                    && (from_s..to_s).contains(&t)
                {
                    entry.1.insert((t / 60.0).floor() as i64, m.steps);
                }
            }
        }
        stays.extend(
            r.stays
                .iter()
                .filter(|s| s.to_s > from_s && s.from_s < to_s)
                .cloned(),
        );
        for (who, a) in p.alerts.iter().chain(&r.alerts) {
            let known = alerts
                .entry(a.key())
                .or_insert_with(|| (who.clone(), a.clone()));
            // The one that knows more: acknowledged, over, a fall's answer.
            let more = |x: &Alert| {
                usize::from(x.acked_s.is_some())
                    + usize::from(x.cleared_s.is_some())
                    + usize::from(x.fall.as_ref().is_some_and(|f| f.cause.is_some()))
            };
            if more(a) > more(&known.1) {
                *known = (who.clone(), a.clone());
            }
        }
        covered.extend(
            r.covered_s
                .iter()
                .map(|&(a, b)| (a.max(from_s), b.min(to_s)))
                .filter(|(a, b)| b > a),
        );
    }
    let midnights: Vec<f64> = parts.iter().map(|p| p.report.day_start_s).collect();
    let whole = whole_stays(stays, &midnights);
    covered.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut alerts: Vec<(String, Alert)> = alerts.into_values().collect();
    alerts.sort_by(|a, b| a.1.raised_s.total_cmp(&b.1.raised_s));
    Joined {
        minutes,
        stays: whole,
        alerts,
        covered,
    }
}

/// The stays of the parts as one night: a stay the day reports cut at `midnights` is one
/// stay.
fn whole_stays(mut stays: Vec<Stay>, midnights: &[f64]) -> Vec<Stay> {
    stays.sort_by(|a, b| a.wearer.cmp(&b.wearer).then(a.from_s.total_cmp(&b.from_s)));
    let mut whole: Vec<Stay> = Vec::new();
    for s in stays {
        let n = whole.len();
        let same = |l: &Stay| l.wearer == s.wearer && l.room == s.room;
        if let Some(l) = whole.last_mut()
            && same(l)
            && s.from_s - l.to_s < MIDNIGHT_GAP_S
        {
            l.to_s = l.to_s.max(s.to_s);
            continue;
        }
        // The same room before and after a moment elsewhere as a new day's track starts
        // (where the day before's ended, unsure for a moment): the same stay.
        if n >= 2 && same(&whole[n - 2]) && whole[n - 1].wearer == s.wearer {
            let blip = &whole[n - 1];
            let at_midnight = midnights
                .iter()
                .any(|&m| (-1.0..MIDNIGHT_GAP_S).contains(&(blip.from_s - m)));
            if at_midnight && blip.to_s - blip.from_s < MIDNIGHT_BLIP_S && blip.kind != "bathroom" {
                whole.pop();
                if let Some(l) = whole.last_mut() {
                    l.to_s = l.to_s.max(s.to_s);
                }
                continue;
            }
        }
        whole.push(s);
    }
    whole
}

/// The stretches of `from`..`to` outside `covered` (sorted).
fn gaps(from_s: f64, to_s: f64, covered: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    let mut at = from_s;
    for &(a, b) in covered {
        if a > at + 59.0 {
            out.push((at, a.min(to_s)));
        }
        at = at.max(b);
    }
    if to_s > at + 59.0 {
        out.push((at, to_s));
    }
    out
}

/// The times up in a resident's minutes (minute index → steps), with the rooms entered.
fn ups_of(steps: &BTreeMap<i64, u16>, stays: &[&Stay]) -> Vec<Up> {
    let mut ups: Vec<Up> = Vec::new();
    for (&m, &n) in steps.iter().filter(|(_, n)| **n > 0) {
        let t = m as f64 * 60.0;
        match ups.last_mut() {
            Some(u) if t - u.to_s <= (UP_GAP_MIN * 60) as f64 => {
                u.to_s = t + 60.0;
                u.steps += u64::from(n);
            }
            _ => ups.push(Up {
                from_s: t,
                to_s: t + 60.0,
                steps: u64::from(n),
                rooms: Vec::new(),
            }),
        }
    }
    for u in &mut ups {
        for s in stays {
            if s.from_s >= u.from_s - 60.0
                && s.from_s < u.to_s + 120.0
                && !u.rooms.contains(&s.room)
            {
                u.rooms.push(s.room.clone());
            }
        }
    }
    ups
}

/// The rooms gone into after the first, each (room, from, minutes), of the stays begun in
/// the shift: a stay in the room the resident was already in (back after under a minute
/// elsewhere, which is no stay) goes on the one before ("Lounge · Lounge" said nothing).
fn moves_of(long: &[&Stay], in_shift: impl Fn(f64) -> bool) -> Vec<(String, f64, f64)> {
    let mut joined: Vec<(String, f64, f64)> = Vec::new();
    for s in long {
        match joined.last_mut() {
            Some(last) if last.0 == s.room => last.2 = s.to_s,
            _ => joined.push((s.room.clone(), s.from_s, s.to_s)),
        }
    }
    joined
        .into_iter()
        .skip(1)
        .filter(|m| in_shift(m.1))
        .map(|(room, from, to)| (room, from, (to - from) / 60.0))
        .collect()
}

/// One resident's shift from the joined parts: `window` the shift's, `normal` what their
/// night is against.
fn resident_of(
    j: &Joined,
    id: u16,
    (name, steps): &(String, BTreeMap<i64, u16>),
    (from_s, to_s): (f64, f64),
    normal: impl FnOnce(normal::Tonight) -> Normal,
) -> ResidentShift {
    let in_shift = |t: f64| (from_s..to_s).contains(&t);
    let long: Vec<&Stay> = j
        .stays
        .iter()
        .filter(|s| s.wearer == id && s.to_s - s.from_s >= VISIT_MIN_S)
        .collect();
    let begun: Vec<&Stay> = long
        .iter()
        .skip(1)
        .filter(|s| in_shift(s.from_s))
        .copied()
        .collect();
    let mine = |fall: bool| {
        j.alerts
            .iter()
            .filter(|(_, a)| a.subject.wearer() == Some(id) && in_shift(a.raised_s))
            .filter(|(_, a)| (a.kind == AlertKind::Fall) == fall)
            .map(|(who, a)| AlertLine::of(who, a))
            .collect::<Vec<_>>()
    };
    let up_min = steps.values().filter(|&&n| n > 0).count() as u32;
    let bathroom: Vec<(f64, f64)> = long
        .iter()
        .filter(|s| s.kind == "bathroom" && in_shift(s.from_s))
        .map(|s| (s.from_s, s.minutes()))
        .collect();
    let tonight = normal::Tonight {
        bathroom_visits: bathroom.len() as u32,
        up_min,
    };
    ResidentShift {
        id,
        name: name.clone(),
        heard_min: steps.len() as u32,
        steps: steps.values().map(|&n| u64::from(n)).sum(),
        up_min,
        ups: ups_of(steps, &begun),
        first_room: long.first().map(|s| (s.room.clone(), s.from_s)),
        moves: moves_of(&long, in_shift),
        bathroom,
        falls: mine(true),
        alerts: mine(false),
        normal: normal(tonight),
    }
}

impl Handover {
    /// The handover of the shift starting on the local day holding `day_s`, from the parts
    /// of the days it touches (the days not given were not recorded), against the days
    /// `kept` before it.
    #[must_use]
    pub fn of(
        parts: &[Part],
        shift: Shift,
        zone: &Zone,
        day_s: f64,
        kept: &[DayFile],
        norms: &crate::history::norms::Norms,
    ) -> Self {
        let (from_s, to_s) = shift.window(zone, day_s);
        let date = zone.date(from_s);
        let j = join(parts, from_s, to_s);
        let in_shift = |t: f64| (from_s..to_s).contains(&t);
        let residents = j
            .minutes
            .iter()
            .map(|(&id, minutes)| {
                resident_of(&j, id, minutes, (from_s, to_s), |tonight| {
                    if shift == Shift::NIGHT {
                        normal::against(id, tonight, &date, kept, norms)
                    } else {
                        Normal::NightOnly
                    }
                })
            })
            .collect::<Vec<_>>();
        let lines = |f: &dyn Fn(&Alert) -> bool| {
            j.alerts
                .iter()
                .filter(|(_, a)| f(a))
                .map(|(who, a)| AlertLine::of(who, a))
                .collect::<Vec<_>>()
        };
        let site = SiteShift {
            residents: residents.len(),
            open_at_end: lines(&|a| {
                // A change from a resident's normal is a note, not an alert left open.
                a.kind != AlertKind::Changed
                    && a.raised_s < to_s
                    && a.raised_s >= to_s - crate::limits::ALERT_ARCHIVE_AFTER_S
                    && a.acked_s.is_none_or(|k| k > to_s)
            }),
            beacons_silent: lines(&|a| {
                a.kind == AlertKind::BeaconSilent
                    && a.raised_s < to_s
                    && a.cleared_s.is_none_or(|c| c > from_s)
            }),
            alerts: lines(&|a| {
                a.subject.wearer().is_none()
                    && a.kind != AlertKind::BeaconSilent
                    && in_shift(a.raised_s)
            }),
            not_recorded: gaps(from_s, to_s, &j.covered),
        };
        Self {
            shift,
            date,
            from_s,
            to_s,
            until_s: to_s,
            zone: zone.clone(),
            residents,
            site,
        }
    }

    /// The shift in words: "Shift of 2026-03-01, 22:00 to 07:00 on 2026-03-02 (9 h, UTC)".
    #[must_use]
    pub fn title(&self) -> String {
        let z = &self.zone;
        let hours = (self.to_s - self.from_s) / 3600.0;
        let end_date = z.date(self.to_s - 1.0);
        let to = if end_date == self.date {
            z.hm(self.to_s)
        } else {
            format!("{} on {end_date}", z.hm(self.to_s))
        };
        let so_far = if self.until_s < self.to_s {
            format!("; so far, until {}", z.hm(self.until_s))
        } else {
            String::new()
        };
        format!(
            "Shift of {}, {} to {to} ({} h, {}{so_far})",
            self.date,
            z.hm(self.from_s),
            fmt_hours(hours),
            z.name()
        )
    }

    /// The same, of a shift going on at `now_s`: what is after now is not yet, rather than
    /// not recorded.
    #[must_use]
    pub fn so_far(mut self, now_s: f64) -> Self {
        if now_s < self.to_s {
            self.until_s = now_s.max(self.from_s);
            let until = self.until_s;
            self.site.not_recorded = std::mem::take(&mut self.site.not_recorded)
                .into_iter()
                .map(|(a, b)| (a, b.min(until)))
                .filter(|(a, b)| b - a >= 60.0)
                .collect();
        }
        self
    }

    /// Whether the source holds any of the shift.
    #[must_use]
    pub fn recorded(&self) -> bool {
        let gaps: f64 = self.site.not_recorded.iter().map(|(a, b)| b - a).sum();
        // Of the shift so far (live: until now, not the hours still to come).
        gaps < self.until_s - self.from_s - 59.0
    }

    /// The file it is saved as: `handover-YYYY-MM-DD.html`, the date the shift starts.
    #[must_use]
    pub fn file_name(&self) -> String {
        format!("handover-{}.html", self.date)
    }

    /// Writes its HTML page into `dir` (made, private), atomically; its path.
    ///
    /// # Errors
    /// The folder or file cannot be written.
    pub fn write(&self, dir: &std::path::Path) -> std::io::Result<std::path::PathBuf> {
        crate::files::private_dir_all(dir)?;
        let files = crate::files::write_set(
            dir,
            &[(self.file_name(), html::page(self).into_bytes())],
            crate::files::write_synced,
        )?;
        files
            .into_iter()
            .next()
            .ok_or_else(|| std::io::Error::other("nothing written"))
    }
}

/// "9", "8", "9.5".
fn fmt_hours(h: f64) -> String {
    if (h - h.round()).abs() < 0.01 {
        format!("{h:.0}")
    } else {
        format!("{h:.1}")
    }
}

#[cfg(test)]
mod tests;
