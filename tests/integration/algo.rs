//! The algorithms on synthetic signals with a known truth: the paper's step method behaves as
//! the paper says, the heading fit leaves at most ±1°, dead reckoning closes the square.

use pns_station::algo::Sample;
use pns_station::algo::counts::{COUNTS_PER_G_S, CountsMeter, CutPoints, Level};
use pns_station::algo::heading::{self, CompassMode, Compensation, Deviation};
use pns_station::algo::steps::{StepParams, default_steps, paper_steps};
use pns_station::algo::stride::{Sex, suggested_stride_m};
use pns_station::algo::track::{DeadReckoner, Position};
use pns_station::rng::Rng;

/// A chest-like walk: a clean vertical bounce per step (1 g ± 0.45 g at 1.8 steps/s) with white
/// noise of `noise_g` per axis, at 50 Hz. Returns the samples and the true step count.
fn chest_walk(steps: usize, noise_g: f64, seed: u64) -> (Vec<[f64; 3]>, usize) {
    let mut rng = Rng::new(seed);
    let rate = 50.0;
    let f = 1.8;
    let n = (steps as f64 / f * rate) as usize + 100;
    let a = (0..n)
        .map(|i| {
            let t = i as f64 / rate;
            let bounce = if t > 1.0 && t < 1.0 + steps as f64 / f {
                0.45 * (std::f64::consts::TAU * f * (t - 1.0)).sin()
            } else {
                0.0
            };
            [
                noise_g * rng.normal(),
                noise_g * rng.normal(),
                1.0 + bounce + noise_g * rng.normal(),
            ]
        })
        .collect();
    (a, steps)
}

#[test]
fn paper_window_10_counts_a_noisy_walk_that_windows_1_and_5_miscount() {
    let (a, truth) = chest_walk(100, 0.12, 7);
    let count = |w| paper_steps(&a, w, 1.3).len();
    assert_eq!(count(10), truth, "W = 10");
    assert!(count(1) > truth + 5, "W = 1 gave {}", count(1));
    assert!(count(5) > truth, "W = 5 gave {}", count(5));
}

#[test]
fn default_method_counts_the_same_walk_at_any_rate() {
    let (a, truth) = chest_walk(100, 0.12, 9);
    for (every, rate) in [(1, 50.0), (2, 25.0)] {
        let samples: Vec<Sample> = a
            .iter()
            .enumerate()
            .step_by(every)
            .map(|(i, a)| Sample {
                t_s: i as f64 / 50.0,
                a_g: *a,
            })
            .collect();
        let n = default_steps(&samples, StepParams::default()).len();
        assert!(
            (n as i64 - truth as i64).abs() <= 1,
            "{rate} Hz: {n} of {truth}"
        );
    }
}

#[test]
fn default_method_ignores_sitting_still() {
    let mut rng = Rng::new(3);
    let samples: Vec<Sample> = (0..50 * 600)
        .map(|i| Sample {
            t_s: f64::from(i) / 50.0,
            a_g: [
                0.3 + 0.004 * rng.normal(),
                0.01 * rng.normal(),
                0.95 + 0.004 * rng.normal(),
            ],
        })
        .collect();
    assert_eq!(default_steps(&samples, StepParams::default()).len(), 0);
}

#[test]
fn counts_scale_gives_the_papers_figures() {
    // A signal whose mean absolute dynamic acceleration summed over the axes is `level` g.
    let minute = |level: f64| {
        let mut m = CountsMeter::new();
        let mut last = None;
        for i in 0..=(50 * 120) {
            let t = f64::from(i) / 50.0;
            // A square wave of ±level on z has mean |·| = level.
            let s = if (i / 10) % 2 == 0 { level } else { -level };
            if let Some(done) = m.push(t, [0.0, 0.0, 1.0 + s]) {
                last = Some(done.counts);
            }
        }
        last.expect("a whole minute")
    };
    let expect = |g: f64| g * 60.0 * COUNTS_PER_G_S;
    for (g, paper) in [(0.03, 50.0), (0.4, 650.0), (1.3, 2100.0)] {
        let c = f64::from(minute(g));
        assert!((c - expect(g)).abs() / expect(g) < 0.05, "{g} g: {c}");
        assert!(
            (c - paper).abs() / paper < 0.15,
            "{g} g: {c} vs the paper's {paper}"
        );
    }
    let cuts = CutPoints::default();
    assert_eq!(cuts.level(50), Level::Sitting);
    assert_eq!(cuts.level(650), Level::Walking);
    assert_eq!(cuts.level(2100), Level::Running);
}

