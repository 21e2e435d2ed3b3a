//! The site editor's lists: the floor plan and its scale, the beacons (and those the station
//! hears that the site lacks), the walls, the rooms and the wearers, each editable in place.
//! A field takes effect when it is left or Enter is pressed; a refusal is said in red and the
//! field goes back to what the site holds.

use egui::RichText;

use super::editor::{Editor, Tool, parse_number};
use crate::algo::rooms::RoomKind;
use crate::model::Station;

/// A field that commits when left (or on Enter): true then.
fn field(ui: &mut egui::Ui, label: &str, text: &mut String, width: f32) -> bool {
    labelled(ui, label, text, "", width).lost_focus()
}

/// A text field after its label (which names it to assistive tools and tests), with a hint
/// shown while it is empty.
pub(super) fn labelled(
    ui: &mut egui::Ui,
    label: &str,
    text: &mut String,
    hint: &str,
    width: f32,
) -> egui::Response {
    let l = ui.label(label);
    ui.add(
        egui::TextEdit::singleline(text)
            .hint_text(hint)
            .desired_width(width),
    )
    .labelled_by(l.id)
}

/// The floor plan: its image, scale and rotation; walls from an occupancy grid.
pub fn plan_ui(ui: &mut egui::Ui, e: &mut Editor) {
    egui::CollapsingHeader::new("Floor plan")
        .default_open(true)
        .show(ui, |ui| {
            ui.horizontal_wrapped(|ui| {
                if field(ui, "Site name", &mut e.fields.name, 120.0) {
                    let n = e.fields.name.clone();
                    let r = e
                        .doc
                        .set_name(&n)
                        .map(|()| format!("The site is {:?}.", n.trim()));
                    e.said(r);
                }
                if field(ui, "Time zone", &mut e.fields.timezone, 120.0) {
                    let z = e.fields.timezone.clone();
                    let r = e.doc.set_timezone(&z).map(|()| "Time zone set.".to_owned());
                    e.said(r);
                }
            });
            ui.horizontal_wrapped(|ui| {
                labelled(
                    ui,
                    "Floor plan image",
                    &mut e.fields.plan,
                    "PNG or JPEG",
                    170.0,
                );
                if ui.button("Load plan").clicked() {
                    // Read anew (the file may have been replaced under the same name).
                    e.texture = None;
                    let image = e.fields.plan.clone();
                    let found = crate::site::find_asset(image.trim())
                        .ok_or_else(|| format!("floor plan {:?} not found", image.trim()))
                        .and_then(|p| {
                            image::image_dimensions(&p)
                                .map_err(|err| format!("{}: {err}", p.display()))
                        });
                    let r = found.and_then(|(w, h)| {
                        e.doc
                            .set_floor_plan(&image)
                            .map(|()| format!("Floor plan {w}×{h} px loaded: now set its scale."))
                    });
                    e.fit = true;
                    e.said(r);
                }
            });
            if e.doc.site().site.floor_plan.is_some() {
                ui.horizontal_wrapped(|ui| {
                    if field(ui, "Metres per pixel", &mut e.fields.m_per_px, 80.0) {
                        let r = parse_number(&e.fields.m_per_px).and_then(|m| {
                            e.doc
                                .set_m_per_px(m)
                                .map(|()| format!("Scale: {m} m a pixel."))
                        });
                        if r.is_ok() {
                            e.survey_moved();
                        }
                        e.said(r);
                    }
                });
            }
            ui.horizontal_wrapped(|ui| {
                if field(ui, "Rotation to north (°)", &mut e.fields.rotation, 60.0) {
                    let r = parse_number(&e.fields.rotation)
                        .and_then(|d| e.doc.set_rotation(d).map(|()| format!("Rotation {d}°.")));
                    e.said(r);
                }
            });
            grid_survey_ui(ui, e);
        });
}

/// The walls from an occupancy grid, and the radio survey's file.
fn grid_survey_ui(ui: &mut egui::Ui, e: &mut Editor) {
    ui.horizontal_wrapped(|ui| {
        labelled(
            ui,
            "Walls from grid",
            &mut e.fields.grid,
            ".occ or .occ.gz",
            140.0,
        );
        egui::ComboBox::from_label("Grid's floor cells")
            .selected_text(format!("floor = {}", e.fields.grid_walkable))
            .show_ui(ui, |ui| {
                ui.selectable_value(&mut e.fields.grid_walkable, 1, "floor = 1");
                ui.selectable_value(&mut e.fields.grid_walkable, 0, "floor = 0");
            });
        if ui.button("Use grid").clicked() {
            e.walls_texture = None;
            let file = e.fields.grid.clone();
            let r = e
                .doc
                .set_walls_grid(&file, e.fields.grid_walkable)
                .map(|()| "Walls taken from the grid.".to_owned());
            e.said(r);
        }
    });
    ui.horizontal_wrapped(|ui| {
        labelled(
            ui,
            "Radio survey file",
            &mut e.fields.survey,
            "survey.ron, beside the site",
            140.0,
        );
        if ui.button("Use survey").clicked() {
            let file = e.fields.survey.clone();
            let r = e
                .doc
                .set_survey_file(&file)
                .map(|()| "The site's radio is taken from that survey.".to_owned());
            e.said(r);
        }
    });
}

