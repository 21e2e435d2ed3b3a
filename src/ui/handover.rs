//! The *Shift handover* window: the handover ([`crate::handover`]) of the shift being handed
//! over (live) or of the night that ended on the replayed day's morning — the site's summary on top, then
//! each resident — for a shift typed as its start and end, and *Save as HTML* into a folder
//! typed in the window (as the export dialog: no native file dialog), the page a browser
//! prints.

use std::path::PathBuf;

use egui::{Color32, RichText};

use super::{App, Command, Session, View};
use crate::handover::{Handover, Shift};

/// The window's state while it is open.
#[derive(Debug, Default)]
pub struct HandoverWindow {
    /// Whether the hours are the window's own choice (the night or the day, by the time),
    /// not typed: live, it then moves on to the one being handed over as time goes on.
    pub picked: bool,
    /// The shift's start typed ("22:00").
    pub from: String,
    /// Its end typed ("07:00").
    pub to: String,
    /// The folder typed.
    pub folder: String,
    /// The handover shown, or why there is none.
    pub shown: Option<Result<Handover, String>>,
    /// What the last save said.
    pub message: String,
    /// The file the last save wrote.
    pub saved: Option<PathBuf>,
    /// The handover being worked out, on its thread (the watch does not wait for it).
    pub working: Option<std::thread::JoinHandle<Result<Handover, String>>>,
    /// The shift worked out last (not the fields, which may be half typed), and whether
    /// the work going on is only keeping it up (a failure then keeps the one shown).
    pub worked: Option<(Shift, bool)>,
}

impl HandoverWindow {
    /// Starts working the handover of `shift` out: what the session holds now, then the
    /// rest (another day of the logs replayed) on a thread of its own.
    pub fn work_out(&mut self, session: &mut Session, shift: Shift) {
        self.shown = None;
        self.worked = Some((shift, false));
        self.start(session, shift);
    }

    /// Works a live shift going on out again, the one shown kept until the new one is done:
    /// a minute after what it tells of ends (the window keeps up while it is open); and once
    /// the next shift of those hours has begun, that one, as *Show handover* would (a window
    /// opened at 06:00 for 07:00–19:00 shows yesterday's until 07:00, then today's).
    pub fn keep_up(&mut self, session: &mut Session) {
        let Some(Ok(h)) = &self.shown else {
            return;
        };
        let live = session.feed.is_live();
        let Some((shift, _)) = self.worked else {
            return;
        };
        if self.working.is_some() || !live {
            return;
        }
        let now = session.feed.live_now_unix_s();
        let zone = session.zone();
        // Hours the window chose follow the one being handed over (left open all day, it
        // shows the night again from 22:00, still at 07:00).
        if self.picked {
            let want = Shift::NIGHT.to_hand_over(zone, now);
            if want != shift {
                self.from = want.from_label();
                self.to = want.to_label();
                self.work_out(session, want);
                return;
            }
        }
        let latest = shift.window(zone, shift.start_day_latest(zone, now)).0;
        let newer = latest > h.from_s + 1.0;
        let going_on = h.until_s < h.to_s && now - h.until_s >= KEEP_UP_S;
        if newer || going_on {
            self.worked = Some((shift, true));
            self.start(session, shift);
        }
    }

    fn start(&mut self, session: &mut Session, shift: Shift) {
        let job = match session.handover_job(shift, None, false) {
            Ok(job) => job,
            Err(e) => {
                self.shown = Some(Err(e));
                return;
            }
        };
        match std::thread::Builder::new()
            .name("pns-handover".into())
            .spawn(move || job.run())
        {
            Ok(j) => self.working = Some(j),
            Err(e) => self.shown = Some(Err(format!("cannot work the handover out: {e}"))),
        }
    }

    /// Takes in the handover once its thread is done.
    pub fn take_done(&mut self) {
        if self
            .working
            .as_ref()
            .is_some_and(std::thread::JoinHandle::is_finished)
            && let Some(job) = self.working.take()
        {
            let done = job
                .join()
                .unwrap_or_else(|_| Err("working the handover out failed".into()));
            let keeping_up = self.worked.is_some_and(|w| w.1);
            match done {
                // Keeping up failed: the one shown stays, and says why it is not newer.
                Err(e) if keeping_up && matches!(self.shown, Some(Ok(_))) => self.message = e,
                done => self.shown = Some(done),
            }
        }
    }

