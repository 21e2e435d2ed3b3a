//! Beacon-assisted drift correction, as a user measures it: `replay --summary` beside a truth
//! file gives the corrected and the raw position errors; on the shipped care-home day the
//! corrected track stays within the targets where dead reckoning drifts far beyond; the radio
//! is calibrated from the data; and the filter itself behaves (walking in place stays put,
//! a beacon pass pulls the estimate back and is marked).

use std::path::PathBuf;

use pns_station::model::fusion::{BeaconRadio, Fusion, RadioCalibration, RadioModel, normal_cdf};
use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_care_home_day_is_corrected_within_the_targets_where_dead_reckoning_drifts() {
    let _children = crate::util::children();
    let o = crate::util::station_command()
        .args(["replay", "--summary"])
        .arg(root().join("sample-logs/care-home-day.pnslog.gz"))
        .output()
        .expect("run");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: Value = serde_json::from_slice(&o.stdout).expect("json");
    let wearers = v["wearers"].as_array().expect("wearers");
    assert_eq!(wearers.len(), 4);
    for w in wearers {
        let f = |k: &str| w[k].as_f64().unwrap_or_else(|| panic!("{k} in {w}"));
        let name = w["name"].as_str().unwrap_or_default();
        assert!(
            f("error_p75_m") <= 1.5,
            "{name}: corrected p75 {}",
            f("error_p75_m")
        );
        assert!(
            f("error_final_m") <= 0.01 * f("walked_m"),
            "{name}: final {} of {} m walked",
            f("error_final_m"),
            f("walked_m")
        );
        assert!(f("error_p50_m") <= f("error_p75_m") && f("error_p75_m") <= f("error_max_m"));
        // Plain dead reckoning drifts beyond.
        assert!(
            f("raw_error_p75_m") >= 2.0 * f("error_p75_m"),
            "{name}: raw p75 {} vs corrected {}",
            f("raw_error_p75_m"),
            f("error_p75_m")
        );
    }
    // The radio model was fitted from the day itself, close to the scenario's own (P0 −59.3
    // dBm, n 1.7, shadowing 5.35 dB), which the station is never told; and each beacon's own
    // offset, as the simulator drew it (the truth file says).
    let r = &v["radio"];
    let p0 = r["p0_dbm"].as_f64().expect("p0");
    let n = r["exponent"].as_f64().expect("n");
    let sigma = r["sigma_db"].as_f64().expect("sigma");
    assert!((p0 + 59.3).abs() < 1.5, "P0 {p0}");
    assert!((n - 1.7).abs() < 0.15, "n {n}");
    assert!((sigma - 5.35).abs() < 0.8, "sigma {sigma}");
    let truth =
        pns_station::sim::truth::Truth::beside(&root().join("sample-logs/care-home-day.pnslog.gz"))
            .expect("truth");
    assert_eq!(truth.beacon_offsets_db.len(), 5);
    for (id, want) in &truth.beacon_offsets_db {
        let got = r["beacon_offsets_db"][id.to_string()]
            .as_f64()
            .expect("offset");
        assert!((got - want).abs() < 1.0, "beacon {id}: {got} vs {want}");
    }
}

