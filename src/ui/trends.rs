//! The *Trends* window: each resident's last 7, 30 or 90 days kept ([`crate::history`]) beside
//! their own usual range, the residents listed most changed first, and the day chosen shown
//! as a replay — beside a live source, whose watch goes on, or in place of a replay.
//!
//! The days are read from the folder of days beside the logs shown (a live station's own, or
//! `days/` beside a replay's logs, as `pns-station days LOGS --out DIR` makes it); *Build
//! missing days* makes those the logs hold and the folder lacks, on a thread of its own. The
//! figures and ranges are [`crate::history::trend`]'s: those the "changed" alerts use.

use std::path::PathBuf;
use std::thread::JoinHandle;

use egui::{Color32, RichText};

use super::{Command, Session, View};
use crate::history::DayFile;
use crate::history::build::Built;
use crate::history::norms::Norms;
use crate::history::trend::{Figure, Standing};

/// The spans offered, days.
pub const SPANS: [usize; 3] = [7, 30, 90];

/// The window's state while it is open.
#[derive(Debug, Default)]
pub struct TrendsView {
    /// The folder of days read.
    pub dir: PathBuf,
    /// The days kept there, in date order.
    pub days: Vec<DayFile>,
    /// Files that could not be read, in words.
    pub problems: Vec<String>,
    /// Days shown.
    pub span: usize,
    /// The figure charted.
    pub figure: Figure,
    /// The list most changed first (else by name).
    pub by_change: bool,
    /// The resident charted.
    pub wearer: Option<u16>,
    /// The day chosen, YYYY-MM-DD.
    pub day: Option<String>,
    /// What the last action said.
    pub message: String,
    /// The thresholds the changes are found with.
    pub norms: Norms,
    /// The residents' standing over the span (worked out when the days or the span change).
    pub standings: Vec<Standing>,
    /// The days building, on their thread.
    pub building: Option<JoinHandle<Result<Built, String>>>,
    /// A past day's logs opening, on their thread, and where to show them.
    pub opening: Option<(JoinHandle<anyhow::Result<crate::app::Log>>, f64)>,
    /// Closed while a thread of its was at work: not drawn, kept until the thread is done
    /// (the day opening is shown; what went wrong opens the window again to say so).
    pub hidden: bool,
}

impl TrendsView {
    /// The days of `dir`, the last 30 shown, most changed first.
    #[must_use]
    pub fn load(dir: PathBuf, norms: Norms) -> Self {
        let mut v = Self {
            dir,
            span: 30,
            by_change: true,
            norms,
            ..Self::default()
        };
        v.reload();
        v
    }

    /// Reads the folder again.
    pub fn reload(&mut self) {
        let (days, problems) = crate::history::load_dir(&self.dir);
        self.days = days;
        self.problems = problems;
        self.restand();
        if self.wearer.is_none() {
            self.wearer = self.standings.first().map(|s| s.wearer);
        }
    }

    /// Works out the standings again (the days or the span changed), and the day chosen
    /// kept among those shown.
    fn restand(&mut self) {
        self.standings = crate::history::trend::most_changed(&self.days, self.span, &self.norms);
        self.resort();
        let shown = self.shown();
        if self
            .day
            .as_ref()
            .is_none_or(|d| !shown.iter().any(|x| &x.date == d))
        {
            self.day = shown.last().map(|d| d.date.clone());
        }
    }

    /// The list in the order chosen (no working out again).
    fn resort(&mut self) {
        if self.by_change {
            crate::history::trend::sort_most_changed(&mut self.standings);
        } else {
            self.standings.sort_by(|a, b| a.name.cmp(&b.name));
        }
    }

    /// The days shown: the last [`Self::span`] kept.
    #[must_use]
    pub fn shown(&self) -> &[DayFile] {
        &self.days[self.days.len().saturating_sub(self.span)..]
    }

