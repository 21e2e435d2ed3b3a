//! The *Station node* panel, the installer's: the serial port's baud and API mode, what the
//! XBee on it says of itself in plain words, the classic mistakes its answers show and their
//! fixes (sent only once confirmed), the radio link's counters, the site's radio model and
//! each wearer's unit on the radio. The caregiver's screen keeps none of these figures.

use egui::{Color32, RichText};

use super::{Command, View};
use crate::app::{Feed, Session};

/// A node that does not answer: say so, look for its baud and mode, and offer what was found.
fn link_ui(ui: &mut egui::Ui, s: &crate::app::Serial, view: &mut View, out: &mut Vec<Command>) {
    use crate::app::ProbeResult;
    if s.probing {
        ui.horizontal_wrapped(|ui| {
            ui.spinner();
            ui.label(
                "Looking for the node: each baud in API mode 1 and 2, then transparent mode \
                 (up to 20 s; nothing is read meanwhile)…",
            );
        });
        return;
    }
    if let Some(secs) = s.unanswered_s() {
        ui.label(
            RichText::new(format!(
                "The node has not answered for {secs:.0} s at {} baud in API mode {}: \
                 nothing from it parses. It may use another baud or API mode, or be in \
                 transparent mode.",
                s.baud,
                s.mode.ap()
            ))
            .color(Color32::from_rgb(190, 100, 0)),
        );
        if ui.button("Find the node's settings").clicked() {
            out.push(Command::ProbeNode);
        }
    }
    let Some(found) = &s.probe else { return };
    ui.label(found.describe());
    match *found {
        ProbeResult::Api { baud, mode } | ProbeResult::Switched { baud, mode } => {
            if ui
                .button(format!("Connect at {baud} baud, API mode {}", mode.ap()))
                .clicked()
            {
                out.push(Command::UseLink(baud, mode));
            }
        }
        ProbeResult::Transparent { baud } => {
            if view.node_confirm == Some(usize::MAX) {
                ui.label(format!(
                    "Send +++, ATAP{}, ATWR and ATCN to the node at {baud} baud?",
                    s.mode.ap()
                ));
                ui.horizontal(|ui| {
                    if ui.button("Yes, switch it").clicked() {
                        out.push(Command::SwitchNodeToApi(baud));
                        view.node_confirm = None;
                    }
                    if ui.button("Cancel").clicked() {
                        view.node_confirm = None;
                    }
                });
            } else if ui
                .button(format!("Switch the node to API mode {}…", s.mode.ap()))
                .clicked()
            {
                view.node_confirm = Some(usize::MAX);
            }
        }
        ProbeResult::Nothing | ProbeResult::SwitchFailed(_) | ProbeResult::Failed(_) => {}
    }
}

/// The station node's API mode, as the station reads it.
fn api_mode_ui(ui: &mut egui::Ui, view: &mut View) {
    let label = ui.label("API mode");
    egui::ComboBox::from_id_salt("api mode")
        .selected_text(view.persisted.api_mode.to_string())
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut view.persisted.api_mode, 2, "2 (escaped)");
            ui.selectable_value(&mut view.persisted.api_mode, 1, "1");
        })
        .response
        .labelled_by(label.id)
        .on_hover_text("The station node's API mode (AP)");
}

/// The serial port's settings, used at the next *Connect*.
fn port_settings_ui(ui: &mut egui::Ui, view: &mut View) {
    ui.horizontal_wrapped(|ui| {
        ui.label("Serial port settings:");
        let baud = ui.label("Baud");
        ui.add(egui::DragValue::new(&mut view.persisted.baud).range(1200..=921_600))
            .labelled_by(baud.id);
        api_mode_ui(ui, view);
    })
    .response
    .on_hover_text("Used at the next Connect; Find the node's settings looks for them");
}

/// The radio link: bytes per second, frames read and refused (by reason), messages.
fn link_counters_ui(ui: &mut egui::Ui, session: &Session) {
    if let Feed::Serial(s) = &session.feed {
        ui.label(format!("{:.0} bytes/s", s.stats.bytes_per_s));
    }
    let Some((frames, messages)) = super::source::frame_stats(session) else {
        return;
    };
    let mut line = format!(
        "Frames ok {} · rejected {}",
        frames.accepted_total(),
        frames.rejected_total()
    );
    if let Some(m) = messages {
        line = format!("{line} · messages {m}");
    }
    ui.label(line);
    let reasons: Vec<String> =
        <crate::protocol::xbee::Reject as crate::protocol::counters::Counted>::ALL
            .iter()
            .filter(|r| frames.rejected(**r) > 0)
            .map(|r| format!("{r:?} {}", frames.rejected(*r)))
            .collect();
    if !reasons.is_empty() {
        ui.label(RichText::new(format!("Rejected: {}", reasons.join(", "))).small());
    }
}

