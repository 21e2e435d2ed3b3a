//! A viewer of every station under a broker: each site's retained status, wearers and
//! beacons; the events of all sites, each once however often it came (`QoS` 1 delivers at
//! least once, and a station sends again what it was not sure the broker had); the alerts
//! of all sites in one list; acknowledgements sent to the station that raised the alert.

use std::collections::{BTreeMap, HashSet};

use rumqttc::QoS;
use serde_json::{Value, json};

use super::net::{Link, LinkSpec, Net};
use super::{BrokerUrl, ROOT, topic};

/// A site is stale when nothing came from it for this long, s (three heartbeats).
pub const STALE_AFTER_S: f64 = 3.0 * super::publish::HEARTBEAT_S;

/// Events kept, at most (the oldest go first).
pub const EVENTS_KEPT: usize = 10_000;

/// What a viewer knows of one site.
#[derive(Clone, Debug, Default)]
pub struct SiteView {
    /// The station's status, as last published.
    pub status: Option<Value>,
    /// Wearers' states by id.
    pub wearers: BTreeMap<u16, Value>,
    /// Beacons' states by id.
    pub beacons: BTreeMap<u16, Value>,
    /// When anything last came from the station (not from the broker's retained store), on
    /// the viewer's clock, Unix s.
    pub last_heard_s: Option<f64>,
}

impl SiteView {
    /// The station's own name for the site.
    #[must_use]
    pub fn name(&self) -> Option<&str> {
        self.status.as_ref()?.get("name")?.as_str()
    }

    /// The station says it is online (its last will says otherwise when it goes).
    #[must_use]
    pub fn online(&self) -> bool {
        self.status
            .as_ref()
            .and_then(|s| s.get("online"))
            .and_then(Value::as_bool)
            .unwrap_or(false)
    }

    /// Since when the site's picture is stale (the station is offline, or silent for
    /// [`STALE_AFTER_S`]): the time of the last word from it.
    #[must_use]
    pub fn stale_since(&self, now_s: f64) -> Option<f64> {
        let sent = self
            .status
            .as_ref()
            .and_then(|s| s.get("sent_unix_s"))
            .and_then(Value::as_f64);
        let last = match (self.last_heard_s, sent) {
            (Some(a), Some(b)) => Some(a.max(b)),
            (a, b) => a.or(b),
        };
        let silent = last.is_none_or(|t| now_s - t > STALE_AFTER_S);
        (!self.online() || silent).then(|| last.unwrap_or(now_s))
    }
}

/// An event as the viewer keeps it.
#[derive(Clone, Debug, PartialEq)]
pub struct Seen {
    /// The site's topic name.
    pub site: String,
    /// The event's id.
    pub id: String,
    /// The event's JSON.
    pub payload: Value,
    /// When it arrived, Unix s (viewer's clock).
    pub received_s: f64,
}

/// An alert in the viewer's list.
#[derive(Clone, Debug, PartialEq)]
pub struct ViewAlert {
    /// The site's topic name.
    pub site: String,
    /// The alert's JSON (as the station published it, with its key).
    pub alert: Value,
    /// An acknowledgement was sent from here and the station has not confirmed it yet.
    pub ack_sent: bool,
}

impl ViewAlert {
    /// Acknowledged at the station.
    #[must_use]
    pub fn acknowledged(&self) -> bool {
        self.alert
            .get("acknowledged_unix_s")
            .is_some_and(|v| !v.is_null())
    }
    /// Cleared (the condition ended).
    #[must_use]
    pub fn cleared(&self) -> bool {
        self.alert
            .get("cleared_unix_s")
            .is_some_and(|v| !v.is_null())
    }
    /// In words.
    #[must_use]
    pub fn text(&self) -> &str {
        self.alert.get("text").and_then(Value::as_str).unwrap_or("")
    }
    /// When raised, Unix s.
    #[must_use]
    pub fn raised_s(&self) -> f64 {
        self.alert
            .get("raised_unix_s")
            .and_then(Value::as_f64)
            .unwrap_or(0.0)
    }
}