    /// The day chosen, moved `by` days among those shown.
    fn step_day(&mut self, by: isize) {
        let shown = self.shown();
        let at = self
            .day
            .as_ref()
            .and_then(|d| shown.iter().position(|x| &x.date == d))
            .unwrap_or(shown.len().saturating_sub(1));
        let to = at
            .saturating_add_signed(by)
            .min(shown.len().saturating_sub(1));
        self.day = shown.get(to).map(|d| d.date.clone());
    }
}

/// The window, when open.
pub fn trends_ui(ctx: &egui::Context, session: &Session, view: &mut View, out: &mut Vec<Command>) {
    let Some(t) = view.trends.as_mut().filter(|t| !t.hidden) else {
        return;
    };
    let mut open = true;
    // At the right, under the top bar: the clock, the alert line and the wearers stay in
    // sight beside it.
    let screen = ctx.content_rect();
    egui::Window::new("Trends")
        .open(&mut open)
        .pivot(egui::Align2::RIGHT_TOP)
        .default_pos(egui::pos2(screen.right() - 8.0, screen.top() + 120.0))
        .default_size([900.0_f32.min(screen.width() - 340.0).max(520.0), 560.0])
        .min_width(520.0)
        .show(ctx, |ui| {
            header_ui(ui, t, out);
            ui.separator();
            if t.days.is_empty() {
                empty_ui(ui, t);
                return;
            }
            egui::Panel::left("trends-residents")
                .resizable(false)
                .default_size(250.0)
                .show(ui, |ui| residents_ui(ui, t));
            egui::CentralPanel::default().show(ui, |ui| {
                super::trends_chart::chart_ui(ui, t);
                day_ui(ui, session, t, out);
            });
        });
    if !open {
        if t.building.is_some() || t.opening.is_some() {
            t.hidden = true;
        } else {
            view.trends = None;
        }
    }
}

/// The span, the figure, the order, and building the days missing.
fn header_ui(ui: &mut egui::Ui, t: &mut TrendsView, out: &mut Vec<Command>) {
    ui.horizontal_wrapped(|ui| {
        for span in SPANS {
            if ui
                .selectable_label(t.span == span, format!("{span} days"))
                .clicked()
            {
                t.span = span;
                t.restand();
            }
        }
        ui.separator();
        let l = ui.label("Figure");
        egui::ComboBox::from_id_salt("trend figure")
            .selected_text(t.figure.label())
            .show_ui(ui, |ui| {
                for f in Figure::ALL {
                    ui.selectable_value(&mut t.figure, f, f.label());
                }
            })
            .response
            .labelled_by(l.id);
        ui.separator();
        let building = t.building.is_some();
        if ui
            .add_enabled(!building, egui::Button::new("Build missing days"))
            .on_hover_text("Summarise each day the logs hold and the folder lacks")
            .clicked()
        {
            out.push(Command::BuildDays);
        }
        if building {
            ui.spinner();
            ui.label("building the days…");
        }
        if ui.button("Reload").clicked() {
            t.reload();
        }
    });
    ui.label(RichText::new(format!("{} days kept in {}", t.days.len(), t.dir.display())).small());
    for p in t.problems.iter().take(3) {
        ui.colored_label(Color32::from_rgb(200, 30, 30), p);
    }
    if !t.message.is_empty() {
        ui.add(egui::Label::new(&t.message).wrap());
    }
}

fn empty_ui(ui: &mut egui::Ui, t: &TrendsView) {
    ui.add(
        egui::Label::new(format!(
            "No days are kept in {} yet. A station watching a serial port keeps each day once \
             it is over; for logs, Build missing days summarises the days they hold (or run \
             pns-station days LOGS --out {}).",
            t.dir.display(),
            t.dir.display()
        ))
        .wrap(),
    );
}

