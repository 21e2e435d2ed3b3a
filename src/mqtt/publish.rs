//! A station publishing to a broker, beside its live [`Session`]: retained state of the
//! station, each wearer and each beacon at connect and within a second of a change; the
//! alerts' and configurations' events through the on-disk [`Outbox`]; and the
//! acknowledgements viewers send, applied to the session (which journals them) and published
//! back as events. Optionally the serial bytes as they arrived (`raw`).

use std::collections::{BTreeMap, HashMap, HashSet};
use std::path::PathBuf;
use std::time::Instant;

use rumqttc::{LastWill, QoS};

use super::guard::Guard;
use super::net::{Link, LinkSpec, Net};
use super::outbox::Outbox;
use super::{BrokerUrl, payload, topic, topic_safe};
use crate::app::Session;
use crate::model::alerts::AlertKey;
use crate::record::journal::JournalEvent;

/// How often the retained state is looked at for changes, s.
pub const STATE_EVERY_S: f64 = 0.5;
/// How often the station's status is published even without a change, s (a viewer calls a
/// site stale when it hears nothing for three of these).
pub const HEARTBEAT_S: f64 = 10.0;
/// Escalations held while the broker is away (each is in the outbox's events as well).
const ESCALATIONS_HELD: usize = 64;
/// An event not confirmed this long after it was sent is sent again, s.
pub const RESEND_AFTER_S: f64 = 5.0;
/// An event going out this long without the broker taking it is said in the status, s.
pub const UNTAKEN_WARN_S: f64 = 30.0;
/// Events sent and not yet confirmed, at most.
pub const MAX_UNCONFIRMED: usize = 32;

/// What to publish, and where.
#[derive(Clone, Debug)]
pub struct Options {
    /// The broker.
    pub url: BrokerUrl,
    /// Publish the serial bytes too (`pns/<site>/raw`).
    pub raw: bool,
    /// Publish Home Assistant discovery messages, so that its MQTT integration shows each
    /// wearer's battery, room, activity and steps.
    pub home_assistant: bool,
    /// The outbox file (`None`: in memory only).
    pub outbox: Option<PathBuf>,
}

/// A station's publisher.
pub struct Publisher {
    options: Options,
    link: Link,
    /// The site's topic name.
    pub site: String,
    outbox: Outbox,
    /// What each retained topic holds as last published in this connection.
    retained: HashMap<String, Vec<u8>>,
    /// Events already put in the outbox, by id.
    emitted: HashSet<String>,
    /// Escalations not yet handed to the broker's client (`pns/<site>/escalations`), at most
    /// [`ESCALATIONS_HELD`].
    escalations: Vec<Vec<u8>>,
    /// Each wearer's configurations sent, the station's time of the last, and whether its
    /// outcome was published.
    syncs: BTreeMap<u16, (u64, f64, bool)>,
    since_state_s: f64,
    since_heartbeat_s: f64,
    /// Who acknowledged which alert, from viewers' messages.
    by: HashMap<AlertKey, String>,
    /// What the outbox file said when it was opened (lines left out).
    pub notes: Vec<String>,
    /// Events the broker confirmed.
    pub delivered: u64,
    /// Acknowledgements from viewers applied.
    pub acknowledgements: u64,
    /// What came from the broker and was not believed (not signed, no caregiver, too big).
    pub guard: Guard,
}

impl Publisher {
    /// Starts publishing `session`'s site to `options.url` (connecting in the background).
    pub fn start(options: Options, session: &Session) -> Result<Self, String> {
        let site = site_of(session);
        let (outbox, notes) = match &options.outbox {
            Some(p) => Outbox::open(p, super::outbox::CAP),
            None => (Outbox::in_memory(super::outbox::CAP), Vec::new()),
        };
        let link = connect(&options.url, &site)?;
        let guard = Guard::new(options.url.keys.clone());
        Ok(Self {
            options,
            link,
            site,
            outbox,
            retained: HashMap::new(),
            emitted: HashSet::new(),
            escalations: Vec::new(),
            syncs: BTreeMap::new(),
            since_state_s: STATE_EVERY_S,
            since_heartbeat_s: 0.0,
            by: HashMap::new(),
            notes,
            delivered: 0,
            acknowledgements: 0,
            guard,
        })
    }

