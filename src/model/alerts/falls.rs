//! Fall alerts: raised from the unit's FALL (at the impact's time), brought up to date by its
//! repeats ("lying still for", "moved again"), raised again every `fall_remind_min` and
//! escalated after `fall_escalate_min` while nobody acknowledges them.
//!
//! A fall alert is ongoing while the wearer lies (it clears when the unit says they moved
//! again), and needs a caregiver until acknowledged, whether or not they got up. A second fall
//! of the same wearer ends the first's ongoing part.

use super::{Alert, AlertKind, Alerts, BTreeMap, FallAlert, FallCause, Subject, WearerState};
use crate::model::wearer::falls::FallSeen;

impl Alerts {
    /// A FALL copy about `fall_id` was taken into `w`.
    pub(super) fn fall_heard(
        &mut self,
        t_s: f64,
        w: &WearerState,
        fall_id: u16,
        rooms: &[crate::algo::rooms::Room],
    ) {
        let Some(rec) = w.fall(fall_id).copied() else {
            return;
        };
        let who = Subject::Wearer(w.config.id);
        let zone = self.zone.clone();
        if let Some(a) = self.fall_alert_mut(who, rec.serial) {
            if let Some(f) = &mut a.fall {
                f.still_s = rec.lying_still_s(t_s);
                f.moved_again_s = rec.moved_again_s;
            }
            a.detail = fall_words(&zone, a, &rec);
            // Only this fall's own ongoing part ends (a second fall may be ongoing now).
            if let Some(moved) = rec.moved_again_s
                && a.cleared_s.is_none()
            {
                self.clear(who, AlertKind::Fall, moved);
            }
            return;
        }
        let newer = self
            .ongoing(who, AlertKind::Fall)
            .is_some_and(|a| a.raised_s > rec.impact_s);
        let mut alert = Alert {
            kind: AlertKind::Fall,
            subject: who,
            raised_s: rec.impact_s,
            cleared_s: None,
            acked_s: None,
            acked_by: String::new(),
            detail: String::new(),
            fall: Some(FallAlert {
                serial: rec.serial,
                fall_id,
                impact_g: rec.impact_g,
                tilt_deg: rec.tilt_deg,
                heard_s: t_s,
                still_s: rec.lying_still_s(t_s),
                moved_again_s: rec.moved_again_s,
                reminders: 0,
                escalated_s: None,
                by: String::new(),
                cause: None,
                place: place_of(w, rec.impact_s, rooms),
                worded_acked: false,
            }),
        };
        alert.detail = fall_words(&zone, &alert, &rec);
        if newer {
            // An older fall heard after a newer one (kept in the unit while out of range):
            // listed, needing a caregiver, its lying over by the newer fall at the latest.
            let until = self
                .ongoing(who, AlertKind::Fall)
                .map_or(rec.impact_s, |a| a.raised_s);
            alert.cleared_s = Some(rec.moved_again_s.unwrap_or(until).min(until));
            self.push_closed(alert);
            return;
        }
        self.clear(who, AlertKind::Fall, rec.impact_s);
        self.raise(who, AlertKind::Fall, rec.impact_s, String::new());
        if let Some(a) = self.list.last_mut() {
            *a = alert;
        }
        if let Some(moved) = rec.moved_again_s {
            self.clear(who, AlertKind::Fall, moved);
        }
    }

    fn fall_alert_mut(&mut self, who: Subject, serial: u64) -> Option<&mut Alert> {
        self.list.iter_mut().rev().find(|a| {
            a.kind == AlertKind::Fall
                && a.subject == who
                && a.fall.as_ref().is_some_and(|f| f.serial == serial)
        })
    }

