//! The window on logs, continued: the day report's export, recorded walks, the settings file, a
//! folder of daily logs.

use crate::gui::{
    driven, fresh_dir, harness, harness_in, label_containing, open_log, open_log_at, root,
};
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable as _;
use pns_station::app::Feed;
use pns_station::ui::{App, Persisted};
use std::path::PathBuf;

#[test]
fn a_recorded_walk_opens_with_its_receivers_its_true_path_and_its_surveyed_radio() {
    let dir = std::env::temp_dir().join(format!("pns-gui-walk-log-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let data = root().join("data/ble_tracks");
    let log = dir.join("straight_04.pnslog");
    let o = {
        let _children = crate::util::children();
        crate::util::station_command()
            .arg("simulate")
            .arg("--recorded-track")
            .arg(data.join("trk/straight_04_all_sensors.mbd.gz"))
            .arg("--devices")
            .arg(data.join("cnf/tetam.dev"))
            .arg("--out")
            .arg(&log)
            .args(["--seed", "2"])
            .output()
            .expect("simulate")
    };
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut h = harness("recorded");
    open_log_at(&mut h, &log);
    // The receivers are the site's beacons, the radio is the survey's, the truth can be drawn.
    if let Feed::None(e) = &h.state().session().feed {
        panic!("{e}");
    }
    {
        let session = h.state().session();
        let st = session.feed.station().expect("station");
        assert_eq!(
            st.beacons.values().filter(|b| b.config.is_some()).count(),
            12
        );
        assert!(st.walls.is_some());
    }
    // The site's radio is the installer's: in the Station node panel, not on the main screen.
    assert!(h.query_by_label_contains("Radio:").is_none());
    h.get_all_by_label("Station node")
        .next()
        .expect("the button")
        .click();
    h.run_steps(2);
    assert!(label_containing(&h, "Radio:").contains("surveyed"));
    h.get_all_by_label("Station node")
        .next()
        .expect("the button")
        .click();
    h.run_steps(2);
    assert!(h.state().session().feed.truth().is_some());
    h.get_by_label("True path").click();
    h.run_steps(2);
    assert!(!h.state().view.persisted.show_truth);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Whether `text` names `file` with a line and column ("…/wearers.ron:3:1: …").
fn names_line_and_column(text: &str, file: &str) -> bool {
    text.split(file).skip(1).any(|rest| {
        let mut parts = rest.split(':');
        parts.next() == Some("")
            && parts.next().is_some_and(|l| l.parse::<u32>().is_ok())
            && parts.next().is_some_and(|c| c.parse::<u32>().is_ok())
    })
}

fn set_stride(h: &mut Harness<'static, App>, stride: &str) {
    h.get_by_label("Stride (m)").focus();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Stride (m)").type_text(stride);
    h.run_steps(1);
    h.get_by_label("Apply").click();
    h.run_steps(3);
}

#[test]
fn a_broken_settings_file_is_reported_and_kept_until_a_save_moves_it_aside() {
    let dir = fresh_dir("broken-settings");
    let broken = "(\n    version: 1,\n    wearers: [\n        (id: 1, name: \"Kim\"\n";
    std::fs::write(dir.join("wearers.ron"), broken).expect("write");
    let mut h = harness_in(&dir);
    let status = label_containing(&h, "Wearer settings not loaded");
    assert!(names_line_and_column(&status, "wearers.ron"), "{status}");
    assert_eq!(
        std::fs::read_to_string(dir.join("wearers.ron")).expect("read"),
        broken,
        "the file is left as it is"
    );
    open_log(&mut h, "square-walk.pnslog");
    h.get_by_label("Test walker").click();
    h.run_steps(2);
    set_stride(&mut h, "0.800");
    let aside: Vec<PathBuf> = std::fs::read_dir(&dir)
        .expect("dir")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.to_string_lossy().contains("wearers.ron.broken-"))
        .collect();
    assert_eq!(aside.len(), 1, "moved aside once: {aside:?}");
    assert_eq!(std::fs::read_to_string(&aside[0]).expect("read"), broken);
    let saved = std::fs::read_to_string(dir.join("wearers.ron")).expect("saved");
    assert!(
        saved.contains("version: 1") && saved.contains("stride_m: 0.8"),
        "{saved}"
    );
    assert!(
        h.query_by_label_contains("Wearer settings not loaded")
            .is_none()
    );
}

#[test]
fn a_settings_file_broken_while_running_keeps_the_last_good_settings() {
    let dir = fresh_dir("settings-turn-bad");
    let mut h = harness_in(&dir);
    open_log(&mut h, "square-walk.pnslog");
    h.get_by_label("Test walker").click();
    h.run_steps(2);
    set_stride(&mut h, "0.800");
    let good = std::fs::read_to_string(dir.join("wearers.ron")).expect("saved");
    assert!(good.contains("stride_m: 0.8"), "{good}");
    // Half written by an editor: reported, the settings held stay, the file is not touched.
    std::fs::write(dir.join("wearers.ron"), &good[..good.len() / 2]).expect("write");
    h.state_mut().session().tick(1.0);
    h.state_mut().session().tick(1.0);
    h.state_mut().session().tick(1.0);
    h.run_steps(2);
    let status = label_containing(&h, "Wearer settings not loaded");
    assert!(names_line_and_column(&status, "wearers.ron"), "{status}");
    {
        let session = h.state().session();
        let held = &session.settings.wearers[&1];
        assert!((held.stride_m - 0.8).abs() < 1e-9, "{}", held.stride_m);
        let st = session.feed.station().expect("station");
        assert!((st.wearers[&1].config.stride_m - 0.8).abs() < 1e-9);
    }
    // Mended: read again.
    std::fs::write(dir.join("wearers.ron"), good.replace("0.8", "0.7")).expect("write");
    for _ in 0..3 {
        h.state_mut().session().tick(1.0);
    }
    h.run_steps(2);
    assert!(
        h.query_by_label_contains("Wearer settings not loaded")
            .is_none()
    );
    {
        let session = h.state().session();
        let st = session.feed.station().expect("station");
        assert!((st.wearers[&1].config.stride_m - 0.7).abs() < 1e-9);
    }
    // The open form shows what the file holds now (an Apply from it keeps 0.7).
    let form = h.state().view.form.clone().expect("the form is open");
    assert_eq!(form.stride_m, "0.700");
    assert!(
        form.message.contains("settings file changed"),
        "{}",
        form.message
    );
}

#[test]
fn a_broken_site_file_is_reported_at_connect_with_its_line_and_column() {
    let dir = fresh_dir("broken-site");
    std::fs::write(
        dir.join("site.ron"),
        "Scenario(\n    name: \"home\",\n    oops\n",
    )
    .expect("write");
    let (_master, slave) = serialport::TTYPort::pair().expect("pty");
    let path = serialport::SerialPort::name(&slave).expect("name");
    let mut h = harness_in(&dir);
    h.get_by_label("Serial port").click();
    h.run_steps(1);
    h.get_by_label("Serial port").type_text(&path);
    h.run_steps(1);
    h.get_by_label("Connect").click();
    h.run_steps(3);
    let status = label_containing(&h, "Site not loaded");
    assert!(names_line_and_column(&status, "site.ron"), "{status}");
    drop(slave);
}

#[test]
fn a_broken_site_file_is_reported_at_start_and_when_it_changes() {
    let dir = fresh_dir("site-at-start");
    std::fs::write(
        dir.join("site.ron"),
        "Scenario(\n    name: \"home\",\n    oops\n",
    )
    .expect("write");
    let mut h = harness_in(&dir);
    let status = label_containing(&h, "Site not loaded");
    assert!(names_line_and_column(&status, "site.ron"), "{status}");
    // Mended: the problem goes once the file is read again.
    let good =
        std::fs::read_to_string(root().join("assets/scenarios/square-walk.ron")).expect("scenario");
    std::fs::write(dir.join("site.ron"), good).expect("write");
    for _ in 0..3 {
        h.state_mut().session().tick(1.0);
    }
    h.run_steps(2);
    assert!(h.query_by_label_contains("Site not loaded").is_none());
}

#[test]
fn the_station_node_panel_names_a_mistake_and_fixes_it_once_confirmed() {
    let mut scenario = pns_station::sim::scenario::Scenario::load(
        &root().join("assets/scenarios/square-walk.ron"),
    )
    .expect("scenario");
    scenario.node.ao = 1;
    let dir = fresh_dir("node");
    let app = App::new(
        Persisted::default(),
        Feed::Demo(Box::new(pns_station::app::Demo::new(scenario, 0.0))),
        dir.join("wearers.ron"),
    );
    let mut h = driven(app);
    h.set_size(egui::vec2(1400.0, 900.0));
    h.run_steps(5);
    h.get_by_label_contains("Station node: 1 to check").click();
    h.run_steps(2);
    assert!(
        h.query_by_label("coordinator").is_some(),
        "its role in words"
    );
    assert!(h.query_by_label("0x2026").is_some(), "its PAN");
    assert!(
        h.query_by_label_contains("explicit frame (AO = 1)")
            .is_some(),
        "the mistake in a sentence"
    );
    // Nothing is sent until the user says yes.
    h.get_by_label_contains("Set AO to 0").click();
    h.run_steps(2);
    assert!(h.query_by_label_contains("send AO0 and WR").is_some());
    {
        let Feed::Demo(d) = &h.state().session().feed else {
            panic!("a demo")
        };
        assert_eq!(d.station.node.number(*b"AO"), Some(1), "not sent yet");
    }
    h.get_by_label("Yes, send").click();
    let until = std::time::Instant::now() + std::time::Duration::from_secs(5);
    while h.query_by_label("Nothing to fix.").is_none() && std::time::Instant::now() < until {
        h.run_steps(1);
    }
    assert!(
        h.query_by_label("Nothing to fix.").is_some(),
        "the node asked again"
    );
    let Feed::Demo(d) = &h.state().session().feed else {
        panic!("a demo")
    };
    assert_eq!(d.station.node.number(*b"AO"), Some(0));
}

/// A folder of daily logs opens as one replay, a day at a time: the bar says which day of
/// how many, and steps a day on and back.
#[test]
fn a_folder_of_daily_logs_replays_a_day_at_a_time() {
    let dir = fresh_dir("days");
    let one = std::fs::read(root().join("sample-logs/square-walk.pnslog")).expect("log");
    let (header, start) = pns_station::record::parse_header(&one).expect("header");
    for d in 0..3i64 {
        let mut h = header.clone();
        h.start_unix_us += d * 86_400_000_000;
        let mut log = h.to_bytes();
        for r in pns_station::record::Records::new(&one, start) {
            pns_station::record::write_record(&mut log, r.t_us, r.bytes);
        }
        std::fs::write(dir.join(format!("pns-2026030{}.pnslog", d + 2)), log).expect("write");
    }
    let mut h = harness("days-gui");
    open_log_at(&mut h, &dir);
    if let Feed::None(e) = &h.state().session().feed {
        panic!("{e}");
    }
    assert!(label_containing(&h, "(day 1 of 3)").contains("2026-03-02"));
    h.get_by_label("Next day").click();
    h.run_steps(3);
    assert!(label_containing(&h, "(day 2 of 3)").contains("2026-03-03"));
    h.get_by_label("Next day").click();
    h.run_steps(3);
    assert!(label_containing(&h, "(day 3 of 3)").contains("2026-03-04"));
    if let Feed::Log(l) = &mut h.state_mut().session().feed {
        l.seek(f64::INFINITY);
    }
    h.run_steps(2);
    {
        let session = h.state().session();
        let st = session.feed.station().expect("station");
        assert_eq!(st.wearers[&1].total_steps(), 112, "the day's own steps");
    }
    h.get_by_label("Previous day").click();
    h.run_steps(3);
    assert!(label_containing(&h, "(day 2 of 3)").contains("2026-03-03"));
}

/// The replay's time is typed: "HH:MM[:SS]" and Enter goes there on the day shown; a time
/// that is not one says how to type it, and the replay stays where it was.
#[test]
fn a_typed_time_goes_there_on_the_day_shown() {
    let mut h = harness("goto");
    open_log(&mut h, "square-walk.pnslog");
    let (t0, zone) = {
        let s = h.state().session();
        let Feed::Log(l) = &s.feed else {
            panic!("no replay");
        };
        (l.replay.span_s().0, l.replay.station().zone().clone())
    };
    let at = |h: &Harness<'static, App>| match &h.state().session().feed {
        Feed::Log(l) => l.playback.t_s,
        _ => f64::NAN,
    };
    let target = (t0 + 90.0).floor();
    let typed = zone.hms(target);
    h.get_by_label("Go to").click();
    h.run_steps(1);
    h.get_by_label("Go to").type_text(&typed);
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
    assert!(
        (at(&h) - target).abs() < 1.0,
        "{typed}: at {}",
        zone.hms(at(&h))
    );
    // Not a time: said, and the replay stays.
    h.get_by_label("Go to").click();
    h.run_steps(1);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::A);
    h.get_by_label("Go to").type_text("25:99");
    h.run_steps(1);
    h.key_press(egui::Key::Enter);
    h.run_steps(3);
    assert!(h.query_by_label_contains("HH:MM").is_some());
    assert!((at(&h) - target).abs() < 1.0);
}

