//! Checking a foot-switch record, the ground truth of a step count, against what feet can do.
//!
//! The Oxford optimisation walks take their true steps from two foot switches: a step is each
//! 0→1 change of either switch. A switch can *chatter* (open for an instant in the middle of a
//! foot's contact and close again) and can *miss* a landing (a soft or tilted footfall that
//! never closes it). Walking itself says which is which, with no step detector involved:
//! * between two landings a foot swings through the air, which takes a good part of its stride
//!   (in the shared walks no switch that opened for a real swing was open less than 0.24 s,
//!   most 0.6–0.8 s): a closing after the switch was open for less than a third of that foot's
//!   median opening is a bounce of the contact before, not a step (in the swinging-arm walk
//!   the switch then opened for one sample, 90 ms, and no real swing was shorter than 0.54 s);
//! * a switch can close for an instant early in a swing and open again with no stance after
//!   it (push-off chatter, or the toe touching): a *scuff* here. A closing after the switch
//!   was open for less than half the foot's median opening, that opens again within half the
//!   foot's median contact, is no step: neither the swing before it nor the stance it would
//!   begin is long enough for one (in the front-pocket walk one switch opened for 0.19–0.20 s,
//!   closed for one 0.1 s sample and opened again, five times, each 0.3–0.4 s before that foot's
//!   next landing; the bounce rule's third, 0.195 s, caught two and let three
//!   through);
//! * the feet take turns: the same foot landing twice in a row, within one and a half of its
//!   median strides and with the other switch silent in between, means the other foot's
//!   landing was missed (that foot was not standing still while its partner took a whole
//!   stride).
//!
//! Every rule is in units of the walk's own gait, so they hold for a slow or a fast walker.
//! [`check`] counts each; `listed − bounces − scuffs + missed` is the count the feet allow.
//! The Oxford `stepcounter.csv` files are read by [`crate::recording::read_stepcounter`].

/// One closing of a foot's switch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Landing {
    /// When it closed, s.
    pub t_s: f64,
    /// How long it had been open before, s (infinite for the record's first closing).
    pub open_s: f64,
}

/// What a foot-switch record holds, checked.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SwitchCheck {
    /// Every 0→1 change of either switch: the count a truth file lists.
    pub listed: usize,
    /// Closings of a switch after it was open for less than a third of that foot's swing.
    pub bounces: usize,
    /// Touches of a swinging foot: a closing after less than half the foot's swing that
    /// lasts less than half its contact.
    pub scuffs: usize,
    /// Landings of the other foot that its switch never recorded.
    pub missed: usize,
}

impl SwitchCheck {
    /// The steps the two feet allow: the listed ones, less the bounces and scuffs, plus the
    /// missed.
    #[must_use]
    pub fn checked(&self) -> usize {
        (self.listed + self.missed).saturating_sub(self.bounces + self.scuffs)
    }
}

/// A closing is a bounce when the switch was open for less than this share of the foot's
/// median opening (its swing).
const BOUNCE_SHARE: f64 = 1.0 / 3.0;
/// A closing is a scuff when the switch was open for less than this share of the foot's
/// median opening and closed for less than this share of its median contact.
const SCUFF_SHARE: f64 = 0.5;
/// The same foot landing twice in a row within this many of its strides means the other foot's
/// landing went unrecorded (longer is a pause, a turn on the spot, the walk's end).
const MISSED_WITHIN: f64 = 1.5;

fn median(mut v: Vec<f64>) -> Option<f64> {
    v.sort_by(f64::total_cmp);
    v.get(v.len() / 2).copied()
}

