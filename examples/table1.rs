//! The paper's Table 1 on the simulator: 100-step walks, six trials per placement, counted by
//! the paper's method (W = 10, Th = 1.3 g²) and by the station's default detector; and the
//! waist's counts/min for sitting, walking and running in place (the paper: 50, 650, 2100);
//! then each walk's calibration range of Th (the paper's upper and lower bounds).
//!
//! `cargo run --release --example table1`

use pns_station::algo::counts::CountsMeter;
use pns_station::algo::steps::{PaperDetector, StepParams, default_steps, paper_steps};
use pns_station::sim::body::{Body, Motion, Placement, counted_walk};

const RATE_HZ: f64 = 50.0;

fn main() {
    println!("placement  paper W=10 Th=1.3 (6 trials)        mean   default");
    for placement in [Placement::Chest, Placement::Waist, Placement::Ankle] {
        let mut paper = Vec::new();
        let mut ours = Vec::new();
        for seed in 0..6 {
            let s = counted_walk(placement, 1000 + seed, 100, RATE_HZ);
            let a: Vec<[f64; 3]> = s.iter().map(|x| x.a_g).collect();
            paper.push(
                paper_steps(
                    &a,
                    PaperDetector::DEFAULT_WINDOW,
                    PaperDetector::DEFAULT_THRESHOLD_G2,
                )
                .len(),
            );
            ours.push(default_steps(&s, StepParams::default()).len());
        }
        let mean = paper.iter().sum::<usize>() as f64 / paper.len() as f64;
        println!(
            "{:<9}  {:<34} {mean:>6.2}   {ours:?}",
            format!("{placement:?}"),
            format!("{paper:?}")
        );
    }
    println!();
    for motion in [Motion::Sitting, Motion::Walking, Motion::Running] {
        let mut minutes = Vec::new();
        for seed in 0..3 {
            let mut body = Body::new(Placement::Waist, seed);
            body.set_motion(motion);
            let mut s = Vec::new();
            body.record(0.0, 240.0, RATE_HZ, &mut s);
            let mut meter = CountsMeter::new();
            minutes.extend(
                s.iter()
                    .filter_map(|x| meter.push(x.t_s, x.a_g))
                    .map(|m| m.counts),
            );
        }
        println!("waist {motion:?}: counts/min {minutes:?}");
    }
    println!();
    ranges();
    println!();
    slow_gaits();
}

/// The slow and shuffling gaits: six 100-step walks per placement and gait, at 25, 50 and
/// 100 Hz, counted by the paper's method and the default detector (mean error).
fn slow_gaits() {
    use pns_station::sim::body::{Gait, counted_walk_with};
    println!(
        "| gait | speed | placement | rate | paper (mean of 6) | default (mean of 6) | default, worst walk |"
    );
    println!("|---|---|---|---|---|---|---|");
    for gait in [Gait::Normal, Gait::Slow, Gait::Shuffle] {
        for placement in [Placement::Chest, Placement::Waist, Placement::Ankle] {
            for rate in [25.0, 50.0, 100.0] {
                let (mut paper, mut ours, mut worst, mut keen) = (0.0, 0.0, 0.0f64, 0.0);
                let sensitive = StepParams {
                    sensitivity: 10,
                    ..StepParams::default()
                };
                for seed in 0..6 {
                    let s = counted_walk_with(placement, 2000 + seed, 100, rate, gait);
                    let a: Vec<[f64; 3]> = s.iter().map(|x| x.a_g).collect();
                    let window =
                        (PaperDetector::DEFAULT_WINDOW as f64 * rate / RATE_HZ).round() as usize;
                    let p = paper_steps(&a, window, PaperDetector::DEFAULT_THRESHOLD_G2).len();
                    let d = default_steps(&s, StepParams::default()).len();
                    keen += default_steps(&s, sensitive).len() as f64 - 100.0;
                    paper += p as f64 - 100.0;
                    ours += d as f64 - 100.0;
                    if (d as f64 - 100.0).abs() > worst.abs() {
                        worst = d as f64 - 100.0;
                    }
                }
                println!(
                    "| {gait:?} | {:.2} m/s | {placement:?} | {rate} Hz | {:+.1} % | {:+.1} % | {worst:+.0} % | {:+.1} % |",
                    gait.cadence_hz() * gait.step_m(),
                    paper / 6.0,
                    ours / 6.0,
                    keen / 6.0
                );
            }
        }
    }
}

/// Each walk's calibration range: the thresholds at which the paper's method counts it exactly.
fn ranges() {
    for placement in [Placement::Chest, Placement::Waist, Placement::Ankle] {
        for seed in 0..6 {
            let s = counted_walk(placement, 1000 + seed, 100, RATE_HZ);
            let a: Vec<[f64; 3]> = s.iter().map(|x| x.a_g).collect();
            println!(
                "{placement:?} {:?}",
                pns_station::algo::steps::threshold_range(&a, 10, 100)
            );
        }
    }
}
