//! A wearer's clock as the station learns it from the device times of its messages, and
//! the messages not to be believed for their time or their steps ([`crate::model::trust`]).

use super::{
    Body, Message, OFFSET_CREEP, OFFSET_JUMP_S, OFFSET_LATE_S, OFFSET_NEW_CLOCK_S, WearerState,
};

impl WearerState {
    /// Why a message received at `t_s` is not to be believed, if it is not
    /// ([`crate::model::trust`]): an old one sent again, or a step count or move no one can make.
    pub(super) fn refusal(&self, t_s: f64, m: &Message) -> Option<crate::model::trust::Refusal> {
        use crate::model::trust::{
            MAX_CADENCE_HZ, MAX_STRIDE_M, POSITION_SLACK_M, REPLAY_LATE_S, Refusal, STEP_SLACK,
            replayed,
        };
        let boot = t_s - f64::from(m.header.time_ms) / 1000.0;
        // Late beyond any delay, or early (a boot before the unit's clock): another boot's
        // message, and not one after a reboot.
        if let (Some((o, at)), Some(last_seq), Some(last_seen)) =
            (self.offset_s, self.last_seq, self.last_seen_s)
            && replayed(
                boot,
                o + OFFSET_CREEP * (t_s - at).max(0.0),
                m.header.seq,
                last_seq,
                last_seen,
            )
        {
            return Some(Refusal::Replayed);
        }
        if let (Body::Step(s), Some(prev)) = (&m.body, self.steps.last())
            && s.step_total > prev.step_total
        {
            // The time between the two by the unit's clock (a burst delivers minutes of
            // steps at once), but no more than a message can be late by.
            let received = (t_s - prev.t_s).max(0.0);
            let device = self.last_step_device_s.map_or(received, |d| {
                let dt = f64::from(m.header.time_ms) / 1000.0 - d;
                if dt >= 0.0 { dt } else { received }
            });
            let dt = device.min(received + REPLAY_LATE_S);
            let steps = f64::from(s.step_total - prev.step_total);
            let moved = (f64::from(s.east_cm) / 100.0 - prev.onboard.0)
                .hypot(f64::from(s.north_cm) / 100.0 - prev.onboard.1);
            if steps > MAX_CADENCE_HZ * dt + STEP_SLACK
                || moved > MAX_STRIDE_M * steps + POSITION_SLACK_M
            {
                return Some(Refusal::Implausible);
            }
        }
        None
    }

    /// Learns the unit's clock from a message received at `t_s` stamped `device_s`. A message
    /// is only ever late (the radio, a beacon's queue, a busy port, a reconnect), never early,
    /// so the smallest receive − device difference is the truest: the offset follows a
    /// smaller one at once and a larger one only as fast as a unit's crystal can drift
    /// ([`OFFSET_CREEP`]); a jump of more than [`OFFSET_JUMP_S`] is a reboot or a wrapped
    /// clock, and is taken as it is.
    ///
    /// A unit that reboots soon after its last boot moves its clock by less than that: when
    /// every message for [`OFFSET_NEW_CLOCK_S`] of receive time has been later than the
    /// offset by more than [`OFFSET_LATE_S`], the least of them is the new clock (a burst of
    /// late messages arrives at one moment, and carries prompt ones at its end).
    pub(super) fn clock_offset(&mut self, t_s: f64, device_s: f64) {
        let sample = t_s - device_s;
        self.offset_s = Some(match self.offset_s {
            Some((o, at)) => {
                let crept = o + OFFSET_CREEP * (t_s - at).max(0.0);
                if (sample - crept).abs() > OFFSET_JUMP_S {
                    self.offset_above = None;
                    (sample, t_s)
                } else if sample > crept + OFFSET_LATE_S {
                    let (since, least) = self.offset_above.unwrap_or((t_s, sample));
                    let least = least.min(sample);
                    if t_s - since >= OFFSET_NEW_CLOCK_S {
                        self.offset_above = None;
                        (least, t_s)
                    } else {
                        self.offset_above = Some((since, least));
                        (crept, t_s)
                    }
                } else {
                    self.offset_above = None;
                    (sample.min(crept), t_s)
                }
            }
            None => (sample, t_s),
        });
    }
}
