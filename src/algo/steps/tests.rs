//! The default detector's unit tests, on made-up walks.

use super::*;

/// A walk at 2 steps/s, a 0.3 g bounce of the magnitude a step, but one step in ten
/// `soft` g (the backward swing of an arm), sampled at 100 Hz for 60 s.
fn limping_walk(soft: f64) -> Vec<Sample> {
    (0..6000)
        .map(|i| {
            let t = f64::from(i) / 100.0;
            let step = (t * 2.0).floor() as i64;
            let amp = if step % 10 == 5 { soft } else { 0.3 };
            let phase = (t * 2.0).fract();
            Sample {
                t_s: t,
                a_g: [
                    0.0,
                    0.0,
                    1.0 + amp * (2.0 * std::f64::consts::PI * phase).sin(),
                ],
            }
        })
        .collect()
}

#[test]
fn a_step_too_soft_to_trigger_between_two_that_did_is_counted_in_rhythm() {
    // 120 steps; the soft ones (0.03 g) do not reach the trigger.
    let n = default_steps(&limping_walk(0.03), StepParams::default()).len();
    assert!((117..=121).contains(&n), "{n} of 120");
    // Steps all alike count as they are (nothing is added).
    let even = default_steps(&limping_walk(0.3), StepParams::default()).len();
    assert!((117..=121).contains(&even), "{even} of 120");
}

#[test]
fn a_walk_that_slows_to_half_its_cadence_is_not_counted_double() {
    // 20 s at 2 steps/s, then 20 s at 1 step/s: 40 + 20 steps.
    let mut samples: Vec<Sample> = limping_walk(0.3)[..2000].to_vec();
    samples.extend((0..2000).map(|i| {
        let t = f64::from(i) / 100.0;
        let phase = t.fract();
        Sample {
            t_s: 20.0 + t,
            a_g: [
                0.0,
                0.0,
                1.0 + 0.3 * (2.0 * std::f64::consts::PI * phase).sin(),
            ],
        }
    }));
    let n = default_steps(&samples, StepParams::default()).len();
    assert!((57..=62).contains(&n), "{n} of 60");
}

/// 30 s at 50 Hz of 1 g plus `extra(t)` g, on one axis.
fn signal(extra: impl Fn(f64) -> f64) -> Vec<Sample> {
    (0..1500)
        .map(|i| {
            let t = f64::from(i) / 50.0;
            Sample {
                t_s: t,
                a_g: [0.0, 0.0, 1.0 + extra(t)],
            }
        })
        .collect()
}

/// `n` steps at 2 a second from `t0` s, a bounce of `amp` g each, at time `t`.
fn steps_at(t: f64, t0: f64, n: f64, amp: f64) -> f64 {
    if (t0..t0 + n * 0.5).contains(&t) {
        amp * (2.0 * std::f64::consts::PI * 2.0 * (t - t0)).sin()
    } else {
        0.0
    }
}

#[test]
fn jerks_of_the_unit_before_a_walk_are_not_its_steps() {
    // The phone put in a pocket: five jerks at no rhythm, then 40 steps from 4 s.
    let jerks = [0.5, 0.85, 1.7, 2.4, 2.75];
    let samples = signal(|t| {
        steps_at(t, 4.0, 40.0, 0.3)
            + jerks
                .iter()
                .map(|j| 0.3 * (-0.5 * ((t - j) / 0.06).powi(2)).exp())
                .sum::<f64>()
    });
    let n = default_steps(&samples, StepParams::default()).len();
    assert!((38..=41).contains(&n), "{n} of 40");
}

#[test]
fn a_walks_soft_last_steps_are_counted() {
    // 40 firm steps from 2 s, then two too soft to trigger (the walk slowing to a stop).
    let samples = signal(|t| steps_at(t, 2.0, 40.0, 0.3) + steps_at(t, 22.0, 2.0, 0.08));
    let n = default_steps(&samples, StepParams::default()).len();
    assert!((41..=43).contains(&n), "{n} of 42");
}