#[test]
fn posture_alone_makes_no_counts() {
    let mut m = CountsMeter::new();
    let mut counts = Vec::new();
    for i in 0..(50 * 180) {
        let t = f64::from(i) / 50.0;
        // Lying tilted: |ax| + |ay| + |az| = 1.6 g, but nothing moves.
        if let Some(c) = m.push(t, [0.57, 0.57, 0.57]) {
            counts.push(c.counts);
        }
    }
    assert_eq!(counts, vec![0, 0]);
}

/// A compass with the paper's ±12.5° sinusoidal error, a phase offset and a second harmonic.
fn reading(true_deg: f64) -> f64 {
    let t = true_deg.to_radians();
    heading::wrap_deg(true_deg + 12.5 * (t + 0.35).sin() + 2.0 * (2.0 * t + 1.0).sin() + 0.8)
}

#[test]
fn five_coefficient_fit_leaves_at_most_one_degree() {
    let swing: Vec<(f64, f64)> = (0..72)
        .map(|k| f64::from(k) * 5.0)
        .map(|t| (reading(t), t))
        .collect();
    let fit = heading::fit(&swing).expect("fit");
    assert!(fit.raw_max_deg > 12.0, "{}", fit.raw_max_deg);
    assert!(fit.residual_max_deg <= 1.0, "{fit:?}");
    // And on headings the swing did not contain.
    for k in 0..360 {
        let t = f64::from(k) + 0.5;
        let e = heading::diff_deg(fit.deviation.correct(reading(t)), t);
        assert!(e.abs() <= 1.0, "{t}: {e}");
    }
    // The paper's single A cannot do as well on this compass.
    let paper = swing
        .iter()
        .map(|(r, t)| heading::diff_deg(heading::compensate(*r, 10.2), *t).abs())
        .fold(0.0, f64::max);
    assert!(paper > 4.0, "{paper}");
}

#[test]
fn dual_compass_wraps_correctly_at_north() {
    for (t1, t2, want) in [
        (359.0, 181.0, 0.0),
        (1.0, 179.0, 0.0),
        (10.0, 190.0, 10.0),
        (200.0, 20.0, 200.0),
        (358.0, 180.0, 359.0),
    ] {
        let got = heading::dual(t1, t2);
        assert!(
            heading::diff_deg(got, want).abs() < 1e-9,
            "{t1} {t2}: {got}"
        );
    }
    // Errors of opposite sign cancel.
    let h = heading::dual(90.0 + 12.0, 270.0 - 12.0);
    assert!((h - 90.0).abs() < 1e-9);
}

#[test]
fn fitted_track_closes_the_papers_square_within_half_a_metre() {
    // 10 m square walked twice, 14 steps of 0.714 m a side.
    let comp = |c: Compensation| {
        let mut dr = DeadReckoner::new(Position::default(), 0.0);
        for _ in 0..2 {
            for side in [0.0, 90.0, 180.0, 270.0] {
                for _ in 0..14 {
                    dr.step(
                        0.714,
                        heading::heading(reading(side), None, CompassMode::Single, c),
                    );
                }
            }
        }
        dr.position.east_m.hypot(dr.position.north_m)
    };
    let swing: Vec<(f64, f64)> = (0..36)
        .map(|k| f64::from(k) * 10.0)
        .map(|t| (reading(t), t))
        .collect();
    let fitted = comp(Compensation::Fitted(
        heading::fit(&swing).expect("fit").deviation,
    ));
    let raw = comp(Compensation::Fitted(Deviation::default()));
    assert!(fitted <= 0.5, "fitted closes at {fitted} m");
    assert!(raw > 2.0 * fitted, "raw {raw} m");
}

#[test]
fn stride_suggestions_follow_the_paper() {
    assert!((suggested_stride_m(30, Sex::Male) - 0.745).abs() < 1e-9);
    assert!((suggested_stride_m(45, Sex::Male) - 0.712).abs() < 1e-9);
    assert!((suggested_stride_m(55, Sex::Male) - 0.678).abs() < 1e-9);
    assert!((suggested_stride_m(80, Sex::Male) - 0.63).abs() < 1e-9);
    let w = suggested_stride_m(45, Sex::Female);
    assert!((0.562..=0.612).contains(&w), "{w}");
}