/// A viewer id that stays the same from run to run: made once and kept in `dir` (the
/// station's config folder) as `mqtt-viewer-id`, so that the broker keeps one session for
/// this viewer, not one per run.
#[must_use]
pub fn viewer_id(dir: &std::path::Path) -> String {
    let path = dir.join("mqtt-viewer-id");
    if let Ok(id) = std::fs::read_to_string(&path)
        && !id.trim().is_empty()
    {
        return id.trim().to_owned();
    }
    let id = super::client_id("viewer", "all");
    let _ = crate::files::private_dir_all(dir)
        .and_then(|()| crate::record::write_atomically(&path, id.as_bytes()));
    id
}

/// A viewer.
pub struct Watcher {
    link: Link,
    /// Every site heard, by topic name.
    pub sites: BTreeMap<String, SiteView>,
    /// Events, each once, in the order they arrived.
    pub events: Vec<Seen>,
    ids: HashSet<(String, String)>,
    /// Alerts by (site, key), from events and from the retained states.
    alerts: BTreeMap<(String, String), ViewAlert>,
    /// Event latencies, station's publish to arrival here, s (for the benchmark).
    pub latencies_s: Vec<f64>,
    /// Messages taken.
    pub messages: u64,
    /// Events that came again and were not listed twice.
    pub duplicates: u64,
    /// The last word on acknowledging ("not sent: …").
    pub message: String,
    viewer: String,
}

impl Watcher {
    /// Starts watching every site under `url` (connecting in the background). With a
    /// `persistent_id` the broker keeps this viewer's subscriptions and queues the events it
    /// misses while away (give the same id each run: [`viewer_id`]); without, it starts clean
    /// (`watch --summary`).
    pub fn start(
        url: &BrokerUrl,
        wake: Option<Box<dyn Fn() + Send>>,
        persistent_id: Option<String>,
    ) -> Result<Self, String> {
        let link = Link::start(
            url,
            LinkSpec {
                role: "viewer",
                site: "all".into(),
                // State at QoS 0: the broker does not queue it for a viewer that is away (it
                // would crowd out the events), and the retained copy is sent at each
                // subscribe.
                subscriptions: vec![
                    (format!("{ROOT}/+/status"), QoS::AtMostOnce),
                    (format!("{ROOT}/+/wearers/+/state"), QoS::AtMostOnce),
                    (format!("{ROOT}/+/beacons/+/state"), QoS::AtMostOnce),
                    (format!("{ROOT}/+/events"), QoS::AtLeastOnce),
                ],
                will: None,
                wake,
                persistent_id,
            },
        )?;
        let host = std::fs::read_to_string("/etc/hostname").unwrap_or_default();
        Ok(Self {
            link,
            sites: BTreeMap::new(),
            events: Vec::new(),
            ids: HashSet::new(),
            alerts: BTreeMap::new(),
            latencies_s: Vec::new(),
            messages: 0,
            duplicates: 0,
            message: String::new(),
            viewer: format!("viewer on {}", host.trim()),
        })
    }

    /// Connected to the broker now.
    #[must_use]
    pub fn connected(&self) -> bool {
        self.link.connected
    }

    /// The connection in words.
    #[must_use]
    pub fn status(&self) -> &str {
        &self.link.status
    }

    /// Takes what arrived; how many messages.
    pub fn poll(&mut self) -> usize {
        let got = self.link.poll();
        let now = super::now_unix_s();
        let mut n = 0;
        for net in got {
            if let Net::Message {
                topic,
                payload,
                retained,
            } = net
            {
                n += 1;
                self.take(&topic, &payload, retained, now);
            }
        }
        self.messages += n as u64;
        n
    }

    fn take(&mut self, t: &str, payload: &[u8], retained: bool, now: f64) {
        let parts: Vec<&str> = t.split('/').collect();
        let (Some(&site), Ok(v)) = (parts.get(1), serde_json::from_slice::<Value>(payload)) else {
            return;
        };
        let site = site.to_owned();
        let view = self.sites.entry(site.clone()).or_default();
        if !retained {
            view.last_heard_s = Some(now);
        }
        match parts.as_slice() {
            [_, _, "status"] => {
                self.alerts_of_state(&site, &v);
                self.sites.entry(site).or_default().status = Some(v);
            }
            [_, _, "wearers" | "beacons", id, "state"] => {
                let Ok(id) = id.parse::<u16>() else { return };
                self.alerts_of_state(&site, &v);
                let view = self.sites.entry(site).or_default();
                if parts[2] == "wearers" {
                    view.wearers.insert(id, v);
                } else {
                    view.beacons.insert(id, v);
                }
            }
            [_, _, "events"] => self.event(site, v, now),
            _ => {}
        }
    }

