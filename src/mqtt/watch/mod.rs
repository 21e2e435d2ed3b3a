//! A viewer of every station under a broker: each site's retained status, wearers and
//! beacons; the events of all sites, each once however often it came (`QoS` 1 delivers at
//! least once, and a station sends again what it was not sure the broker had); the alerts
//! of all sites in one list; acknowledgements sent to the station that raised the alert.

mod alerts;

use std::collections::{BTreeMap, HashSet};

use rumqttc::QoS;
use serde_json::{Value, json};

use super::guard::Guard;
use super::net::{Link, LinkSpec, Net};
use super::{BrokerUrl, ROOT, topic};

/// A site is stale when nothing came from it for this long, s (three heartbeats).
pub const STALE_AFTER_S: f64 = 3.0 * super::publish::HEARTBEAT_S;

/// Events kept, at most (the oldest go first).
pub const EVENTS_KEPT: usize = 10_000;

/// Sites followed, at most (a broker shared with other systems, or a misbehaving peer,
/// cannot grow the viewer without end).
pub const MAX_SITES: usize = 1000;

mod types;
pub use types::{ACK_WAIT_S, Seen, SiteView, Stale, ViewAlert};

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
    /// The same ids in the order they came, to forget the oldest
    /// ([`crate::limits::VIEWER_EVENT_IDS`]).
    id_order: std::collections::VecDeque<(String, String)>,
    /// Alerts by (site, key), from events and from the retained states.
    alerts: BTreeMap<(String, String), ViewAlert>,
    /// Messages taken.
    pub messages: u64,
    /// Events that came again and were not listed twice.
    pub duplicates: u64,
    /// Messages not believed or over a cap (another site's payload under a site's topic, a
    /// site or wearer past the caps).
    pub refused: u64,
    /// Messages of sites past [`MAX_SITES`], not shown (a broker holding more sites than
    /// a viewer follows: name one with `--site`).
    pub sites_over_cap: u64,
    /// Sites admitted whatever the cap (the ones the user named).
    pub named: Vec<String>,
    /// What was not believed: not signed with the site's key, older than what is shown,
    /// too big.
    pub guard: Guard,
    /// The user took this broker though it is open ([`BrokerUrl::trust_problem`]): said in
    /// [`Self::trust_words`].
    insecure: bool,
    fresh: Vec<String>,
    /// The last word on acknowledging ("not sent: …").
    pub message: String,
    /// Who acknowledges from here: a name the site lists among its caregivers (the broker
    /// user's name unless told another).
    pub caregiver: String,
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
        Self::start_for(url, wake, persistent_id, None)
    }

    /// [`Self::start`], for one site only when `only` names it: only its subtree is
    /// subscribed to, so the sites cap ([`MAX_SITES`]) never hides it, however many others
    /// the broker holds.
    pub fn start_for(
        url: &BrokerUrl,
        wake: Option<Box<dyn Fn() + Send>>,
        persistent_id: Option<String>,
        only: Option<&str>,
    ) -> Result<Self, String> {
        // A site name with a topic's wildcards or levels in it names no one site.
        let site = only
            .filter(|s| !s.is_empty() && !s.contains(['+', '#', '/']))
            .unwrap_or("+");
        let link = Link::start(
            url,
            LinkSpec {
                role: "viewer",
                site: if site == "+" {
                    "all".into()
                } else {
                    site.to_owned()
                },
                // State at QoS 0: the broker does not queue it for a viewer that is away (it
                // would crowd out the events), and the retained copy is sent at each
                // subscribe.
                subscriptions: vec![
                    (format!("{ROOT}/{site}/status"), QoS::AtMostOnce),
                    (format!("{ROOT}/{site}/wearers/+/state"), QoS::AtMostOnce),
                    (format!("{ROOT}/{site}/beacons/+/state"), QoS::AtMostOnce),
                    (format!("{ROOT}/{site}/events"), QoS::AtLeastOnce),
                ],
                will: None,
                wake,
                persistent_id,
            },
        )?;
        let host = std::fs::read_to_string("/etc/hostname").unwrap_or_default();
        let caregiver = url
            .user
            .clone()
            .unwrap_or_else(|| format!("viewer on {}", host.trim()));
        Ok(Self {
            link,
            sites: BTreeMap::new(),
            events: Vec::new(),
            ids: HashSet::new(),
            id_order: std::collections::VecDeque::new(),
            alerts: BTreeMap::new(),
            messages: 0,
            duplicates: 0,
            refused: 0,
            sites_over_cap: 0,
            named: only.map(str::to_owned).into_iter().collect(),
            guard: Guard::new(url.keys.clone()),
            insecure: url.insecure && url.trust_problem().is_some(),
            fresh: Vec::new(),
            message: String::new(),
            caregiver,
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

    /// What it holds of what others sent: events listed, event ids remembered, alerts (each
    /// bounded: [`EVENTS_KEPT`], [`crate::limits::VIEWER_EVENT_IDS`], and
    /// [`crate::limits::VIEWER_ALERTS_PER_SITE`] a site).
    #[must_use]
    pub fn held(&self) -> (usize, usize, usize) {
        (self.events.len(), self.ids.len(), self.alerts.len())
    }

    /// What this viewer does not trust, and what it refused, in words ("" when all is well).
    #[must_use]
    pub fn trust_words(&self) -> String {
        let mut parts = Vec::new();
        if self.insecure {
            parts.push(
                "INSECURE broker (no login or plain text): anyone on the way can read and forge"
                    .to_owned(),
            );
        }
        if self.guard.keys.is_none() {
            parts.push("messages not checked (no key_file): a forged alert would be shown".into());
        }
        let g = self.guard.words();
        if !g.is_empty() {
            parts.push(g);
        }
        parts.join("; ")
    }

    /// Takes what arrived; how many messages.
    pub fn poll(&mut self) -> usize {
        let got = self.link.poll();
        let now = super::now_unix_s();
        let mut n = 0;
        for net in got {
            match net {
                Net::Message {
                    topic,
                    payload,
                    retained,
                } => {
                    n += 1;
                    self.take(&topic, &payload, retained, now);
                }
                Net::Oversized { topic, bytes } => self.guard.oversized(&topic, bytes),
                Net::Up | Net::Down(_) => {}
            }
        }
        self.messages += n as u64;
        n
    }

    fn take(&mut self, t: &str, payload: &[u8], retained: bool, now: f64) {
        let parts: Vec<&str> = t.split('/').collect();
        let Some(&site) = parts.get(1) else {
            return;
        };
        if !self.sites.contains_key(site)
            && self.sites.len() >= MAX_SITES
            && !self.named.iter().any(|n| n == site)
        {
            self.refused += 1;
            self.sites_over_cap += 1;
            return;
        }
        let site = site.to_owned();
        if payload.is_empty() {
            self.cleared(&site, t, &parts);
            return;
        }
        let Some(body) = self.guard.open(&site, t, payload) else {
            return;
        };
        let Ok(v) = serde_json::from_slice::<Value>(&body) else {
            self.guard.refuse("not JSON");
            return;
        };
        // A payload of another site than its topic's is not believed.
        if v.get("site")
            .and_then(Value::as_str)
            .is_some_and(|s| s != site)
        {
            self.refused += 1;
            return;
        }
        let view = self.sites.entry(site.clone()).or_default();
        // (An event may be an old one the broker kept for this viewer: it says when below.)
        if !retained && parts.get(2) != Some(&"events") {
            view.last_heard_s = Some(now);
        }
        match parts.as_slice() {
            [_, _, "status"] => {
                if older(self.sites.get(&site).and_then(|v| v.status.as_ref()), &v) {
                    self.guard.refuse("older than the state shown (replayed)");
                    return;
                }
                // A station gone says nothing of its alerts: what was open stays so.
                if v.get("online").and_then(Value::as_bool) == Some(true) {
                    self.alerts_of_state(&site, t, &v, now);
                    self.forget_others(&site, &v);
                }
                self.sites.entry(site).or_default().status = Some(v);
            }
            [_, _, kind @ ("wearers" | "beacons"), id, "state"] => {
                let Ok(id) = id.parse::<u16>() else { return };
                let view = self.sites.entry(site.clone()).or_default();
                let map = if *kind == "wearers" {
                    &mut view.wearers
                } else {
                    &mut view.beacons
                };
                // The reliability cap, per site.
                if !map.contains_key(&id) && map.len() >= crate::model::unknown::MAX_WEARERS {
                    self.refused += 1;
                    return;
                }
                // An older state than the one shown: a copy played back (a signed message
                // can be replayed, not made).
                if older(map.get(&id), &v) {
                    self.guard.refuse("older than the state shown (replayed)");
                    return;
                }
                self.alerts_of_state(&site, t, &v, now);
                let view = self.sites.entry(site).or_default();
                let map = if *kind == "wearers" {
                    &mut view.wearers
                } else {
                    &mut view.beacons
                };
                map.insert(id, v);
            }
            [_, _, "events"] => self.event(site, v, now),
            _ => {}
        }
    }

    /// An empty retained message: the station cleared a wearer or beacon gone. (With keys
    /// it cannot be told from anyone's: the signed status's lists forget them instead.)
    fn cleared(&mut self, site: &str, t: &str, parts: &[&str]) {
        if self.guard.keys.is_some() {
            return;
        }
        if let (Some(view), [_, _, kind @ ("wearers" | "beacons"), id, "state"]) =
            (self.sites.get_mut(site), parts)
            && let Ok(id) = id.parse::<u16>()
        {
            let map = if *kind == "wearers" {
                &mut view.wearers
            } else {
                &mut view.beacons
            };
            map.remove(&id);
            view.open.remove(t);
        }
    }

    pub(super) fn event(&mut self, site: String, v: Value, now: f64) {
        let Some(id) = v.get("id").and_then(Value::as_str).map(str::to_owned) else {
            return;
        };
        if !self.ids.insert((site.clone(), id.clone())) {
            self.duplicates += 1;
            return;
        }
        self.id_order.push_back((site.clone(), id.clone()));
        if self.id_order.len() > crate::limits::VIEWER_EVENT_IDS
            && let Some(old) = self.id_order.pop_front()
        {
            self.ids.remove(&old);
        }
        let published = v.get("published_unix_s").and_then(Value::as_f64);
        // Made in the last two minutes: news (else one the broker kept while this viewer
        // was away: listed, not notified, and no word of the station being alive now).
        let recent = published.is_none_or(|p| now - p < 120.0);
        if recent && let Some(view) = self.sites.get_mut(&site) {
            view.last_heard_s = Some(now);
        }
        if let Some(a) = v.get("alert") {
            self.alert(&site, a, now);
            if (v["event"] == "raised" || v["event"] == "escalated") && recent {
                self.fresh.push(format!(
                    "{}: {}",
                    self.sites
                        .get(&site)
                        .and_then(SiteView::name)
                        .unwrap_or(&site),
                    a["text"].as_str().unwrap_or("")
                ));
            }
        }
        self.events.push(Seen {
            site,
            id,
            payload: v,
            received_s: now,
        });
        // The oldest tenth at once, not one at a time (a flood would move the whole list
        // for each event).
        if self.events.len() > EVENTS_KEPT {
            let gone = self.events.len() - EVENTS_KEPT * 9 / 10;
            self.events.drain(..gone);
        }
    }

    /// Forgets the wearers and beacons an online status does not list (cleared while this
    /// viewer was away).
    fn forget_others(&mut self, site: &str, status: &Value) {
        let ids = |k: &str| -> Option<HashSet<u16>> {
            status.get(k)?.as_array().map(|a| {
                a.iter()
                    .filter_map(|x| x.as_u64().and_then(|x| u16::try_from(x).ok()))
                    .collect()
            })
        };
        let Some(view) = self.sites.get_mut(site) else {
            return;
        };
        for (kind, listed) in [
            ("wearers", ids("wearer_ids")),
            ("beacons", ids("beacon_ids")),
        ] {
            let Some(listed) = listed else { continue };
            let map = if kind == "wearers" {
                &mut view.wearers
            } else {
                &mut view.beacons
            };
            let gone: Vec<u16> = map
                .keys()
                .filter(|id| !listed.contains(id))
                .copied()
                .collect();
            for id in gone {
                map.remove(&id);
                view.open
                    .remove(&format!("{ROOT}/{site}/{kind}/{id}/state"));
            }
        }
    }

    /// The alerts raised since the last call, in words, for notifications.
    pub fn take_fresh(&mut self) -> Vec<String> {
        std::mem::take(&mut self.fresh)
    }

    /// Sends an acknowledgement of `alert` to its station, which journals it and publishes
    /// it back as an event. False (with [`Self::message`] saying why) when it cannot go now.
    pub fn acknowledge(&mut self, site: &str, key: &Value) -> bool {
        self.acknowledge_as(site, key, None)
    }

    /// [`Self::acknowledge`], saying what a fall was (a fall, a near-miss, a false alarm).
    pub fn acknowledge_as(
        &mut self,
        site: &str,
        key: &Value,
        cause: Option<crate::model::alerts::FallCause>,
    ) -> bool {
        let body = json!({
            "v": super::VERSION,
            "key": key,
            "by": self.caregiver,
            "cause": cause.map(crate::model::alerts::FallCause::label),
            "t_unix_s": super::now_unix_s(),
        });
        let t = topic(site, "ack");
        let p = self.guard.seal(site, &t, body.to_string().into_bytes());
        let sent = self.link.publish(&t, QoS::AtLeastOnce, false, p);
        self.message = if sent {
            String::new()
        } else {
            format!("acknowledgement not sent: {}", self.link.status)
        };
        if sent && let Some(a) = self.alerts.get_mut(&(site.to_owned(), key.to_string())) {
            a.ack_sent_s = Some(super::now_unix_s());
        }
        sent
    }
}

/// `new` says it was sent before what is held was (both stations' own clocks).
fn older(held: Option<&Value>, new: &Value) -> bool {
    let sent = |v: &Value| v.get("sent_unix_s").and_then(Value::as_f64);
    matches!((held.and_then(sent), sent(new)), (Some(h), Some(n)) if n < h)
}

mod summary;

#[cfg(test)]
mod tests {
    use super::SiteView;
    use crate::model::Station;
    use crate::model::alerts::AlertKind;

    /// A station whose receiver is unplugged is live on the broker but hears nobody: its
    /// status lists the ongoing site alert, and the viewer says so until it clears.
    #[test]
    fn a_station_whose_receiver_is_unplugged_is_not_shown_live() {
        let mut st = Station::default();
        let t = 1_772_409_600.0;
        st.alerts.site_condition(
            AlertKind::ReceiverLost,
            t,
            Some("/dev/ttyUSB0 is gone".into()),
        );
        let status = |st: &Station| {
            let alerts: Vec<_> = st
                .alerts
                .all()
                .map(|a| crate::mqtt::payload::alert(st, a))
                .collect();
            serde_json::json!({"online": true, "alerts": alerts})
        };
        let mut v = SiteView {
            status: Some(status(&st)),
            ..SiteView::default()
        };
        assert_eq!(v.deaf(), Some(("receiver unplugged", Some(t))));
        st.alerts
            .site_condition(AlertKind::ReceiverLost, t + 60.0, None);
        v.status = Some(status(&st));
        assert_eq!(v.deaf(), None);
        st.alerts.site_condition(
            AlertKind::NoFrames,
            t + 90.0,
            Some("nothing decodes".into()),
        );
        v.status = Some(status(&st));
        assert_eq!(v.deaf(), Some(("no frames", Some(t + 90.0))));
    }
}
