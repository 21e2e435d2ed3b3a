//! A session's falls: the `FALL_ACK` its unit is owed once a caregiver has acknowledged it,
//! and acknowledging one with who and what it was.

use super::{Feed, Session};
use crate::model::alerts::{AlertKey, AlertKind, FallCause};
use crate::protocol::pns::{Body, FallAck};

impl Session {
    /// Each tick: answers `FALL_ACK` for each acknowledged fall whose unit has sent it since
    /// the last answer (the first answer may be lost).
    pub(super) fn answer_falls(&mut self) {
        if matches!(self.feed, Feed::Log(_) | Feed::None(_)) {
            return;
        }
        let Some(st) = self.feed.live_station() else {
            return;
        };
        let mut owed = Vec::new();
        for a in st.alerts.list.iter().filter(|a| a.kind == AlertKind::Fall) {
            let (Some(f), Some(id)) = (&a.fall, a.subject.wearer()) else {
                continue;
            };
            let Some(rec) = st.wearers.get(&id).and_then(|w| w.fall_serial(f.serial)) else {
                continue;
            };
            if a.acked_s.is_some() && rec.answered_s.is_none_or(|s| rec.last_heard_s > s) {
                owed.push((id, f.fall_id, f.serial));
            }
        }
        let now = self.feed.live_now_unix_s();
        for (id, fall_id, serial) in owed {
            let frame_id = self.next_frame_id;
            self.next_frame_id = self.next_frame_id.checked_add(1).unwrap_or(1);
            let sent = self
                .feed
                .send_down(id, frame_id, Body::FallAck(FallAck { fall_id }));
            if let Err(e) = &sent {
                self.alert_message = format!("FALL_ACK not sent: {e}");
            }
            // Marked either way: the next copy from the unit asks again.
            if let Some(rec) = self
                .feed
                .station_mut()
                .and_then(|st| st.wearers.get_mut(&id))
                .and_then(|w| w.falls.iter_mut().rev().find(|r| r.serial == serial))
            {
                rec.answered_s = Some(now);
            }
        }
    }

    /// Acknowledges a fall alert as `by`, who found it was `cause` (journaled with both; the
    /// unit is answered `FALL_ACK` at the next tick).
    pub fn acknowledge_fall(&mut self, key: AlertKey, by: &str, cause: FallCause) {
        if let Some(st) = self.feed.station_mut() {
            st.alerts.fall_answered(key, by, cause);
        }
        self.acknowledge_as(key, by);
    }
}