#[test]
fn a_log_without_truth_has_no_error_fields() {
    let dir = std::env::temp_dir().join(format!("pns-fusion-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let log = dir.join("walk.pnslog");
    std::fs::copy(root().join("sample-logs/square-walk.pnslog"), &log).expect("copy");
    let _children = crate::util::children();
    let o = crate::util::station_command()
        .args(["replay", "--summary"])
        .arg(&log)
        .output()
        .expect("run");
    let v: Value = serde_json::from_slice(&o.stdout).expect("json");
    assert!(v["wearers"][0].get("error_p75_m").is_none(), "{v}");
    assert!(v["wearers"][0]["corrected_east_m"].is_number());
}

/// Three beacons around (10, 10); RSSIs exactly as the model expects from `at`.
fn hear(f: &mut Fusion, t: f64, at: (f64, f64), radio: &RadioModel) {
    for (id, pos) in [(1, (4.0, 10.0)), (2, (16.0, 12.0)), (3, (10.0, 3.0))] {
        let d = (at.0 - pos.0).hypot(at.1 - pos.1);
        let rssi = radio.expected_dbm(d).round();
        f.observe(t, id, pos, rssi, radio, BeaconRadio::default());
    }
}

#[test]
fn walking_in_place_beside_beacons_stays_put() {
    let radio = RadioModel {
        p0_dbm: -40.0,
        exponent: 3.0,
        sigma_db: 4.0,
        sensitivity_dbm: -95.0,
        ..RadioModel::default()
    };
    let start = (10.0, 10.0);
    let mut f = Fusion::new(start.into(), 1);
    // Ten minutes of steps heading north, each heard by the three beacons, standing still.
    let mut t = 0.0;
    for _ in 0..1000 {
        t += 0.55;
        f.step(t, 0.6, 0.0, None);
        hear(&mut f, t, start, &radio);
    }
    let at = f.position();
    let (e, n) = (at.east_m, at.north_m);
    // Dead reckoning would be 600 m north.
    assert!((e - start.0).hypot(n - start.1) < 2.0, "({e:.1}, {n:.1})");
}

#[test]
fn a_beacon_pass_pulls_a_drifted_estimate_back_and_is_marked() {
    let radio = RadioModel {
        p0_dbm: -40.0,
        exponent: 3.0,
        sigma_db: 4.0,
        sensitivity_dbm: -95.0,
        ..RadioModel::default()
    };
    // The unit believes it walks north, but truly walks a little east of it (a 10° compass
    // error the filter does not know): after 60 steps heard by nobody, it passes beside a
    // beacon.
    let mut f = Fusion::new((0.0, 0.0).into(), 7);
    let mut truth = (0.0, 0.0);
    let mut t = 0.0;
    for _ in 0..60 {
        t += 0.55;
        f.step(t, 0.7, 0.0, None);
        truth.0 += 0.7 * 10f64.to_radians().sin();
        truth.1 += 0.7 * 10f64.to_radians().cos();
    }
    let before = f.position();
    let drift = (before.east_m - truth.0).hypot(before.north_m - truth.1);
    assert!(drift > 5.0, "drifted {drift}");
    // A beacon 1 m from the true position hears it strongly, several times.
    let beacon = (truth.0 + 1.0, truth.1);
    for k in 0..20 {
        let rssi = radio.expected_dbm(1.0);
        f.observe(
            t + f64::from(k),
            9,
            beacon,
            rssi,
            &radio,
            BeaconRadio::default(),
        );
    }
    let after = f.position();
    let left = (after.east_m - truth.0).hypot(after.north_m - truth.1);
    assert!(left < 0.4 * drift, "{drift} → {left}");
    assert!(!f.fixes.is_empty(), "the pull is marked");
    assert!(f.fixes.iter().all(|x| x.beacon == 9));
}

#[test]
fn the_radio_is_calibrated_from_wearers_at_their_start_and_far_beacons_are_left_out() {
    let mut cal = RadioCalibration::default();
    let truth = RadioModel {
        p0_dbm: -42.0,
        exponent: 3.1,
        sigma_db: 4.0,
        sensitivity_dbm: -86.0,
        ..RadioModel::default()
    };
    let mut rng = pns_station::rng::Rng::new(3);
    let mut fitted = None;
    // Three wearers; beacons at several distances, the farthest heard only when the fade
    // lifts it over the sensitivity.
    for i in 0..3000 {
        for (w, dists) in [
            (1u16, [2.0, 6.0, 30.0]),
            (2, [3.5, 9.0, 40.0]),
            (3, [5.0, 12.0, 35.0]),
        ] {
            if i % 3 != usize::from(w - 1) {
                continue;
            }
            cal.message_at_start(w);
            for (b, d) in dists.iter().enumerate() {
                // Beacon 1 reads 6 dB higher than beacon 0 (its own antenna, its mounting).
                let own = [-3.0, 3.0, 0.0][b];
                let rssi = (truth.expected_dbm(*d) + own + truth.sigma_db * rng.normal()).round();
                if rssi >= truth.sensitivity_dbm
                    && let Some(m) = cal.relay_at_start(w, b as u16, *d, rssi)
                {
                    fitted = Some(m);
                }
            }
        }
    }
    let (m, offsets) = fitted.expect("a fit");
    // The far beacon, heard only on kind fades, is left out; the other two's offsets are
    // found (zero-mean over them), and P0 is the site's.
    assert!(!offsets.contains_key(&2), "{offsets:?}");
    let (o0, o1) = (offsets[&0].0, offsets[&1].0);
    assert!((o1 - o0 - 6.0).abs() < 1.0, "{offsets:?}");
    assert!((m.p0_dbm - truth.p0_dbm).abs() < 1.0, "{m:?}");
    assert!((m.exponent - truth.exponent).abs() < 0.1, "{m:?}");
    assert!((m.sigma_db - truth.sigma_db).abs() < 0.5, "{m:?}");
    // Only one distance: no slope, no fit.
    let mut one = RadioCalibration::default();
    for _ in 0..500 {
        one.message_at_start(1);
        for b in 0..3 {
            one.relay_at_start(1, b, 5.0, -60.0);
        }
    }
    assert!(one.fit().is_none());
}

#[test]
fn the_normal_distribution_function_is_right() {
    for (x, p) in [
        (0.0, 0.5),
        (1.0, 0.841_344_7),
        (-1.959_964, 0.025),
        (3.0, 0.998_650_1),
    ] {
        assert!((normal_cdf(x) - p).abs() < 1e-6, "{x}: {}", normal_cdf(x));
    }
}

#[test]
fn a_seek_back_rewinds_the_correction_to_exactly_what_playing_gives() {
    use pns_station::model::fusion::FusionCache;
    use pns_station::replay::Replay;
    let sc = pns_station::sim::scenario::Scenario::load(
        &root().join("assets/scenarios/care-home-day.ron"),
    )
    .expect("scenario");
    let log =
        pns_station::files::read_maybe_gz(&root().join("sample-logs/care-home-day.pnslog.gz"))
            .expect("log");
    let site = pns_station::sim::scenario::station_for(&sc);
    let mut played = Replay::from_bytes(log.clone(), site.clone()).expect("log");
    played.run_to_end();
    let whole = FusionCache::of(played.station());

    // Follow a replay the way the GUI does: sync after every move, forwards and back.
    let mut r = Replay::from_bytes(log, site).expect("log");
    let (t0, t1) = r.span_s();
    let mut cache = FusionCache::default();
    for f in [0.6, 0.35, 0.4, 1.0] {
        r.seek(t0 + f * (t1 - t0));
        cache.sync(r.station());
    }
    for id in 1..=4 {
        let (a, b) = (whole.get(id).expect("fused"), cache.get(id).expect("fused"));
        assert!(a.track.len() > 1000, "{}", a.track.len());
        assert_eq!(a.track.len(), b.track.len());
        assert!(a.track == b.track, "the same corrected track");
        assert!(a.fixes == b.fixes, "the same marks");
    }
}

#[test]
fn a_still_wearers_track_says_where_the_estimate_was_every_minute() {
    // One step, then an hour sitting, heard every 20 s by three beacons: the track must hold
    // a point at least every POINT_EVERY_S (a replay's error, the map's trail read it), not
    // one point whose time keeps moving.
    let radio = RadioModel::default();
    let mut f = Fusion::new((10.0, 10.0).into(), 3);
    f.step(1.0, 0.6, 0.0, None);
    let mut t = 1.0;
    while t < 3601.0 {
        t += 20.0;
        hear(&mut f, t, (10.0, 10.6), &radio);
    }
    let times: Vec<f64> = f.track.iter().map(|p| p.0).collect();
    assert!(times.len() >= 55, "{} points in an hour", times.len());
    let gap = times.windows(2).map(|w| w[1] - w[0]).fold(0.0, f64::max);
    assert!(
        gap <= pns_station::model::fusion::POINT_EVERY_S + 20.0,
        "a {gap} s gap between track points"
    );
}

#[test]
fn a_walking_wearers_readings_are_points_of_their_own_from_when_they_came() {
    // A walker stepping every 1.5 s, heard by three beacons (one message's relays together)
    // three times between steps: each hearing is a point of its own, first shown when it came,
    // so the rooms see the estimate every reading and none from before the walker was there;
    // the relays of one message move one point. Standing still afterwards, a minute's
    // hearings move the last point in place as before.
    let radio = RadioModel::default();
    let mut f = Fusion::new((10.0, 10.0).into(), 5);
    let mut t = 0.0;
    for k in 0..10 {
        t = 1.5 * f64::from(k + 1);
        f.step(t, 0.6, 0.0, None);
        for j in 1..=3 {
            let at = (10.0, 10.0 + 0.6 * f64::from(k) + 0.15 * f64::from(j));
            hear(&mut f, t + 0.45 * f64::from(j), at, &radio);
        }
    }
    assert_eq!(
        f.track.len(),
        10 * 4,
        "a point a step and a point a hearing"
    );
    for w in f.track_added.windows(2) {
        assert!(
            w[1] > w[0],
            "each point first shown later than the one before: {w:?}"
        );
    }
    for (p, added) in f.track.iter().zip(&f.track_added) {
        assert!(
            p.0 - added < 0.1,
            "a walking point moved on from {added} to {}",
            p.0
        );
    }
    let walking = f.track.len();
    let mut still = t + 10.0;
    while still < t + 50.0 {
        still += 5.0;
        hear(&mut f, still, (10.0, 16.0), &radio);
    }
    assert!(
        f.track.len() <= walking + 1,
        "{} points still",
        f.track.len() - walking
    );
}

/// A wearer just inside the building's north wall, with beacons on that wall to the west and
/// east: the radio alone cannot tell the place from its mirror just outside (the same
/// distances), but the outer wall takes a few dB from a unit outside, so readings as strong
/// as the indoor model expects put the estimate inside. The estimate starts on the wall line,
/// as an unsure one would after a walk in the garden. (Without the wall's loss it ends at
/// 9.7 m; with it, 8.7 m.)
#[test]
fn readings_as_strong_as_indoors_put_an_estimate_by_the_outer_wall_inside() {
    for beacons_north in [10.0, 10.3] {
        let north = north_after_readings(beacons_north);
        assert!(
            north < 9.3,
            "beacons at {beacons_north} m: the estimate is at {north:.2} m north, the wall at 10 m"
        );
    }
}

/// Where the estimate of a wearer at (10, 9.3), started unsure on the north wall line of a
/// building [0, 0, 20, 10], ends after four seconds of readings from beacons at (4, N) and
/// (16, N) (a beacon mounted on the wall's outside, N a little over 10, is inside).
fn north_after_readings(beacons_north: f64) -> f64 {
    let radio = RadioModel::default();
    let truth: (f64, f64) = (10.0, 9.3);
    let beacons = [(1, (4.0, beacons_north)), (2, (16.0, beacons_north))];
    let building = Some([0.0, 0.0, 20.0, 10.0]);
    let mut f = Fusion::unsure((10.0, 10.0).into(), 1.5, 7, building);
    f.bounds = building;
    // Half a second apart for four seconds: a few independent readings, before the
    // particles diffuse (which would weigh the outside by itself).
    let mut t = 0.0;
    for _ in 0..8 {
        t += 0.5;
        for (id, pos) in beacons {
            let d = (truth.0 - pos.0).hypot(truth.1 - pos.1);
            f.observe(
                t,
                id,
                pos,
                radio.expected_dbm(d),
                &radio,
                BeaconRadio::default(),
            );
        }
    }
    f.position().north_m
}
