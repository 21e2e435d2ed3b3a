//! Real radio through the station: a recorded walk (`data/ble_tracks/`, real RSSI
//! from twelve receivers, centimetre truth) becomes a station log whose relays are the
//! recording reading for reading; its truth is the recorded positions; the drift correction
//! beats plain dead reckoning on it; the site's radio is fitted from recordings with truth;
//! and bad recordings are refused with the file, line and problem, writing nothing.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use pns_station::protocol::pns::Packet;
use pns_station::protocol::{Decoder, Event};
use pns_station::record::{Records, parse_header};
use pns_station::sim::recorded;
use serde_json::Value;

fn data() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/ble_tracks")
}

fn devices() -> PathBuf {
    data().join("cnf/tetam.dev")
}

fn track(name: &str) -> PathBuf {
    data().join(format!("trk/{name}_all_sensors.mbd.gz"))
}

fn tmp(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pns-recorded-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    dir
}

fn run(args: &[&std::ffi::OsStr]) -> std::process::Output {
    let _children = crate::util::children();
    crate::util::station_command()
        .args(args)
        .output()
        .expect("run")
}

/// `simulate --recorded-track TRACK --devices (the room's) --out OUT` and `extra` arguments.
fn simulate_walk(track: &Path, out: &Path, extra: &[&std::ffi::OsStr]) -> std::process::Output {
    let dev = devices();
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "simulate".as_ref(),
        "--recorded-track".as_ref(),
        track.as_os_str(),
        "--devices".as_ref(),
        dev.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ];
    args.extend_from_slice(extra);
    run(&args)
}

