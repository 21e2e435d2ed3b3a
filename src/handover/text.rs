//! The handover in words: a section for the site, then one per resident, each a list of
//! lines — what the window shows, the HTML page prints and the tests read.

use std::fmt::Write as _;

use super::{AlertLine, Handover, Normal, ResidentShift};
use crate::model::alerts::{AlertKind, FallCause};

/// One line; `marked` for what needs someone's eye (a fall, an alert still open, a night out
/// of the usual).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Line {
    /// The words.
    pub text: String,
    /// Whether it needs someone's eye.
    pub marked: bool,
    /// Whether it is a detail of the line before (shown indented).
    pub detail: bool,
}

/// A section: its heading and lines.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Section {
    /// The heading (the site, or the resident's name as given).
    pub title: String,
    /// Its lines.
    pub lines: Vec<Line>,
}

/// Minutes into a shift going on before a resident not heard in it is marked: each minute is
/// told at its end, and a record may come a minute late.
const FIRST_MIN: f64 = 3.0;

fn line(text: String) -> Line {
    Line {
        text,
        marked: false,
        detail: false,
    }
}

fn marked(text: String, yes: bool) -> Line {
    Line {
        text,
        marked: yes,
        detail: false,
    }
}

fn detail(text: String) -> Line {
    Line {
        text,
        marked: false,
        detail: true,
    }
}

/// "45 s", "3 min", "1 h 05 min".
#[must_use]
pub fn duration(s: f64) -> String {
    let s = s.max(0.0).round();
    if s < 90.0 {
        format!("{s:.0} s")
    } else if s < 90.0 * 60.0 {
        format!("{:.0} min", s / 60.0)
    } else {
        let m = (s / 60.0).round() as u64;
        format!("{} h {:02} min", m / 60, m % 60)
    }
}

impl Handover {
    /// A time of the shift: "03:05", with its date when it is on neither of the shift's days.
    #[must_use]
    pub fn when(&self, t_s: f64) -> String {
        let z = &self.zone;
        let d = z.date(t_s);
        if d == self.date || d == z.date(self.to_s - 1.0) {
            z.hm(t_s)
        } else {
            z.date_hm(t_s)
        }
    }

    /// How an alert was answered: "acknowledged by Nurse Ada at 03:03, after 3 min: near-miss",
    /// "acknowledged at 03:03, after 3 min", "NOT acknowledged".
    fn answer(&self, a: &AlertLine) -> String {
        let Some(k) = a.acked_s else {
            return "NOT acknowledged".into();
        };
        let by =
            a.by.as_ref()
                .map_or_else(String::new, |b| format!(" by {b}"));
        let late = if k > self.to_s {
            " (after the shift)"
        } else {
            ""
        };
        let cause = a
            .cause
            .map_or_else(String::new, |c| format!(": {}", c.label()));
        format!(
            "acknowledged{by} at {}{late}, after {}{cause}",
            self.when(k),
            duration(k - a.raised_s)
        )
    }

    fn alert_line(&self, a: &AlertLine, with_who: bool) -> Line {
        let who = if with_who {
            format!("{}: ", a.who)
        } else {
            String::new()
        };
        let what = if a.kind == AlertKind::Fall {
            let place = a
                .place
                .as_ref()
                .map_or_else(String::new, |p| format!(" {p}"));
            format!("{who}fall at {}{place}", self.when(a.raised_s))
        } else {
            let detail = if a.detail.is_empty() {
                String::new()
            } else {
                format!(" ({})", a.detail)
            };
            format!(
                "{who}{} at {}{detail}",
                a.kind.label(),
                self.when(a.raised_s)
            )
        };
        // A change from their normal is a note to read, not a call to answer.
        if a.kind == AlertKind::Changed {
            return marked(
                format!("{who}noted against their normal: {}", a.detail),
                false,
            );
        }
        marked(
            format!("{what} — {}", self.answer(a)),
            a.kind == AlertKind::Fall || a.open_at(self.until_s),
        )
    }

