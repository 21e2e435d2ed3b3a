//! The map's header: the track span, follow, true path, dead reckoning, *Fit site*, *Where
//! is*, and what of the site could not be used; and the site's radio in a line, for the
//! Station node panel.

use egui::{Color32, RichText};

use super::{Session, View};

/// The map's header: track span, follow, dead reckoning, fit.
pub(super) fn map_header(ui: &mut egui::Ui, session: &Session, view: &mut View) {
    // Wrapped: a narrow window puts the toggles on a second line instead of cutting them off.
    ui.horizontal_wrapped(|ui| {
        ui.strong("Site map");
        let l = ui.label("Track");
        egui::ComboBox::from_id_salt("track-span")
            .selected_text(if view.persisted.track_minutes == 0 {
                "whole day".to_owned()
            } else {
                format!("last {} min", view.persisted.track_minutes)
            })
            .show_ui(ui, |ui| {
                for m in [10, 30, 60, 180, 0] {
                    let text = if m == 0 {
                        "whole day".to_owned()
                    } else {
                        format!("last {m} min")
                    };
                    ui.selectable_value(&mut view.persisted.track_minutes, m, text);
                }
            })
            .response
            .labelled_by(l.id);
        ui.checkbox(&mut view.persisted.follow, "Follow selected");
        if session.feed.truth().is_some() {
            ui.checkbox(&mut view.persisted.show_truth, "True path")
                .on_hover_text(
                    "Thin grey: where the wearer truly was (the truth file beside this log), to \
                 judge the corrected track by.",
                );
        }
        ui.checkbox(&mut view.persisted.show_raw, "Dead reckoning")
            .on_hover_text(
                "Solid: the position corrected by the beacons. Dashed: plain dead reckoning \
                 from steps and headings. Rings: where a beacon pass pulled the estimate back.",
            );
        if ui.button("Fit site").clicked() {
            view.fit_map = true;
        }
        where_is_ui(ui, session, view);
    });
    // The site's radio model is the installer's (Station node panel); what of the site
    // could not be used stays here, for whoever reads the map.
    if let Some(st) = session.feed.station() {
        for problem in &st.site_problems {
            let text = RichText::new(problem).small().color(Color32::LIGHT_RED);
            ui.add(egui::Label::new(text).wrap());
        }
    }
}

/// "Where is …": a name (or part of it) typed, Enter: the map centres on that wearer, who
/// is selected, and the line says where they are, as the time shown goes on (a line written
/// once would keep an old room while the resident moved on).
fn where_is_ui(ui: &mut egui::Ui, session: &Session, view: &mut View) {
    let l = ui.label("Where is");
    let r = ui
        .add(
            egui::TextEdit::singleline(&mut view.find_field)
                .hint_text("a name")
                .desired_width(110.0),
        )
        .labelled_by(l.id);
    let asked = r.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
    if asked && !view.find_field.trim().is_empty() {
        let typed = view.find_field.trim();
        let found = session.feed.station().map_or(Err(Vec::new()), |st| {
            named(
                st.wearers
                    .iter()
                    .map(|(id, w)| (*id, w.config.name.as_str())),
                typed,
            )
        });
        view.find_found = found.as_ref().ok().copied();
        match found {
            Ok(id) => {
                view.center_on = Some(id);
                view.persisted.selected = Some(id);
            }
            Err(several) if several.len() > 1 => {
                view.find_message = format!(
                    "{} match {typed:?}: type more of the name",
                    several.join(", ")
                );
            }
            Err(_) => view.find_message = format!("No wearer named {typed:?}"),
        }
    }
    if let Some(id) = view.find_found {
        view.find_message = where_words(session, id);
    }
    if !view.find_message.is_empty() {
        ui.label(&view.find_message);
    }
}

/// The one wearer of `wearers` (id, name) that `typed` names, whatever its case: the name
/// itself; else the only name holding it; else, of those, the only one holding it as whole
/// words ("mr park" is Mr Park, not Mrs Kim). Not one: the names it could be, in order
/// (none, or several).
pub(crate) fn named<'a>(
    wearers: impl Iterator<Item = (u16, &'a str)>,
    typed: &str,
) -> Result<u16, Vec<String>> {
    let typed = typed.trim().to_lowercase();
    let words = |s: &str| s.split_whitespace().map(str::to_owned).collect::<Vec<_>>();
    let want = words(&typed);
    let mut holding: Vec<(u16, &str)> = wearers
        .filter(|(_, n)| n.to_lowercase().contains(&typed))
        .collect();
    holding.sort_by_key(|(_, n)| n.to_lowercase());
    if let Some((id, _)) = holding.iter().find(|(_, n)| n.to_lowercase() == typed) {
        return Ok(*id);
    }
    let whole: Vec<&(u16, &str)> = holding
        .iter()
        .filter(|(_, n)| {
            let have = words(&n.to_lowercase());
            !want.is_empty() && have.windows(want.len()).any(|w| w == want.as_slice())
        })
        .collect();
    // Those held as whole words when any are, else all that hold it.
    let could: Vec<&(u16, &str)> = if whole.is_empty() {
        holding.iter().collect()
    } else {
        whole
    };
    match could.as_slice() {
        [(id, _)] => Ok(*id),
        _ => Err(could.iter().map(|(_, n)| (*n).to_owned()).collect()),
    }
}