/// The residents, most changed first (or by name), each with how they stand.
fn residents_ui(ui: &mut egui::Ui, t: &mut TrendsView) {
    ui.horizontal(|ui| {
        if ui.selectable_label(t.by_change, "Most changed").clicked() && !t.by_change {
            t.by_change = true;
            t.resort();
        }
        if ui.selectable_label(!t.by_change, "By name").clicked() && t.by_change {
            t.by_change = false;
            t.resort();
        }
    });
    egui::ScrollArea::vertical().show(ui, |ui| {
        let mut chosen = None;
        for s in &t.standings {
            let words = s.words(&t.norms);
            let changed = !s.changes.is_empty();
            let text = RichText::new(&s.name).strong();
            let picked = ui
                .selectable_label(t.wearer == Some(s.wearer), text)
                .clicked();
            let color = if changed {
                Color32::from_rgb(0xc0, 0x60, 0x00)
            } else {
                ui.visuals().weak_text_color()
            };
            ui.label(RichText::new(words).color(color));
            for c in s.changes.iter().take(2) {
                ui.add(
                    egui::Label::new(
                        RichText::new(format!(
                            "{}: {}",
                            c.date.get(5..).unwrap_or(&c.date),
                            c.text
                        ))
                        .small(),
                    )
                    .wrap(),
                );
            }
            ui.add_space(4.0);
            if picked {
                chosen = Some(s.wearer);
            }
        }
        if chosen.is_some() {
            t.wearer = chosen;
        }
    });
}

/// The day chosen: back and forth, and shown as a replay.
fn day_ui(ui: &mut egui::Ui, session: &Session, t: &mut TrendsView, out: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        if ui.button("◀").on_hover_text("The day before").clicked() {
            t.step_day(-1);
        }
        let day = t.day.clone().unwrap_or_default();
        ui.strong(&day)
            .on_hover_text("Click a day in the chart to choose it");
        if ui.button("▶").on_hover_text("The day after").clicked() {
            t.step_day(1);
        }
        let start = t.days.iter().find(|d| d.date == day).map(|d| d.day_start_s);
        let opening = t.opening.is_some();
        let live = !matches!(session.feed, super::Feed::Log(_));
        let what = if live {
            "Show this day (the watch goes on)"
        } else {
            "Show this day"
        };
        if let Some(start) = start
            && ui.add_enabled(!opening, egui::Button::new(what)).clicked()
        {
            out.push(Command::OpenDay(start));
        }
        if opening {
            ui.spinner();
            ui.label("opening its logs…");
        }
    });
}

impl super::App {
    /// The *Trends* window's commands.
    /// `daily_busy`: the live station's own builder is at work (the same files: not twice).
    pub(super) fn apply_trends(&mut self, c: &Command, s: &mut Session, daily_busy: bool) {
        match c {
            Command::ShowTrends => {
                // Open already: read again (what its threads are doing goes on).
                if let Some(t) = &mut self.view.trends {
                    t.hidden = false;
                    t.reload();
                    return;
                }
                let dir = crate::app::past::days_folder(s);
                self.view.trends = Some(TrendsView::load(dir, s.norms()));
            }
            Command::BuildDays => {
                let Some(t) = &mut self.view.trends else {
                    return;
                };
                if daily_busy || t.building.is_some() {
                    "The station is building the days already: they show when it is done."
                        .clone_into(&mut t.message);
                    return;
                }
                let folder = crate::app::past::logs_folder(s);
                if !folder.is_dir() {
                    t.message = format!(
                        "No logs to build days from: {} does not exist yet. A station keeps \
                         its logs there while it watches a serial port (the demo keeps none); \
                         open a log to build the days it holds.",
                        folder.display()
                    );
                    return;
                }
                let logs = vec![folder];
                let site = matches!(s.feed, super::Feed::Serial(_))
                    .then(|| s.site_path.clone())
                    .filter(|p| p.is_file());
                let settings = s.settings.path.clone();
                let out = t.dir.clone();
                let job = std::thread::Builder::new()
                    .name("pns-days-window".into())
                    .spawn(move || {
                        let src = crate::history::build::Sources {
                            logs: &logs,
                            site: site.as_deref(),
                            settings: &settings,
                        };
                        // Every day that is over by now.
                        let now = jiff::Timestamp::now().as_millisecond() as f64 / 1000.0;
                        crate::history::build::build_missing(&src, &out, now)
                            .map_err(|e| format!("{e:#}"))
                    });
                match job {
                    Ok(j) => t.building = Some(j),
                    Err(e) => t.message = format!("cannot start building: {e}"),
                }
            }
            Command::OpenDay(start) => self.open_day(*start, s),
            _ => {}
        }
    }