/// The beacons placed, and those heard that the site lacks.
pub fn beacons_ui(ui: &mut egui::Ui, e: &mut Editor, heard: Option<&Station>) {
    let placed: Vec<(u16, u64, f64, f64)> = e
        .doc
        .site()
        .site
        .beacons
        .iter()
        .map(|b| (b.id, b.address, b.east_m, b.north_m))
        .collect();
    egui::CollapsingHeader::new(format!("Beacons ({})", placed.len()))
        .id_salt("beacons")
        .default_open(true)
        .show(ui, |ui| {
            for (id, _, east, north) in &placed {
                ui.horizontal_wrapped(|ui| {
                    let selected = e.selected == Some(*id);
                    if ui.selectable_label(selected, format!("{id}")).clicked() {
                        e.selected = Some(*id);
                        e.tool = Tool::Move;
                    }
                    let name = e.fields.beacon_names.entry(*id).or_default();
                    if field(ui, "Name", name, 90.0) {
                        let n = name.clone();
                        let r = e
                            .doc
                            .rename_beacon(*id, &n)
                            .map(|()| format!("Beacon {id} is {n:?}."));
                        e.said(r);
                    }
                    let addr = e.fields.beacon_addresses.entry(*id).or_default();
                    if field(ui, "Address", addr, 130.0) {
                        let a = addr.clone();
                        let r = e
                            .doc
                            .set_beacon_address(*id, &a)
                            .map(|()| format!("Beacon {id}'s address set."));
                        e.said(r);
                    }
                    let height = e.fields.beacon_heights.entry(*id).or_default();
                    if field(ui, "Height (m)", height, 40.0) {
                        let h = height.trim().to_owned();
                        let r = if h.is_empty() {
                            e.doc.set_beacon_height(*id, None)
                        } else {
                            parse_number(&h).and_then(|v| e.doc.set_beacon_height(*id, Some(v)))
                        };
                        e.said(r.map(|()| format!("Beacon {id}'s height set.")));
                    }
                    ui.label(RichText::new(format!("{east:.1}, {north:.1}")).weak());
                    if ui.button(format!("Delete beacon {id}")).clicked() {
                        let r = e
                            .doc
                            .delete_beacon(*id)
                            .map(|()| format!("Beacon {id} deleted."));
                        e.said(r);
                    }
                });
            }
        });
    let unplaced = unplaced(e, heard);
    if unplaced.is_empty() {
        return;
    }
    egui::CollapsingHeader::new(format!("Heard, not placed ({})", unplaced.len()))
        .id_salt("unplaced")
        .default_open(true)
        .show(ui, |ui| {
            for (id, address, rssi) in unplaced {
                ui.horizontal_wrapped(|ui| {
                    let a =
                        address.map_or_else(|| "address not known".into(), |a| format!("{a:016X}"));
                    let r = rssi.map_or_else(String::new, |r| format!(", {r} dBm"));
                    ui.label(format!("Beacon {id}: {a}{r}"));
                    if ui.button(format!("Place beacon {id}")).clicked() {
                        e.use_tool(Tool::Beacon);
                        e.placing = Some((id, address));
                        e.message = (format!("Click where beacon {id} is."), false);
                    }
                });
            }
        });
}

/// The beacons the station hears that the site does not place: node id, address, the
/// strongest RSSI it heard a wearer at.
fn unplaced(e: &Editor, heard: Option<&Station>) -> Vec<(u16, Option<u64>, Option<i8>)> {
    let Some(st) = heard else {
        return Vec::new();
    };
    let site = &e.doc.site().site.beacons;
    let placed = |id: u16, a: Option<u64>| site.iter().any(|b| b.id == id || Some(b.address) == a);
    let mut out: Vec<_> = st
        .beacons
        .iter()
        .filter(|(id, b)| b.last_heard_s.is_some() && !placed(**id, b.address))
        .map(|(id, b)| (*id, b.address, b.rssi.values().map(|r| r.0).max()))
        .collect();
    out.extend(
        st.unknown
            .units
            .iter()
            .filter(|(id, u)| u.beacon && !placed(**id, u.address))
            .map(|(id, u)| (*id, u.address, u.last_rssi_dbm)),
    );
    out
}