    /// Fall alerts as of `t_s`: "lying still for" grows, reminders and escalation fall due;
    /// an acknowledged fall's lying is over (someone is with them). Returns when the next of
    /// these is due.
    pub(super) fn falls_tick(&mut self, t_s: f64, wearers: &BTreeMap<u16, WearerState>) -> f64 {
        let (remind, escalate) = (self.rules.fall_remind_min, self.rules.fall_escalate_min);
        let zone = self.zone.clone();
        let mut next = f64::INFINITY;
        let mut over = Vec::new();
        for a in self.list.iter_mut().filter(|a| a.kind == AlertKind::Fall) {
            let Some(f) = a.fall.as_mut() else { continue };
            if a.acked_s.is_some() && a.cleared_s.is_some() && f.worded_acked {
                continue; // done with
            }
            if a.acked_s.is_none() {
                let waited = t_s - f.heard_s;
                if remind > 0 {
                    let every = f64::from(remind) * 60.0;
                    let due = (waited / every).floor().max(0.0) as u32;
                    f.reminders = f.reminders.max(due);
                    next = next.min(f.heard_s + f64::from(f.reminders + 1) * every);
                }
                if escalate > 0 && f.escalated_s.is_none() {
                    let at = f.heard_s + f64::from(escalate) * 60.0;
                    if t_s >= at {
                        f.escalated_s = Some(at);
                    } else {
                        next = next.min(at);
                    }
                }
            }
            let Some(rec) = a
                .subject
                .wearer()
                .and_then(|id| wearers.get(&id))
                .and_then(|w| w.fall_serial(f.serial))
                .copied()
            else {
                // Its record is gone (a wearer's oldest falls make room, a wearer removed):
                // what the acknowledgement ended leaves its words all the same.
                if a.acked_s.is_some() && !f.worded_acked {
                    a.detail = a.detail.replacen(ESCALATED, "", 1);
                    f.worded_acked = true;
                }
                continue;
            };
            // The count stops when someone came.
            f.still_s = rec.lying_still_s(a.acked_s.map_or(t_s, |k| k.min(t_s)));
            f.moved_again_s = rec.moved_again_s;
            a.detail = fall_words(&zone, a, &rec);
            if let Some(f) = a.fall.as_mut() {
                f.worded_acked = a.acked_s.is_some();
            }
            match (rec.moved_again_s, a.acked_s) {
                (Some(m), _) if a.cleared_s.is_none() => over.push((a.subject, m)),
                (None, Some(k)) if a.cleared_s.is_none() => over.push((a.subject, k)),
                // "Lying still for" is shown to the second.
                (None, None) => next = next.min(t_s + 1.0),
                _ => {}
            }
        }
        for (who, m) in over {
            self.clear(who, AlertKind::Fall, m);
        }
        next
    }

    /// Records who acknowledged the fall alert raised at `raised_ms` for `wearer`, and what
    /// they found; false when there is no such alert.
    pub fn fall_answered(&mut self, key: super::AlertKey, by: &str, cause: FallCause) -> bool {
        let Some(a) = self.list.iter_mut().find(|a| a.key() == key) else {
            return false;
        };
        let Some(f) = a.fall.as_mut() else {
            return false;
        };
        by.trim().clone_into(&mut f.by);
        f.cause = Some(cause);
        true
    }
}

/// Where `w` was at `t_s`, in words: the room of the site its track was in then (its last
/// point before), else the position.
fn place_of(w: &WearerState, t_s: f64, rooms: &[crate::algo::rooms::Room]) -> Option<String> {
    let &(_, e, n) = w
        .track
        .iter()
        .rev()
        .find(|p| p.0 <= t_s)
        .or_else(|| w.track.first())?;
    if rooms.is_empty() {
        return Some(format!("near {e:.1} m east, {n:.1} m north"));
    }
    Some(match crate::algo::rooms::room_at(rooms, e, n) {
        Some(r) => format!("in {}", rooms[r].name),
        None => format!("outside every room, near {e:.1} m east, {n:.1} m north"),
    })
}

/// A fall alert in words: when, how hard, and how the wearer is now.
fn fall_words(zone: &crate::days::Zone, a: &Alert, rec: &FallSeen) -> String {
    let Some(f) = &a.fall else {
        return String::new();
    };
    let when = if rec.exact { "at" } else { "by" };
    let over = if rec.exact || rec.moved_again_s.is_some() {
        ""
    } else {
        "over "
    };
    let now = match rec.moved_again_s {
        Some(_) => format!("moved again after {}", seconds(f.still_s)),
        None if a.acked_s.is_some() => {
            format!(
                "had lain still for {} when acknowledged",
                seconds(f.still_s)
            )
        }
        // The unit repeats for 120 s: past its last copy, the count goes on from the station.
        None if f.still_s - f64::from(rec.still_s) > QUIET_S => format!(
            "lying still for {over}{} (last word from the unit at {})",
            seconds(f.still_s),
            zone.hms(rec.last_heard_s)
        ),
        None => format!("lying still for {over}{}", seconds(f.still_s)),
    };
    let escalated = if f.escalated_s.is_some() && a.acked_s.is_none() {
        ESCALATED
    } else {
        ""
    };
    let place = f
        .place
        .as_deref()
        .map(|p| format!(" {p}"))
        .unwrap_or_default();
    format!(
        "{escalated}fell{place} {when} {} ({:.1} g, turned {:.0}°), {now}",
        zone.hms(rec.impact_s),
        rec.impact_g,
        rec.tilt_deg
    )
}

/// The words that open a fall nobody acknowledged in time.
const ESCALATED: &str = "ESCALATED: nobody has acknowledged it. ";

/// Past the unit's latest word by more than its repeat interval and a margin, s.
const QUIET_S: f64 = 15.0;

/// Seconds as a caregiver reads them: "40 s", "3 min 5 s", "4 h 10 min".
fn seconds(s: f64) -> String {
    let s = s.max(0.0).round() as u64;
    match s {
        0..60 => format!("{s} s"),
        60..3600 => format!("{} min {} s", s / 60, s % 60),
        _ => format!("{} h {} min", s / 3600, (s % 3600) / 60),
    }
}
