//! `watch --summary`: what a viewer holds, as one JSON value.

use serde_json::{Value, json};

use super::{MAX_SITES, SiteView, Watcher};

impl Watcher {
    /// What `watch --summary` prints: every site's wearers and beacons, or one site's.
    #[must_use]
    pub fn summary(&self, site: Option<&str>, now_s: f64) -> Value {
        let one = |name: &str, v: &SiteView| {
            json!({
                "site": name,
                "name": v.name(),
                "online": v.online(),
                "stale_since_unix_s": v.stale(now_s).map(|x| x.since_s),
                // Why it hears nobody, while it does not ("receiver unplugged", "no frames").
                "deaf": v.deaf().map(|(what, since)| json!({"why": what, "since_unix_s": since})),
                "wearers": v.wearers.values().collect::<Vec<_>>(),
                "beacons": v.beacons.values().collect::<Vec<_>>(),
                "alerts": self
                    .alerts()
                    .into_iter()
                    .filter(|a| a.site == name && a.open)
                    .map(|a| a.alert)
                    .collect::<Vec<_>>(),
            })
        };
        let trust = self.guard.json();
        if let Some(s) = site {
            let mut out = self
                .sites
                .get(s)
                .map_or_else(|| json!({"wearers": [], "beacons": []}), |v| one(s, v));
            out["trust"] = trust;
            return out;
        }
        let mut out = json!({
            "sites": self.sites.iter().map(|(n, v)| one(n, v)).collect::<Vec<_>>(),
            "trust": trust,
        });
        if self.sites_over_cap > 0 {
            out["warning"] = format!(
                "the broker holds more than {MAX_SITES} sites: messages of {} more were not \
                 shown (watch one with --site NAME)",
                self.sites_over_cap
            )
            .into();
        }
        out
    }
}
