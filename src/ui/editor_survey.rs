//! The site editor's radio survey: the unit carried, the point being read and its readings,
//! readings imported from CSV, the fit with each beacon's offset and spread (a beacon that
//! stands out said so), and saving it as the site's survey.

use egui::{Color32, RichText};

use super::editor::{Editor, Tool};
use crate::model::Station;

/// The survey's section of the editor's lists. Takes the readings that came since the last
/// frame.
pub fn survey_ui(ui: &mut egui::Ui, e: &mut Editor, heard: Option<&Station>) {
    if let Some(p) = e.survey_click.take() {
        match e.survey_unit {
            Some(_) if e.survey.walk.is_some() => waypoint(e, p, heard),
            Some(w) => {
                e.survey.start_point(p, w, heard);
                e.message = (
                    format!(
                        "Point {} at {:.2}, {:.2}: stand still.",
                        e.survey.points, p.0, p.1
                    ),
                    false,
                );
            }
            None => e.message = ("Choose the unit you carry first.".into(), true),
        }
    }
    if let Some(st) = heard {
        e.survey.take(st);
    }
    egui::CollapsingHeader::new(format!("Radio survey ({} readings)", e.survey.taken.len()))
        .id_salt("radio survey")
        .open((e.tool == Tool::Survey).then_some(true))
        .show(ui, |ui| {
            taking_ui(ui, e, heard);
            walk_ui(ui, e, heard);
            if let Some(c) = &e.coverage {
                ui.add(egui::Label::new(c.coverage.words()).wrap());
            }
            import_ui(ui, e);
            ui.horizontal_wrapped(|ui| {
                if ui.button("Fit survey").clicked() {
                    match e.survey.fit(e.doc.site(), 1.0) {
                        Ok(s) => {
                            e.message = (
                                format!(
                                    "Fitted: P0 {:.1} dBm, exponent {:.2}, σ {:.1} dB, {} readings.",
                                    s.p0_dbm, s.exponent, s.sigma_db, s.readings
                                ),
                                false,
                            );
                            e.survey_fit = Some(s);
                        }
                        Err(m) => e.message = (m, true),
                    }
                }
                if let Some(s) = e.survey_fit.clone()
                    && ui
                        .button("Use survey fit")
                        .on_hover_text("The site's radio from now on: Save site writes it, as survey.ron beside the site")
                        .clicked()
                {
                    let r = e.doc.use_survey(&s).map(|()| {
                        "The site's radio is this survey: Save site writes it (survey.ron beside the site)."
                            .to_owned()
                    });
                    e.said(r);
                }
            });
            if let Some(s) = &e.survey_fit {
                fit_table(ui, e, s);
            }
        });
}

/// The unit carried and the point being read.
fn taking_ui(ui: &mut egui::Ui, e: &mut Editor, heard: Option<&Station>) {
    ui.horizontal_wrapped(|ui| {
        let name = |id: u16| {
            heard
                .and_then(|st| st.wearers.get(&id))
                .map_or_else(|| format!("Wearer {id}"), |w| w.config.name.clone())
        };
        egui::ComboBox::from_label("Unit carried")
            .selected_text(e.survey_unit.map_or_else(|| "choose".into(), name))
            .show_ui(ui, |ui| {
                for id in heard
                    .map(|st| st.wearers.keys().copied().collect::<Vec<_>>())
                    .unwrap_or_default()
                {
                    ui.selectable_value(&mut e.survey_unit, Some(id), name(id));
                }
            });
        if e.tool != Tool::Survey && ui.button("Start survey").clicked() {
            e.use_tool(Tool::Survey);
        }
        if let Some((at, _)) = e.survey.current {
            ui.label(format!(
                "point {} at {:.1}, {:.1}: {} readings",
                e.survey.points,
                at.0,
                at.1,
                e.survey.at_current()
            ));
            if ui.button("Stop point").clicked() {
                e.survey.stop();
            }
        }
    });
}

