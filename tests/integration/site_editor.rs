//! The site editor as an installer meets it: build a site from nothing on the map (load the
//! plan, scale it, place three beacons, draw two rooms and a wall, add a wearer, save), open
//! the file again and it is the same site; undo and redo; a zero scale and a room of two
//! corners are refused with the reason; the saved site is the serial station's.

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use pns_station::config::site_doc::SiteDoc;
use pns_station::ui::App;

/// Clicks the editor's map at the site point (east, north), m.
pub(crate) fn click_map(h: &mut Harness<'static, App>, p: (f64, f64)) {
    let t = h
        .state()
        .editor
        .as_ref()
        .and_then(|e| e.transform)
        .expect("the map was drawn");
    let pos = t.position_from_point(&egui_plot::PlotPoint::new(p.0, p.1));
    assert!(
        t.frame().contains(pos),
        "{p:?} is off the map {:?}",
        t.bounds()
    );
    h.hover_at(pos);
    h.run_steps(1);
    h.event(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed: true,
        modifiers: egui::Modifiers::NONE,
    });
    h.run_steps(1);
    h.event(egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed: false,
        modifiers: egui::Modifiers::NONE,
    });
    h.run_steps(2);
}

fn type_into(h: &mut Harness<'static, App>, label: &str, text: &str) {
    h.get_by_label(label).click();
    h.run_steps(1);
    h.get_by_label(label).type_text(text);
    h.run_steps(1);
}

pub(crate) fn press(h: &mut Harness<'static, App>, label: &str) {
    h.get_by_label(label).click();
    h.run_steps(3);
}

pub(crate) fn said(h: &Harness<'static, App>) -> (String, bool) {
    h.state().editor.as_ref().expect("editor").message.clone()
}

fn site(h: &Harness<'static, App>) -> pns_station::sim::scenario::Scenario {
    h.state()
        .editor
        .as_ref()
        .expect("editor")
        .doc
        .site()
        .clone()
}