#[test]
fn north_is_cos_and_east_is_sin() {
    let mut dr = DeadReckoner::new(Position::default(), 0.0);
    let p = dr.step(1.0, 90.0);
    assert!((p.east_m - 1.0).abs() < 1e-12 && p.north_m.abs() < 1e-12);
    // On a map whose up points 90° east of magnetic north, walking east is walking up.
    let mut dr = DeadReckoner::new(Position::default(), 90.0);
    let p = dr.step(1.0, 90.0);
    assert!((p.north_m - 1.0).abs() < 1e-12 && p.east_m.abs() < 1e-12);
}

/// The paper's two compasses, as a model consistent with every figure it reports: compass 1
/// errs by 10.6·sin θ − 4.5·cos θ + 1.1·sin 2θ (within ±12.5°, sin-shaped; ±5.2° after eq. (5)
/// with A = 10.2°), compass 2, turned 180°, by −3.2·sin θ + 3.2·cos θ + 4.5·sin 2θ, so that
/// their eq. (6) combination is within ±6.1° and, with A = 5°, within ±4.3°.
fn paper_compasses(true_deg: f64) -> (f64, f64) {
    let t = true_deg.to_radians();
    let d1 = 10.6 * t.sin() - 4.5 * t.cos() + 1.1 * (2.0 * t).sin();
    let d2 = -3.2 * t.sin() + 3.2 * t.cos() + 4.5 * (2.0 * t).sin();
    (
        heading::wrap_deg(true_deg + d1),
        heading::wrap_deg(true_deg + 180.0 + d2),
    )
}

