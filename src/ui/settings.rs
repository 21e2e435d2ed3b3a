//! The selected wearer's settings: stride, threshold, compasses and compensation, cut points,
//! applied to the station's model and sent to the unit; the calibration walk and loading a
//! compass calibration.

use egui::{Color32, RichText};
use egui_plot::{HLine, Line, Plot, PlotPoints};

use super::{Command, Session, View};
use crate::config::ranges;

/// Settings of the selected wearer.
pub fn settings_ui(ui: &mut egui::Ui, session: &Session, view: &mut View, out: &mut Vec<Command>) {
    let Some(form) = &mut view.form else { return };
    let Some(base) = session
        .feed
        .station()
        .and_then(|st| st.wearers.get(&form.wearer))
        .map(|w| w.config.clone())
    else {
        ui.label("This wearer is not in the current source.");
        return;
    };
    ui.heading("Wearer settings");
    form_fields(ui, form, out);
    let mut close = false;
    ui.horizontal(|ui| {
        if ui.button("Apply").clicked() {
            match form.validate(&base) {
                Ok(c) => out.push(Command::Apply(c)),
                Err(e) => form.message = format!("Refused: {e}. Nothing was saved."),
            }
        }
        if ui.button("Send to wearer").clicked() {
            out.push(Command::Send(form.wearer));
        }
        close = ui.button("Close").clicked();
    });
    if close {
        view.form = None;
        return;
    }
    calibration_ui(ui, session, view, out, &base);
    if let Some(form) = &view.form {
        if !form.message.is_empty() {
            ui.label(RichText::new(&form.message).italics());
        }
        ui.label(
            RichText::new(format!(
                "Settings file: {}",
                session.settings.path.display()
            ))
            .small(),
        );
    }
}

/// The calibration walk (the paper's test walk for setting the threshold): with raw streaming
/// on, the Σa curve with the threshold line; the caregiver enters the steps walked and gets the
/// range of thresholds that count exactly that many, and its middle to send.
fn calibration_ui(
    ui: &mut egui::Ui,
    session: &Session,
    view: &mut View,
    out: &mut Vec<Command>,
    base: &crate::model::WearerConfig,
) {
    let id = base.id;
    let streaming = session.raw_on.contains(&id);
    ui.separator();
    ui.strong("Calibration walk");
    if ui
        .button(if streaming {
            "Stop raw streaming"
        } else {
            "Start raw streaming"
        })
        .clicked()
    {
        out.push(Command::Stream(id, !streaming));
    }
    let Some(w) = session.feed.station().and_then(|st| st.wearers.get(&id)) else {
        return;
    };
    if w.raw.is_empty() {
        ui.label("No raw samples yet: start raw streaming, then let the wearer walk a counted number of steps.");
        return;
    }
    let window = usize::from(base.window.max(1));
    let samples: Vec<[f64; 3]> = w.raw.iter().map(|(_, a)| *a).collect();
    let mut det = crate::algo::steps::PaperDetector::new(window, base.threshold_g2);
    let t_end = w.raw.back().map_or(0.0, |r| r.0);
    let curve: PlotPoints = w
        .raw
        .iter()
        .filter_map(|(t, a)| {
            det.push(*a);
            det.level_g2().map(|l| [t - t_end, l])
        })
        .collect();
    Plot::new("calibration")
        .height(120.0)
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .show_crosshair(false)
        .y_axis_label("mean |a|² (g²)")
        .show(ui, |p| {
            p.line(Line::new("moving average of |a|²", curve));
            p.hline(
                HLine::new("threshold", base.threshold_g2)
                    .color(Color32::from_rgb(0xe0, 0x6c, 0x00)),
            );
        });
    let Some(form) = &mut view.form else { return };
    ui.horizontal(|ui| {
        let l = ui.label("Steps walked");
        ui.add(egui::TextEdit::singleline(&mut form.walked_steps).desired_width(60.0))
            .labelled_by(l.id);
    });
    let Ok(n) = form.walked_steps.trim().parse::<usize>() else {
        return;
    };
    match crate::algo::steps::threshold_range(&samples, window, n) {
        Some((lo, hi)) => {
            let mid = (f64::midpoint(lo, hi) * 100.0).round() / 100.0;
            ui.label(format!(
                "Thresholds from {lo:.2} to {hi:.2} g² count {n} steps; the middle is {mid:.2} g²."
            ));
            if ui.button(format!("Use {mid:.2} g² and send")).clicked() {
                out.push(Command::UseThreshold(id, mid));
            }
        }
        None => {
            ui.label(format!(
                "No threshold from 1.00 to 4.00 g² counts exactly {n} steps in these samples."
            ));
        }
    }
}

/// Loading a compass calibration (what `compass-fit` printed, or its CSV input).
fn calibration_file_ui(ui: &mut egui::Ui, form: &mut super::SettingsForm, out: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        let l = ui.label("Calibration file");
        ui.add(
            egui::TextEdit::singleline(&mut form.calibration_file)
                .desired_width(120.0)
                .hint_text("fit.json"),
        )
        .labelled_by(l.id);
        if ui.button("Load").clicked() {
            out.push(Command::LoadCalibration(form.calibration_file.clone()));
        }
    });
}

/// The form's fields.
fn form_fields(ui: &mut egui::Ui, form: &mut super::SettingsForm, out: &mut Vec<Command>) {
    let field = |ui: &mut egui::Ui, label: &str, value: &mut String, hint: &str| {
        ui.horizontal(|ui| {
            let l = ui.label(label);
            ui.add(
                egui::TextEdit::singleline(value)
                    .desired_width(110.0)
                    .hint_text(hint),
            )
            .labelled_by(l.id);
        });
    };
    field(ui, "Name", &mut form.name, "");
    field(
        ui,
        "Stride (m)",
        &mut form.stride_m,
        &ranges::STRIDE_M.span(),
    );
    stride_suggestion(ui, form);
    field(
        ui,
        "Step threshold (g²)",
        &mut form.threshold_g2,
        &ranges::THRESHOLD_G2.span(),
    );
    field(
        ui,
        "Window (samples)",
        &mut form.window,
        &ranges::WINDOW.span(),
    );
    ui.checkbox(&mut form.dual, "Two compasses");
    field(
        ui,
        "Compensation A (°)",
        &mut form.comp_a_deg,
        &format!("{} or fitted", ranges::COMP_A_DEG.span()),
    );
    calibration_file_ui(ui, form, out);
    field(
        ui,
        "Walking from (counts/min)",
        &mut form.cut_walking,
        "180",
    );
    field(
        ui,
        "Running from (counts/min)",
        &mut form.cut_running,
        "1170",
    );
}

/// A stride for the wearer's age and sex (the paper's typical one), to use at a click.
fn stride_suggestion(ui: &mut egui::Ui, form: &mut super::SettingsForm) {
    ui.horizontal(|ui| {
        let l = ui.label("Age");
        ui.add(egui::TextEdit::singleline(&mut form.age).desired_width(40.0))
            .labelled_by(l.id);
        ui.checkbox(&mut form.female, "Female");
        if let Ok(age) = form.age.trim().parse::<u32>() {
            let sex = if form.female {
                crate::algo::stride::Sex::Female
            } else {
                crate::algo::stride::Sex::Male
            };
            let s = crate::algo::stride::suggested_stride_m(age, sex);
            if ui
                .button(format!("Use {s:.3} m"))
                .on_hover_text("The paper's typical stride for this age and sex")
                .clicked()
            {
                form.stride_m = format!("{s:.3}");
            }
        }
    });
}