    /// The residents at a glance: falls, who was up, who had a night out of the usual.
    fn overview_lines(&self, lines: &mut Vec<Line>) {
        // By what the caregiver who came found: a near-miss or a false alarm is not counted
        // as a fall, but said beside them.
        let of = |want: FallCause| -> Vec<String> {
            self.residents
                .iter()
                .flat_map(|r| {
                    r.falls
                        .iter()
                        .filter(|f| f.found() == want)
                        .map(|f| format!("{} at {}", r.name, self.when(f.raised_s)))
                })
                .collect()
        };
        let falls = of(FallCause::Fall);
        let mut text = if falls.is_empty() {
            "Falls: none".to_owned()
        } else {
            format!("Falls: {} — {}", falls.len(), falls.join(", "))
        };
        for (cause, title) in [
            (FallCause::NearMiss, "near-misses"),
            (FallCause::FalseAlarm, "false alarms"),
        ] {
            let these = of(cause);
            if !these.is_empty() {
                let _ = write!(text, " · {title}: {} — {}", these.len(), these.join(", "));
            }
        }
        // Marked for a fall or a near-miss; a false alarm alone needs nobody's eye.
        let any = self
            .residents
            .iter()
            .flat_map(|r| &r.falls)
            .any(|f| f.found() != FallCause::FalseAlarm);
        lines.push(marked(text, any));
        let up: Vec<String> = self
            .residents
            .iter()
            .filter(|r| !r.ups.is_empty())
            .map(|r| format!("{} ({}×, {} min)", r.name, r.ups.len(), r.up_min))
            .collect();
        lines.push(line(if up.is_empty() {
            "Up in the shift: nobody".into()
        } else {
            format!("Up in the shift: {}", up.join(", "))
        }));
        let unusual: Vec<&str> = self
            .residents
            .iter()
            .filter(|r| !r.normal.unusual().is_empty())
            .map(|r| r.name.as_str())
            .collect();
        if !unusual.is_empty() {
            lines.push(marked(
                format!("Unusual against their normal: {}", unusual.join(", ")),
                true,
            ));
        }
    }

    /// The alerts still open at the shift's end, the beacons silent, the site's alerts.
    fn open_lines(&self, lines: &mut Vec<Line>) {
        let s = &self.site;
        let end = self.when(self.until_s);
        if s.open_at_end.is_empty() {
            lines.push(line(format!("Alerts open at {end}: none")));
        } else {
            lines.push(marked(
                format!("Alerts open at {end}: {}", s.open_at_end.len()),
                true,
            ));
            for a in &s.open_at_end {
                let going = match a.cleared_s {
                    Some(c) if c <= self.until_s => format!("over at {}", self.when(c)),
                    _ => "still going on".into(),
                };
                lines.push(detail(format!(
                    "{}: {} raised {} ({going})",
                    a.who,
                    a.kind.label(),
                    self.when(a.raised_s)
                )));
            }
        }
        if s.beacons_silent.is_empty() {
            lines.push(line("Beacons silent: none".into()));
        }
        for b in &s.beacons_silent {
            let until = match b.cleared_s {
                Some(c) if c <= self.until_s => format!("to {}", self.when(c)),
                _ => format!("still silent at {end}"),
            };
            lines.push(marked(
                format!("{} silent from {} {until}", b.who, self.when(b.raised_s)),
                true,
            ));
        }
        for a in &s.alerts {
            lines.push(self.alert_line(a, true));
        }
    }

    /// The site's section.
    #[must_use]
    pub fn site_section(&self) -> Section {
        let s = &self.site;
        let mut lines = vec![line(format!("Residents: {}", s.residents))];
        self.overview_lines(&mut lines);
        self.open_lines(&mut lines);
        let gaps: Vec<String> = s
            .not_recorded
            .iter()
            .map(|&(a, b)| format!("{}–{}", self.when(a), self.when(b)))
            .collect();
        lines.push(marked(
            if gaps.is_empty() {
                "Recorded throughout the shift".into()
            } else {
                format!(
                    "Not recorded: {} min ({})",
                    s.not_recorded_min(),
                    gaps.join(", ")
                )
            },
            !gaps.is_empty(),
        ));
        Section {
            title: "Site".into(),
            lines,
        }
    }

    /// When they were up.
    fn up_lines(&self, r: &ResidentShift, lines: &mut Vec<Line>) {
        let so_far_min = ((self.until_s - self.from_s) / 60.0).floor();
        if r.heard_min == 0 && self.until_s < self.to_s && so_far_min < FIRST_MIN {
            // A minute is told at its end (the unit's ACTIVITY): a shift just begun has none.
            lines.push(line(format!(
                "Nothing heard yet (the shift began at {}, told until {})",
                self.zone.hm(self.from_s),
                self.zone.hm(self.until_s)
            )));
        } else if r.heard_min == 0 {
            lines.push(marked(
                "Not heard in the shift (the unit off, out of range, or not recorded)".into(),
                true,
            ));
        } else if r.ups.is_empty() {
            lines.push(line(format!(
                "Not up: no steps in the shift ({} min heard)",
                r.heard_min
            )));
        } else {
            let times = if r.ups.len() == 1 { "once" } else { "times" };
            let n = if r.ups.len() == 1 {
                String::new()
            } else {
                format!("{} ", r.ups.len())
            };
            lines.push(line(format!(
                "Up {n}{times}: {} min with steps, {} steps",
                r.up_min, r.steps
            )));
            for u in &r.ups {
                let rooms = if u.rooms.is_empty() {
                    String::new()
                } else {
                    format!(" — {}", u.rooms.join(", "))
                };
                lines.push(detail(format!(
                    "{}–{}, {} steps{rooms}",
                    self.when(u.from_s),
                    self.when(u.to_s),
                    u.steps
                )));
            }
        }
    }

