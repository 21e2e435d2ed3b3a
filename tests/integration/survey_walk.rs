//! The site editor's survey walk (issue 30): a unit carried along a path, each turn clicked as
//! it is reached; the readings between two clicks are placed between them, and the floor the
//! walk passed is no longer said to be unsurveyed.

use crate::site_editor::{click_map, press, said};

fn words(h: &egui_kittest::Harness<'static, pns_station::ui::App>) -> String {
    use egui_kittest::kittest::Queryable as _;
    h.get_by_label_contains("Not surveyed: ")
        .value()
        .unwrap_or_default()
}

fn share(words: &str) -> f64 {
    words
        .trim_start_matches("Not surveyed: ")
        .split(" %")
        .next()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{words}"))
}

#[test]
fn a_survey_walk_places_its_readings_on_the_path_and_covers_the_floor_it_passed() {
    use egui_kittest::kittest::Queryable as _;
    let dir = crate::gui::fresh_dir("survey-walk");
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
    let said_before = words(&h);
    let before = share(&said_before);
    assert!(before > 99.0, "nothing surveyed yet: {said_before}");
    assert!(said_before.contains("Room 1 (all of it)"), "{said_before}");
    for _ in 0..3 {
        if h.query_by_label("Mrs Kim").is_some() {
            break;
        }
        h.get_by_label("Unit carried").click();
        h.run_steps(2);
    }
    h.get_by_label("Mrs Kim").click();
    h.run_steps(2);
    press(&mut h, "Walk a path");
    // Along the west rooms' corridor side, from one end to the other.
    click_map(&mut h, (2.0, 16.0));
    let waiting = |h: &egui_kittest::Harness<'static, pns_station::ui::App>| {
        let e = h.state().editor.as_ref().expect("editor");
        e.survey.walk.as_ref().map_or(0, |w| w.waiting.len())
    };
    let mut frames = 0;
    while waiting(&h) < 20 && frames < 3000 {
        h.run_steps(1);
        frames += 1;
    }
    assert!(
        waiting(&h) >= 20,
        "{} readings in {frames} frames",
        waiting(&h)
    );
    click_map(&mut h, (14.0, 16.0));
    let (m, refused) = said(&h);
    assert!(!refused && m.starts_with("Waypoint 2"), "{m}");
    let e = h.state().editor.as_ref().expect("editor");
    let placed: Vec<(f64, f64)> = e.survey.taken.iter().map(|t| t.at).collect();
    assert!(placed.len() >= 20, "{m}");
    // On the segment clicked, spread along it by time.
    assert!(
        placed
            .iter()
            .all(|p| (1.9..=14.1).contains(&p.0) && (p.1 - 16.0).abs() < 0.1),
        "{placed:?}"
    );
    let xs: Vec<f64> = placed.iter().map(|p| p.0).collect();
    assert!(xs.windows(2).all(|w| w[0] <= w[1] + 1e-9), "{xs:?}");
    assert!(xs[xs.len() - 1] - xs[0] > 6.0, "{xs:?}");
    press(&mut h, "End walk");
    h.run_steps(3);
    // The rooms the walk went through are surveyed in part now, the others not at all.
    let said_after = words(&h);
    assert!(share(&said_after) < before, "{said_after}");
    assert!(!said_after.contains("Room 1 (all of it)"), "{said_after}");
    assert!(
        said_after.contains("Dining room (all of it)"),
        "{said_after}"
    );
}
