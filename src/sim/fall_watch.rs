//! The unit's fall watch (protocol.md §2, 0x05 FALL): the fall detector on the high-g
//! accelerometer, and the FALL copies it owes the station.
//!
//! * a fall found is sent at once, then every [`REPEAT_S`] with the same `fall_id`, `still_s`
//!   and the moved-again flag brought up to date, until the station answers `FALL_ACK` for it or
//!   [`REPEAT_FOR_S`] have passed;
//! * the last [`KEPT`] falls the station has not answered are kept: one no copy of which a
//!   beacon heard (the radio's acknowledgement) is sent again when a message next gets through,
//!   like the stored ACTIVITY minutes, and repeated from then as a new one is;
//! * the wearer has moved again once the magnitude has left its lying value by more than the
//!   detector's `still_g`, or the unit has turned more than [`MOVED_TURN_DEG`] from where it
//!   landed, for [`MOVED_FOR_S`] together.

use std::collections::VecDeque;

use crate::algo::Sample;
use crate::algo::falls::{Detector, Params, angle_deg};
use crate::protocol::pns::{FALL_MOVED, FALL_TILT_MAX, Fall};

/// Between two copies of an unanswered fall, s.
pub const REPEAT_S: f64 = 10.0;
/// How long an unanswered fall is repeated, s.
pub const REPEAT_FOR_S: f64 = 120.0;
/// Unanswered falls kept.
pub const KEPT: usize = 8;
/// Turned this far from the landing: moving again, degrees.
pub const MOVED_TURN_DEG: f64 = 30.0;
/// Moving for this long together: moving again, s.
pub const MOVED_FOR_S: f64 = 0.5;

/// One fall the unit owes the station.
#[derive(Clone, Copy, Debug)]
struct Owed {
    fall: Fall,
    /// Device time of the impact, s.
    impact_s: f64,
    /// Lying: the resting magnitude and the orientation after the landing.
    rest_g: f64,
    lying: [f64; 3],
    /// Device time the wearer moved again.
    moved_s: Option<f64>,
    /// Moving since (not yet long enough).
    moving_since: Option<f64>,
    /// When the next repeat is due; `None` once repeating is over.
    next_s: Option<f64>,
    /// Repeating goes on until this device time (120 s from the first copy, or from a copy
    /// sent again when the link returned).
    until_s: f64,
    /// A beacon heard a copy.
    delivered: bool,
    /// The station answered `FALL_ACK`.
    answered: bool,
}

/// The unit's fall watch.
#[derive(Clone, Debug)]
pub struct FallWatch {
    detector: Detector,
    params: Params,
    next_id: u16,
    owed: VecDeque<Owed>,
}

impl Default for FallWatch {
    fn default() -> Self {
        let params = Params::default();
        Self {
            detector: Detector::new(params),
            params,
            next_id: 1,
            owed: VecDeque::new(),
        }
    }
}

impl FallWatch {
    /// One high-g sample at device time `t_s`; the FALL bodies due now (a new fall, and
    /// repeats).
    pub fn sample(&mut self, t_s: f64, a_g: [f64; 3], out: &mut Vec<Fall>) {
        let s = Sample { t_s, a_g };
        let m = crate::algo::norm2(a_g).sqrt();
        let still_g = self.params.still_g;
        for o in &mut self.owed {
            if o.moved_s.is_some() || t_s < o.impact_s + self.params.after_s.1 {
                continue;
            }
            let turned = angle_deg(o.lying, a_g);
            let moving = (m - o.rest_g).abs() > still_g || turned > MOVED_TURN_DEG;
            match (moving, o.moving_since) {
                (true, None) => o.moving_since = Some(t_s),
                (true, Some(since)) if t_s - since >= MOVED_FOR_S => {
                    o.moved_s = Some(since);
                    // Said at once: the station may stop worrying.
                    o.next_s = o.next_s.map(|_| t_s);
                }
                (false, _) => o.moving_since = None,
                _ => {}
            }
        }
        if let Some(f) = self.detector.push(s) {
            self.found(t_s, &f);
        }
        for o in &mut self.owed {
            let Some(due) = o.next_s else { continue };
            if o.answered || t_s >= o.until_s {
                o.next_s = None;
                continue;
            }
            if t_s >= due {
                o.next_s = Some(t_s + REPEAT_S);
                out.push(body(o, t_s));
            }
        }
    }

    fn found(&mut self, t_s: f64, f: &crate::algo::falls::Fall) {
        let lying = f.lying_g;
        let fall = Fall {
            fall_id: self.next_id,
            impact_mg: (f.impact_g * 1000.0).round().clamp(0.0, 65535.0) as u16,
            tilt_ddeg: ((f.tilt_deg * 10.0).round() as u16).min(FALL_TILT_MAX),
            still_s: 0,
            flags: 0,
        };
        self.next_id = self.next_id.wrapping_add(1);
        if self.owed.len() >= KEPT {
            // (Answered ones have left already.)
            self.owed.pop_front();
        }
        self.owed.push_back(Owed {
            fall,
            impact_s: f.t_s,
            rest_g: crate::algo::norm2(lying).sqrt(),
            lying,
            moved_s: None,
            moving_since: None,
            next_s: Some(t_s),
            until_s: t_s + REPEAT_FOR_S,
            delivered: false,
            answered: false,
        });
    }

    /// The station answered `FALL_ACK` for `fall_id`: no more copies of it.
    pub fn answered(&mut self, fall_id: u16) {
        for o in self.owed.iter_mut().filter(|o| o.fall.fall_id == fall_id) {
            o.answered = true;
            o.next_s = None;
        }
        self.owed.retain(|o| !o.answered);
    }

    /// A beacon heard a copy of `fall_id` (the radio's acknowledgement).
    pub fn delivered(&mut self, fall_id: u16) {
        for o in self.owed.iter_mut().filter(|o| o.fall.fall_id == fall_id) {
            o.delivered = true;
        }
    }

    /// After a message got through at device time `t_s`: the falls no copy of which was
    /// heard and that are not being repeated, to send again now; each is repeated again from
    /// now (the station learns whether the wearer still lies).
    pub fn resends(&mut self, t_s: f64) -> Vec<Fall> {
        let mut out = Vec::new();
        for o in self
            .owed
            .iter_mut()
            .filter(|o| !o.delivered && !o.answered && o.next_s.is_none())
        {
            o.next_s = Some(t_s + REPEAT_S);
            o.until_s = t_s + REPEAT_FOR_S;
            out.push(body(o, t_s));
        }
        out
    }

    /// Falls not yet answered.
    #[must_use]
    pub fn unanswered(&self) -> usize {
        self.owed.iter().filter(|o| !o.answered).count()
    }
}

/// A copy of `o` sent at device time `t_s`.
fn body(o: &Owed, t_s: f64) -> Fall {
    let until = o.moved_s.unwrap_or(t_s);
    let still = (until - o.impact_s).clamp(0.0, 255.0);
    Fall {
        still_s: still.floor() as u8,
        flags: if o.moved_s.is_some() { FALL_MOVED } else { 0 },
        ..o.fall
    }
}