/// Help is in the program: F1 (or *Help*) opens it, for the caregiver (each alert, what to
/// do) and for the installer (the station node, dialout, the site editor, the broker).
#[test]
fn help_opens_with_f1_and_speaks_to_caregivers_and_installers() {
    let mut h = harness("help");
    assert!(h.query_by_label("What each alert means").is_none());
    // The button opens it, F1 closes it, F1 opens it again.
    h.get_by_label("Help").click();
    h.run_steps(4);
    assert!(h.query_by_label("What each alert means").is_some());
    h.key_press(egui::Key::F1);
    h.run_steps(4);
    assert!(h.query_by_label("What each alert means").is_none());
    h.key_press(egui::Key::F1);
    h.run_steps(4);
    assert!(h.query_by_label("What each alert means").is_some());
    assert_eq!(
        h.query_all_by_label_contains("NOBODY IS WATCHED").count(),
        2
    );
    assert!(h.query_by_label_contains("Counts per minute").is_some());
    h.get_by_label("For installers").click();
    h.run_steps(3);
    assert!(h.query_by_label_contains("dialout").is_some());
    h.key_press(egui::Key::F1);
    h.run_steps(4);
    assert!(
        h.query_by_label_contains("dialout").is_none(),
        "closed again"
    );
}

/// A desktop without notify-send is told so once, in the status line (the badge still
/// flashes).
#[test]
fn a_missing_notifier_is_said_once_in_the_status_line() {
    let mut h = harness("notifier");
    {
        let mut core = h.state().core.lock();
        core.notify = true;
        core.notifier = "pns-station-no-such-notifier".into();
        core.notify_alerts(&["Mrs Kim: inactive".into(), "Mr Park: silent".into()]);
    }
    h.run_steps(2);
    let said = h
        .get_all_by_label_contains("No desktop notifications")
        .count();
    assert_eq!(said, 1);
    assert!(
        h.state()
            .session()
            .desktop_note
            .as_deref()
            .is_some_and(|n| n.contains("libnotify-bin"))
    );
}

/// A second start reopens the last log where its replay was left.
#[test]
fn a_second_start_reopens_the_last_log_where_it_was_left() {
    let mut h = harness("reopen");
    open_log(&mut h, "square-walk.pnslog");
    let t0 = match &h.state().session().feed {
        Feed::Log(l) => l.replay.span_s().0,
        _ => panic!("no replay"),
    };
    if let Feed::Log(l) = &mut h.state_mut().session().feed {
        l.seek(t0 + 100.0);
    }
    h.run_steps(2);
    // What eframe saves at the window's close.
    h.state_mut().remember_playhead();
    let mut persisted = h.state().view.persisted.clone();
    assert!(
        persisted
            .log_at_s
            .is_some_and(|t| (t - (t0 + 100.0)).abs() < 1e-6)
    );
    let feed = pns_station::ui::first_source(&pns_station::ui::Start::default(), &mut persisted)
        .expect("the last log");
    let Feed::Log(l) = feed else {
        panic!("not the last log");
    };
    assert!(
        (l.playback.t_s - (t0 + 100.0)).abs() < 1e-6,
        "{}",
        l.playback.t_s - t0
    );
}