    /// Who acknowledged which alert, as viewers said: how many held (never more than the
    /// alerts the station holds).
    #[must_use]
    pub fn acknowledgers_held(&self) -> usize {
        self.by.len()
    }

    /// Connected to the broker now.
    #[must_use]
    pub fn connected(&self) -> bool {
        self.link.connected
    }

    /// The ids of every event made since the publisher started.
    pub fn made(&self) -> impl Iterator<Item = &str> {
        self.emitted.iter().map(String::as_str)
    }

    /// Events waiting for the broker.
    #[must_use]
    pub fn waiting(&self) -> usize {
        self.outbox.len()
    }

    /// The publisher in one line: "Broker: connected to `mqtt://h:1883` (as pns/care-home);
    /// 3 events waiting".
    #[must_use]
    pub fn status(&self) -> String {
        use std::fmt::Write as _;
        let mut s = format!(
            "Broker: {} (as {}/{})",
            self.link.status,
            super::ROOT,
            self.site
        );
        if !self.outbox.is_empty() {
            let _ = write!(s, "; {} events waiting", self.outbox.len());
        }
        // Sent again and again and never taken: a broker that lets this station connect but
        // not publish its events (MQTT 3.1.1 drops such a message without a word).
        if self.link.connected
            && let Some(t) = self
                .outbox
                .unconfirmed_for_s(Instant::now())
                .filter(|t| *t > UNTAKEN_WARN_S)
        {
            let _ = write!(
                s,
                "; the broker has not taken the events for {t:.0} s: does its ACL let this \
                 station publish to {}?",
                topic(&self.site, "events")
            );
        }
        if self.outbox.dropped > 0 {
            let _ = write!(s, "; {} events dropped (outbox full)", self.outbox.dropped);
        }
        if let Some(p) = &self.outbox.problem {
            let _ = write!(s, "; {p}");
        }
        if self.options.url.insecure && self.options.url.trust_problem().is_some() {
            s.push_str(
                "; INSECURE broker (no login or plain text): anyone on the way can read and forge",
            );
        }
        if self.guard.keys.is_none() {
            s.push_str("; messages not signed (no key_file)");
        }
        let guarded = self.guard.words();
        if !guarded.is_empty() {
            let _ = write!(s, "; {guarded}");
        }
        s
    }

    /// Publishes one of ours, signed when there is a key (the serial bytes and Home
    /// Assistant's discovery messages are not ours to sign; empty retained messages clear).
    fn send(&self, t: &str, qos: QoS, retain: bool, body: Vec<u8>) -> bool {
        let ours = t.starts_with(super::ROOT) && !t.ends_with("/raw") && !body.is_empty();
        let p = if ours {
            self.guard.seal(&self.site, t, body)
        } else {
            body
        };
        self.link.publish(t, qos, retain, p)
    }

