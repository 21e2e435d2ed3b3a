//! The radio survey: the fit recovers each beacon's offset from readings with a real radio's
//! spread (σ 6 dB, 50 readings a beacon), a beacon behind a metal door stands out, and a
//! survey typed in as CSV goes through `radio-fit --survey-csv` into a site that names it.

use std::fmt::Write as _;

use pns_station::model::survey::{SurveyBeacon, SurveyReading, fit, readings_of_csv};
use pns_station::rng::Rng;

/// Eight beacons around a 20 m × 14 m floor, with offsets of zero mean; the fifth is behind a
/// metal door (−12 dB).
fn beacons() -> (Vec<SurveyBeacon>, Vec<f64>) {
    let pos = [
        (1.0, 1.0),
        (10.0, 0.5),
        (19.0, 1.0),
        (19.5, 7.0),
        (19.0, 13.0),
        (10.0, 13.5),
        (1.0, 13.0),
        (0.5, 7.0),
    ];
    let mut offsets = vec![2.0, -3.0, 4.5, -1.0, -12.0, 3.0, 1.5, 0.0];
    let mean = offsets.iter().sum::<f64>() / offsets.len() as f64;
    for o in &mut offsets {
        *o -= mean;
    }
    let b = pos
        .iter()
        .enumerate()
        .map(|(i, &(e, n))| SurveyBeacon {
            id: 101 + u16::try_from(i).expect("few"),
            address: 0x0013_A200_40A1_0065 + i as u64,
            pos: [e, n, 2.3],
        })
        .collect();
    (b, offsets)
}

/// A random point of the floor (the unit at 1 m) and what beacon `b`, with `offset`, reads
/// there by the log-distance model (P0 −59 dBm, n 1.7).
fn random_point(rng: &mut Rng, b: &SurveyBeacon, offset: f64) -> ([f64; 3], f64) {
    let unit = [rng.f64() * 20.0, rng.f64() * 14.0, 1.0];
    let d = ((b.pos[0] - unit[0]).powi(2)
        + (b.pos[1] - unit[1]).powi(2)
        + (b.pos[2] - unit[2]).powi(2))
    .sqrt()
    .max(0.5);
    (unit, -59.0 + offset - 17.0 * d.log10())
}

/// Readings at random points of the floor, `per_beacon` for each beacon, Gaussian σ 6 dB
/// about the log-distance model (P0 −59 dBm, n 1.7) plus the beacon's offset.
fn readings(seed: u64, per_beacon: usize) -> Vec<SurveyReading> {
    let (beacons, offsets) = beacons();
    let mut rng = Rng::new(seed);
    let mut out = Vec::new();
    for (i, b) in beacons.iter().enumerate() {
        for k in 0..per_beacon {
            let (unit, model) = random_point(&mut rng, b, offsets[i]);
            out.push(SurveyReading {
                beacon: i,
                beacon_pos: b.pos,
                unit_pos: unit,
                rssi_dbm: model + 6.0 * rng.normal(),
                t_s: 0.0,
                session: i * per_beacon + k,
            });
        }
    }
    out
}

fn names() -> Vec<String> {
    beacons()
        .0
        .iter()
        .map(|b| format!("{:016x}", b.address))
        .collect()
}

/// With σ 6 dB and 50 readings a beacon, one offset's standard error is 6/√50 = 0.85 dB: no
/// fit holds every beacon within 1 dB on every survey, so this asks what a fit can give, on
/// 20 surveys: the offsets' error 1 dB or less as an RMS over all of them, every offset within
/// three of its own stated standard errors, and the stated errors honest (the errors' RMS
/// in units of them near 1).
#[test]
fn the_fit_recovers_each_beacons_offset_from_readings_with_a_real_spread() {
    let (_, truth) = beacons();
    let (mut sq, mut n, mut z2) = (0.0, 0.0, 0.0);
    for seed in 1..=20 {
        let survey = fit(&readings(seed, 50), &names()).expect("fits");
        assert!((survey.sigma_db - 6.0).abs() < 0.6, "{survey:?}");
        assert!((survey.exponent - 1.7).abs() < 0.5, "{survey:?}");
        for (b, want) in survey.beacons.iter().zip(&truth) {
            let err = b.offset_db - want;
            assert!(b.offset_error_db > 0.5 && b.offset_error_db < 1.5, "{b:?}");
            assert!(
                err.abs() <= 3.0 * b.offset_error_db,
                "seed {seed}: {} off by {err:.2} dB (± {:.2})",
                b.beacon,
                b.offset_error_db
            );
            sq += err * err;
            z2 += (err / b.offset_error_db).powi(2);
            n += 1.0;
        }
    }
    let rms = (sq / n).sqrt();
    let z = (z2 / n).sqrt();
    eprintln!("offset error {rms:.2} dB RMS, {z:.2} standard errors RMS");
    assert!(rms <= 1.0, "offsets off by {rms:.2} dB RMS");
    assert!(
        (0.7..=1.3).contains(&z),
        "errors in standard errors: {z:.2} RMS"
    );
}