#[test]
fn a_site_is_built_from_nothing_saved_and_opened_again_the_same() {
    let dir = crate::gui::fresh_dir("site-editor");
    let mut h = crate::gui::harness_in(&dir);
    press(&mut h, "Edit site");
    assert!(
        h.state().editor.is_some(),
        "{}",
        h.state().session().source_message
    );

    // The plan: 420 × 220 px, at first 0.05 m a pixel (21 m × 11 m on the map).
    let plan = crate::gui::root().join("assets/floorplans/care-home.png");
    type_into(&mut h, "Floor plan image", plan.to_str().expect("utf-8"));
    press(&mut h, "Load plan");
    let (m, refused) = said(&h);
    assert!(!refused && m.contains("420×220"), "{m}");

    // Scale: its bottom corners are 42 m apart. Zero is refused.
    press(&mut h, "Scale");
    click_map(&mut h, (0.0, 0.0));
    click_map(&mut h, (21.0, 0.0));
    type_into(&mut h, "Distance (m)", "0");
    press(&mut h, "Set scale");
    let (m, refused) = said(&h);
    assert!(refused && m.contains("above zero"), "{m}");
    assert!((site(&h).site.floor_plan.expect("plan").m_per_px - 0.05).abs() < 1e-12);
    // Typed after the 0: "042", 42 m.
    type_into(&mut h, "Distance (m)", "42");
    press(&mut h, "Set scale");
    let (m, refused) = said(&h);
    assert!(!refused, "{m}");
    let m_per_px = site(&h).site.floor_plan.expect("plan").m_per_px;
    // A click lands on a pixel: as near as the screen can say.
    assert!((m_per_px - 0.1).abs() < 1e-4, "{m_per_px}");

    // Three beacons.
    press(&mut h, "Place beacon");
    for p in [(6.0, 5.0), (30.0, 5.0), (20.0, 12.0)] {
        click_map(&mut h, p);
    }
    let beacons = site(&h).site.beacons;
    assert_eq!(beacons.len(), 3, "{:?}", said(&h));
    assert!((beacons[1].east_m - 30.0).abs() < 0.2 && (beacons[1].north_m - 5.0).abs() < 0.2);

    // A room of four corners; one of two is refused, and a third corner makes it.
    press(&mut h, "Draw room");
    for p in [(0.0, 0.0), (19.0, 0.0), (19.0, 11.0), (0.0, 11.0)] {
        click_map(&mut h, p);
    }
    type_into(&mut h, "Room name", "Lounge");
    press(&mut h, "Finish room");
    assert!(!said(&h).1, "{:?}", said(&h));
    click_map(&mut h, (19.0, 0.0));
    click_map(&mut h, (40.0, 0.0));
    type_into(&mut h, "Room name", "Dining room");
    press(&mut h, "Finish room");
    let (m, refused) = said(&h);
    assert!(refused && m.contains("at least three"), "{m}");
    click_map(&mut h, (40.0, 11.0));
    press(&mut h, "Finish room");
    assert!(!said(&h).1, "{:?}", said(&h));
    assert_eq!(site(&h).site.rooms.len(), 2);

    // A rule for the lounge: nobody there for an hour at night; a time that is none refused.
    press(&mut h, "Rules of Lounge (0)");
    h.get_by_label("Condition").click();
    h.run_steps(2);
    h.get_by_label("empty for").click();
    h.run_steps(2);
    type_into(&mut h, "Minutes", "60");
    type_into(&mut h, "From", "25:00");
    type_into(&mut h, "To", "07:00");
    press(&mut h, "Add rule to Lounge");
    let (m, refused) = said(&h);
    assert!(refused && m.contains("HH:MM"), "{m}");
    clear(&mut h, "From", 0);
    type_into(&mut h, "From", "22:00");
    press(&mut h, "Add rule to Lounge");
    assert!(!said(&h).1, "{:?}", said(&h));
    assert_eq!(
        site(&h).site.rooms[0].rules,
        [pns_station::algo::rooms::ZoneRule {
            when: pns_station::algo::rooms::ZoneWhen::Empty { min: 60 },
            hours: pns_station::days::Hours {
                from_min: 22 * 60,
                to_min: 7 * 60
            },
            wearers: Vec::new(),
        }]
    );

    // A wall, undone and redone.
    press(&mut h, "Draw wall");
    click_map(&mut h, (0.0, 15.0));
    click_map(&mut h, (40.0, 15.0));
    press(&mut h, "Finish wall");
    assert_eq!(site(&h).site.wall_lines.len(), 1);
    press(&mut h, "Undo");
    assert!(site(&h).site.wall_lines.is_empty());
    press(&mut h, "Redo");
    assert_eq!(site(&h).site.wall_lines.len(), 1);
    // The keys: Ctrl+Z undoes, Ctrl+Shift+Z makes it again.
    h.hover_at(egui::pos2(5.0, 5.0));
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    h.run_steps(2);
    assert!(site(&h).site.wall_lines.is_empty(), "{:?}", said(&h));
    h.key_press_modifiers(
        egui::Modifiers::COMMAND | egui::Modifiers::SHIFT,
        egui::Key::Z,
    );
    h.run_steps(2);
    assert_eq!(site(&h).site.wall_lines.len(), 1, "{:?}", said(&h));
    // Closing with changes not saved asks first.
    press(&mut h, "Close editor");
    assert!(h.state().editor.is_some());
    let (m, refused) = said(&h);
    assert!(refused && m.contains("not saved"), "{m}");

    // A wearer.
    type_into(&mut h, "New wearer", "Mrs Kim");
    type_into(&mut h, "Unit address", "0013A20040B20001");
    press(&mut h, "Add wearer");
    assert_eq!(site(&h).wearers.len(), 1, "{:?}", said(&h));

    press(&mut h, "Save site");
    let (m, refused) = said(&h);
    assert!(!refused, "{m}");
    let path = dir.join("site.ron");
    let again = SiteDoc::open(&path).expect("opens");
    assert_eq!(again.site(), &site(&h));
    // It is the serial station's site: beacons, rooms and walls for the drift correction.
    let (st, note) = pns_station::config::site_station_from(&path);
    assert!(note.is_none(), "{note:?}");
    assert_eq!(st.beacons.len(), 3);
    assert_eq!(st.rooms.len(), 2);
    assert!(st.walls.is_some());
    assert_eq!(st.wearers.len(), 1);
    press(&mut h, "Close editor");
    assert!(h.state().editor.is_none());
}

