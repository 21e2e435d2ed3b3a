//! The selected wearer's settings: stride, threshold, compasses and compensation, cut points,
//! applied to the station's model and sent to the unit; the calibration walk and loading a
//! compass calibration.

use egui::{Color32, RichText};
use egui_plot::{HLine, Line, Plot, PlotPoints};

use super::{Command, Feed, Session, View};
use crate::config::ranges;
use crate::model::WearerConfig;

/// A field of the form (what a refusal is about).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Field {
    /// The name.
    Name,
    /// The stride.
    Stride,
    /// The step threshold.
    Threshold,
    /// The detector's window.
    Window,
    /// The compass compensation.
    CompA,
    /// The walking cut point.
    CutWalking,
    /// The running cut point.
    CutRunning,
}

/// The settings being edited for a wearer, as text, validated on Apply.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SettingsForm {
    /// Which wearer.
    pub wearer: u16,
    /// Name.
    pub name: String,
    /// Stride, m.
    pub stride_m: String,
    /// Threshold, g².
    pub threshold_g2: String,
    /// Window, samples.
    pub window: String,
    /// Dual compass.
    pub dual: bool,
    /// Compensation A, degrees.
    pub comp_a_deg: String,
    /// Walking cut point.
    pub cut_walking: String,
    /// Running cut point.
    pub cut_running: String,
    /// Age, for the stride suggestion.
    pub age: String,
    /// Female, for the stride suggestion.
    pub female: bool,
    /// The last message (error or "saved to …").
    pub message: String,
    /// Calibration walk: the steps the wearer walked.
    pub walked_steps: String,
    /// A compass calibration file (what `compass-fit` printed, or its CSV input).
    pub calibration_file: String,
    /// The five-coefficient curve loaded from it.
    pub fitted: Option<crate::algo::heading::Deviation>,
    /// The last refusal: the field, and why (shown in red beside it).
    pub refusal: Option<(Field, String)>,
    /// Open the *Advanced* fold on the next frame (a refusal in it).
    pub open_advanced: bool,
}

impl SettingsForm {
    /// A form showing a wearer's settings.
    #[must_use]
    pub fn of(c: &WearerConfig) -> Self {
        Self {
            wearer: c.id,
            name: c.name.clone(),
            stride_m: format!("{:.3}", c.stride_m),
            threshold_g2: format!("{:.2}", c.threshold_g2),
            window: c.window.to_string(),
            dual: c.compass == crate::algo::heading::CompassMode::Dual,
            comp_a_deg: match c.compensation {
                crate::algo::heading::Compensation::PaperA(a) => format!("{a:.1}"),
                crate::algo::heading::Compensation::Fitted(_) => "fitted".into(),
            },
            cut_walking: c.cut_points.walking.to_string(),
            cut_running: c.cut_points.running.to_string(),
            age: String::new(),
            female: false,
            message: String::new(),
            walked_steps: String::new(),
            calibration_file: String::new(),
            fitted: match c.compensation {
                crate::algo::heading::Compensation::Fitted(d) => Some(d),
                crate::algo::heading::Compensation::PaperA(_) => None,
            },
            refusal: None,
            open_advanced: false,
        }
    }

    /// The text of a field.
    fn text_mut(&mut self, f: Field) -> &mut String {
        match f {
            Field::Name => &mut self.name,
            Field::Stride => &mut self.stride_m,
            Field::Threshold => &mut self.threshold_g2,
            Field::Window => &mut self.window,
            Field::CompA => &mut self.comp_a_deg,
            Field::CutWalking => &mut self.cut_walking,
            Field::CutRunning => &mut self.cut_running,
        }
    }

    /// Refuses what was typed in `field`: the field goes back to its value in `base` (the
    /// last good one) and the reason is shown beside it.
    pub fn refuse(&mut self, field: Field, why: &str, base: &WearerConfig) {
        let mut good = Self::of(base);
        std::mem::swap(self.text_mut(field), good.text_mut(field));
        let kept = self.text_mut(field).clone();
        self.open_advanced = matches!(field, Field::Threshold | Field::Window | Field::CompA);
        self.refusal = Some((
            field,
            format!("Refused: {why}. Back to {kept}; nothing was saved."),
        ));
        self.message.clear();
    }