#[test]
fn a_pause_of_several_steps_adds_nothing() {
    // Walk 10 s, stand 3 s, walk 10 s, at 2 steps/s.
    let walk = limping_walk(0.3);
    let mut samples: Vec<Sample> = walk[..1000].to_vec();
    samples.extend((1000..1300).map(|i| Sample {
        t_s: f64::from(i) / 100.0,
        a_g: [0.0, 0.0, 1.0],
    }));
    samples.extend(walk[..1000].iter().map(|s| Sample {
        t_s: s.t_s + 13.0,
        ..*s
    }));
    let n = default_steps(&samples, StepParams::default()).len();
    assert!((37..=41).contains(&n), "{n} of 40");
}

#[test]
fn a_unit_turned_over_in_rhythm_before_a_walk_takes_no_steps() {
    // Picked up and turned upright over 3 s, jogged at the rhythm of steps as it turns (a
    // rhythm the stride rule cannot tell from a walk's), set still for 3 s, then 40 steps.
    let samples: Vec<Sample> = (0..1500)
        .map(|i| {
            let t = f64::from(i) / 50.0;
            let (bounce, tilt) = if t < 3.0 {
                (
                    steps_at(t, 0.0, 6.0, 0.3),
                    (1.0 - t / 3.0) * 90f64.to_radians(),
                )
            } else {
                (steps_at(t, 6.0, 40.0, 0.3), 0.0)
            };
            let g = 1.0 + bounce;
            Sample {
                t_s: t,
                a_g: [g * tilt.sin(), 0.0, g * tilt.cos()],
            }
        })
        .collect();
    let n = default_steps(&samples, StepParams::default()).len();
    assert!((39..=41).contains(&n), "{n} of 40");
    // The turn is what tells: without its rule the jogging counts.
    let any_turn = StepTuning {
        turn_deg: None,
        ..StepTuning::default()
    };
    let n = tuned_steps(&samples, StepParams::default(), any_turn).len();
    assert!(
        n >= 44,
        "{n}: the jogging was not taken for steps without the turn rule"
    );
}

#[test]
fn a_sample_with_a_number_missing_does_not_stop_the_count() {
    let mut samples = limping_walk(0.3);
    samples[1500].a_g[1] = f64::NAN;
    samples[3000].t_s = f64::NAN;
    samples[4500].a_g[2] = f64::INFINITY;
    let n = default_steps(&samples, StepParams::default()).len();
    assert!((117..=121).contains(&n), "{n} of 120");
}

/// A unit in a thigh pocket, the wearer sitting (the thigh level) until 3 s and standing up
/// over 0.8 s, walking `n` bounces 0.55 s apart from 3.5 s, as they rise.
fn sit_to_walk(n: usize) -> Vec<Sample> {
    let (t0, interval) = (3.5, 0.55);
    (0..(50.0 * (t0 + n as f64 * interval + 4.0)) as usize)
        .map(|i| {
            let t = i as f64 / 50.0;
            let tilt = 90f64.to_radians() * (1.0 - ((t - 3.0) / 0.8).clamp(0.0, 1.0));
            let bounce = if (t0..t0 + n as f64 * interval).contains(&t) {
                0.3 * (2.0 * std::f64::consts::PI * (t - t0) / interval).sin()
            } else {
                0.0
            };
            let g = 1.0 + bounce;
            Sample {
                t_s: t,
                a_g: [g * tilt.sin(), 0.0, g * tilt.cos()],
            }
        })
        .collect()
}

#[test]
fn a_walk_begun_while_standing_up_keeps_its_first_steps() {
    // The unit still turns as the walk begins, so its first onsets are let go; once it is
    // steady the look back takes them (a walk of five is lost: see docs/accuracy.md).
    let any_turn = StepTuning {
        turn_deg: None,
        ..StepTuning::default()
    };
    for n in [7, 8, 12, 30] {
        let samples = sit_to_walk(n);
        let with = default_steps(&samples, StepParams::default()).len();
        let without = tuned_steps(&samples, StepParams::default(), any_turn).len();
        assert_eq!(with, without, "{n} bounces");
        assert!(with + 1 >= n, "{with} of {n}");
    }
}