fn max_error(f: impl Fn(f64) -> f64) -> f64 {
    (0..3600)
        .map(|k| f64::from(k) / 10.0)
        .map(|t| heading::diff_deg(f(t), t).abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_papers_compass_model_matches_its_figures() {
    let one = |t| paper_compasses(t).0;
    let both = |t| {
        let (a, b) = paper_compasses(t);
        heading::dual(a, b)
    };
    let within = |got: f64, paper: f64| (got - paper).abs() <= 0.4;
    assert!(within(max_error(one), 12.5), "{}", max_error(one));
    assert!(within(
        max_error(|t| heading::compensate(one(t), 10.2)),
        5.2
    ));
    assert!(within(max_error(both), 6.1), "{}", max_error(both));
    assert!(within(
        max_error(|t| heading::compensate(both(t), 5.0)),
        4.3
    ));
}

/// Walks the paper's 10 m square twice (14 steps of 0.714 m a side); returns the distance
/// between the end and the start, m.
fn square_closure(heading_of: impl Fn(f64, f64) -> f64) -> f64 {
    let mut dr = DeadReckoner::new(Position::default(), 0.0);
    for _ in 0..2 {
        for side in [0.0, 90.0, 180.0, 270.0] {
            let (h1, h2) = paper_compasses(side);
            for _ in 0..14 {
                dr.step(0.714, heading_of(h1, h2));
            }
        }
    }
    dr.position.east_m.hypot(dr.position.north_m)
}

#[test]
fn the_papers_square_closes_within_1_5_m_and_within_0_5_m_when_fitted() {
    let paper = square_closure(|a, b| {
        heading::heading(a, Some(b), CompassMode::Dual, Compensation::PaperA(5.0))
    });
    assert!(paper <= 1.5, "dual + A = 5: {paper} m");
    // A calibration swing of the dual combination, every 15 degrees.
    let swing: Vec<(f64, f64)> = (0..24)
        .map(|k| f64::from(k) * 15.0)
        .map(|t| {
            let (a, b) = paper_compasses(t);
            (heading::dual(a, b), t)
        })
        .collect();
    let fit = heading::fit(&swing).expect("fit");
    let fitted = square_closure(|a, b| {
        heading::heading(
            a,
            Some(b),
            CompassMode::Dual,
            Compensation::Fitted(fit.deviation),
        )
    });
    assert!(fitted <= 0.5, "dual + fit: {fitted} m");
    let raw = square_closure(|a, _| a);
    assert!(raw > 3.0 * paper.max(fitted), "uncorrected: {raw} m");
}

/// The real walks, copied into the project with their licences (`data/`, see its README): a
/// missing file fails its test with the path it wanted.
fn data_dir() -> std::path::PathBuf {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let truth = dir.join("steps_truth.csv");
    assert!(truth.exists(), "missing {}", truth.display());
    dir
}

/// Every walk of both truth files and each foot of the gaitmap walk, with its true steps: the
/// listed count, except where the walk has foot switches (`stepcounter.csv.gz`, the Oxford
/// optimisation walks): then the count its feet allow, the listed one less the switches'
/// bounces and scuffs plus their missed landings (`algo::switches`). The listed count is
/// returned beside it.
fn real_walks(dir: &std::path::Path) -> Vec<(std::path::PathBuf, Option<&'static str>, f64, f64)> {
    let mut walks = Vec::new();
    for w in pns_station::recording::truth_walks(dir).expect("truth files") {
        let listed = w.listed as f64;
        let mut truth = listed;
        if let Some(c) = pns_station::recording::switches_beside(&w.path).expect("switches") {
            assert!(
                (c.listed as f64 - listed).abs() < 0.5,
                "{}: the switches list {} steps, the file {listed}",
                w.file,
                c.listed
            );
            truth = c.checked() as f64;
        }
        walks.push((w.path, None, truth, listed));
    }
    for sensor in ["left_sensor", "right_sensor"] {
        walks.push((
            dir.join("gaitmap_foot_example/imu_sample.csv.gz"),
            Some(sensor),
            58.0,
            58.0,
        ));
    }
    assert!(walks.len() >= 19, "{} walks", walks.len());
    walks
}

/// The default method within ±3 % on every real walk, fed as recorded or resampled to
/// `rate_hz`, with a mean absolute error of at most `mae_limit` %, and of at most 1.5 %
/// against the listed counts (the checked truth of a walk moved onto the method's own count on
/// three walks: the listed counts hold the method where the check cannot).
fn every_real_walk_within_3_percent(rate_hz: Option<f64>, mae_limit: f64) {
    let dir = data_dir();
    let mut errors = Vec::new();
    let mut against_listed = Vec::new();
    for (file, sensor, steps, listed) in real_walks(&dir) {
        let rec = pns_station::recording::load(&file, None, sensor).expect("loads");
        let samples = match rate_hz {
            Some(r) => pns_station::algo::resample::resample(&rec.samples, r),
            None => rec.samples,
        };
        let n = default_steps(&samples, StepParams::default()).len() as f64;
        let e = 100.0 * (n - steps) / steps;
        assert!(
            e.abs() <= 3.0,
            "{} at {rate_hz:?} Hz: {n} of {steps} ({e:+.1} %; {listed} listed)",
            file.display()
        );
        errors.push(e.abs());
        against_listed.push((100.0 * (n - listed) / listed).abs());
    }
    let mae = errors.iter().sum::<f64>() / errors.len() as f64;
    assert!(
        mae <= mae_limit,
        "mean absolute error {mae:.2} % at {rate_hz:?} Hz"
    );
    let listed_mae = against_listed.iter().sum::<f64>() / against_listed.len() as f64;
    assert!(
        listed_mae <= 1.5,
        "mean absolute error {listed_mae:.2} % against the listed counts at {rate_hz:?} Hz"
    );
}

#[test]
fn default_method_is_within_3_percent_on_every_real_walk() {
    every_real_walk_within_3_percent(None, 0.8);
}

#[test]
fn default_method_is_within_3_percent_on_every_real_walk_at_25_hz() {
    every_real_walk_within_3_percent(Some(25.0), 0.8);
}

#[test]
fn default_method_is_within_3_percent_on_every_real_walk_at_50_hz() {
    every_real_walk_within_3_percent(Some(50.0), 0.8);
}

#[test]
fn default_method_is_within_3_percent_on_every_real_walk_at_100_hz() {
    every_real_walk_within_3_percent(Some(100.0), 0.8);
}

#[test]
fn the_swinging_arms_foot_switches_bounce_and_the_clean_walks_do_not() {
    // The check the real-walk tests lean on, on the files themselves: the swinging arm's
    // listed 270 holds 15 closings after the switch was open for one 90 ms sample and one
    // landing missed, 256 steps; the walks with clean switches are left as listed.
    let dir = data_dir();
    let sub = dir.join("oxford_step_counter/optimisation_subset");
    let check = |walk: &str| {
        let feet =
            pns_station::recording::read_stepcounter(&sub.join(walk).join("stepcounter.csv.gz"))
                .expect("switches");
        pns_station::algo::switches::check([&feet[0], &feet[1]])
    };
    let arm = check("Pixel_Jamie_Hard_SwingingArm_2");
    assert_eq!(
        (arm.listed, arm.bounces, arm.missed, arm.checked()),
        (270, 15, 1, 256),
        "{arm:?}"
    );
    for clean in [
        "Samsung_Dario_Hard_InHand_1",
        "Samsung_Carmelo_Hard_Purse_2",
        "Nexus_Jamie_Hard_InHand_1",
    ] {
        let c = check(clean);
        assert_eq!((c.bounces, c.missed), (0, 0), "{clean}: {c:?}");
    }
}

#[test]
fn the_front_pockets_swinging_foot_touches_the_floor_and_is_no_step() {
    // The front pocket's second switch opens at toe-off, closes for one 0.1 s sample
    // 0.19–0.20 s into the swing and opens again for the rest of it, five times: two of them
    // open under a third of the median swing (bounces, with one chatter of the first switch),
    // three just over (scuffs). Neither is a step, and neither leaves a landing of the other
    // foot missed; 15 real ones are.
    let dir = data_dir();
    let feet = pns_station::recording::read_stepcounter(
        &dir.join("oxford_step_counter/optimisation_subset/Samsung_Dario_Hard_FrontPocket_1/stepcounter.csv.gz"),
    )
    .expect("switches");
    let c = pns_station::algo::switches::check([&feet[0], &feet[1]]);
    assert_eq!(
        (c.listed, c.bounces, c.scuffs, c.missed, c.checked()),
        (306, 3, 3, 15, 315),
        "{c:?}"
    );
}

#[test]
fn a_truth_file_with_a_bad_line_is_named_with_its_line() {
    let dir = crate::handover::temp("truth-files");
    let header = "file,placement,median_rate_hz,true_steps\n";
    std::fs::write(
        dir.join("steps_truth.csv"),
        format!("{header}a.csv,hand,100,12\n"),
    )
    .expect("write");
    std::fs::write(
        dir.join("steps_truth_more.csv"),
        format!("{header}b.csv,bag,100,12\nc.csv,bag,100,many\n"),
    )
    .expect("write");
    let e = format!(
        "{:#}",
        pns_station::recording::truth_walks(&dir).expect_err("a bad count")
    );
    assert!(
        e.contains("steps_truth_more.csv:3") && e.contains("\"many\""),
        "{e}"
    );
    std::fs::write(dir.join("steps_truth_more.csv"), header).expect("write");
    let walks = pns_station::recording::truth_walks(&dir).expect("reads");
    assert_eq!(walks.len(), 1);
    assert_eq!((walks[0].placement.as_str(), walks[0].listed), ("hand", 12));
    assert_eq!(walks[0].path, dir.join("a.csv"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn calibration_walk_gives_the_range_of_thresholds_that_count_it() {
    let (a, truth) = chest_walk(40, 0.03, 11);
    let (lo, hi) = pns_station::algo::steps::threshold_range(&a, 10, truth).expect("a range");
    assert!(lo <= 1.3 && 1.3 <= hi, "{lo}..{hi}");
    assert!(hi - lo > 0.2, "a usable range: {lo}..{hi}");
    let mid = f64::midpoint(lo, hi);
    assert_eq!(paper_steps(&a, 10, mid).len(), truth);
    assert_ne!(
        paper_steps(&a, 10, hi + 0.05).len(),
        truth,
        "just above the range miscounts"
    );
    assert!(pns_station::algo::steps::threshold_range(&a, 10, 1000).is_none());
}

#[test]
fn a_stepcounter_file_reads_as_landings_and_a_bad_line_is_named() {
    let dir = std::env::temp_dir().join(format!("pns-switches-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("io");
    let good = dir.join("stepcounter.csv");
    std::fs::write(
        &good,
        "1000000000,1,1\n1100000000,0,1\n1200000000,1,0\n1300000000,0,1\n1400000000,1,1\n",
    )
    .expect("io");
    let feet = pns_station::recording::read_stepcounter(&good).expect("io");
    assert_eq!(feet[0].len(), 2);
    assert_eq!(feet[1].len(), 1);
    assert!((feet[0][0].t_s - 0.2).abs() < 1e-9);
    assert!((feet[0][0].open_s - 0.1).abs() < 1e-9, "{:?}", feet[0][0]);
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "1000000000,1,1\n1100000000,x,1\n").expect("io");
    let e = pns_station::recording::read_stepcounter(&bad)
        .expect_err("refused")
        .to_string();
    assert!(e.contains("bad.csv:2:") && e.contains("\"x\""), "{e}");
    std::fs::write(&bad, "1000000000,1\n").expect("io");
    let e = pns_station::recording::read_stepcounter(&bad)
        .expect_err("refused")
        .to_string();
    assert!(e.contains("bad.csv:1:") && e.contains("2 fields"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}