    /// Validates the form into settings based on `base`; the error names the field.
    pub fn validate(&self, base: &WearerConfig) -> Result<WearerConfig, (Field, String)> {
        let num = |s: &str, what: &str, f: Field| -> Result<f64, (Field, String)> {
            s.trim()
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| (f, format!("{what}: {s:?} is not a number")))
        };
        let check = |r: Result<f64, String>, f: Field| r.map_err(|e| (f, e));
        let mut c = base.clone();
        let name = self.name.trim();
        if name.is_empty() || name.chars().count() > 60 {
            return Err((Field::Name, "Name: 1 to 60 characters".into()));
        }
        name.clone_into(&mut c.name);
        c.stride_m = check(
            ranges::STRIDE_M.check(num(&self.stride_m, "Stride", Field::Stride)?),
            Field::Stride,
        )?;
        c.threshold_g2 = check(
            ranges::THRESHOLD_G2.check(num(
                &self.threshold_g2,
                "Step threshold",
                Field::Threshold,
            )?),
            Field::Threshold,
        )?;
        c.window = check(
            ranges::WINDOW.check(num(&self.window, "Window", Field::Window)?),
            Field::Window,
        )? as u8;
        c.compass = if self.dual {
            crate::algo::heading::CompassMode::Dual
        } else {
            crate::algo::heading::CompassMode::Single
        };
        if self.comp_a_deg.trim() == "fitted" {
            if let Some(d) = self.fitted {
                c.compensation = crate::algo::heading::Compensation::Fitted(d);
            }
        } else {
            let a = check(
                ranges::COMP_A_DEG.check(num(
                    &self.comp_a_deg,
                    "Compass correction",
                    Field::CompA,
                )?),
                Field::CompA,
            )?;
            c.compensation = crate::algo::heading::Compensation::PaperA(a);
        }
        let walking = num(&self.cut_walking, "Walking cut point", Field::CutWalking)?;
        let running = num(&self.cut_running, "Running cut point", Field::CutRunning)?;
        let cuts = crate::algo::counts::CutPoints {
            walking: ranges::CUT_POINT
                .check(walking)
                .map_err(|e| (Field::CutWalking, format!("Walking {e}")))?
                as u32,
            running: ranges::CUT_POINT
                .check(running)
                .map_err(|e| (Field::CutRunning, format!("Running {e}")))?
                as u32,
        };
        if !cuts.is_valid() {
            // The one typed anew is the one refused.
            let walking_typed = self.cut_walking.trim() != base.cut_points.walking.to_string();
            return Err((
                if walking_typed {
                    Field::CutWalking
                } else {
                    Field::CutRunning
                },
                "Cut points: walking must be below running".into(),
            ));
        }
        c.cut_points = cuts;
        Ok(c)
    }
}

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
                Ok(c) => {
                    form.refusal = None;
                    out.push(Command::Apply(c));
                }
                Err((field, why)) => form.refuse(field, &why, &base),
            }
        }
        let live = !matches!(session.feed, Feed::Log(_));
        if ui
            .add_enabled(live, egui::Button::new("Send to wearer"))
            .on_disabled_hover_text("A replay cannot send to a wearer: connect the station")
            .clicked()
        {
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
            ui.label(&form.message);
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
    base: &WearerConfig,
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
fn calibration_file_ui(ui: &mut egui::Ui, form: &mut SettingsForm, out: &mut Vec<Command>) {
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

/// One labelled field, with its refusal in red beside it.
fn field(ui: &mut egui::Ui, form: &mut SettingsForm, which: Field, label: &str, hint: &str) {
    ui.horizontal_wrapped(|ui| {
        let l = ui.label(label);
        let refused = form.refusal.as_ref().filter(|(f, _)| *f == which).cloned();
        let mut edit = egui::TextEdit::singleline(form.text_mut(which))
            .desired_width(110.0)
            .hint_text(hint);
        if refused.is_some() {
            edit = edit.text_color(Color32::from_rgb(200, 30, 30));
        }
        let r = ui.add(edit).labelled_by(l.id);
        if r.changed() && refused.is_some() {
            form.refusal = None;
        }
        if let Some((_, why)) = refused {
            ui.label(RichText::new(why).color(Color32::from_rgb(200, 30, 30)));
        }
    });
}

/// The form's fields: what a caregiver sets, then the technical ones under *Advanced*.
fn form_fields(ui: &mut egui::Ui, form: &mut SettingsForm, out: &mut Vec<Command>) {
    field(ui, form, Field::Name, "Name", "");
    field(
        ui,
        form,
        Field::Stride,
        "Stride (m)",
        &ranges::STRIDE_M.span(),
    );
    stride_suggestion(ui, form);
    field(
        ui,
        form,
        Field::CutWalking,
        "Walking from (counts/min)",
        "180",
    );
    field(
        ui,
        form,
        Field::CutRunning,
        "Running from (counts/min)",
        "1170",
    );
    // A refusal in a folded field opens the fold (once: it can be folded again).
    let advanced = std::mem::take(&mut form.open_advanced);
    egui::CollapsingHeader::new("Advanced")
        .id_salt("advanced settings")
        .open(advanced.then_some(true))
        .show(ui, |ui| {
            field(
                ui,
                form,
                Field::Threshold,
                "Step threshold (g²)",
                &ranges::THRESHOLD_G2.span(),
            );
            // The unit counts the steps: a new threshold counts once the unit has it.
            ui.weak("The threshold and window count on the unit once it has them: Send to wearer.");
            field(
                ui,
                form,
                Field::Window,
                "Window (samples)",
                &ranges::WINDOW.span(),
            );
            ui.checkbox(&mut form.dual, "Two compasses");
            field(
                ui,
                form,
                Field::CompA,
                "Compass correction A (°)",
                &format!("{} or fitted", ranges::COMP_A_DEG.span()),
            );
            calibration_file_ui(ui, form, out);
        });
}

/// A stride for the wearer's age and sex (the paper's typical one), to use at a click.
fn stride_suggestion(ui: &mut egui::Ui, form: &mut SettingsForm) {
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
