//! The *Export day report* dialog: which day, into which folder (a field in the window: a
//! native file dialog needs a desktop portal that kiosks and tests lack), the files written,
//! and *Open folder*.

use std::path::PathBuf;

use egui::{Color32, RichText};

use super::{Command, Feed, Session, View};

/// The dialog's state while it is open.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ExportDialog {
    /// The folder typed.
    pub folder: String,
    /// The files the last export wrote.
    pub written: Vec<PathBuf>,
    /// What opening the folder said, when it failed.
    pub open_message: String,
}

/// The dialog, when open.
pub fn export_ui(ctx: &egui::Context, session: &Session, view: &mut View, out: &mut Vec<Command>) {
    take_handover(view);
    let working = view.export_handover.is_some();
    let Some(dialog) = &mut view.export else {
        return;
    };
    let mut open = true;
    let mut close = false;
    egui::Window::new("Export day report")
        .open(&mut open)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_TOP, [0.0, 60.0])
        .show(ctx, |ui| {
            ui.set_max_width(460.0);
            ui.label(what_is_reported(session));
            ui.horizontal(|ui| {
                let l = ui.label("Folder");
                ui.add(egui::TextEdit::singleline(&mut dialog.folder).desired_width(320.0))
                    .labelled_by(l.id);
            });
            ui.horizontal(|ui| {
                let folder = PathBuf::from(dialog.folder.trim());
                if ui
                    .add_enabled(
                        !dialog.folder.trim().is_empty(),
                        egui::Button::new("Export"),
                    )
                    .clicked()
                {
                    out.push(Command::ExportReport(folder.clone()));
                }
                if ui
                    .add_enabled(folder.is_dir(), egui::Button::new("Open folder"))
                    .on_disabled_hover_text("The folder does not exist yet: Export makes it")
                    .clicked()
                {
                    out.push(Command::OpenFolder(folder));
                }
                close = ui.button("Close").clicked();
            });
            if !session.report_message.is_empty() {
                let ok = !dialog.written.is_empty();
                ui.label(RichText::new(&session.report_message).color(if ok {
                    ui.visuals().text_color()
                } else {
                    Color32::from_rgb(200, 30, 30)
                }));
            }
            for f in &dialog.written {
                ui.label(
                    RichText::new(
                        f.file_name()
                            .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
                    )
                    .monospace(),
                );
            }
            if working {
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label("writing last night's handover beside it…");
                });
            }
            if !dialog.open_message.is_empty() {
                ui.colored_label(Color32::from_rgb(200, 120, 0), &dialog.open_message);
            }
        });
    if !open || close {
        view.export = None;
    }
}

/// "The whole of 2026-03-02 (Asia/Seoul) that the log holds", or "today until now".
fn what_is_reported(session: &Session) -> String {
    let zone = session.zone();
    let now = session.feed.report_now_unix_s();
    let day = zone.date(now);
    match session.feed {
        Feed::Log(_) => format!(
            "The day report of {day} ({}): all of that local day the log holds, wherever the \
             replay is; and the handover of the night before (22:00–07:00), as far as the logs \
             hold it.",
            zone.name()
        ),
        Feed::None(_) => "No source to report on.".into(),
        _ => format!(
            "The day report of {day} ({}) until now, {}.",
            zone.name(),
            zone.hm(now)
        ),
    }
}

/// Opens `dir` in the desktop's file manager (`xdg-open`, `open`, `explorer`); the child is
/// returned to be reaped, or why it could not start.
pub fn open_folder(dir: &std::path::Path) -> Result<std::process::Child, String> {
    let opener = if cfg!(target_os = "macos") {
        "open"
    } else if cfg!(windows) {
        "explorer"
    } else {
        "xdg-open"
    };
    std::process::Command::new(opener)
        .arg(dir)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .map_err(|e| {
            format!(
                "Cannot open the folder ({opener}: {e}); the files are in {}",
                dir.display()
            )
        })
}

/// The handover written beside the report, once its thread is done: in the dialog's list.
fn take_handover(view: &mut View) {
    if view
        .export_handover
        .as_ref()
        .is_some_and(std::thread::JoinHandle::is_finished)
        && let Some(job) = view.export_handover.take()
    {
        let done = job
            .join()
            .unwrap_or_else(|_| Err("the handover failed".into()));
        if let Some(d) = &mut view.export {
            match done {
                Ok(Some(p)) => d.written.push(p),
                Ok(None) => {}
                Err(e) => d.open_message = e,
            }
        }
    }
}
