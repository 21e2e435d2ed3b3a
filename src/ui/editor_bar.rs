//! The site editor's bar: its tools, undo and redo, save and close, what the tool in hand
//! needs typed, and what the last action said.

use egui::{Color32, RichText};

use super::editor::{Editor, Tool, parse_point};
use crate::algo::rooms::RoomKind;

/// The editor's bar: tools, undo and redo, save and close, what the tool needs typed, and
/// what the last action said. Returns true when the editor is to close.
pub fn tools_ui(ui: &mut egui::Ui, e: &mut Editor) -> bool {
    let mut close = false;
    ui.horizontal_wrapped(|ui| {
        ui.strong("Site editor");
        ui.label(RichText::new(e.doc.path.display().to_string()).weak());
        ui.separator();
        for t in Tool::ALL {
            if ui.selectable_label(e.tool == t, t.label()).clicked() {
                e.use_tool(t);
            }
        }
        ui.separator();
        // Ctrl+Shift+Z first (a Ctrl+Z check would take it too); a field being typed in keeps
        // its own undo.
        let typing = ui.ctx().egui_wants_keyboard_input();
        let redo_key = !typing
            && ui.input_mut(|i| {
                i.consume_key(
                    egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
                    egui::Key::Z,
                )
            });
        let undo_key =
            !typing && ui.input_mut(|i| i.consume_key(egui::Modifiers::COMMAND, egui::Key::Z));
        if ui
            .add_enabled(e.doc.can_undo(), egui::Button::new("Undo"))
            .clicked()
            || undo_key
        {
            e.undo();
        }
        if ui
            .add_enabled(e.doc.can_redo(), egui::Button::new("Redo"))
            .clicked()
            || redo_key
        {
            e.redo();
        }
        if ui
            .button("Save site")
            .on_hover_text("Checked, then written in one piece")
            .clicked()
        {
            e.save();
        }
        if e.doc.dirty() {
            ui.label(RichText::new("changes not saved").italics());
        }
        if ui.button("Close editor").clicked() {
            // Unsaved changes are not dropped on one click: the first says so.
            if e.doc.dirty() && !e.closing {
                e.closing = true;
                e.message = (
                    "The site has changes not saved: Save site, or Close editor again to drop them."
                        .into(),
                    true,
                );
            } else {
                close = true;
            }
        }
    });
    ui.horizontal_wrapped(|ui| drawing_ui(ui, e));
    let (text, refused) = &e.message;
    if !text.is_empty() {
        let color = if *refused {
            Color32::from_rgb(200, 30, 30)
        } else {
            ui.visuals().text_color()
        };
        ui.label(RichText::new(text).color(color));
    }
    close
}

/// What the tool in hand needs besides clicks: the room's name and kind, the distance, a
/// point typed rather than clicked.
fn drawing_ui(ui: &mut egui::Ui, e: &mut Editor) {
    match e.tool {
        Tool::Wall | Tool::Room => {
            ui.label(format!("{} corner(s)", e.drawing.len()));
            if e.tool == Tool::Room {
                super::editor_lists::labelled(ui, "Room name", &mut e.fields.room_name, "", 140.0);
                egui::ComboBox::from_label("Kind")
                    .selected_text(e.fields.room_kind.label())
                    .show_ui(ui, |ui| {
                        for k in RoomKind::ALL {
                            ui.selectable_value(&mut e.fields.room_kind, k, k.label());
                        }
                    });
            }
            let finish = if e.tool == Tool::Wall {
                "Finish wall"
            } else {
                "Finish room"
            };
            if ui.button(finish).clicked() {
                e.finish();
            }
            if ui
                .add_enabled(!e.drawing.is_empty(), egui::Button::new("Drop last corner"))
                .clicked()
            {
                e.drawing.pop();
            }
        }
        Tool::Scale => {
            super::editor_lists::labelled(ui, "Distance (m)", &mut e.fields.distance, "", 60.0);
            if ui.button("Set scale").clicked() {
                e.set_scale();
            }
        }
        _ => {}
    }
    if e.tool != Tool::Move {
        super::editor_lists::labelled(ui, "At (east, north)", &mut e.fields.at, "3.5, 7", 90.0)
            .on_hover_text("A point typed in metres, for a measured position");
        if ui.button("Click there").clicked() {
            match parse_point(&e.fields.at) {
                Ok(p) => e.click(p),
                Err(m) => e.message = (m, true),
            }
        }
    }
}
