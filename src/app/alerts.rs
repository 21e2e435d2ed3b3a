//! A session's alerts: acknowledging them, and journaling what a live feed's alerts do.

use super::{Feed, Session, alert_text};
use crate::model::alerts::{Alert, AlertKey, AlertKind};
use crate::record::journal::{JournalEntry, JournalEvent};

impl Session {
    /// Acknowledges every alert not yet acknowledged but falls: each of those is
    /// acknowledged alone, by someone with the wearer, saying what it was.
    pub fn acknowledge_all(&mut self) {
        let (keys, falls): (Vec<_>, usize) = self
            .feed
            .live_station()
            .map(|st| {
                let waiting: Vec<&Alert> = st.alerts.unacknowledged().collect();
                let falls = waiting.iter().filter(|a| a.kind == AlertKind::Fall).count();
                let keys = waiting
                    .iter()
                    .filter(|a| a.kind != AlertKind::Fall)
                    .map(|a| a.key())
                    .collect();
                (keys, falls)
            })
            .unwrap_or_default();
        let done = keys.len();
        for k in keys {
            self.acknowledge(k);
        }
        // Said, so a caregiver does not take the list for cleared.
        let them = |n: usize, one: &str, many: &str| {
            if n == 1 {
                format!("1 {one}")
            } else {
                format!("{n} {many}")
            }
        };
        self.alert_note = match (done, falls) {
            (0, 0) => "Nothing waits to be acknowledged.".to_owned(),
            (_, 0) => format!("Acknowledged {}.", them(done, "alert", "alerts")),
            (d, f) => format!(
                "{}{} still {}: a fall is acknowledged on its own card, by someone who is with \
                 the resident, saying what it was.",
                if d == 0 {
                    String::new()
                } else {
                    format!("Acknowledged {}; ", them(d, "alert", "alerts"))
                },
                them(f, "fall", "falls"),
                if f == 1 { "waits" } else { "wait" },
            ),
        };
    }

    /// Acknowledges an alert as the window's acknowledger (journaled for a live feed;
    /// beside the log for a replay).
    pub fn acknowledge(&mut self, key: AlertKey) {
        let by = self.acknowledger.clone();
        self.acknowledge_as(key, &by);
    }

    /// Acknowledges an alert by `by` (a caregiver's name; empty: not given).
    pub fn acknowledge_as(&mut self, key: AlertKey, by: &str) {
        // What was said of an earlier Acknowledge all is old news.
        self.alert_note.clear();
        if let Feed::Log(l) = &mut self.feed {
            // A failure stays said (a later success in the same Acknowledge all does not
            // hide it).
            if let Err(e) = l.acknowledge(key, by) {
                self.alert_message = e;
            }
            return;
        }
        let now = self.feed.live_now_unix_s();
        let Some(st) = self.feed.station_mut() else {
            return;
        };
        if !st.alerts.acknowledge_by(key, now, by) {
            return;
        }
        let entry = st
            .alerts
            .all()
            .find(|a| a.key() == key)
            .map(|a| JournalEntry::of(a, JournalEvent::Acknowledged, now));
        if let (Some(j), Some(e)) = (&mut self.journal, entry)
            && let Err(err) = j.append(&e)
        {
            self.alert_message = format!("acknowledged, but not saved: {err}");
        }
    }

    /// Journals what a live feed's alerts did since the last look; returns the alerts raised
    /// since then, in words (for desktop notifications). The first look only journals.
    pub fn watch_alerts(&mut self) -> Vec<String> {
        if matches!(self.feed, Feed::Log(_) | Feed::None(_)) {
            return Vec::new();
        }
        let Some(st) = self.feed.live_station() else {
            return Vec::new();
        };
        let first = !self.watch.looked;
        self.watch.looked = true;
        let mut entries = Vec::new();
        let mut fresh = Vec::new();
        for a in st.alerts.all() {
            let key = a.key();
            if self.watch.raised.insert(key) {
                entries.push(JournalEntry::of(a, JournalEvent::Raised, a.raised_s));
                if !first {
                    fresh.push(alert_text(st, a));
                    if a.kind == AlertKind::Fall {
                        self.fall_news += 1;
                    }
                }
            }
            if let Some(c) = a.cleared_s
                && self.watch.cleared.insert(key)
            {
                entries.push(JournalEntry::of(a, JournalEvent::Cleared, c));
            }
            // A fall nobody has acknowledged: raised again, and escalated, each once.
            if let Some(f) = &a.fall
                && a.acked_s.is_none()
            {
                let seen = self.watch.falls.entry(key).or_insert((0, false));
                if f.reminders > seen.0 {
                    seen.0 = f.reminders;
                    entries.push(JournalEntry::of(a, JournalEvent::Reminded, st.now_s));
                    if !first {
                        fresh.push(format!(
                            "{} (not acknowledged: raised again)",
                            alert_text(st, a)
                        ));
                        self.fall_news += 1;
                    }
                }
                if let Some(at) = f.escalated_s
                    && !seen.1
                {
                    seen.1 = true;
                    entries.push(JournalEntry::of(a, JournalEvent::Escalated, at));
                    if !first {
                        fresh.push(alert_text(st, a));
                        self.fall_news += 1;
                    }
                }
            }
        }
        // Those archived out of the live list are forgotten here too.
        let held = st.alerts.all().count();
        if self.watch.raised.len() > 2 * held + 64 {
            let keys: std::collections::HashSet<AlertKey> =
                st.alerts.all().map(Alert::key).collect();
            // A zone alert may be missing a while, as its track is worked out again: its key
            // is kept two days (else it would be journaled and notified again).
            let now_ms = (st.now_s * 1000.0) as i64;
            let keep_ms = (crate::limits::ZONE_ACK_KEEP_S * 1000.0) as i64;
            let keep = |k: &AlertKey| {
                keys.contains(k) || (k.kind.of_zone() && k.raised_ms > now_ms - keep_ms)
            };
            self.watch.raised.retain(keep);
            self.watch.cleared.retain(keep);
            self.watch.falls.retain(|k, _| keep(k));
        }
        if let Some(j) = &mut self.journal {
            for e in &entries {
                if let Err(err) = j.append(e) {
                    self.alert_message = format!("alerts not saved: {err}");
                    break;
                }
            }
        }
        fresh
    }
}