    /// Does what is due: takes the broker's news, puts new events in the outbox, sends what
    /// is due, and the retained state that changed. `dt_s`: real seconds since the last call.
    pub fn tick(&mut self, session: &mut Session, dt_s: f64) {
        let site = site_of(session);
        if site != self.site {
            // A new site file: its own topics (and its own last will). The old name's wearers
            // and beacons are cleared, and it says it is offline.
            for t in self.retained.keys().filter(|t| !t.ends_with("/status")) {
                let _ = self.link.publish(t, QoS::AtLeastOnce, true, Vec::new());
            }
            let _ = self.send(
                &topic(&self.site, "status"),
                QoS::AtLeastOnce,
                true,
                payload::offline(&self.site).to_string().into_bytes(),
            );
            if let Ok(link) = connect(&self.options.url, &site) {
                self.link = link;
                self.site = site;
                self.retained.clear();
                self.outbox.connection_lost();
            }
        }
        for n in self.link.poll() {
            match n {
                Net::Up => {
                    self.retained.clear();
                    self.outbox.connection_lost();
                    self.since_state_s = STATE_EVERY_S;
                }
                Net::Message { topic, payload, .. } => self.take(session, &topic, &payload),
                Net::Oversized { topic, bytes } => self.guard.oversized(&topic, bytes),
                Net::Down(_) => {}
            }
        }
        self.collect_events(session);
        if !self.link.connected {
            // The raw bytes of a time without the broker are in the logs, not sent later.
            if self.options.raw {
                session.take_raw();
            }
            return;
        }
        let escalations = topic(&self.site, "escalations");
        while let Some(p) = self.escalations.first() {
            if !self
                .link
                .publish(&escalations, QoS::AtLeastOnce, false, p.clone())
            {
                break;
            }
            self.escalations.remove(0);
        }
        let events = topic(&self.site, "events");
        for (id, p) in self
            .outbox
            .due(Instant::now(), RESEND_AFTER_S, MAX_UNCONFIRMED)
        {
            // (Signed as it went into the outbox.)
            if !self.link.publish(&events, QoS::AtLeastOnce, false, p) {
                self.outbox.unsend(&id);
            }
        }
        if self.options.raw {
            let raw = topic(&self.site, "raw");
            for (t, bytes) in session.take_raw() {
                let mut p = ((t * 1e6).round() as i64).to_le_bytes().to_vec();
                p.extend_from_slice(&bytes);
                // At most once: a byte stream a moment late is of no use.
                let _ = self.link.publish(&raw, QoS::AtMostOnce, false, p);
            }
        }
        self.since_state_s += dt_s;
        self.since_heartbeat_s += dt_s;
        if self.since_state_s >= STATE_EVERY_S {
            self.since_state_s = 0.0;
            self.publish_state(session);
        }
    }

    /// A message from the broker: one of our events back (the broker has it), or a viewer's
    /// acknowledgement.
    fn take(&mut self, session: &mut Session, t: &str, payload: &[u8]) {
        if t == topic(&self.site, "events") {
            // Checked too: a forged copy of an event would take it out of the outbox unsent.
            if let Some(body) = self.guard.open(&self.site, t, payload)
                && let Some(id) = super::outbox::event_id(&body)
                && self.outbox.confirm(&id)
            {
                self.delivered += 1;
            }
        } else if t == topic(&self.site, "ack") {
            let Some(body) = self.guard.open(&self.site, t, payload) else {
                return;
            };
            let Ok(v) = serde_json::from_slice::<serde_json::Value>(&body) else {
                self.guard.refuse("not JSON");
                return;
            };
            let Some(key) = v
                .get("key")
                .and_then(|k| serde_json::from_value::<AlertKey>(k.clone()).ok())
            else {
                self.guard.refuse("acknowledgements of no alert");
                return;
            };
            let Some(st) = session.feed.live_station() else {
                return;
            };
            // Who, in a few words (a name, not a document), and one the site lists.
            let by: String = v
                .get("by")
                .and_then(serde_json::Value::as_str)
                .unwrap_or("")
                .chars()
                .take(crate::limits::CAREGIVER_NAME_MAX_CHARS)
                .collect();
            if !st.caregivers.iter().any(|c| c.trim() == by.trim()) {
                self.guard
                    .refuse("acknowledgements by no caregiver the site lists");
                return;
            }
            // Already acknowledged (the viewer missed the word of it): said again, naming who
            // did acknowledge it.
            if let Some(a) = st
                .alerts
                .all()
                .find(|a| a.key() == key && a.acked_s.is_some())
            {
                let id = payload::alert_event_id(&self.site, a, JournalEvent::Acknowledged);
                self.emitted.remove(&id);
                return;
            }
            // Only for an alert the station holds: a stranger's keys are not kept.
            if !st.alerts.all().any(|a| a.key() == key) {
                self.guard.refuse("acknowledgements of an alert not held");
                return;
            }
            let cause = v
                .get("cause")
                .and_then(serde_json::Value::as_str)
                .and_then(|c| {
                    crate::model::alerts::FallCause::ALL
                        .into_iter()
                        .find(|k| k.label() == c)
                });
            match cause {
                // A fall: who came and what it was, journaled like the station's own.
                Some(cause) if key.kind == crate::model::alerts::AlertKind::Fall => {
                    session.acknowledge_fall(key, by.trim(), cause);
                }
                _ => session.acknowledge_as(key, by.trim()),
            }
            self.by.insert(key, by);
            self.acknowledgements += 1;
        }
    }