    /// Where they were, and went.
    fn where_lines(&self, r: &ResidentShift, lines: &mut Vec<Line>) {
        if let Some((room, since)) = &r.first_room {
            let began_recording = self
                .site
                .not_recorded
                .iter()
                .any(|g| (g.1 - since).abs() < 60.0);
            let at = if *since <= self.from_s + 60.0 {
                format!("In {room} as the shift began")
            } else if began_recording {
                format!("In {room} as the recording began ({})", self.when(*since))
            } else {
                format!("In {room} from {}", self.when(*since))
            };
            let moves: Vec<String> = r
                .moves
                .iter()
                .map(|(room, t, m)| {
                    let end = t + m * 60.0;
                    let stay = if end >= self.until_s - 1.0 {
                        format!("still there at {}", self.when(self.until_s))
                    } else if self
                        .site
                        .not_recorded
                        .iter()
                        .any(|g| (g.0 - end).abs() < 60.0)
                    {
                        format!("{}, as the recording ended", duration(m * 60.0))
                    } else {
                        duration(m * 60.0)
                    };
                    format!("{} {room} ({stay})", self.when(*t))
                })
                .collect();
            lines.push(line(if moves.is_empty() {
                format!("{at}; stayed there")
            } else {
                format!("{at}; then {}", moves.join(" · "))
            }));
        }
    }

    /// A resident's section.
    #[must_use]
    pub fn resident_section(&self, r: &ResidentShift) -> Section {
        let mut lines = Vec::new();
        self.up_lines(r, &mut lines);
        self.where_lines(r, &mut lines);
        lines.push(line(if r.bathroom.is_empty() {
            "Bathroom visits: none".into()
        } else {
            let each: Vec<String> = r
                .bathroom
                .iter()
                .map(|(t, m)| format!("{} ({})", self.when(*t), duration(m * 60.0)))
                .collect();
            format!(
                "Bathroom visits: {} — {}",
                r.bathroom.len(),
                each.join(", ")
            )
        }));
        if r.falls.is_empty() {
            lines.push(line("Falls: none".into()));
        }
        for f in &r.falls {
            lines.push(self.alert_line(f, false));
        }
        if r.alerts.is_empty() {
            lines.push(line("Other alerts: none".into()));
        }
        for a in &r.alerts {
            lines.push(self.alert_line(a, false));
        }
        lines.extend(normal_lines(&r.normal));
        Section {
            title: r.name.clone(),
            lines,
        }
    }

    /// The site's section, then each resident's.
    #[must_use]
    pub fn sections(&self) -> Vec<Section> {
        std::iter::once(self.site_section())
            .chain(self.residents.iter().map(|r| self.resident_section(r)))
            .collect()
    }

    /// The whole handover as plain text.
    #[must_use]
    pub fn text(&self) -> String {
        let mut out = format!("{}\n", self.title());
        for s in self.sections() {
            let _ = write!(out, "\n{}\n", s.title);
            for l in s.lines {
                let lead = if l.detail { "    " } else { "  " };
                let mark = if l.marked { "! " } else { "" };
                let _ = writeln!(out, "{lead}{mark}{}", l.text);
            }
        }
        out
    }
}

fn normal_lines(n: &Normal) -> Vec<Line> {
    match n {
        Normal::Learning { days, need } => vec![line(format!(
            "Against their normal: still learning ({days} of {need} days kept)"
        ))],
        Normal::NightOnly => vec![line(
            "Against their normal: the days kept know the night shift (22:00-07:00) only".into(),
        )],
        Normal::Known { days, figures } => {
            let mut v = vec![line(format!(
                "Against their normal (the last {days} nights kept):"
            ))];
            for f in figures {
                let more = if f.unusual {
                    " — more than usual"
                } else {
                    ""
                };
                v.push(Line {
                    text: format!(
                        "{} {:.0}, usually {:.0} ({:.1}–{:.1}){more}",
                        f.what, f.tonight, f.usual, f.low, f.high
                    ),
                    marked: f.unusual,
                    detail: true,
                });
            }
            v
        }
    }
}
