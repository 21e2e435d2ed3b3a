//! The viewer's alerts: each known once by site and key, the later word on it winning, at
//! most [`crate::limits::VIEWER_ALERTS_PER_SITE`] a site.

use serde_json::Value;

use super::{ViewAlert, Watcher};

impl Watcher {
    /// The open alerts a state topic lists: each known, and the topic's list replaced.
    pub(super) fn alerts_of_state(&mut self, site: &str, topic: &str, v: &Value, now: f64) {
        let list = v
            .get("alerts")
            .and_then(Value::as_array)
            .cloned()
            .unwrap_or_default();
        let keys = list
            .iter()
            .filter_map(|a| a.get("key").map(Value::to_string))
            .collect();
        self.sites
            .entry(site.to_owned())
            .or_default()
            .open
            .insert(topic.to_owned(), keys);
        for a in &list {
            self.alert(site, a, now);
        }
    }

    /// An alert as a station published it: the later word on it wins (acknowledged and
    /// cleared only ever get set).
    pub(super) fn alert(&mut self, site: &str, a: &Value, now: f64) {
        let Some(key) = a.get("key").map(Value::to_string) else {
            return;
        };
        let e = self
            .alerts
            .entry((site.to_owned(), key))
            .or_insert_with(|| ViewAlert {
                site: site.to_owned(),
                alert: a.clone(),
                ack_sent_s: None,
                first_seen_s: now,
                open: true,
            });
        let mut merged = a.clone();
        for f in ["cleared_unix_s", "acknowledged_unix_s"] {
            if merged.get(f).is_none_or(Value::is_null)
                && let Some(old) = e.alert.get(f).filter(|o| !o.is_null())
            {
                merged[f] = old.clone();
            }
        }
        e.alert = merged;
        if e.acknowledged() {
            e.ack_sent_s = None;
        }
        self.cap_alerts(site);
    }

    /// At most [`crate::limits::VIEWER_ALERTS_PER_SITE`] alerts of a site: the closed go
    /// first, oldest first (then the oldest of all), nine tenths of the cap kept.
    fn cap_alerts(&mut self, site: &str) {
        let of_site = || {
            self.alerts
                .range((site.to_owned(), String::new())..)
                .take_while(|((s, _), _)| s == site)
        };
        let n = of_site().count();
        if n <= crate::limits::VIEWER_ALERTS_PER_SITE {
            return;
        }
        let mut held: Vec<(bool, f64, String)> = of_site()
            .map(|((_, k), a)| {
                let closed = a.alert.get("cleared_unix_s").is_some_and(|c| !c.is_null());
                (!closed, a.raised_s(), k.clone())
            })
            .collect();
        // Closed before open, then oldest first.
        held.sort_by(|a, b| a.0.cmp(&b.0).then(a.1.total_cmp(&b.1)));
        // Down to nine tenths: a site sending alert after alert is sorted once in a while,
        // not at each.
        for (_, _, k) in held
            .into_iter()
            .take(n - crate::limits::VIEWER_ALERTS_PER_SITE * 9 / 10)
        {
            self.alerts.remove(&(site.to_owned(), k));
        }
    }

    /// Every alert of every site: those still open first, the ones to acknowledge before
    /// the ongoing, urgent before the rest, newest first; then the closed, newest first. An
    /// alert is open while its site's retained states list it (or for a moment after it
    /// arrived, before they do): an event missed while away does not leave one open here
    /// for ever.
    #[must_use]
    pub fn alerts(&self) -> Vec<ViewAlert> {
        let now = crate::mqtt::now_unix_s();
        let mut v: Vec<ViewAlert> = self
            .alerts
            .iter()
            .map(|((site, key), a)| {
                let mut a = a.clone();
                a.open = now - a.first_seen_s < 3.0 * crate::mqtt::publish::STATE_EVERY_S + 1.0
                    || self.sites.get(site).is_some_and(|v| v.lists(key));
                a
            })
            .collect();
        let rank = |a: &ViewAlert| (!a.open, a.acknowledged(), !a.urgent());
        v.sort_by(|a, b| {
            rank(a)
                .cmp(&rank(b))
                .then(b.raised_s().total_cmp(&a.raised_s()))
        });
        v
    }
}

#[cfg(test)]
mod tests {
    use serde_json::json;

    use super::Watcher;
    use crate::limits::VIEWER_ALERTS_PER_SITE;

    #[test]
    fn a_site_that_sends_alert_after_alert_is_held_to_its_cap_closed_first() {
        // No broker at this address: the viewer is fed by hand.
        let mut url = crate::mqtt::BrokerUrl::parse("mqtt://127.0.0.1:9").expect("url");
        url.insecure = true;
        let mut w = Watcher::start(&url, None, None).expect("viewer");
        let n = VIEWER_ALERTS_PER_SITE + 300;
        for i in 0..n {
            // Every third stays open; the rest closed.
            let cleared = if i % 3 == 0 {
                serde_json::Value::Null
            } else {
                json!(1000.0 + i as f64)
            };
            let alert =
                json!({"key": {"n": i}, "raised_unix_s": i as f64, "cleared_unix_s": cleared});
            w.event(
                "s".into(),
                json!({"id": format!("e{i}"), "alert": alert}),
                10.0,
            );
        }
        // Another site is not crowded out.
        w.event(
            "t".into(),
            json!({"id": "x", "alert": {"key": 1, "raised_unix_s": 5.0}}),
            10.0,
        );
        let of = |site: &str| w.alerts.keys().filter(|(s, _)| s == site).count();
        let held = of("s");
        assert!(
            (VIEWER_ALERTS_PER_SITE * 9 / 10..=VIEWER_ALERTS_PER_SITE).contains(&held),
            "{held}"
        );
        assert_eq!(of("t"), 1);
        // Every open one is still there.
        let open = w
            .alerts
            .values()
            .filter(|a| a.site == "s" && a.alert["cleared_unix_s"].is_null())
            .count();
        assert_eq!(open, n.div_ceil(3));
    }
}
