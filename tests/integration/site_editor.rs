//! The site editor as an installer meets it: build a site from nothing on the map (load the
//! plan, scale it, place three beacons, draw two rooms and a wall, add a wearer, save), open
//! the file again and it is the same site; undo and redo; a zero scale and a room of two
//! corners are refused with the reason; the saved site is the serial station's.

use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use pns_station::config::site_doc::SiteDoc;
use pns_station::ui::App;

/// Clicks the editor's map at the site point (east, north), m.
fn click_map(h: &mut Harness<'static, App>, p: (f64, f64)) {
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

fn press(h: &mut Harness<'static, App>, label: &str) {
    h.get_by_label(label).click();
    h.run_steps(3);
}

fn said(h: &Harness<'static, App>) -> (String, bool) {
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
        h.state().session.source_message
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