/// Presses Enter in the `nth` field with this label after typing `text` into it (a field of
/// a list commits when left).
fn enter_into(h: &mut Harness<'static, App>, label: &str, nth: usize, text: &str) {
    h.get_all_by_label(label).nth(nth).expect(label).click();
    h.run_steps(1);
    h.get_all_by_label(label)
        .nth(nth)
        .expect(label)
        .type_text(text);
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
}

/// Clears a list's field (select all, delete) before it is typed into.
fn clear(h: &mut Harness<'static, App>, label: &str, nth: usize) {
    h.get_all_by_label(label).nth(nth).expect(label).click();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.key_press(egui::Key::Backspace);
    h.run_steps(1);
}

/// The room of the real BLE recordings (`data/ble_tracks/`), built in the editor
/// from its receivers file as an installer would (names, addresses and heights typed, every
/// position typed as measured), its turned floor plan at its scale, its occupancy grid as
/// walls, its rooms as four quadrants and its radio survey: the site saved is
/// `assets/sites/ble-lab.ron`, which a recorded track of that room opens with. Set
/// `PNS_WRITE_SHIPPED_SITE=1` to write it anew.
#[test]
fn the_ble_lab_site_is_the_one_the_editor_makes() {
    let dev = pns_station::sim::recorded::load_devices(
        &crate::gui::root().join("data/ble_tracks/cnf/tetam.dev"),
    )
    .expect("devices");
    let dir = crate::gui::fresh_dir("ble-lab");
    // The survey, beside the site as it ships.
    std::fs::create_dir_all(dir.join("tetam")).expect("dir");
    std::fs::copy(
        crate::gui::root().join("assets/sites/tetam/survey.ron"),
        dir.join("tetam/survey.ron"),
    )
    .expect("survey");
    let mut h = crate::gui::harness_in(&dir);
    h.set_size(egui::vec2(1900.0, 1200.0));
    h.run_steps(2);
    press(&mut h, "Edit site");
    clear(&mut h, "Site name", 0);
    enter_into(&mut h, "Site name", 0, "ble-lab");
    type_into(&mut h, "Floor plan image", "sites/tetam/floorplan.png");
    press(&mut h, "Load plan");
    clear(&mut h, "Metres per pixel", 0);
    enter_into(&mut h, "Metres per pixel", 0, "0.029599051601892735");
    // The plan's corner at pixel (22, 9) of the original is the area's origin.
    press(&mut h, "Origin");
    type_into(&mut h, "At (east, north)", "0.2664, 0.6808");
    press(&mut h, "Click there");
    assert!(!said(&h).1, "{:?}", said(&h));
    press(&mut h, "Place beacon");
    for (k, r) in dev.receivers.iter().enumerate() {
        clear(&mut h, "At (east, north)", 0);
        type_into(
            &mut h,
            "At (east, north)",
            &format!("{}, {}", r.pos[0], r.pos[1]),
        );
        press(&mut h, "Click there");
        clear(&mut h, "Name", k);
        enter_into(&mut h, "Name", k, &r.alias);
        let address = pns_station::sim::recorded::eui64_of_mac(&r.mac).expect("mac");
        clear(&mut h, "Address", k);
        enter_into(&mut h, "Address", k, &format!("{address:016X}"));
        enter_into(&mut h, "Height (m)", k, &format!("{}", r.pos[2]));
        assert!(!said(&h).1, "{}: {:?}", r.alias, said(&h));
    }
    type_into(&mut h, "Walls from grid", "sites/tetam/walls_0.1.occ.gz");
    h.get_by_label("Grid's floor cells").click();
    h.run_steps(2);
    h.get_by_label("floor = 0").click();
    h.run_steps(2);
    press(&mut h, "Use grid");
    assert!(!said(&h).1, "{:?}", said(&h));
    // Four quadrants of the plan, split at the middle of the receivers' extent.
    let xs = dev.receivers.iter().map(|r| r.pos[0]);
    let ys = dev.receivers.iter().map(|r| r.pos[1]);
    let mid = |v: Vec<f64>| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        f64::midpoint(lo, hi)
    };
    let (mx, my) = (mid(xs.collect()), mid(ys.collect()));
    let (x0, y0, x1, y1) = (-0.3, -0.7, 21.0, 18.3);
    press(&mut h, "Draw room");
    for (name, a, b) in [
        ("South-west", (x0, y0), (mx, my)),
        ("South-east", (mx, y0), (x1, my)),
        ("North-west", (x0, my), (mx, y1)),
        ("North-east", (mx, my), (x1, y1)),
    ] {
        for corner in [(a.0, a.1), (b.0, a.1), (b.0, b.1), (a.0, b.1)] {
            clear(&mut h, "At (east, north)", 0);
            type_into(
                &mut h,
                "At (east, north)",
                &format!("{}, {}", corner.0, corner.1),
            );
            press(&mut h, "Click there");
        }
        type_into(&mut h, "Room name", name);
        press(&mut h, "Finish room");
        assert!(!said(&h).1, "{name}: {:?}", said(&h));
    }
    type_into(&mut h, "Radio survey file", "tetam/survey.ron");
    press(&mut h, "Use survey");
    assert!(!said(&h).1, "{:?}", said(&h));
    press(&mut h, "Save site");
    assert!(!said(&h).1, "{:?}", said(&h));

    let made = pns_station::sim::scenario::Scenario::load(&dir.join("site.ron")).expect("made");
    let shipped_path = crate::gui::root().join("assets/sites/ble-lab.ron");
    if std::env::var_os("PNS_WRITE_SHIPPED_SITE").is_some() {
        std::fs::copy(dir.join("site.ron"), &shipped_path).expect("write");
    }
    let shipped = pns_station::sim::scenario::Scenario::load(&shipped_path).expect("shipped");
    assert_eq!(made, shipped);
    assert_eq!(shipped.site.beacons.len(), 12);
    assert_eq!(shipped.site.rooms.len(), 4);
    // A recorded track of that room opens with it.
    let room = pns_station::cli::simulate::shipped_room(&dev).expect("the room is known");
    assert_eq!(room, shipped.site);
}