    fn event(&mut self, site: String, v: Value, now: f64) {
        let Some(id) = v.get("id").and_then(Value::as_str).map(str::to_owned) else {
            return;
        };
        if !self.ids.insert((site.clone(), id.clone())) {
            self.duplicates += 1;
            return;
        }
        if let Some(p) = v.get("published_unix_s").and_then(Value::as_f64) {
            self.latencies_s.push(now - p);
        }
        if let Some(a) = v.get("alert") {
            self.alert(&site, a);
        }
        self.events.push(Seen {
            site,
            id,
            payload: v,
            received_s: now,
        });
        if self.events.len() > EVENTS_KEPT {
            let gone = self.events.len() - EVENTS_KEPT;
            self.events.drain(..gone);
        }
    }

    fn alerts_of_state(&mut self, site: &str, v: &Value) {
        if let Some(list) = v.get("alerts").and_then(Value::as_array) {
            for a in list {
                self.alert(site, a);
            }
        }
    }

    /// An alert as a station published it: the later word on it wins (acknowledged and
    /// cleared only ever get set).
    fn alert(&mut self, site: &str, a: &Value) {
        let Some(key) = a.get("key").map(Value::to_string) else {
            return;
        };
        let e = self
            .alerts
            .entry((site.to_owned(), key))
            .or_insert_with(|| ViewAlert {
                site: site.to_owned(),
                alert: a.clone(),
                ack_sent: false,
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
            e.ack_sent = false;
        }
    }

    /// Every alert of every site, newest first.
    #[must_use]
    pub fn alerts(&self) -> Vec<&ViewAlert> {
        let mut v: Vec<&ViewAlert> = self.alerts.values().collect();
        v.sort_by(|a, b| b.raised_s().total_cmp(&a.raised_s()));
        v
    }

    /// Sends an acknowledgement of `alert` to its station, which journals it and publishes
    /// it back as an event. False (with [`Self::message`] saying why) when it cannot go now.
    pub fn acknowledge(&mut self, site: &str, key: &Value) -> bool {
        let body = json!({
            "v": super::VERSION,
            "key": key,
            "by": self.viewer,
            "t_unix_s": super::now_unix_s(),
        });
        let sent = self.link.publish(
            &topic(site, "ack"),
            QoS::AtLeastOnce,
            false,
            body.to_string().into_bytes(),
        );
        self.message = if sent {
            String::new()
        } else {
            format!("acknowledgement not sent: {}", self.link.status)
        };
        if sent && let Some(a) = self.alerts.get_mut(&(site.to_owned(), key.to_string())) {
            a.ack_sent = true;
        }
        sent
    }

    /// What `watch --summary` prints: every site's wearers and beacons, or one site's.
    #[must_use]
    pub fn summary(&self, site: Option<&str>, now_s: f64) -> Value {
        let one = |name: &str, v: &SiteView| {
            json!({
                "site": name,
                "name": v.name(),
                "online": v.online(),
                "stale_since_unix_s": v.stale_since(now_s),
                "wearers": v.wearers.values().collect::<Vec<_>>(),
                "beacons": v.beacons.values().collect::<Vec<_>>(),
                "alerts": self
                    .alerts()
                    .iter()
                    .filter(|a| a.site == name)
                    .map(|a| &a.alert)
                    .collect::<Vec<_>>(),
            })
        };
        match site {
            Some(s) => self
                .sites
                .get(s)
                .map_or_else(|| json!({"wearers": [], "beacons": []}), |v| one(s, v)),
            None => json!({
                "sites": self.sites.iter().map(|(n, v)| one(n, v)).collect::<Vec<_>>(),
            }),
        }
    }
}