/// Each wearer's unit on the radio: messages lost, encryption.
fn units_ui(ui: &mut egui::Ui, st: &crate::model::Station) {
    egui::Grid::new("units radio")
        .num_columns(3)
        .striped(true)
        .show(ui, |ui| {
            ui.strong("Unit");
            ui.strong("Messages lost");
            ui.strong("Encryption");
            ui.end_row();
            for w in st.wearers.values() {
                ui.label(&w.config.name);
                ui.label(format!("{:.1} %", w.loss_pct()));
                ui.label(match w.encrypted {
                    Some(true) => "encrypted",
                    Some(false) => "not encrypted",
                    None => "not known yet",
                });
                ui.end_row();
            }
        });
}

/// The panel.
pub fn node_ui(ui: &mut egui::Ui, session: &Session, view: &mut View, out: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        ui.heading("Station node");
        if ui.button("Close").clicked() {
            out.push(Command::ToggleNode);
        }
    });
    let Some(st) = session.feed.station() else {
        ui.label("No source.");
        return;
    };
    let live = session.feed.has_node();
    if live {
        if ui
            .button("Ask the node again")
            .on_hover_text("Sends the AT queries (AP, AO, BD, ID, CE, VR, HV, SH, SL, NI, EE, AI)")
            .clicked()
        {
            out.push(Command::QueryNode);
        }
    } else {
        ui.label("What the node said while this log was recorded.");
    }
    if !session.node_message.is_empty() {
        ui.label(&session.node_message);
    }
    if let Feed::Serial(s) = &session.feed {
        link_ui(ui, s, view, out);
    }
    port_settings_ui(ui, view);
    // What is wrong first, with its fix: the badge "1 to check" opened the panel for it.
    findings_ui(ui, session, view, out);
    ui.separator();
    let facts = st.node.facts();
    if facts.is_empty() {
        ui.label(if live {
            "The node has not answered yet. A node in transparent mode (AP = 0), or read at \
             the wrong baud or API mode, never answers."
        } else {
            "The node's answers are not in this log."
        });
    } else {
        // Long answers ("joined (coordinator: network formed) (0x00)") wrap in the panel,
        // which a narrow window makes a third of its width.
        let width = ui.available_width();
        egui::Grid::new("node facts")
            .num_columns(2)
            .striped(true)
            .max_col_width((width * 0.6).max(80.0))
            .show(ui, |ui| {
                for f in &facts {
                    ui.label(f.label).on_hover_text(format!("AT {}", f.command));
                    ui.add(egui::Label::new(&f.value).wrap());
                    ui.end_row();
                }
            });
    }
    if st.require_encrypted {
        ui.label(format!(
            "The site believes only encrypted frames; {} message{} not believed.",
            st.untrusted.messages,
            if st.untrusted.messages == 1 { "" } else { "s" }
        ));
    }
    ui.separator();
    ui.strong("Radio link");
    link_counters_ui(ui, session);
    let (radio, why) = super::map_header::radio_status(st);
    ui.add(egui::Label::new(radio).wrap()).on_hover_text(why);
    ui.separator();
    ui.strong("Wearers' units");
    units_ui(ui, st);
}

/// What the node's answers show is wrong, each with its fix (confirmed before it is sent).
fn findings_ui(ui: &mut egui::Ui, session: &Session, view: &mut View, out: &mut Vec<Command>) {
    let Some(st) = session.feed.station() else {
        return;
    };
    let live = session.feed.has_node();
    let no_facts = st.node.is_empty();
    let findings = session.node_findings();
    if findings.is_empty() {
        if !no_facts {
            ui.colored_label(Color32::from_rgb(30, 130, 60), "Nothing to fix.");
        }
        return;
    }
    ui.separator();
    for (k, f) in findings.iter().enumerate() {
        ui.label(RichText::new(&f.problem).color(Color32::from_rgb(190, 100, 0)));
        if f.commands.is_empty() || !live {
            ui.label(format!("Fix: {}", f.fix));
        } else if view.node_confirm == Some(k) {
            ui.label(format!(
                "{}: send {} and WR to the station node?",
                f.fix,
                f.commands_text()
            ));
            ui.horizontal(|ui| {
                if ui.button("Yes, send").clicked() {
                    out.push(Command::FixNode(f.commands.clone()));
                    view.node_confirm = None;
                }
                if ui.button("Cancel").clicked() {
                    view.node_confirm = None;
                }
            });
        } else if ui.button(format!("{}…", f.fix)).clicked() {
            view.node_confirm = Some(k);
        }
        ui.add_space(6.0);
    }
}