/// A radio survey taken in the editor on the built-in simulation: the residents sit still
/// at 07:00, so each one's unit is carried to a point where they sit (its true place)
/// and read there; the fit has the simulated radio's exponent and spread near, is saved
/// beside the site, and the saved site names it.
#[test]
fn a_survey_taken_in_the_editor_is_fitted_saved_and_named_by_the_site() {
    let dir = crate::gui::fresh_dir("editor-survey");
    std::fs::copy(
        crate::gui::root().join("assets/scenarios/care-home-day.ron"),
        dir.join("site.ron"),
    )
    .expect("site");
    let mut h = crate::gui::harness_in(&dir);
    press(&mut h, "Demo");
    if let pns_station::app::Feed::Demo(d) = &mut h.state_mut().session().feed {
        d.speed = 60.0;
    }
    press(&mut h, "Edit site");
    press(&mut h, "Survey");
    // Where each sits from before 07:00 until after 07:12.
    for (who, at) in [
        ("Mrs Kim", (4.0, 18.0)),
        ("Mr Choi", (36.0, 18.0)),
        ("Mrs Lee", (28.0, 18.0)),
    ] {
        // The list opens on a click (a click on an open one closes it).
        for _ in 0..3 {
            if h.query_by_label(who).is_some() {
                break;
            }
            h.get_by_label("Unit carried").click();
            h.run_steps(2);
        }
        h.get_by_label(who).click();
        h.run_steps(2);
        click_map(&mut h, at);
        let mut steps = 0;
        while h
            .state()
            .editor
            .as_ref()
            .expect("editor")
            .survey
            .at_current()
            < 20
            && steps < 2000
        {
            h.run_steps(1);
            steps += 1;
        }
        let got = h
            .state()
            .editor
            .as_ref()
            .expect("editor")
            .survey
            .at_current();
        assert!(got >= 20, "{who}: {got} readings in {steps} frames");
    }
    press(&mut h, "Stop point");
    press(&mut h, "Fit survey");
    let (m, refused) = said(&h);
    assert!(!refused, "{m}");
    let fit = h
        .state()
        .editor
        .as_ref()
        .and_then(|e| e.survey_fit.clone())
        .expect("fitted");
    // The simulated radio: exponent 1.7, spread 5.35 dB (and three points: roughly).
    assert!((0.8..=2.6).contains(&fit.exponent), "{fit:?}");
    assert!((3.0..=8.0).contains(&fit.sigma_db), "{fit:?}");
    assert_eq!(fit.beacons.len(), 5, "{fit:?}");
    press(&mut h, "Use survey fit");
    assert!(!said(&h).1, "{:?}", said(&h));
    // Nothing is written before the site is saved, and an undo takes it back.
    assert!(!dir.join("survey.ron").exists());
    press(&mut h, "Undo");
    assert_eq!(site(&h).site.survey_file, None);
    press(&mut h, "Redo");
    press(&mut h, "Save site");
    assert!(!said(&h).1, "{:?}", said(&h));
    let saved = pns_station::sim::scenario::Scenario::load(&dir.join("site.ron")).expect("site");
    assert_eq!(saved.site.survey_file.as_deref(), Some("survey.ron"));
    assert_eq!(saved.site.survey.as_ref(), Some(&fit));
    let written =
        pns_station::model::survey::RadioSurvey::load(&dir.join("survey.ron")).expect("written");
    assert_eq!(written, fit);
}