/// A waypoint of the walk clicked at `p`: the readings since the last one placed.
fn waypoint(e: &mut Editor, p: (f64, f64), heard: Option<&Station>) {
    let Some(now) = heard
        .map(|st| st.now_s)
        .filter(|t| t.is_finite() && *t > 0.0)
    else {
        e.message = (
            "Nothing is heard yet: the walk waits for the station.".into(),
            true,
        );
        return;
    };
    if let Some(st) = heard {
        // What came up to the click belongs before it.
        e.survey.take(st);
    }
    let placed = e.survey.waypoint(p, now);
    let n = e.survey.walk.as_ref().map_or(0, |w| w.waypoints.len());
    e.message = (
        if n == 1 {
            format!(
                "Walk started at {:.1}, {:.1}: walk on, and click each turn as you reach it.",
                p.0, p.1
            )
        } else {
            format!(
                "Waypoint {n} at {:.1}, {:.1}: {placed} readings placed on the way.",
                p.0, p.1
            )
        },
        false,
    );
}

/// Walking a path with the unit: started, its waypoints and readings, ended.
fn walk_ui(ui: &mut egui::Ui, e: &mut Editor, heard: Option<&Station>) {
    ui.horizontal_wrapped(|ui| {
        match &e.survey.walk {
            None => {
                let unit = e.survey_unit;
                if ui
                    .add_enabled(unit.is_some(), egui::Button::new("Walk a path"))
                    .on_hover_text(
                        "Carry the unit along a path and click each turn on the map as you reach                          it: the readings between two clicks are placed between them",
                    )
                    .on_disabled_hover_text("Choose the unit you carry first")
                    .clicked()
                    && let Some(w) = unit
                {
                    e.survey.start_walk(w, heard);
                    e.use_tool(Tool::Survey);
                    e.message = (
                        "Click where you stand to start the walk, then each turn as you reach it."
                            .into(),
                        false,
                    );
                }
            }
            Some(w) => {
                ui.label(format!(
                    "walk: {} waypoints, {} readings placed, {} waiting for the next click",
                    w.waypoints.len(),
                    e.survey.walk_placed(),
                    w.waiting.len()
                ));
                if ui.button("End walk").clicked() {
                    e.survey.end_walk();
                }
            }
        }
    });
}

/// Readings imported from a CSV file.
fn import_ui(ui: &mut egui::Ui, e: &mut Editor) {
    ui.horizontal_wrapped(|ui| {
        super::editor_lists::labelled(
            ui,
            "Survey CSV",
            &mut e.fields.survey_csv,
            "east_m,north_m,beacon,rssi_dbm",
            160.0,
        );
        if ui.button("Import readings").clicked() {
            let path = e.fields.survey_csv.trim().to_owned();
            let cap = crate::limits::SURVEY_FILE_MAX_BYTES;
            let r = crate::files::read_text_capped(std::path::Path::new(&path), cap, "readings")
                .map_err(|err| format!("cannot read {path}: {err}"))
                .and_then(|text| e.survey.import_csv(&text, &path, e.doc.site()));
            e.message = match r {
                Ok(notes) if notes.is_empty() => ("Readings imported.".into(), false),
                Ok(notes) => (format!("Imported; left out: {}", notes.join("; ")), true),
                Err(m) => (m, true),
            };
        }
    });
}

/// Each beacon's offset, its uncertainty and its readings' spread; one that stands out in red.
fn fit_table(ui: &mut egui::Ui, e: &Editor, s: &crate::model::survey::RadioSurvey) {
    egui::Grid::new("survey fit").striped(true).show(ui, |ui| {
        for h in ["beacon", "offset (dB)", "spread (dB)", "readings", ""] {
            ui.strong(h);
        }
        ui.end_row();
        for b in &s.beacons {
            let name = e
                .doc
                .site()
                .site
                .beacons
                .iter()
                .find(|x| crate::sim::recorded::mac_of_address(x.address) == b.beacon)
                .map_or_else(|| b.beacon.clone(), |x| x.name.clone());
            let odd = b.stands_out(&s.beacons);
            let color = if odd {
                Color32::from_rgb(200, 30, 30)
            } else {
                ui.visuals().text_color()
            };
            ui.label(RichText::new(name).color(color));
            ui.label(format!("{:+.1} ± {:.1}", b.offset_db, b.offset_error_db));
            ui.label(format!("{:.1}", b.residual_db));
            ui.label(format!("{}", b.readings));
            ui.label(if odd {
                RichText::new("stands out: look at what is around it").color(color)
            } else {
                RichText::new("")
            });
            ui.end_row();
        }
    });
}
