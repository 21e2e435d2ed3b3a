//! What a viewer holds: each site's picture, the events seen, the alerts listed.

use std::collections::BTreeMap;

use serde_json::Value;

use super::STALE_AFTER_S;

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
    /// The keys of the open alerts each state topic lists now.
    pub(super) open: BTreeMap<String, Vec<String>>,
}

/// How a site's picture is stale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stale {
    /// The station said it went (its status, or its last will), rather than fell silent.
    pub offline: bool,
    /// The last word from it that this viewer knows the time of, Unix s.
    pub since_s: Option<f64>,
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

    /// Whether the site's picture is stale: the station is offline, or silent for
    /// [`STALE_AFTER_S`] on this viewer's clock. (The station's own clock is used only for a
    /// site heard of only from the broker's retained store.)
    #[must_use]
    pub fn stale(&self, now_s: f64) -> Option<Stale> {
        let sent = self
            .status
            .as_ref()
            .and_then(|s| s.get("sent_unix_s"))
            .and_then(Value::as_f64);
        // Heard of only from the retained store: the latest its states say they were sent
        // (a last will carries no time).
        let retained = self
            .wearers
            .values()
            .chain(self.beacons.values())
            .filter_map(|v| v.get("sent_unix_s").and_then(Value::as_f64))
            .reduce(f64::max);
        let last = self.last_heard_s.or(sent).or(retained);
        let offline = !self.online();
        let silent = last.is_none_or(|t| now_s - t > STALE_AFTER_S);
        (offline || silent).then_some(Stale {
            offline,
            since_s: last,
        })
    }

    /// Whether the station cannot hear its wearers: its receiver is unplugged, or its port
    /// decodes nothing (an ongoing site alert its status lists); the alert's label and since
    /// when, Unix s.
    #[must_use]
    pub fn deaf(&self) -> Option<(&'static str, Option<f64>)> {
        let alerts = self.status.as_ref()?.get("alerts")?.as_array()?;
        alerts.iter().find_map(|a| {
            let kind: crate::model::alerts::AlertKind =
                serde_json::from_value(a.get("kind")?.clone()).ok()?;
            let ongoing = a.get("cleared_unix_s").is_none_or(Value::is_null);
            matches!(
                kind,
                crate::model::alerts::AlertKind::ReceiverLost
                    | crate::model::alerts::AlertKind::NoFrames
            )
            .then_some(())
            .filter(|()| ongoing)?;
            Some((kind.label(), a.get("raised_unix_s").and_then(Value::as_f64)))
        })
    }

    /// Whether an alert (by its key's JSON) is among the open alerts the site's states list.
    #[must_use]
    pub fn lists(&self, key: &str) -> bool {
        self.open.values().any(|keys| keys.iter().any(|k| k == key))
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
    /// When an acknowledgement was sent from here (until the station confirms it).
    pub ack_sent_s: Option<f64>,
    /// When this viewer first had it, Unix s.
    pub first_seen_s: f64,
    /// Still open at the station (ongoing or not yet acknowledged): listed in its site's
    /// retained states now, or just arrived.
    pub open: bool,
}

/// An acknowledgement not confirmed by the station within this long may be sent again, s.
pub const ACK_WAIT_S: f64 = 15.0;

impl ViewAlert {
    /// An acknowledgement was sent from here less than [`ACK_WAIT_S`] ago and is not yet
    /// confirmed.
    #[must_use]
    pub fn ack_pending(&self, now_s: f64) -> bool {
        !self.acknowledged() && self.ack_sent_s.is_some_and(|t| now_s - t < ACK_WAIT_S)
    }
    /// Urgent (a fall, a silent wearer: what a nurse goes to first).
    #[must_use]
    pub fn urgent(&self) -> bool {
        self.alert["urgent"].as_bool().unwrap_or(false)
    }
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
