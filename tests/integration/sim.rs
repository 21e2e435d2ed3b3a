//! The simulated body: its signals give the paper's counts at the waist, and walks whose steps
//! the station's own detector counts.

use pns_station::algo::counts::CountsMeter;
use pns_station::algo::steps::{PaperDetector, StepParams, default_steps, paper_steps};
use pns_station::sim::body::{Body, Motion, Placement, counted_walk};

const RATE_HZ: f64 = 50.0;

#[test]
fn waist_counts_are_the_papers_for_sitting_walking_and_running_in_place() {
    for (motion, paper) in [
        (Motion::Sitting, 50.0),
        (Motion::Walking, 650.0),
        (Motion::Running, 2100.0),
    ] {
        for seed in 0..3 {
            let mut body = Body::new(Placement::Waist, seed);
            body.set_motion(motion);
            let mut s = Vec::new();
            body.record(0.0, 240.0, RATE_HZ, &mut s);
            let mut meter = CountsMeter::new();
            let minutes: Vec<f64> = s
                .iter()
                .filter_map(|x| meter.push(x.t_s, x.a_g))
                .map(|m| f64::from(m.counts))
                .collect();
            assert_eq!(minutes.len(), 3);
            for c in minutes {
                assert!(
                    (c - paper).abs() <= 0.15 * paper,
                    "{motion:?} seed {seed}: {c} vs {paper}"
                );
            }
        }
    }
}

#[test]
fn a_unit_taken_off_counts_almost_nothing() {
    let mut body = Body::new(Placement::Chest, 1);
    body.set_motion(Motion::NotWorn);
    let mut s = Vec::new();
    body.record(0.0, 120.0, RATE_HZ, &mut s);
    let mut meter = CountsMeter::new();
    let first = s
        .iter()
        .find_map(|x| meter.push(x.t_s, x.a_g))
        .expect("a minute");
    assert!(first.counts < 15, "{first:?}");
}

#[test]
fn the_default_detector_counts_simulated_walks_at_every_placement() {
    for placement in [Placement::Chest, Placement::Waist, Placement::Ankle] {
        for seed in 0..4 {
            let s = counted_walk(placement, 100 + seed, 100, RATE_HZ);
            let n = default_steps(&s, StepParams::default()).len();
            assert!((98..=102).contains(&n), "{placement:?} seed {seed}: {n}");
        }
    }
}

/// The paper's Table 1: six 100-step walks per placement counted by its own method gave chest
/// 99.83, right waist 105.33 (left and right steps differ there) and right ankle 101.83.
#[test]
fn the_papers_method_counts_simulated_walks_in_the_pattern_of_table_1() {
    let mean_count = |placement| {
        let counts: Vec<usize> = (0..6)
            .map(|seed| {
                let a: Vec<[f64; 3]> = counted_walk(placement, 1000 + seed, 100, RATE_HZ)
                    .iter()
                    .map(|x| x.a_g)
                    .collect();
                paper_steps(
                    &a,
                    PaperDetector::DEFAULT_WINDOW,
                    PaperDetector::DEFAULT_THRESHOLD_G2,
                )
                .len()
            })
            .collect();
        counts.iter().sum::<usize>() as f64 / counts.len() as f64
    };
    let chest = mean_count(Placement::Chest);
    let waist = mean_count(Placement::Waist);
    let ankle = mean_count(Placement::Ankle);
    let error = |c: f64| (c - 100.0).abs();
    assert!(error(chest) <= 1.0, "chest {chest}");
    assert!(error(chest) < error(ankle), "chest {chest}, ankle {ankle}");
    assert!(
        ankle > 100.0 && ankle < waist,
        "ankle {ankle}, waist {waist}"
    );
    assert!((103.0..=110.0).contains(&waist), "waist {waist}");
}

/// An elderly resident's slow walk (0.5 m/s, a third of the bounce) is counted within ±5 % by
/// the default method at every placement and at 25, 50 and 100 Hz, on every one of six
/// 100-step walks; at 50 Hz the paper's fixed threshold loses most of them at the chest and
/// waist.
#[test]
fn the_default_method_counts_a_slow_walk_within_5_percent() {
    use pns_station::algo::steps::{PaperDetector, StepParams, default_steps, paper_steps};
    use pns_station::sim::body::{Gait, Placement, counted_walk_with};
    for placement in [Placement::Chest, Placement::Waist, Placement::Ankle] {
        for rate in [25.0, 50.0, 100.0] {
            let mut paper = 0;
            for seed in 0..6 {
                let s = counted_walk_with(placement, 2000 + seed, 100, rate, Gait::Slow);
                let n = default_steps(&s, StepParams::default()).len();
                assert!(
                    (95..=105).contains(&n),
                    "{placement:?} at {rate} Hz, seed {seed}: {n} of 100"
                );
                let a: Vec<[f64; 3]> = s.iter().map(|x| x.a_g).collect();
                paper += paper_steps(
                    &a,
                    PaperDetector::DEFAULT_WINDOW,
                    PaperDetector::DEFAULT_THRESHOLD_G2,
                )
                .len();
            }
            // At the paper's own rate (its window is 10 samples, 0.2 s at 50 Hz).
            if placement != Placement::Ankle && (rate - 50.0_f64).abs() < 1e-9 {
                assert!(
                    paper < 300,
                    "{placement:?} at {rate} Hz: the paper counted {paper} of 600"
                );
            }
        }
    }
}