    /// The shift typed, or what is wrong with it.
    ///
    /// # Errors
    /// Not a shift, in words.
    pub fn shift(&self) -> Result<Shift, String> {
        let mut minutes = [0; 2];
        for (k, (field, t)) in [("Shift from", &self.from), ("until", &self.to)]
            .into_iter()
            .enumerate()
        {
            minutes[k] = minute_of_day(t).ok_or_else(|| {
                format!(
                    "{field}: {:?} is not a time of day: type it as HH:MM, like 07:00",
                    t.trim()
                )
            })?;
        }
        if minutes[0] == minutes[1] {
            return Err("The shift must end at another time than it starts.".to_owned());
        }
        Shift::parse(&format!("{}-{}", self.from.trim(), self.to.trim()))
    }

    /// The hours typed, when they are not those of the handover shown (which *Show
    /// handover* would bring): a page saved now would be of the other shift.
    fn typed_not_shown(&self) -> Option<Shift> {
        let typed = self.shift().ok()?;
        let (shown, _) = self.worked?;
        (typed != shown).then_some(typed)
    }
}

/// "7:00", "07:00", "23:59": a time of day on a 24-hour clock, in minutes after midnight.
fn minute_of_day(t: &str) -> Option<u16> {
    let (h, m) = t.trim().split_once(':')?;
    let digits = |s: &str, n: std::ops::RangeInclusive<usize>| {
        n.contains(&s.len()) && s.bytes().all(|b| b.is_ascii_digit())
    };
    if !(digits(h, 1..=2) && digits(m, 2..=2)) {
        return None;
    }
    let (h, m): (u16, u16) = (h.parse().ok()?, m.parse().ok()?);
    (h < 24 && m < 60).then_some(h * 60 + m)
}

/// How often a shift going on is worked out again while the window is open, s.
const KEEP_UP_S: f64 = 60.0;

/// The marked lines' colour (a fall, an alert still open, a night out of the usual).
const MARKED: Color32 = Color32::from_rgb(190, 30, 30);

/// The window, when open.
pub fn handover_ui(ctx: &egui::Context, view: &mut View, out: &mut Vec<Command>) {
    let Some(w) = &mut view.handover else {
        return;
    };
    w.take_done();
    let mut open = true;
    let mut close = false;
    let height = (ctx.content_rect().height() - 140.0).max(240.0);
    let width = (ctx.content_rect().width() - 60.0).clamp(300.0, 620.0);
    egui::Window::new("Shift handover")
        .open(&mut open)
        .collapsible(false)
        .resizable(true)
        .default_width(640.0)
        .max_height(height)
        .anchor(egui::Align2::CENTER_TOP, [0.0, 50.0])
        .show(ctx, |ui| {
            // As wide whatever it shows (it shrank to a line when an error showed, and the
            // fields jumped under the pointer).
            ui.set_min_width(width);
            let stale = shift_ui(ui, w, out);
            match &w.shown {
                None => {
                    ui.label("Working it out…");
                }
                Some(Err(e)) => {
                    ui.colored_label(MARKED, e);
                }
                Some(Ok(h)) => {
                    ui.label(RichText::new(h.title()).strong());
                    ui.separator();
                    egui::ScrollArea::vertical()
                        .max_height((height - 150.0).max(120.0))
                        .auto_shrink([false, true])
                        .show(ui, |ui| sections_ui(ui, h));
                }
            }
            ui.separator();
            ui.horizontal(|ui| {
                let l = ui.label("Handover folder");
                ui.add(egui::TextEdit::singleline(&mut w.folder).desired_width(300.0))
                    .labelled_by(l.id);
                let can = !w.folder.trim().is_empty()
                    && matches!(w.shown, Some(Ok(_)))
                    && stale.is_none()
                    && w.shift().is_ok();
                if ui
                    .add_enabled(can, egui::Button::new("Save as HTML"))
                    .on_hover_text("One page a browser prints (A4): the site, then each resident")
                    .on_disabled_hover_text(
                        "Show the handover of the hours typed first (and name a folder)",
                    )
                    .clicked()
                {
                    out.push(Command::SaveHandover(PathBuf::from(w.folder.trim())));
                }
                close = ui.button("Close").clicked();
            });
            if !w.message.is_empty() {
                let color = if w.saved.is_some() {
                    ui.visuals().text_color()
                } else {
                    MARKED
                };
                ui.label(RichText::new(&w.message).color(color));
            }
        });
    if !open || close {
        view.handover = None;
    }
}