/// On 20 surveys the beacon behind the door stands out every time, and an ordinary one
/// (offsets within ±4.5 dB, as antennas and mountings give) at most once in twenty.
#[test]
fn a_beacon_behind_a_metal_door_stands_out_and_the_others_do_not() {
    let door = names()[4].clone();
    let mut false_alarms = 0;
    for seed in 1..=20 {
        let survey = fit(&readings(seed, 50), &names()).expect("fits");
        let out: Vec<&str> = survey
            .beacons
            .iter()
            .filter(|b| b.stands_out(&survey.beacons))
            .map(|b| b.beacon.as_str())
            .collect();
        assert!(out.contains(&door.as_str()), "seed {seed}: {survey:#?}");
        false_alarms += out.len() - 1;
    }
    assert!(
        false_alarms <= 7,
        "{false_alarms} of 140 ordinary beacons stood out"
    );
}

/// A survey typed in as CSV: beacons by node id or address, a bad line named and left out;
/// `radio-fit --survey-csv` writes the fit, and a site naming it (`survey_file`) reads it in
/// place of the one it carries.
#[test]
fn a_csv_survey_is_fitted_and_a_site_that_names_it_uses_it() {
    let (beacons, _) = beacons();
    let mut csv = String::from("east_m,north_m,beacon,rssi_dbm\n");
    for (k, r) in readings(3, 50).iter().enumerate() {
        let b = &beacons[r.beacon];
        let who = if k % 2 == 0 {
            b.id.to_string()
        } else {
            format!("{:016X}", b.address)
        };
        writeln!(
            csv,
            "{:.2},{:.2},{who},{:.1}",
            r.unit_pos[0], r.unit_pos[1], r.rssi_dbm
        )
        .expect("write");
    }
    csv.push_str("3.0,4.0,999,-70\n3.0,four,101,-70\n");
    let (got, notes) = readings_of_csv(&csv, "s.csv", &beacons, 1.0).expect("reads");
    assert_eq!(got.len(), 400);
    assert_eq!(notes.len(), 2, "{notes:?}");
    assert!(
        notes[0].starts_with("s.csv:402: no beacon 999"),
        "{notes:?}"
    );
    assert!(
        notes[1].contains("s.csv:403") && notes[1].contains("north_m"),
        "{notes:?}"
    );

    let dir = crate::gui::fresh_dir("survey-csv");
    let csv_path = dir.join("survey.csv");
    std::fs::write(&csv_path, &csv).expect("csv");
    // The site: a scenario's, with these beacons.
    let mut sc = crate::util::scenario("care-home-day");
    sc.site.beacons = beacons
        .iter()
        .map(|b| pns_station::sim::scenario::Beacon {
            id: b.id,
            name: format!("B{}", b.id),
            address: b.address,
            east_m: b.pos[0],
            north_m: b.pos[1],
            height_m: Some(b.pos[2]),
            ..sc.site.beacons[0].clone()
        })
        .collect();
    let site = dir.join("site.ron");
    let text = ron::ser::to_string_pretty(&sc, ron::ser::PrettyConfig::default()).expect("ron");
    std::fs::write(&site, &text).expect("site");
    let out = dir.join("fit.ron");
    let o = crate::util::station_command()
        .args(["radio-fit", "--survey-csv"])
        .arg(&csv_path)
        .arg("--site")
        .arg(&site)
        .arg("--out")
        .arg(&out)
        .output()
        .expect("runs");
    let said = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{said}");
    assert!(said.contains("survey.csv:402: no beacon 999"), "{said}");
    assert!(said.contains("stands out"), "{said}");
    let fitted = pns_station::model::survey::RadioSurvey::load(&out).expect("survey");
    assert_eq!(fitted.beacons.len(), 8);

    // The site names the file: loading it takes that survey.
    sc.site.survey_file = Some("fit.ron".into());
    let named = dir.join("named.ron");
    std::fs::write(
        &named,
        ron::ser::to_string_pretty(&sc, ron::ser::PrettyConfig::default()).expect("ron"),
    )
    .expect("site");
    let loaded = pns_station::sim::scenario::Scenario::load(&named).expect("loads");
    assert_eq!(loaded.site.survey.as_ref(), Some(&fitted));
    // A survey file that is not there is named, and the rest of the site is used.
    std::fs::remove_file(&out).expect("rm");
    let without = pns_station::sim::scenario::Scenario::load(&named).expect("still a site");
    assert_eq!(without.site.beacons.len(), 8);
    let said = without.load_notes.join("; ");
    assert!(
        said.contains("survey_file") && said.contains("fit.ron"),
        "{said}"
    );
    let st = pns_station::sim::scenario::station_for(&without);
    assert!(
        st.site_problems.iter().any(|p| p.contains("fit.ron")),
        "{:?}",
        st.site_problems
    );
}

