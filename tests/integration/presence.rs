//! Rooms and presence as a caregiver meets them: the care-home day's rooms, each resident's
//! room shown against the room of their true position, the day report's minutes per room,
//! the wearer list saying where each one is, and rooms that cannot be used named.

use std::path::PathBuf;

use egui_kittest::kittest::Queryable as _;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `replay --summary` on the care-home day: the room shown (the corrected track, with the
/// doorway hysteresis) is the room of the true position for at least 95 % of each
/// resident's heard minutes.
#[test]
fn the_room_shown_is_the_true_room_on_the_care_home_day() {
    let _children = crate::util::children();
    let out = crate::util::station_command()
        .args(["replay", "--summary"])
        .arg(root().join("sample-logs/care-home-day.pnslog.gz"))
        .output()
        .expect("runs");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    for w in v["wearers"].as_array().expect("wearers") {
        let share = w["room_accuracy"].as_f64().expect("room_accuracy");
        let minutes = w["room_samples"].as_u64().expect("room_samples");
        assert!(minutes > 1000, "{}: {minutes} minutes", w["name"]);
        assert!(share >= 0.95, "{}: {share}", w["name"]);
    }
}

/// The day report has each resident's stays and minutes per room; Mr Park's twenty minutes
/// in the garden are there, and everyone's minutes add up to the day.
#[test]
fn the_day_report_has_minutes_per_room_and_the_stays() {
    let _children = crate::util::children();
    let out = std::env::temp_dir().join(format!("pns-presence-report-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = crate::util::station_command()
        .arg("report")
        .arg(root().join("sample-logs/care-home-day.pnslog.gz"))
        .arg("--out")
        .arg(&out)
        .output()
        .expect("run");
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let read = |f: &str| {
        std::fs::read_to_string(out.join(format!("report-2026-03-02-{f}.csv")))
            .unwrap_or_else(|e| panic!("{f}: {e}"))
            .trim_start_matches('\u{feff}')
            .to_owned()
    };
    let minutes = read("room-minutes");
    let rows: Vec<Vec<&str>> = minutes
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    for who in ["Mrs Kim", "Mr Park", "Mrs Lee", "Mr Choi"] {
        let total: f64 = rows
            .iter()
            .filter(|r| r[0] == who)
            .map(|r| r[2].parse::<f64>().expect("minutes"))
            .sum();
        assert!(
            (1400.0..=1440.5).contains(&total),
            "{who}: {total} min\n{minutes}"
        );
    }
    // Every resident's minutes in every room, held to the truth's (the truth file's true
    // positions through the same rooms, no hysteresis): within three minutes, or 2 % of a
    // long stay. Mr Park's 22 minutes in the garden, where no beacon hears him, among them.
    let truth =
        pns_station::sim::truth::Truth::beside(&root().join("sample-logs/care-home-day.pnslog.gz"))
            .expect("truth");
    let st = pns_station::sim::scenario::station_for(
        &pns_station::sim::scenario::Scenario::load(
            &root().join("assets/scenarios/care-home-day.ron"),
        )
        .expect("scenario"),
    );
    let mut true_minutes: std::collections::BTreeMap<(String, String), f64> =
        std::collections::BTreeMap::new();
    for (id, w) in &st.wearers {
        let pts: Vec<_> = truth.track.iter().filter(|p| p.wearer == *id).collect();
        // (A true point holds until the next, the last until the day's end.)
        for (k, p) in pts.iter().enumerate() {
            let until = pts.get(k + 1).map_or(86_400.0, |q| q.t_s);
            let room = pns_station::algo::rooms::room_at(&st.rooms, p.east_m, p.north_m)
                .map_or_else(|| "outside".to_owned(), |r| st.rooms[r].name.clone());
            *true_minutes
                .entry((w.config.name.clone(), room))
                .or_default() += (until - p.t_s) / 60.0;
        }
    }
    let shown = |who: &str, room: &str| -> f64 {
        rows.iter()
            .filter(|r| r[0] == who && r[1] == room)
            .map(|r| r[2].parse::<f64>().expect("minutes"))
            .sum()
    };
    assert!(
        true_minutes[&("Mr Park".to_owned(), "Garden".to_owned())] > 15.0,
        "{true_minutes:?}"
    );
    for ((who, room), want) in &true_minutes {
        let got = shown(who, room);
        assert!(
            (got - want).abs() <= 3.0_f64.max(0.02 * want),
            "{who} in {room}: {got:.1} min shown, truly {want:.1}\n{minutes}"
        );
    }
    for r in &rows {
        assert!(
            true_minutes.contains_key(&(r[0].to_owned(), r[1].to_owned()))
                || r[2].parse::<f64>().expect("minutes") <= 3.0,
            "{r:?}: a room they were never in\n{minutes}"
        );
    }
    let stays = read("rooms");
    assert!(
        stays.starts_with("who,room,kind,from,to,minutes\n"),
        "{stays}"
    );
    assert!(
        stays.contains("Mr Park,Garden,garden,2026-03-02T"),
        "{stays}"
    );
}

/// The wearer list says where each resident is and since when; a room the site file gets
/// wrong is named and the others are used.
#[test]
fn the_wearer_list_says_where_each_one_is() {
    let mut h = crate::gui::harness("rooms-list");
    crate::gui::open_log(&mut h, "care-home-day.pnslog.gz");
    h.state_mut().session().seek(1_772_409_600.0 + 2.5 * 3600.0);
    // The corrected tracks reach 02:30, and the rooms are worked out.
    crate::gui_caregiver::wait_for_corrected_tracks(&mut h);
    h.run_steps(70);
    let said = h
        .get_by_label_contains("in Room 1 since")
        .value()
        .unwrap_or_default();
    assert!(said.starts_with("in Room 1 since 00:"), "{said}");
    assert!(h.query_by_label_contains("in Room 2 since").is_some());

    let bad = pns_station::algo::rooms::Room {
        name: "Hall".into(),
        kind: pns_station::algo::rooms::RoomKind::Room,
        polygon: vec![(0.0, 0.0), (1.0, 1.0)],
        rules: Vec::new(),
    };
    let mut sc = pns_station::sim::scenario::Scenario::load(
        &root().join("assets/scenarios/care-home-day.ron"),
    )
    .expect("scenario");
    sc.site.rooms.push(bad);
    let st = pns_station::sim::scenario::station_for(&sc);
    assert_eq!(st.rooms.len(), 10, "the good rooms are kept");
    assert!(
        st.site_problems
            .iter()
            .any(|p| p.contains("\"Hall\"") && p.contains("three")),
        "{:?}",
        st.site_problems
    );
}

/// Types `name` over what the *Where is* field holds, and presses Enter.
fn ask_where_is(h: &mut egui_kittest::Harness<'static, pns_station::ui::App>, name: &str) {
    h.get_by_label("Where is").click();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Where is").type_text(name);
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(2);
}

/// "Where is": part of a name, Enter: the map centres on that wearer, who is selected, and
/// the line says which room they are in.
#[test]
fn where_is_centres_the_map_on_a_wearer() {
    let mut h = crate::gui::harness("where-is");
    crate::gui::open_log(&mut h, "care-home-day.pnslog.gz");
    h.state_mut().session().seek(1_772_409_600.0 + 3.0 * 3600.0);
    crate::gui_caregiver::wait_for_corrected_tracks(&mut h);
    h.run_steps(70);
    h.get_by_label("Where is").click();
    h.run_steps(1);
    h.get_by_label("Where is").type_text("park");
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
    assert_eq!(h.state().view.persisted.selected, Some(2));
    let said = h.state().view.find_message.clone();
    assert!(said.starts_with("Mr Park: in Room 2 since"), "{said}");
    // Mr Park is in bed in room 2, about (12, 18): the middle of the map.
    let b = h.state().view.map_bounds.expect("bounds");
    let (e, n) = (f64::midpoint(b[0], b[2]), f64::midpoint(b[1], b[3]));
    assert!((e - 12.0).abs() < 4.0 && (n - 18.0).abs() < 4.0, "{b:?}");
    // At 09:00 he sits in the lounge: the line follows him (it said Room 2 all day, once).
    h.state_mut().session().seek(1_772_409_600.0 + 9.0 * 3600.0);
    crate::gui_caregiver::wait_for_corrected_tracks(&mut h);
    h.run_steps(70);
    let later = h.state().view.find_message.clone();
    assert!(later.starts_with("Mr Park: in Lounge since"), "{later}");
    // Nobody of that name: said so.
    ask_where_is(&mut h, "Nobody");
    assert_eq!(h.state().view.find_message, "No wearer named \"Nobody\"");
    // Part of two names: neither is taken, both are said (it took Mrs Kim for "mr").
    ask_where_is(&mut h, "mr");
    assert_eq!(
        h.state().view.find_message,
        "Mr Choi, Mr Park match \"mr\": type more of the name"
    );
    assert_eq!(h.state().view.find_found, None);
}

/// The care-home day with the West rooms' beacon (104, beside Rooms 1 and 2) switched off
/// from 06:00 to 18:00: nobody spends a minute more in a room they are not in than with it
/// on (a silent beacon moves nobody into the next room); the residents whose rooms it told
/// are shown as "unknown, near" a room for part of the day instead, and the summary says how
/// long.
#[test]
fn a_beacon_switched_off_moves_nobody_into_the_next_room() {
    let _children = crate::util::children();
    let dir = std::env::temp_dir().join(format!("pns-beacon-off-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let text = std::fs::read_to_string(root().join("assets/scenarios/care-home-day.ron"))
        .expect("scenario");
    let west = "east_m: 8.0, north_m: 19.0)";
    assert!(text.contains(west), "the West rooms' beacon has moved");
    let off = text
        .replace(
            west,
            "east_m: 8.0, north_m: 19.0, off_from_s: Some(21600.0), off_until_s: Some(64800.0))",
        )
        .replace(
            "floorplans/care-home.png",
            &root()
                .join("assets/floorplans/care-home.png")
                .display()
                .to_string(),
        );
    let scenario = dir.join("care-home-beacon-off.ron");
    std::fs::write(&scenario, off).expect("write");
    let log = dir.join("off.pnslog");
    let made = crate::util::station_command()
        .args(["simulate", "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(&log)
        .output()
        .expect("simulate");
    assert!(
        made.status.success(),
        "{}",
        String::from_utf8_lossy(&made.stderr)
    );
    let summary = |log: &std::path::Path| {
        crate::util::station_json(&["replay".as_ref(), "--summary".as_ref(), log.as_os_str()])
    };
    let on = summary(&root().join("sample-logs/care-home-day.pnslog.gz"));
    let off = summary(&log);
    let by_name = |v: &serde_json::Value, name: &str, key: &str| -> u64 {
        v["wearers"]
            .as_array()
            .expect("wearers")
            .iter()
            .find(|w| w["name"] == name)
            .and_then(|w| w[key].as_u64())
            .unwrap_or_else(|| panic!("{name}: no {key} in {v}"))
    };
    for name in ["Mrs Kim", "Mr Park", "Mrs Lee", "Mr Choi"] {
        let (wrong_on, wrong_off) = (
            by_name(&on, name, "room_wrong_samples"),
            by_name(&off, name, "room_wrong_samples"),
        );
        assert!(
            wrong_off <= wrong_on,
            "{name}: {wrong_off} minutes in a room not theirs with the beacon off, {wrong_on} with it on"
        );
        assert_eq!(
            by_name(&on, name, "room_unknown_samples"),
            0,
            "{name}: all beacons on"
        );
    }
    // Rooms 1 and 2 are the beacon's: their residents' rooms were unknown for hours of the
    // twelve (asleep until about 07:00, then in and out of them); the east wing's residents
    // only for a minute or two at most, as they walk past the west rooms to the lounge.
    for name in ["Mrs Kim", "Mr Park"] {
        let unknown = by_name(&off, name, "room_unknown_samples");
        assert!(
            (60..=720).contains(&unknown),
            "{name}: {unknown} minutes unknown"
        );
    }
    for name in ["Mrs Lee", "Mr Choi"] {
        let unknown = by_name(&off, name, "room_unknown_samples");
        assert!(unknown <= 3, "{name}: {unknown} minutes unknown");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