fn simulate(track: &Path, out: &Path, seed: u64, stride_error: f64, bias_deg: f64) {
    let o = simulate_walk(
        track,
        out,
        &[
            format!("--seed={seed}").as_ref(),
            format!("--stride-error={stride_error}").as_ref(),
            format!("--heading-bias-deg={bias_deg}").as_ref(),
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn summary(log: &Path) -> Value {
    let o = run(&["replay".as_ref(), log.as_os_str(), "--summary".as_ref()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("json")
}

#[test]
fn a_recorded_track_becomes_a_log_whose_relays_are_the_recording() {
    let dir = tmp("relays");
    let log = dir.join("s4.pnslog");
    simulate(&track("straight_04"), &log, 1, -0.08, 6.0);
    let dev = recorded::load_devices(&devices()).expect("devices");
    let (readings, notes) = recorded::load_track(&track("straight_04"), &dev).expect("track");
    assert!(notes.is_empty(), "{notes:?}");

    // Every reading is one relay, by its receiver, at its RSSI, at its time.
    let bytes = std::fs::read(&log).expect("log");
    let (header, start) = parse_header(&bytes).expect("header");
    let mut dec = Decoder::new(header.mode);
    let mut got: Vec<(u16, i8, i64)> = Vec::new();
    for r in Records::new(&bytes, start) {
        dec.push(r.bytes);
        while let Some(ev) = dec.next_event() {
            if let Event::Received(rx) = ev
                && let Packet::Relay(rel) = rx.packet
            {
                assert_eq!(rel.inner.header.node, recorded::WEARER_ID);
                let t_ms = (header.start_unix_us + r.t_us as i64) / 1000;
                got.push((rel.header.node, rel.rssi_dbm, t_ms));
            }
        }
    }
    let mut want: Vec<(u16, i8, i64)> = readings
        .iter()
        .map(|r| {
            (
                recorded::FIRST_BEACON_ID + r.receiver as u16,
                r.rssi_dbm,
                (r.t_unix_s * 1000.0).round() as i64,
            )
        })
        .collect();
    assert_eq!(got.len(), readings.len());
    let key = |v: &mut Vec<(u16, i8, i64)>| v.sort_unstable_by_key(|x| (x.0, x.2, x.1));
    key(&mut got);
    key(&mut want);
    for (g, w) in got.iter().zip(&want) {
        assert_eq!((g.0, g.1), (w.0, w.1));
        assert!((g.2 - w.2).abs() <= 1, "{g:?} vs {w:?}");
    }

    // The truth is the recorded positions.
    let truth = pns_station::sim::truth::Truth::beside(&log).expect("truth");
    let t0 = truth.start_unix_s as f64;
    let points: Vec<_> = truth.track.iter().skip(1).collect();
    assert_eq!(points.len(), readings.len());
    for (p, r) in points.iter().zip(&readings) {
        assert!((t0 + p.t_s - r.t_unix_s).abs() < 1e-3);
        assert!((p.east_m - r.truth[0]).abs() < 1e-9 && (p.north_m - r.truth[1]).abs() < 1e-9);
    }
    // The unit took a step each true stride along the recorded path (its jitter under 5 cm
    // left out), and counted each.
    let mut path = 0.0;
    let mut last = (readings[0].truth[0], readings[0].truth[1]);
    for r in &readings {
        let d = (r.truth[0] - last.0).hypot(r.truth[1] - last.1);
        if d >= 0.05 {
            path += d;
            last = (r.truth[0], r.truth[1]);
        }
    }
    let strides = (path / pns_station::algo::stride::DEFAULT_STRIDE_M).floor() as usize;
    assert_eq!(truth.step_times.len(), strides, "{path} m walked");
    assert_eq!(
        truth.final_step_total[0].1 as usize, strides,
        "steps counted"
    );

    // The site beside it: the receivers as beacons by alias, the room's survey and walls.
    let site = pns_station::sim::scenario::Scenario::load(&pns_station::app::site_path(&log))
        .expect("site");
    assert_eq!(site.site.beacons.len(), 12);
    assert!(site.site.beacons.iter().any(|b| b.name == "sensor41"));
    assert!(site.site.survey.is_some() && site.site.walls.is_some());
    let s = summary(&log);
    assert_eq!(s["radio"]["surveyed"], true, "{s}");
    let w = &s["wearers"][0];
    // Sampled every second.
    let samples = w["error_samples"].as_u64().expect("samples");
    assert!(samples >= 24, "{samples}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Each walk twice: with the room's shipped survey (fitted on all seven walks, the scored
/// one among them), and with a survey `radio-fit` makes of the other six walks only, as a
/// site's survey would be: one that never saw the walk it is scored on.
#[test]
fn on_real_radio_the_correction_beats_dead_reckoning() {
    let dir = tmp("beats");
    let all: Vec<PathBuf> = std::fs::read_dir(data().join("trk"))
        .expect("tracks")
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.to_string_lossy().ends_with(".mbd.gz"))
        .collect();
    assert_eq!(all.len(), 7, "{all:?}");
    for (name, seed, se, hb) in [
        ("straight_01", 3, 0.08, -6.0),
        ("rectangular_with_rotation", 5, 0.08, -6.0),
    ] {
        let scored = track(name);
        let survey = dir.join(format!("{name}-other-six.ron"));
        let mut args: Vec<&std::ffi::OsStr> = vec!["radio-fit".as_ref()];
        args.extend(all.iter().filter(|t| **t != scored).map(|t| t.as_os_str()));
        let dev = devices();
        args.extend(["--devices".as_ref(), dev.as_os_str()]);
        args.extend(["--out".as_ref(), survey.as_os_str()]);
        assert_eq!(args.len(), 1 + 6 + 4);
        let o = run(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        for (which, bound, extra) in [
            ("the room's survey", 1.0, None),
            ("a survey of the other six", 1.2, Some(&survey)),
        ] {
            let log = dir.join(format!("{name}-{}.pnslog", extra.is_some()));
            let seed = format!("--seed={seed}");
            let stride = format!("--stride-error={se}");
            let bias = format!("--heading-bias-deg={hb}");
            let mut flags: Vec<&std::ffi::OsStr> =
                vec![seed.as_ref(), stride.as_ref(), bias.as_ref()];
            if let Some(file) = extra {
                flags.extend(["--radio-calibration".as_ref(), file.as_os_str()]);
            }
            let o = simulate_walk(&scored, &log, &flags);
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
            let s = summary(&log);
            let w = &s["wearers"][0];
            let f = |k: &str| w[k].as_f64().unwrap_or_else(|| panic!("{k} in {w}"));
            assert!(
                f("error_p75_m") < f("raw_error_p75_m") && f("error_p75_m") < bound,
                "{name} with {which}: corrected p75 {} (bound {bound}) vs dead reckoning {}",
                f("error_p75_m"),
                f("raw_error_p75_m")
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn radio_fit_finds_each_receivers_offset_from_a_walk_with_truth() {
    // A synthetic walk past three receivers with known offsets, in the recordings' format.
    let dir = tmp("fit");
    let dev = dir.join("room.dev");
    std::fs::write(
        &dev,
        "Dongles:{\"aa0000000001\": [[0.0, 0.0, 1.0], 1, \"a\"], \"aa0000000002\": [[10.0, 0.0, 1.0], 2, \"b\"], \"aa0000000003\": [[5.0, 8.0, 1.0], 3, \"c\"]}\nBeacons:{\"bb0000000001\": [[], 1, \"tag\"]}\n",
    )
    .expect("dev");
    let mut rng = pns_station::rng::Rng::new(11);
    let mut text = String::new();
    let offsets = [-4.0, 1.0, 3.0];
    let macs = ["aa0000000001", "aa0000000002", "aa0000000003"];
    let pos = [(0.0, 0.0), (10.0, 0.0), (5.0, 8.0)];
    for k in 0..3000 {
        let time = 1000.0 + f64::from(k) * 0.1;
        let east = 1.0 + 8.0 * (f64::from(k) / 3000.0);
        let north = 1.0 + 5.0 * ((f64::from(k) / 300.0).sin() + 1.0) / 2.0;
        let rx = k as usize % 3;
        let dist = ((east - pos[rx].0).powi(2) + (north - pos[rx].1).powi(2))
            .sqrt()
            .max(0.5);
        let rssi = (-60.0 + offsets[rx] - 17.0 * dist.log10() + 3.0 * rng.normal()).round();
        let _ = writeln!(
            text,
            "{time},{},bb0000000001,{rssi},{east},{north},1.0",
            macs[rx]
        );
    }
    let trk = dir.join("walk.mbd");
    std::fs::write(&trk, text).expect("track");
    let out = dir.join("survey.ron");
    let o = run(&[
        "radio-fit".as_ref(),
        trk.as_os_str(),
        "--devices".as_ref(),
        dev.as_os_str(),
        "--out".as_ref(),
        out.as_os_str(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = pns_station::model::survey::RadioSurvey::load(&out).expect("survey");
    assert!((s.exponent - 1.7).abs() < 0.15, "{s:?}");
    assert!((s.sigma_db - 3.0).abs() < 0.4, "{s:?}");
    assert!((s.p0_dbm - -60.0).abs() < 1.0, "{s:?}");
    for (m, o) in macs.iter().zip(offsets) {
        let got = s.offset_of(m).expect("offset");
        assert!((got - o).abs() < 0.5, "{m}: {got} vs {o}");
    }
    // Independent readings: no correlation beyond the gap between readings.
    assert!(s.correlation_s < 0.8, "{s:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_recordings_are_named_by_file_line_and_problem_and_nothing_is_written() {
    let dir = tmp("bad");
    let good_dev = std::fs::read_to_string(devices()).expect("dev");
    let line = "1581249732.9415135,000000000101,e78f135624ce,-81,17.885,8.433,1.848";
    let cases: [(&str, String, String, &str); 5] = [
        (
            "fields",
            good_dev.clone(),
            format!("{line}\n1581249733.0,000000000101,e78f135624ce,-80\n"),
            ":2: 4 fields",
        ),
        (
            "number",
            good_dev.clone(),
            format!("{line}\n1581249733.0,000000000101,e78f135624ce,-80,abc,8.4,1.8\n"),
            ":2: x \"abc\" is not a number",
        ),
        (
            "mac",
            good_dev.clone(),
            format!("{line}\n1581249733.0,0000000009ff,e78f135624ce,-80,17.8,8.4,1.8\n"),
            ":2: receiver 0000000009ff is not in the devices file",
        ),
        (
            "empty",
            good_dev.clone(),
            String::new(),
            "the track has no readings",
        ),
        (
            "nodev",
            "Beacons:{\"e78f135624ce\": [[], 1, \"b\"]}\n".to_owned(),
            format!("{line}\n"),
            "no receivers",
        ),
    ];
    for (tag, dev, trk, want) in cases {
        let dev_path = dir.join(format!("{tag}.dev"));
        let trk_path = dir.join(format!("{tag}.mbd"));
        std::fs::write(&dev_path, dev).expect("dev");
        std::fs::write(&trk_path, trk).expect("track");
        let out = dir.join(format!("{tag}.pnslog"));
        let o = run(&[
            "simulate".as_ref(),
            "--recorded-track".as_ref(),
            trk_path.as_os_str(),
            "--devices".as_ref(),
            dev_path.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{tag}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(err.trim_end().lines().count(), 1, "{tag}: {err}");
        assert!(err.contains(want), "{tag}: {err}");
        let file = if tag == "nodev" { &dev_path } else { &trk_path };
        assert!(err.contains(&file.display().to_string()), "{tag}: {err}");
        assert!(!out.exists(), "{tag}: a log was written");
        assert!(!pns_station::cli::simulate::truth_path(&out).exists());
        assert!(!pns_station::app::site_path(&out).exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn walls_from_an_occupancy_grid_block_moves_through_them() {
    // 1 m cells, 3 × 2: a wall in the middle of the bottom row.
    let occ = "[[0.0, 0.0], [3.0, 2.0]]::1.0\n[0.0, 0.0]::1\n[1.0, 0.0]::0\n[2.0, 0.0]::1\n[0.0, 1.0]::1\n[1.0, 1.0]::1\n[2.0, 1.0]::1\n";
    let w = pns_station::model::survey::Walls::from_occ(occ, "test.occ", 1).expect("grid");
    let at = |e: f64, n: f64| pns_station::algo::track::Position::new(e, n);
    assert!(w.walkable(at(0.5, 0.5)) && !w.walkable(at(1.5, 0.5)) && w.walkable(at(1.5, 1.5)));
    assert!(w.blocked(at(0.5, 0.5), at(2.5, 0.5)), "through the wall");
    assert!(!w.blocked(at(0.5, 1.5), at(2.5, 1.5)), "along the free row");
    // The same grid written the other way round.
    let flipped = pns_station::model::survey::Walls::from_occ(
        &occ.replace("::1\n", "::x\n")
            .replace("::0\n", "::1\n")
            .replace("::x\n", "::0\n"),
        "test.occ",
        0,
    )
    .expect("grid");
    assert!(!flipped.walkable(at(1.5, 0.5)) && flipped.walkable(at(0.5, 0.5)));
    // A bad line is named.
    let e = pns_station::model::survey::Walls::from_occ(
        "[[0.0, 0.0], [3.0, 2.0]]::1.0\n[0.0, 0.0]::7\n",
        "bad.occ",
        1,
    )
    .expect_err("bad");
    assert!(e.contains("bad.occ:2:"), "{e}");
}

#[test]
fn a_survey_can_be_chosen_and_a_bad_one_is_named() {
    let dir = tmp("survey");
    let shipped = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("assets/sites/tetam/survey.ron");
    let mut s = pns_station::model::survey::RadioSurvey::load(&shipped).expect("shipped survey");
    s.p0_dbm = -70.0;
    s.exponent = 2.2;
    let chosen = dir.join("chosen.ron");
    std::fs::write(&chosen, s.to_ron()).expect("survey");
    let log = dir.join("s4.pnslog");
    let calibration: [&std::ffi::OsStr; 2] = ["--radio-calibration".as_ref(), chosen.as_os_str()];
    let o = simulate_walk(&track("straight_04"), &log, &calibration);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v = summary(&log);
    assert_eq!(v["radio"]["p0_dbm"], -70.0, "{v}");
    assert_eq!(v["radio"]["exponent"], 2.2, "{v}");
    // The filter itself runs on it: the same walk (seed 0) with the room's own survey is
    // corrected differently.
    let own = dir.join("own.pnslog");
    simulate(&track("straight_04"), &own, 0, -0.08, 6.0);
    let o = simulate_walk(
        &track("straight_04"),
        &log,
        &[
            "--seed=0".as_ref(),
            "--stride-error=-0.08".as_ref(),
            "--heading-bias-deg=6".as_ref(),
            calibration[0],
            calibration[1],
        ],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let p75 = |x: &Value| x["wearers"][0]["error_p75_m"].as_f64().expect("p75");
    let (mine, theirs) = (p75(&summary(&own)), p75(&summary(&log)));
    assert!(
        (mine - theirs).abs() > 1e-6,
        "the filter ignored the chosen survey: {mine} vs {theirs}"
    );
    // A survey out of range is refused, naming the file; nothing is written.
    s.exponent = 40.0;
    std::fs::write(&chosen, s.to_ron()).expect("survey");
    let bad_log = dir.join("bad.pnslog");
    let o = simulate_walk(&track("straight_04"), &bad_log, &calibration);
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("chosen.ron") && err.contains("exponent"),
        "{err}"
    );
    assert!(!bad_log.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_site_whose_walls_cannot_be_read_still_replays_and_says_so() {
    let dir = tmp("walls");
    let log = dir.join("s4.pnslog");
    simulate(&track("straight_04"), &log, 1, 0.08, -6.0);
    let site = pns_station::app::site_path(&log);
    let text = std::fs::read_to_string(&site).expect("site");
    assert!(text.contains("walls_0.1.occ.gz"), "{text}");
    std::fs::write(&site, text.replace("walls_0.1.occ.gz", "no_such_walls.occ")).expect("site");
    let o = run(&["replay".as_ref(), log.as_os_str(), "--summary".as_ref()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("no_such_walls.occ") && err.contains("without walls"),
        "{err}"
    );
    let scenario = pns_station::sim::scenario::Scenario::load(&site).expect("site");
    let st = pns_station::sim::scenario::station_for(&scenario);
    assert!(st.walls.is_none());
    assert_eq!(st.site_problems.len(), 1, "{:?}", st.site_problems);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The room's survey maps every receiver over the floor; a receiver moved 2 m since keeps its
/// offset but loses its map, and the site says which and why.
#[test]
fn a_beacon_moved_since_the_survey_loses_its_map_and_the_site_says_so() {
    let dir = tmp("moved");
    let log = dir.join("s1.pnslog");
    simulate(&track("straight_01"), &log, 1, 0.08, 6.0);
    let site = pns_station::app::site_path(&log);
    let mut scenario = pns_station::sim::scenario::Scenario::load(&site).expect("site");
    let st = pns_station::sim::scenario::station_for(&scenario);
    assert_eq!(st.beacon_maps.len(), 12, "{:?}", st.site_problems);
    assert!(st.site_problems.is_empty(), "{:?}", st.site_problems);
    let moved = scenario.site.beacons[3].id;
    scenario.site.beacons[3].east_m += 2.0;
    let st = pns_station::sim::scenario::station_for(&scenario);
    assert_eq!(st.beacon_maps.len(), 11);
    assert!(!st.beacon_maps.contains_key(&moved));
    assert!(st.beacon_radio.contains_key(&moved), "its offset is kept");
    assert!(
        st.site_problems
            .iter()
            .any(|p| p.contains(&format!("beacon {moved} is 2.0 m")) && p.contains("not used")),
        "{:?}",
        st.site_problems
    );
    let _ = std::fs::remove_dir_all(&dir);
}