    /// Shows the day starting at `start`: at once when the replay holds it, else its logs
    /// are opened on a thread ([`Self::trends_done`] shows them).
    fn open_day(&mut self, start: f64, s: &mut Session) {
        let Some(t) = &mut self.view.trends else {
            return;
        };
        if s.show_day_held(start) {
            t.message.clear();
            return;
        }
        let Some(zone) = s.feed.station().map(|st| st.zone().clone()) else {
            return;
        };
        let folder = crate::app::past::logs_folder(s);
        let logs = match crate::app::past::logs_of_day(&folder, (start, zone.next_day_start(start)))
        {
            Ok(l) => l,
            Err(e) => {
                t.message = format!("{} cannot be shown: {e:#}", zone.date(start));
                return;
            }
        };
        let site = matches!(s.feed, super::Feed::Serial(_))
            .then(|| s.site_path.clone())
            .filter(|p| p.is_file());
        let job = std::thread::Builder::new()
            .name("pns-open-day".into())
            .spawn(move || crate::app::Log::open_many(&logs, site.as_deref()));
        match job {
            Ok(j) => t.opening = Some((j, start)),
            Err(e) => t.message = format!("cannot open the day: {e}"),
        }
    }

    /// Takes in what the window's threads finished: the days built (read again), a past
    /// day's logs (shown).
    pub(super) fn trends_done(&mut self, s: &mut Session) {
        let Some(t) = &mut self.view.trends else {
            return;
        };
        if t.building.as_ref().is_some_and(JoinHandle::is_finished)
            && let Some(job) = t.building.take()
        {
            let (built, message) = match job.join() {
                Ok(Ok(b)) => {
                    let mut m = format!("{} days built, {} kept", b.written.len(), b.kept.len());
                    for p in b.problems.iter().take(3) {
                        m.push_str("; ");
                        m.push_str(p);
                    }
                    (b.problems.is_empty(), m)
                }
                Ok(Err(e)) => (false, format!("The days were not built: {e}")),
                Err(_) => (false, "The days' builder failed".to_owned()),
            };
            t.message = message;
            // Closed meanwhile: what went wrong is said in the window opened again.
            t.hidden &= built;
            t.reload();
        }
        if t.opening.as_ref().is_some_and(|o| o.0.is_finished())
            && let Some((job, start)) = t.opening.take()
        {
            match job.join() {
                Ok(Ok(log)) => {
                    let zone = log.replay.station().zone().clone();
                    let first = log
                        .replay
                        .days()
                        .into_iter()
                        .find(|d| zone.day_start(d.0).total_cmp(&start).is_eq());
                    match first {
                        Some((at, _)) => {
                            t.message.clear();
                            s.show_past(log, at.max(start));
                        }
                        None => {
                            t.message = format!("The logs hold nothing of {}", zone.date(start));
                        }
                    }
                }
                Ok(Err(e)) => t.message = format!("The day cannot be shown: {e:#}"),
                Err(_) => "Opening the day failed".clone_into(&mut t.message),
            }
            // Closed meanwhile: what went wrong is said in the window opened again.
            t.hidden &= t.message.is_empty();
        }
        if t.hidden && t.building.is_none() && t.opening.is_none() {
            self.view.trends = None;
        }
    }
}