/// A beacon the station hears that the site lacks is listed with its address and RSSI, and
/// placed with them by a click.
#[test]
fn a_beacon_heard_but_not_placed_is_dropped_onto_the_map() {
    let dir = crate::gui::fresh_dir("editor-unplaced");
    let text =
        std::fs::read_to_string(crate::gui::root().join("assets/scenarios/care-home-day.ron"))
            .expect("scenario");
    let without = text
        .lines()
        .filter(|l| !l.contains("id: 105,"))
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.join("site.ron"), without).expect("site");
    let mut h = crate::gui::harness_in(&dir);
    press(&mut h, "Demo");
    if let pns_station::app::Feed::Demo(d) = &mut h.state_mut().session().feed {
        d.speed = 60.0;
    }
    press(&mut h, "Edit site");
    assert_eq!(site(&h).site.beacons.len(), 4);
    // What the demo hears is said not to be the station's own radio.
    h.get_by_label_contains("The demo is running: what is heard here comes from its own");
    let mut steps = 0;
    while h.query_by_label("Place beacon 105").is_none() && steps < 600 {
        h.run_steps(1);
        steps += 1;
    }
    // Its address, as its frames gave it, and the level it heard a wearer at.
    assert!(
        h.query_by_label_contains("Beacon 105: 0013A20040A10069, -")
            .is_some(),
        "not listed with its address and RSSI"
    );
    press(&mut h, "Place beacon 105");
    click_map(&mut h, (32.0, 19.0));
    let placed = site(&h)
        .site
        .beacons
        .into_iter()
        .find(|b| b.id == 105)
        .expect("placed");
    assert_eq!(placed.address, 0x0013_A200_40A1_0069);
    assert!((placed.east_m - 32.0).abs() < 0.2 && (placed.north_m - 19.0).abs() < 0.2);
    assert!(h.query_by_label("Place beacon 105").is_none());
}

/// Undo and redo over every kind of change, and a save that is refused leaves the file as
/// it was.
#[test]
fn undo_and_redo_walk_the_changes_and_a_bad_site_is_not_saved() {
    let dir = crate::gui::fresh_dir("site-doc");
    let path = dir.join("site.ron");
    let mut doc = SiteDoc::open(&path).expect("new");
    let empty = doc.site().clone();
    // No beacon: not saved, no file.
    let err = doc.save().expect_err("refused");
    assert!(err.contains("no beacons"), "{err}");
    assert!(!path.exists());
    let id = doc.add_beacon((1.0, 2.0), None, None).expect("placed");
    doc.rename_beacon(id, "Hall").expect("renamed");
    doc.move_beacon(id, (3.0, 4.0)).expect("moved");
    doc.set_origin_at((1.0, 1.0)).expect("origin");
    let moved = doc.site().clone();
    assert_eq!(
        (moved.site.beacons[0].east_m, moved.site.beacons[0].north_m),
        (2.0, 3.0)
    );
    assert!(
        doc.add_room(
            "Hall",
            pns_station::algo::rooms::RoomKind::Room,
            vec![(0.0, 0.0)]
        )
        .is_err()
    );
    assert!(doc.set_m_per_px(0.0).is_err());
    for _ in 0..4 {
        assert!(doc.undo());
    }
    assert_eq!(doc.site(), &empty);
    assert!(!doc.undo());
    for _ in 0..4 {
        assert!(doc.redo());
    }
    assert_eq!(doc.site(), &moved);
    doc.save().expect("saved");
    assert!(!doc.dirty());
    assert_eq!(SiteDoc::open(&path).expect("opens").site(), &moved);
    let _ = std::fs::remove_dir_all(&dir);
}