/// The walls drawn, and the rooms and zones.
pub fn walls_rooms_ui(ui: &mut egui::Ui, e: &mut Editor) {
    let walls = e.doc.site().site.wall_lines.len();
    egui::CollapsingHeader::new(format!("Walls ({walls})"))
        .id_salt("walls")
        .show(ui, |ui| {
            if e.doc.site().site.walls.is_some() {
                ui.label("and the occupancy grid's");
            }
            for i in 0..walls {
                if ui.button(format!("Delete wall {}", i + 1)).clicked() {
                    let r = e
                        .doc
                        .delete_wall(i)
                        .map(|()| format!("Wall {} deleted.", i + 1));
                    e.said(r);
                }
            }
        });
    let rooms: Vec<(usize, RoomKind, usize)> = e
        .doc
        .site()
        .site
        .rooms
        .iter()
        .enumerate()
        .map(|(i, r)| (i, r.kind, r.rules.len()))
        .collect();
    egui::CollapsingHeader::new(format!("Rooms and zones ({})", rooms.len()))
        .id_salt("rooms")
        .default_open(true)
        .show(ui, |ui| {
            for (i, kind, rules) in rooms {
                ui.horizontal_wrapped(|ui| {
                    let name = e.fields.room_names.entry(i).or_default();
                    if field(ui, "Room", name, 110.0) {
                        let n = name.clone();
                        let r = e
                            .doc
                            .change_room(i, |r| r.name.clone_from(&n))
                            .map(|()| format!("Room {n:?}."));
                        e.said(r);
                    }
                    let mut k = kind;
                    egui::ComboBox::from_id_salt(("room kind", i))
                        .selected_text(k.label())
                        .show_ui(ui, |ui| {
                            for option in RoomKind::ALL {
                                ui.selectable_value(&mut k, option, option.label());
                            }
                        });
                    if k != kind {
                        let r = e
                            .doc
                            .change_room(i, |r| r.kind = k)
                            .map(|()| format!("Now {}.", k.label()));
                        e.said(r);
                    }
                    if rules > 0 {
                        ui.label(RichText::new(format!("{rules} rule(s)")).weak());
                    }
                    if ui.button(format!("Delete room {}", i + 1)).clicked() {
                        let r = e.doc.delete_room(i).map(|()| "Room deleted.".to_owned());
                        e.said(r);
                    }
                });
                rules_ui(ui, e, i);
            }
        });
}

/// A room's zone rules: each in words with *Delete*, and a form for a new one.
fn rules_ui(ui: &mut egui::Ui, e: &mut Editor, room: usize) {
    let Some(r) = e.doc.site().site.rooms.get(room) else {
        return;
    };
    let name = r.name.clone();
    let rules: Vec<String> = r.rules.iter().map(rule_words).collect();
    egui::CollapsingHeader::new(format!("Rules of {name} ({})", rules.len()))
        .id_salt(("rules", room))
        .show(ui, |ui| {
            for (k, words) in rules.iter().enumerate() {
                ui.horizontal_wrapped(|ui| {
                    ui.label(words);
                    if ui
                        .button(format!("Delete rule {} of {name}", k + 1))
                        .clicked()
                    {
                        let r = e
                            .doc
                            .change_room(room, |r| {
                                r.rules.remove(k);
                            })
                            .map(|()| "Rule deleted.".to_owned());
                        e.said(r);
                    }
                });
            }
            ui.horizontal_wrapped(|ui| {
                let f = &mut e.fields;
                egui::ComboBox::from_label("Condition")
                    .selected_text(WHEN[f.rule_when])
                    .show_ui(ui, |ui| {
                        for (k, w) in WHEN.iter().enumerate() {
                            ui.selectable_value(&mut f.rule_when, k, *w);
                        }
                    });
                if f.rule_when >= 2 {
                    field(ui, "Minutes", &mut f.rule_min, 40.0);
                }
                field(ui, "From", &mut f.rule_from, 50.0);
                field(ui, "To", &mut f.rule_to, 50.0);
                field(ui, "Wearers (ids)", &mut f.rule_wearers, 70.0);
                if ui.button(format!("Add rule to {name}")).clicked() {
                    let r = new_rule(&e.fields).and_then(|rule| {
                        let words = rule_words(&rule);
                        e.doc
                            .change_room(room, |r| r.rules.push(rule))
                            .map(|()| format!("{name}: {words}."))
                    });
                    e.said(r);
                }
            });
        });
}

/// The conditions a new rule may have, in the order of [`super::editor::Fields::rule_when`].
const WHEN: [&str; 5] = [
    "entered",
    "left",
    "stayed over",
    "empty for",
    "not moving for",
];