    /// Who acknowledged an alert: as the remote acknowledgement named them, or as the
    /// window's acknowledger gave their name.
    fn acknowledged_by(&self, a: &crate::model::alerts::Alert) -> Option<String> {
        self.by
            .get(&a.key())
            .or(Some(&a.acked_by).filter(|b| !b.trim().is_empty()))
            .cloned()
    }

    /// New events of the live station into the outbox.
    fn collect_events(&mut self, session: &Session) {
        let Some(st) = session.feed.live_station() else {
            return;
        };
        let mut new = Vec::new();
        for a in st.alerts.all() {
            let happened = [
                (JournalEvent::Raised, true),
                (JournalEvent::Cleared, a.cleared_s.is_some()),
                (JournalEvent::Acknowledged, a.acked_s.is_some()),
                (
                    JournalEvent::Escalated,
                    a.fall.as_ref().is_some_and(|f| f.escalated_s.is_some()),
                ),
            ];
            for (e, did) in happened {
                if !did {
                    continue;
                }
                // The id first: the event is made only when it is new (this runs every tick
                // over every alert of the day).
                if self
                    .emitted
                    .insert(payload::alert_event_id(&self.site, a, e))
                {
                    let (id, mut v) = payload::alert_event(st, &self.site, a, e);
                    if e == JournalEvent::Acknowledged
                        && let Some(by) = self.acknowledged_by(a)
                    {
                        v["by"] = by.into();
                    }
                    new.push((id, v));
                }
            }
        }
        let mut configs = Vec::new();
        for w in st.wearers.values() {
            // Sent and applied may both happen between two looks: each is an event.
            let seen = self
                .syncs
                .entry(w.config.id)
                .or_insert((w.configs_sent, 0.0, true));
            if w.configs_sent > seen.0 {
                *seen = (w.configs_sent, st.now_s, false);
                configs.push(payload::config_event(
                    &self.site,
                    w,
                    "config_sent",
                    st.now_s,
                    st.now_s,
                ));
            }
            if !seen.2
                && let Some(word) = payload::config_outcome(w.sync)
            {
                seen.2 = true;
                configs.push(payload::config_event(&self.site, w, word, seen.1, st.now_s));
            }
        }
        for (id, v) in configs {
            if self.emitted.insert(id.clone()) {
                new.push((id, v));
            }
        }
        let now = super::now_unix_s();
        let events = topic(&self.site, "events");
        let escalations = topic(&self.site, "escalations");
        for (id, mut v) in new {
            v["published_unix_s"] = now.into();
            if v["event"] == "escalated" {
                // Also on a topic of its own, for a phone that listens for nothing else.
                let p = self
                    .guard
                    .seal(&self.site, &escalations, v.to_string().into_bytes());
                if self.escalations.len() >= ESCALATIONS_HELD {
                    self.escalations.remove(0);
                }
                self.escalations.push(p);
            }
            let p = self
                .guard
                .seal(&self.site, &events, v.to_string().into_bytes());
            self.outbox.push(id, p);
        }
        self.forget_archived(st);
    }

    /// Forgets the ids of events of alerts the station no longer holds (archived a day after
    /// they closed), and who acknowledged them: what a publisher remembers is bounded by
    /// what the station holds.
    fn forget_archived(&mut self, st: &crate::model::Station) {
        let held = st.alerts.all().count();
        if self.emitted.len() <= 3 * held + crate::limits::PUBLISHED_IDS_SLACK {
            return;
        }
        let mut ids = HashSet::new();
        for a in st.alerts.all() {
            for e in [
                JournalEvent::Raised,
                JournalEvent::Cleared,
                JournalEvent::Acknowledged,
            ] {
                ids.insert(payload::alert_event_id(&self.site, a, e));
            }
        }
        // A configuration's outcome is published once, by the counts in `syncs`: its ids
        // need not be remembered.
        self.emitted.retain(|id| ids.contains(id));
        let keys: HashSet<AlertKey> = st
            .alerts
            .all()
            .map(crate::model::alerts::Alert::key)
            .collect();
        self.by.retain(|k, _| keys.contains(k));
    }

