//! Checking a foot-switch record, the ground truth of a step count, against what feet can do.
//!
//! The Oxford optimisation walks take their true steps from two foot switches: a step is each
//! 0→1 change of either switch. A switch can *bounce* (close, open and close again as the heel
//! and then the forefoot land) and can *miss* a landing (a soft or tilted footfall that never
//! closes it). Walking itself says which is which, with no step detector involved:
//! * a foot lands once a stride, and between two of its landings it must swing through the air
//!   for most of that stride: a second closing of the same switch less than half that foot's
//!   own median stride after its last landing is a bounce, not a step;
//! * the feet take turns: the same foot landing twice in a row, within one and a half of its
//!   strides and with the other switch silent in between, means the other foot's landing was
//!   missed (that foot was not standing still while its partner took a whole stride).
//!
//! Both rules are in units of the walk's own stride, so they hold for a slow or a fast walker.
//! [`check`] counts both; `listed − bounces + missed` is the count the feet allow. The Oxford
//! `stepcounter.csv` files are read by [`crate::recording::read_stepcounter`].

/// What a foot-switch record holds, checked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SwitchCheck {
    /// Every 0→1 change of either switch: the count a truth file lists.
    pub listed: usize,
    /// Closings of a switch within half a stride of that foot's last landing.
    pub bounces: usize,
    /// Landings of the other foot that its switch never recorded.
    pub missed: usize,
}

impl SwitchCheck {
    /// The steps the two feet allow: the listed ones, less the bounces, plus the missed.
    #[must_use]
    pub fn checked(&self) -> usize {
        self.listed - self.bounces + self.missed
    }
}

/// A closing of a switch is a bounce when it comes less than this share of the foot's own
/// median stride after its last landing.
const BOUNCE_SHARE: f64 = 0.5;
/// The same foot landing twice in a row within this many of its strides means the other foot's
/// landing went unrecorded (longer is a pause, a turn on the spot, the walk's end).
const MISSED_WITHIN: f64 = 1.5;

/// Checks the landings (0→1 times, s) of each foot.
#[must_use]
pub fn check(feet: [&[f64]; 2]) -> SwitchCheck {
    let listed = feet[0].len() + feet[1].len();
    let mut bounces = 0;
    let mut kept: Vec<(f64, usize)> = Vec::with_capacity(listed);
    let mut strides = [0.0; 2];
    for (foot, times) in feet.iter().enumerate() {
        let mut gaps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        gaps.sort_by(f64::total_cmp);
        strides[foot] = gaps.get(gaps.len() / 2).copied().unwrap_or(f64::INFINITY);
        let mut last = f64::NEG_INFINITY;
        for &t in *times {
            if t - last < BOUNCE_SHARE * strides[foot] {
                bounces += 1;
            } else {
                kept.push((t, foot));
                last = t;
            }
        }
    }
    kept.sort_by(|a, b| a.0.total_cmp(&b.0));
    let missed = kept
        .windows(2)
        .filter(|w| w[0].1 == w[1].1 && w[1].0 - w[0].0 < MISSED_WITHIN * strides[w[0].1])
        .count();
    SwitchCheck {
        listed,
        bounces,
        missed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A walk of `n` strides of `stride` s, the feet half a stride apart.
    fn walk(n: usize, stride: f64) -> [Vec<f64>; 2] {
        let left = (0..n).map(|k| k as f64 * stride).collect();
        let right = (0..n).map(|k| (k as f64 + 0.5) * stride).collect();
        [left, right]
    }

    #[test]
    fn a_clean_walk_is_as_listed() {
        let [l, r] = walk(50, 1.1);
        let c = check([&l, &r]);
        assert_eq!(
            c,
            SwitchCheck {
                listed: 100,
                bounces: 0,
                missed: 0
            }
        );
        assert_eq!(c.checked(), 100);
    }

    #[test]
    fn a_switch_that_closes_twice_on_one_landing_is_one_step() {
        let [mut l, r] = walk(50, 1.1);
        for k in [5, 20, 33] {
            l.push(l[k] + 0.27);
        }
        l.sort_by(f64::total_cmp);
        let c = check([&l, &r]);
        assert_eq!((c.listed, c.bounces, c.missed), (103, 3, 0));
        assert_eq!(c.checked(), 100);
    }

    #[test]
    fn a_landing_the_switch_missed_is_counted() {
        let [l, mut r] = walk(50, 1.1);
        r.remove(30);
        r.remove(10);
        let c = check([&l, &r]);
        assert_eq!((c.listed, c.bounces, c.missed), (98, 0, 2));
        assert_eq!(c.checked(), 100);
    }

    #[test]
    fn a_pause_is_not_a_missed_landing() {
        // Twenty strides, the left foot steps up to the right and stands 5 s, then twenty more.
        let [l, r] = walk(20, 1.0);
        let mut l2 = l.clone();
        l2.push(20.0);
        l2.extend(l.iter().map(|t| t + 25.0));
        let r2: Vec<f64> = r
            .iter()
            .chain(r.iter().map(|t| t + 25.0).collect::<Vec<_>>().iter())
            .copied()
            .collect();
        let c = check([&l2, &r2]);
        assert_eq!(c.missed, 0, "{c:?}");
        assert_eq!(c.bounces, 0);
    }
}