/// The shift's hours typed and *Show handover*; when the hours typed are not those shown,
/// a line says so. Returns those hours then.
fn shift_ui(ui: &mut egui::Ui, w: &mut HandoverWindow, out: &mut Vec<Command>) -> Option<Shift> {
    ui.horizontal(|ui| {
        let l = ui.label("Shift from");
        ui.add(egui::TextEdit::singleline(&mut w.from).desired_width(48.0))
            .labelled_by(l.id);
        let l = ui.label("until");
        ui.add(egui::TextEdit::singleline(&mut w.to).desired_width(48.0))
            .labelled_by(l.id)
            .on_hover_text("A night shift ends the next morning");
        let shift = w.shift();
        if ui
            .add_enabled(shift.is_ok(), egui::Button::new("Show handover"))
            .clicked()
            && let Ok(s) = shift
        {
            out.push(Command::WorkOutHandover(s));
        }
    });
    // On a line of its own, wrapped: beside the fields it widened the window, which moved
    // the fields being typed in.
    if let Err(e) = w.shift() {
        ui.add(egui::Label::new(RichText::new(e).color(MARKED)).wrap());
    }
    let stale = w.typed_not_shown();
    if let (Some(typed), Some((shown, _))) = (stale, w.worked) {
        ui.colored_label(
            MARKED,
            format!(
                "Below is the handover of {}: press Show handover for {}.",
                shown.label(),
                typed.label()
            ),
        );
    }
    stale
}

/// The site's section, then each resident's.
fn sections_ui(ui: &mut egui::Ui, h: &Handover) {
    for (i, s) in h.sections().iter().enumerate() {
        if i > 0 {
            ui.separator();
        }
        ui.label(RichText::new(&s.title).strong().size(16.0));
        for l in &s.lines {
            let mut text = RichText::new(&l.text);
            if l.marked {
                text = text.color(MARKED).strong();
            }
            // Indented, a long line wrapping under its own start.
            let left = if l.detail { 26 } else { 8 };
            egui::Frame::NONE
                .inner_margin(egui::Margin {
                    left,
                    ..egui::Margin::ZERO
                })
                .show(ui, |ui| ui.add(egui::Label::new(text).wrap()));
        }
    }
}

impl App {
    /// The window's commands.
    pub(super) fn apply_handover(&mut self, c: Command, session: &mut Session) {
        match c {
            Command::ShowHandover => {
                if self.view.handover.is_some() {
                    return;
                }
                // Live, the shift being handed over now (the day's at 18:00, not last
                // night's); a replay's is last night's.
                let shift = if session.feed.is_live() {
                    Shift::NIGHT.to_hand_over(session.zone(), session.feed.live_now_unix_s())
                } else {
                    Shift::NIGHT
                };
                let mut w = HandoverWindow {
                    picked: true,
                    from: shift.from_label(),
                    to: shift.to_label(),
                    folder: session.report_dir.display().to_string(),
                    ..HandoverWindow::default()
                };
                w.work_out(session, shift);
                self.view.handover = Some(w);
            }
            Command::WorkOutHandover(shift) => {
                if let Some(w) = &mut self.view.handover {
                    // Typed: kept as typed.
                    w.picked = false;
                    w.work_out(session, shift);
                    w.message.clear();
                    w.saved = None;
                }
            }
            Command::SaveHandover(dir) => {
                let Some(w) = &mut self.view.handover else {
                    return;
                };
                let Some(Ok(h)) = &w.shown else {
                    return;
                };
                match h.write(&dir) {
                    Ok(p) => {
                        w.message = format!("Saved as {}", p.display());
                        w.saved = Some(p);
                    }
                    Err(e) => {
                        w.message = format!("Not saved into {}: {e}", dir.display());
                        w.saved = None;
                    }
                }
            }
            _ => {}
        }
    }
}