/// Per beacon, bumps of its readings: (east, north, dB).
type Field = Vec<Vec<(f64, f64, f64)>>;

/// What the room does to each beacon's readings, the same on every walk: per beacon six
/// bumps of ±6 dB at most, 1.5 m wide, at random places of the floor (furniture, pillars).
fn room_field(seed: u64) -> Field {
    let mut rng = Rng::new(seed);
    (0..8)
        .map(|_| {
            (0..6)
                .map(|_| (rng.f64() * 20.0, rng.f64() * 14.0, 12.0 * rng.f64() - 6.0))
                .collect()
        })
        .collect()
}

fn field_at(bumps: &[(f64, f64, f64)], e: f64, n: f64) -> f64 {
    bumps
        .iter()
        .map(|(x, y, a)| a * (-((e - x).powi(2) + (n - y).powi(2)) / (2.0 * 1.5 * 1.5)).exp())
        .sum()
}

/// Four walks of 400 readings a beacon at random points, σ 6 dB, with `field` added (or
/// none).
fn walks(seed: u64, field: Option<&Field>) -> Vec<SurveyReading> {
    let (beacons, offsets) = beacons();
    let mut rng = Rng::new(seed);
    let mut out = Vec::new();
    for walk in 0..4 {
        for (i, b) in beacons.iter().enumerate() {
            for k in 0..400 {
                let (unit, model) = random_point(&mut rng, b, offsets[i]);
                let extra = field.map_or(0.0, |f| field_at(&f[i], unit[0], unit[1]));
                out.push(SurveyReading {
                    beacon: i,
                    beacon_pos: b.pos,
                    unit_pos: unit,
                    rssi_dbm: model + extra + 6.0 * rng.normal(),
                    t_s: f64::from(k) * 0.5,
                    session: walk,
                });
            }
        }
    }
    out
}

/// Where the room makes beacons read high or low, the same on every walk, the fit maps it:
/// at each bump of 4 dB or more the map has the bump's sign and some of its size, and the
/// map predicts walks left out better than none; the same walks in an even room give no map
/// (noise is not mapped).
#[test]
fn the_survey_maps_what_a_room_does_to_each_beacon_and_not_noise() {
    let field = room_field(3);
    let survey = fit(&walks(7, Some(&field)), &names()).expect("fits");
    let map = survey.map.as_ref().expect("a map");
    assert!(
        map.held_out_rms_db[1] < map.held_out_rms_db[0],
        "{:?}",
        map.held_out_rms_db
    );
    let (mut right, mut bumps) = (0, 0);
    for (i, beacon) in field.iter().enumerate() {
        let grid = map.grid(&names()[i]).expect("each beacon's map");
        for &(x, y, _) in beacon.iter().filter(|b| b.2.abs() >= 4.0) {
            let (want, got) = (field_at(beacon, x, y), grid.at(x, y));
            bumps += 1;
            // (Four walks at 1.4 readings a square metre each pin a bump's sign, and a share
            // of its size: the map is shrunk where readings are few, as it should be.)
            if got * want > 0.0 && got.abs() >= 0.15 * want.abs() {
                right += 1;
            }
        }
    }
    assert!(
        bumps >= 10 && right * 10 >= bumps * 8,
        "{right} of {bumps} bumps mapped"
    );
    for seed in [7, 8] {
        assert!(
            fit(&walks(seed, None), &names())
                .expect("fits")
                .map
                .is_none(),
            "seed {seed}"
        );
    }
}

/// A survey file whose map has a row of the wrong length, or a cell that is not a number, is
/// refused with the beacon and the row named.
#[test]
fn a_survey_with_a_broken_map_is_named_by_beacon_and_row() {
    let survey = fit(&walks(8, Some(&room_field(4))), &names()).expect("fits");
    let text = survey.to_ron();
    let dir = std::env::temp_dir().join(format!("pns-survey-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let ok = dir.join("ok.ron");
    std::fs::write(&ok, &text).expect("write");
    assert_eq!(
        pns_station::model::survey::RadioSurvey::load(&ok).expect("loads"),
        survey
    );
    let first_row = text.find("rows: [\n").expect("a map row") + "rows: [\n".len();
    let quote = first_row + text[first_row..].find('"').expect("a quoted row") + 1;
    for (bad, why) in [
        (
            format!("{}x {}", &text[..quote], &text[quote..]),
            "\"x\" is not a whole number",
        ),
        (
            format!("{}5 {}", &text[..quote], &text[quote..]),
            "cells, expected",
        ),
    ] {
        let path = dir.join("bad.ron");
        std::fs::write(&path, bad).expect("write");
        let e = pns_station::model::survey::RadioSurvey::load(&path).expect_err("refused");
        assert!(
            e.contains("bad.ron") && e.contains("row 1") && e.contains(why),
            "{e}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
