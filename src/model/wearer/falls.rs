//! The falls a wearer's unit reported (0x05 FALL, protocol.md §2): one record per fall, its
//! repeats bringing "lying still for" and "moved again" up to date.
//!
//! **When it happened.** A FALL's header carries, like every message, the device time it was
//! sent; `still_s` counts the seconds lain still since the impact at that moment. While the
//! wearer has not moved again the impact was `still_s` before the sending; once they have,
//! `still_s` stops growing and that difference is a bound (the impact was earlier). Each copy's
//! estimate is put on the station's clock through the wearer's clock offset, and the earliest
//! kept, so a fall whose copies were held in the unit while it was out of range is shown at
//! the time it happened, not when it was heard.

use super::WearerState;
use crate::protocol::pns::{Fall, Message};

/// The falls kept per wearer (the unit keeps 8 unanswered; a few answered ones beside).
pub const FALLS_KEPT: usize = 16;
/// Two reports with the same `fall_id` whose units' boots (receive time − device time) are
/// this far apart are two falls: the unit rebooted and counts from 1 again, s (the clock
/// offset's own jump for a new clock).
pub const SAME_BOOT_WITHIN_S: f64 = super::OFFSET_JUMP_S;
/// This many steps, the first more than [`WALKED_AFTER_S`] after an impact, are walking again
/// (one step may be a struggle on the floor).
pub const WALKED_STEPS: usize = 3;

/// A step this long after an impact is walking again (the impact's own jolts and the
/// detector's seconds are before it), s.
pub const WALKED_AFTER_S: f64 = 5.0;

/// One fall as the station knows it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FallSeen {
    /// The station's own number for it, unique for the wearer (`fall_id` restarts at a
    /// reboot): what alerts refer to.
    pub serial: u64,
    /// The unit's number for it.
    pub fall_id: u16,
    /// When the unit that sent it booted, station clock (receive time − device time).
    pub boot_s: f64,
    /// When the impact happened, station clock (Unix s): the earliest estimate so far.
    pub impact_s: f64,
    /// Peak of the impact, g.
    pub impact_g: f64,
    /// How far the unit turned, degrees.
    pub tilt_deg: f64,
    /// Seconds lain still since the impact, as the latest copy said (255 = 255 or more).
    pub still_s: u8,
    /// When the wearer moved again (station clock), once a copy says so.
    pub moved_again_s: Option<f64>,
    /// When the first copy arrived, station clock.
    pub first_heard_s: f64,
    /// When the latest copy arrived.
    pub last_heard_s: f64,
    /// Copies received (the first and its repeats).
    pub copies: u32,
    /// Whether a copy came while the wearer still lay (its `still_s` times the impact
    /// exactly; copies sent after they moved only bound it).
    pub exact: bool,
    /// When the station last answered `FALL_ACK` for it (after a caregiver acknowledged it).
    pub answered_s: Option<f64>,
}

impl FallSeen {
    /// Seconds lain still, as far as the latest copy tells, growing with the time since it
    /// arrived while nobody has said the wearer moved (a unit that stopped repeating after
    /// 120 s does not make a person get up).
    #[must_use]
    pub fn lying_still_s(&self, now_s: f64) -> f64 {
        match self.moved_again_s {
            Some(t) => (t - self.impact_s).max(0.0),
            None => (now_s - self.impact_s).max(f64::from(self.still_s)),
        }
    }
}

impl WearerState {
    /// A FALL copy arrived at `t_s` (not a duplicate of one already taken in).
    pub(super) fn fall_heard(&mut self, t_s: f64, m: &Message, f: Fall) {
        let offset = self
            .offset_s
            .map_or(t_s - f64::from(m.header.time_ms) / 1000.0, |o| o.0);
        let sent_s = offset + f64::from(m.header.time_ms) / 1000.0;
        let impact_s = (sent_s - f64::from(f.still_s)).min(t_s);
        let moved = f.moved_again();
        // 255 is "255 or more": the impact was earlier still.
        let exact = !moved && f.still_s < u8::MAX;
        let rec = self
            .falls
            .iter_mut()
            .rev()
            .find(|r| r.fall_id == f.fall_id && (r.boot_s - offset).abs() < SAME_BOOT_WITHIN_S);
        if let Some(r) = rec {
            if !exact && r.exact {
                // The lying copy's time stands; a later bound does not move it.
            } else if exact && !r.exact {
                r.impact_s = impact_s;
                r.exact = true;
            } else {
                r.impact_s = r.impact_s.min(impact_s);
            }
            r.copies += 1;
            r.last_heard_s = r.last_heard_s.max(t_s);
            r.still_s = r.still_s.max(f.still_s);
            if moved && r.moved_again_s.is_none() {
                r.moved_again_s = Some(r.impact_s + f64::from(f.still_s));
            }
        } else {
            if self.falls.len() >= FALLS_KEPT {
                self.falls.remove(0);
            }
            self.fall_serial += 1;
            self.falls.push(FallSeen {
                serial: self.fall_serial,
                fall_id: f.fall_id,
                boot_s: offset,
                impact_s,
                impact_g: f64::from(f.impact_mg) / 1000.0,
                tilt_deg: f64::from(f.tilt_ddeg) / 10.0,
                still_s: f.still_s,
                moved_again_s: moved.then(|| impact_s + f64::from(f.still_s)),
                first_heard_s: t_s,
                last_heard_s: t_s,
                copies: 1,
                answered_s: None,
                exact,
            });
        }
    }

    /// A step was taken in: a wearer who walks ([`WALKED_STEPS`] steps, the first more than
    /// [`WALKED_AFTER_S`] after the impact) has moved again since every fall before it (the
    /// unit repeats a fall for 120 s only; steps say so later too).
    pub(super) fn walked_after_falls(&mut self) {
        let Some(last) = self.falls.iter().rposition(|r| r.moved_again_s.is_none()) else {
            return;
        };
        for k in 0..=last {
            let r = self.falls[k];
            if r.moved_again_s.is_some() {
                continue;
            }
            let from = self
                .steps
                .partition_point(|s| s.t_s <= r.impact_s + WALKED_AFTER_S);
            if self.steps.len() - from >= WALKED_STEPS {
                self.falls[k].moved_again_s = Some(self.steps[from].t_s);
            }
        }
    }

    /// The latest fall with this id (the one a copy just updated).
    #[must_use]
    pub fn fall(&self, fall_id: u16) -> Option<&FallSeen> {
        self.falls
            .iter()
            .filter(|r| r.fall_id == fall_id)
            .max_by(|a, b| a.last_heard_s.total_cmp(&b.last_heard_s))
    }

    /// The fall with this serial.
    #[must_use]
    pub fn fall_serial(&self, serial: u64) -> Option<&FallSeen> {
        self.falls.iter().rev().find(|r| r.serial == serial)
    }
}