/// A rule in words: "in for over 30 min, 22:00–07:00, wearers 2, 3".
fn rule_words(r: &crate::algo::rooms::ZoneRule) -> String {
    let who = if r.wearers.is_empty() {
        String::new()
    } else {
        let ids: Vec<String> = r.wearers.iter().map(u16::to_string).collect();
        format!(", wearers {}", ids.join(", "))
    };
    format!("{}, {}{who}", r.when.label(), r.hours.label())
}

/// The rule the form holds, or why it cannot be one.
fn new_rule(f: &super::editor::Fields) -> Result<crate::algo::rooms::ZoneRule, String> {
    use crate::algo::rooms::{ZoneRule, ZoneWhen};
    let min = || {
        f.rule_min
            .trim()
            .parse::<u32>()
            .ok()
            .filter(|m| *m > 0)
            .ok_or_else(|| format!("minutes {:?}: a whole number above 0", f.rule_min.trim()))
    };
    let when = match f.rule_when {
        0 => ZoneWhen::Entered,
        1 => ZoneWhen::Left,
        2 => ZoneWhen::StayedOver { min: min()? },
        3 => ZoneWhen::Empty { min: min()? },
        _ => ZoneWhen::StillFor { min: min()? },
    };
    let hm = |t: &str| -> Result<u16, String> {
        let (h, m) = t
            .trim()
            .split_once(':')
            .ok_or_else(|| format!("{:?}: give a time as HH:MM", t.trim()))?;
        match (h.parse::<u16>(), m.parse::<u16>()) {
            (Ok(h), Ok(m)) if h < 24 && m < 60 => Ok(h * 60 + m),
            _ => Err(format!("{:?}: give a time as HH:MM", t.trim())),
        }
    };
    let hours = match (f.rule_from.trim(), f.rule_to.trim()) {
        ("", "") => crate::days::Hours::ALL_DAY,
        (a, b) => crate::days::Hours {
            from_min: hm(a)?,
            to_min: hm(b)?,
        },
    };
    let wearers = f
        .rule_wearers
        .split([',', ' '])
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<u16>()
                .map_err(|_| format!("wearer {s:?}: a node id"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let rule = ZoneRule {
        when,
        hours,
        wearers,
    };
    rule.problem().map_or(Ok(rule), Err)
}

/// The wearers: name, unit address, stride.
pub fn wearers_ui(ui: &mut egui::Ui, e: &mut Editor) {
    let wearers: Vec<(u16, u64)> = e
        .doc
        .site()
        .wearers
        .iter()
        .map(|w| (w.id, w.address))
        .collect();
    egui::CollapsingHeader::new(format!("Wearers ({})", wearers.len()))
        .id_salt("wearers")
        .default_open(true)
        .show(ui, |ui| {
            for (id, address) in wearers {
                ui.horizontal_wrapped(|ui| {
                    ui.label(format!("{id}"));
                    let name = e.fields.wearer_names.entry(id).or_default();
                    if field(ui, "Wearer", name, 100.0) {
                        let n = name.clone();
                        let r = e
                            .doc
                            .change_wearer(id, |w| n.trim().clone_into(&mut w.name))
                            .map(|()| format!("Wearer {id} is {n:?}."));
                        e.said(r);
                    }
                    let stride = e.fields.wearer_strides.entry(id).or_default();
                    if field(ui, "Stride (m)", stride, 50.0) {
                        let r = parse_number(stride).and_then(|m| {
                            e.doc
                                .change_wearer(id, |w| w.stride_m = m)
                                .map(|()| format!("Stride {m} m."))
                        });
                        e.said(r);
                    }
                    ui.label(RichText::new(format!("{address:016X}")).weak());
                    if ui.button(format!("Delete wearer {id}")).clicked() {
                        let r = e
                            .doc
                            .delete_wearer(id)
                            .map(|()| format!("Wearer {id} deleted."));
                        e.said(r);
                    }
                });
            }
            ui.horizontal_wrapped(|ui| {
                field(ui, "New wearer", &mut e.fields.wearer_name, 100.0);
                field(ui, "Unit address", &mut e.fields.wearer_address, 130.0);
                if ui.button("Add wearer").clicked() {
                    let (n, a) = (
                        e.fields.wearer_name.clone(),
                        e.fields.wearer_address.clone(),
                    );
                    let r = e
                        .doc
                        .add_wearer(&n, &a)
                        .map(|id| format!("Wearer {id} added."));
                    if r.is_ok() {
                        e.fields.wearer_name.clear();
                        e.fields.wearer_address.clear();
                    }
                    e.said(r);
                }
            });
        });
}