/// Checks each foot's closings, in time order.
#[must_use]
pub fn check(feet: [&[Landing]; 2]) -> SwitchCheck {
    let listed = feet[0].len() + feet[1].len();
    let (mut bounces, mut scuffs) = (0, 0);
    let mut kept: Vec<(f64, usize)> = Vec::with_capacity(listed);
    let mut strides = [f64::INFINITY; 2];
    for (foot, landings) in feet.iter().enumerate() {
        let finite = |v: f64| v.is_finite().then_some(v);
        let swing = median(landings.iter().filter_map(|l| finite(l.open_s)).collect());
        // A landing's contact lasts until the switch opens before the next one (unknown for
        // the last).
        let contact: Vec<f64> = landings
            .iter()
            .enumerate()
            .map(|(k, l)| {
                landings
                    .get(k + 1)
                    .map_or(f64::INFINITY, |n| n.t_s - n.open_s - l.t_s)
            })
            .collect();
        let stance = median(contact.iter().copied().filter_map(finite).collect());
        let (swing, stance) = (swing.unwrap_or(0.0), stance.unwrap_or(0.0));
        let before = kept.len();
        for (l, c) in landings.iter().zip(&contact) {
            if l.open_s < BOUNCE_SHARE * swing {
                bounces += 1;
            } else if l.open_s < SCUFF_SHARE * swing && *c < SCUFF_SHARE * stance {
                scuffs += 1;
            } else {
                kept.push((l.t_s, foot));
            }
        }
        strides[foot] = median(kept[before..].windows(2).map(|w| w[1].0 - w[0].0).collect())
            .unwrap_or(f64::INFINITY);
    }
    kept.sort_by(|a, b| a.0.total_cmp(&b.0));
    let missed = kept
        .windows(2)
        .filter(|w| w[0].1 == w[1].1 && w[1].0 - w[0].0 < MISSED_WITHIN * strides[w[0].1])
        .count();
    SwitchCheck {
        listed,
        bounces,
        scuffs,
        missed,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A walk of `n` strides of `stride` s, the feet half a stride apart, each switch open for
    /// 40 % of the stride before it closes.
    fn walk(n: usize, stride: f64) -> [Vec<Landing>; 2] {
        let foot = |shift: f64| {
            (0..n)
                .map(|k| Landing {
                    t_s: (k as f64 + shift) * stride,
                    open_s: if k == 0 { f64::INFINITY } else { 0.4 * stride },
                })
                .collect()
        };
        [foot(0.0), foot(0.5)]
    }

    fn chatter(foot: &mut Vec<Landing>, at: usize) {
        // Open for one 90 ms sample in the middle of a contact, then closed again.
        let t = foot[at].t_s + 0.27;
        foot.insert(
            at + 1,
            Landing {
                t_s: t,
                open_s: 0.09,
            },
        );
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
                scuffs: 0,
                missed: 0
            }
        );
        assert_eq!(c.checked(), 100);
    }

    #[test]
    fn a_switch_that_chatters_on_one_landing_is_one_step() {
        let [mut l, r] = walk(50, 1.1);
        for k in [33, 20, 5] {
            chatter(&mut l, k);
        }
        let c = check([&l, &r]);
        assert_eq!((c.listed, c.bounces, c.missed), (103, 3, 0));
        assert_eq!(c.checked(), 100);
    }

    /// The foot of `walk` touches the floor for 0.1 s 0.15 s into the swing before landing
    /// `at`, and swings on: three openings and a closing where one opening was.
    fn scuff(foot: &mut Vec<Landing>, at: usize) {
        let open = foot[at].open_s;
        let from = foot[at].t_s - open;
        foot.insert(
            at,
            Landing {
                t_s: from + 0.15,
                open_s: 0.15,
            },
        );
        foot[at + 1].open_s = open - 0.15 - 0.1;
    }

    #[test]
    fn a_switch_that_closes_for_an_instant_in_a_swing_takes_one_step() {
        // The touch's opening is over a third of the swing, so it is no bounce, and the
        // landing after it opened for less than half a swing but stands: one step each (without
        // the scuff rule the touch counts, and makes a landing of the other foot missed).
        let [l, mut r] = walk(50, 1.1);
        for k in [40, 22, 7] {
            scuff(&mut r, k);
        }
        let c = check([&l, &r]);
        assert_eq!(
            (c.listed, c.bounces, c.scuffs, c.missed),
            (103, 0, 3, 0),
            "{c:?}"
        );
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
        let later = |v: &[Landing]| -> Vec<Landing> {
            v.iter()
                .map(|x| Landing {
                    t_s: x.t_s + 25.0,
                    ..*x
                })
                .collect()
        };
        let mut l2 = l.clone();
        l2.push(Landing {
            t_s: 20.0,
            open_s: 0.4,
        });
        l2.extend(later(&l));
        let r2: Vec<Landing> = r.iter().copied().chain(later(&r)).collect();
        let c = check([&l2, &r2]);
        assert_eq!((c.bounces, c.missed), (0, 0), "{c:?}");
    }

    #[test]
    fn a_walk_that_changes_pace_keeps_every_landing() {
        // 60 strides of 2 s, then 40 of 0.95 s: the fast swings are far longer than chatter.
        let [l, r] = walk(60, 2.0);
        let [fl, fr] = walk(40, 0.95);
        let on = |a: Vec<Landing>, b: Vec<Landing>| -> Vec<Landing> {
            let mut v = a;
            v.extend(b.into_iter().map(|x| Landing {
                t_s: x.t_s + 121.0,
                open_s: if x.open_s.is_finite() { x.open_s } else { 0.38 },
            }));
            v
        };
        let (l, r) = (on(l, fl), on(r, fr));
        let c = check([&l, &r]);
        assert_eq!((c.listed, c.bounces, c.missed), (200, 0, 0), "{c:?}");
    }

    #[test]
    fn nothing_one_foot_or_one_landing_is_taken_as_it_is() {
        assert_eq!(check([&[], &[]]), SwitchCheck::default());
        let [l, _] = walk(10, 1.0);
        let c = check([&l, &[]]);
        assert_eq!((c.listed, c.bounces), (10, 0));
        let one = [Landing {
            t_s: 3.0,
            open_s: f64::INFINITY,
        }];
        assert_eq!(check([&one, &[]]).checked(), 1);
        // Fields set by hand cannot make the count underflow.
        let odd = SwitchCheck {
            listed: 1,
            bounces: 3,
            scuffs: 0,
            missed: 0,
        };
        assert_eq!(odd.checked(), 0);
    }
}