    /// The retained topics whose payload changed (all of them after a connect).
    fn publish_state(&mut self, session: &Session) {
        // The live picture, not the past a caregiver may be looking back at.
        let Some(st) = session.feed.live_station() else {
            return;
        };
        let name = if st.site_name.is_empty() {
            "default".to_owned()
        } else {
            st.site_name.clone()
        };
        let mut state = vec![(
            topic(&self.site, "status"),
            payload::status(session, st, &self.site, &name),
        )];
        for w in st.wearers.values() {
            state.push((
                topic(&self.site, &format!("wearers/{}/state", w.config.id)),
                payload::wearer(session, st, &self.site, w),
            ));
            if self.options.home_assistant {
                state.extend(payload::home_assistant(&self.site, w));
            }
        }
        for (id, b) in &st.beacons {
            state.push((
                topic(&self.site, &format!("beacons/{id}/state")),
                payload::beacon(st, &self.site, *id, b),
            ));
        }
        // A wearer or beacon no longer in the site: its retained state is cleared (an empty
        // retained message deletes it at the broker).
        let now_topics: HashSet<&String> = state.iter().map(|(t, _)| t).collect();
        let gone: Vec<String> = self
            .retained
            .keys()
            .filter(|t| !now_topics.contains(t))
            .cloned()
            .collect();
        for t in gone {
            if self.link.publish(&t, QoS::AtLeastOnce, true, Vec::new()) {
                self.retained.remove(&t);
            }
        }
        let heartbeat = self.since_heartbeat_s >= HEARTBEAT_S;
        if heartbeat {
            self.since_heartbeat_s = 0.0;
        }
        for (t, v) in state {
            let bytes = v.to_string().into_bytes();
            let changed = self.retained.get(&t) != Some(&bytes);
            let is_status = t.ends_with("/status");
            if !(changed || is_status && heartbeat) {
                continue;
            }
            // Each of ours says when it was sent (outside the comparison: the status's
            // heartbeat); Home Assistant's discovery messages are its own format.
            let mut sent = v;
            if t.starts_with(super::ROOT) {
                sent["sent_unix_s"] = super::now_unix_s().into();
            }
            if self.send(&t, QoS::AtLeastOnce, true, sent.to_string().into_bytes()) {
                self.retained.insert(t, bytes);
            }
        }
    }
}

impl Drop for Publisher {
    /// A station that stops says so (a station that dies is said gone by its last will).
    fn drop(&mut self) {
        if self.link.connected {
            let _ = self.send(
                &topic(&self.site, "status"),
                QoS::AtLeastOnce,
                true,
                payload::offline(&self.site).to_string().into_bytes(),
            );
        }
    }
}

/// The session's site as a topic name; the built-in demo's says it is the demo
/// (`demo-care-home-day`), so that a viewer never takes its invented residents for real ones.
fn site_of(session: &Session) -> String {
    let name = session
        .feed
        .live_station()
        .map_or("", |st| st.site_name.as_str());
    match session.feed {
        crate::app::Feed::Demo(_) => topic_safe(&format!("demo-{name}")),
        _ => topic_safe(name),
    }
}

fn connect(url: &BrokerUrl, site: &str) -> Result<Link, String> {
    let status = topic(site, "status");
    let offline = payload::offline(site).to_string().into_bytes();
    let offline = Guard::new(url.keys.clone()).seal(site, &status, offline);
    let will = LastWill::new(status, offline, QoS::AtLeastOnce, true);
    Link::start(
        url,
        LinkSpec {
            role: "station",
            site: site.to_owned(),
            subscriptions: vec![
                (topic(site, "events"), QoS::AtLeastOnce),
                (topic(site, "ack"), QoS::AtLeastOnce),
            ],
            will: Some(will),
            wake: None,
            // A clean session: what the station must not lose waits in its own outbox, and
            // it subscribes anew at each connect.
            persistent_id: None,
        },
    )
}