/// Where wearer `id` is at the time shown, in a line: their name and room.
fn where_words(session: &Session, id: u16) -> String {
    let Some(st) = session.feed.station() else {
        return String::new();
    };
    let Some(w) = st.wearers.get(&id) else {
        return String::new();
    };
    let room = session
        .presence(id)
        .and_then(|p| p.current())
        .map(|v| format!(": {}", super::panels::room_words(st, v, st.zone())))
        .unwrap_or_default();
    format!("{}{room}", w.config.name)
}

/// The survey's map of the floor, for the site line: a clause for the line and a sentence for
/// its tooltip.
fn map_status(
    st: &crate::model::Station,
    s: &crate::model::survey::RadioSurvey,
) -> (String, String) {
    match &s.map {
        Some(m) => (
            format!("; {} beacons mapped over the floor", st.beacon_maps.len()),
            format!(
                " Where each beacon reads beyond the model is mapped over the floor in {} m \
                 cells, smoothed over {} m; on each survey walk left out of it, it brings the \
                 readings' spread from {:.2} to {:.2} dB (it knows the floor the survey walked, \
                 not the rest).",
                m.cell_m, m.scale_m, m.held_out_rms_db[0], m.held_out_rms_db[1]
            ),
        ),
        None => (
            String::new(),
            " No map of the floor: the survey's walks do not pin one (it needs three walks of \
             100 readings, and a map that predicts a walk left out better than none)."
                .to_owned(),
        ),
    }
}

/// The site's radio as the drift correction models it, in a line: where it comes from and
/// what it rests on, or that it is not yet known (and the typical values in use meanwhile).
#[must_use]
pub fn radio_status(st: &crate::model::Station) -> (String, String) {
    let r = &st.radio;
    let model = format!(
        "P0 {:.1} dBm, exponent {:.2}, spread {:.1} dB",
        r.p0_dbm, r.exponent, r.sigma_db
    );
    if !st.fusion_on() {
        return (
            "Radio: no placed beacons, no correction".to_owned(),
            "The site has no beacons with positions: the map shows plain dead reckoning.".into(),
        );
    }
    if let Some(s) = &st.survey {
        let n = st
            .beacons
            .values()
            .filter_map(|b| b.config.as_ref())
            .filter(|c| {
                s.offset_of(&crate::sim::recorded::mac_of_address(c.address))
                    .is_some()
            })
            .count();
        let (mapped, map_note) = map_status(st, s);
        return (
            format!(
                "Radio: surveyed — {model}; {n} of {} beacons' own offsets{mapped}; {} readings",
                st.beacon_radio.len(),
                s.readings
            ),
            format!(
                "From the site survey ({}). Readings of one beacon count as independent \
                 every {:.1} s. Offsets are refined while wearers walk.{map_note}",
                if s.sources.is_empty() {
                    "radio-fit".to_owned()
                } else {
                    s.sources.join(", ")
                },
                s.correlation_s
            ),
        );
    }
    let fitted = st.start_offsets.len();
    if fitted > 0 {
        (
            format!(
                "Radio: fitted at the wearers' starts — {model}; {fitted} of {} beacons' \
                 offsets; {} readings",
                st.beacon_radio.len().max(fitted),
                st.radio_fit.samples()
            ),
            "Fitted from what the beacons heard while each wearer was still at their \
             configured start (a known place). Beacons without an offset use the site's P0."
                .into(),
        )
    } else {
        (
            format!(
                "Radio: not yet fitted — typical indoor values ({model}); {} readings so far",
                st.radio_fit.samples()
            ),
            "The site's radio is fitted once at least three beacons have heard wearers at \
             their configured starts at different distances, nearly every message. Until then \
             the correction uses values measured on real 2.4 GHz recordings, and a survey \
             (pns-station radio-fit) would pin each beacon's own offset."
                .into(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::named;

    #[test]
    fn where_is_names_one_wearer_or_says_who_it_could_be() {
        let people = [
            (1, "Mrs Kim"),
            (2, "Mr Park"),
            (3, "Mrs Lee"),
            (4, "Mr Choi"),
        ];
        let find = |typed: &str| named(people.iter().copied(), typed);
        assert_eq!(find("park"), Ok(2));
        assert_eq!(find("  KIM "), Ok(1));
        assert_eq!(find("mr park"), Ok(2));
        assert_eq!(find("mr"), Err(vec!["Mr Choi".into(), "Mr Park".into()]));
        assert_eq!(find("mrs"), Err(vec!["Mrs Kim".into(), "Mrs Lee".into()]));
        assert_eq!(find("nobody"), Err(vec![]));
        // A name held whole in another is still found.
        let ann = [(1, "Ann"), (2, "Joanne")];
        assert_eq!(named(ann.iter().copied(), "ann"), Ok(1));
        assert_eq!(named(ann.iter().copied(), "jo"), Ok(2));
    }
}
