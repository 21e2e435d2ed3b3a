//! The payloads a station publishes, as JSON (`docs/mqtt.md`). Each carries `"v"`
//! ([`super::VERSION`]) and its site. A wearer's state has the fields of `replay --summary`'s
//! wearers, and what a caregiver looks at: room, activity level, open alerts.

use serde_json::{Value, json};

use crate::app::Session;
use crate::model::Station;
use crate::model::alerts::{Alert, Subject};
use crate::model::{BeaconState, ConfigSync, WearerState};
use crate::record::journal::JournalEvent;

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

/// An alert: its key (what an acknowledgement names), kind, subject, times and words.
#[must_use]
pub fn alert(st: &Station, a: &Alert) -> Value {
    let (wearer, beacon, room) = a.subject.parts();
    json!({
        "key": a.key(),
        "kind": a.kind,
        "urgent": a.kind.urgent(),
        "wearer": wearer,
        "beacon": beacon,
        "room": room.and_then(|r| st.rooms.get(usize::from(r))).map(|r| &r.name),
        "text": crate::app::alert_text(st, a),
        "raised_unix_s": round2(a.raised_s),
        "cleared_unix_s": a.cleared_s.map(round2),
        "acknowledged_unix_s": a.acked_s.map(round2),
        "fall": a.fall.as_ref().map(|f| json!({
            "fall_id": f.fall_id,
            "impact_g": round2(f.impact_g),
            "tilt_deg": f.tilt_deg.round(),
            "lying_still_s": f.still_s.round(),
            "moved_again_unix_s": f.moved_again_s.map(round2),
            "place": f.place,
            "reminders": f.reminders,
            "escalated_unix_s": f.escalated_s.map(round2),
            "by": (!f.by.is_empty()).then_some(&f.by),
            "cause": f.cause.map(crate::model::alerts::FallCause::label),
        })),
    })
}

/// Alerts still open (ongoing, or not yet acknowledged) about what `pick` selects.
fn open_alerts(st: &Station, pick: impl Fn(Subject) -> bool) -> Vec<Value> {
    st.alerts
        .all()
        .filter(|a| (a.active() || a.needs_attention()) && pick(a.subject))
        .map(|a| alert(st, a))
        .collect()
}

/// A wearer's retained state.
#[must_use]
pub fn wearer(session: &Session, st: &Station, site: &str, w: &WearerState) -> Value {
    let id = w.config.id;
    let now = st.now_s;
    let corrected = session
        .tracks
        .get(id)
        .filter(|_| session.corrected_ready(id))
        .map(|c| c.position_at(now));
    let p = corrected.unwrap_or_else(|| w.position());
    // Today on the site's clock (a wearer's model keeps yesterday's last minutes too).
    let today = st.zone().day_start(now);
    let levels = w.minutes_per_level(today, f64::INFINITY);
    let latest = w.latest_minute(now);
    let room = session.presence(id).and_then(|p| p.current()).map(|v| {
        let name = v.room.and_then(|r| st.rooms.get(r)).map(|r| &r.name);
        // Unknown (the beacon that would tell is silent): no room, only where it points.
        json!({
            "name": if v.known { name } else { None },
            "known": v.known,
            "near": if v.known { None } else { name },
            "since_unix_s": round2(v.from_s),
        })
    });
    json!({
        "v": super::VERSION,
        "site": site,
        "id": id,
        "name": w.config.name,
        "room": room,
        "east_m": round2(p.east_m),
        "north_m": round2(p.north_m),
        "position": if corrected.is_some() { "corrected" } else { "dead_reckoning" },
        "level": latest.map(|m| w.config.cut_points.level(m.counts)),
        "counts_per_min": latest.map(|m| m.counts),
        "steps": w.steps_between(today, f64::INFINITY),
        "distance_m": round2(w.distance_between_m(today, f64::INFINITY)),
        "minutes": {"sitting": levels[0], "walking": levels[1], "running": levels[2]},
        "battery_mv": w.battery_mv,
        "last_seen_unix_s": w.last_seen_s.map(round2),
        "loss_pct": round2(w.loss_pct()),
        "config": sync_word(w.sync),
        "alerts": open_alerts(st, |s| s.wearer() == Some(id)),
    })
}

/// A beacon's retained state.
#[must_use]
pub fn beacon(st: &Station, site: &str, id: u16, b: &BeaconState) -> Value {
    let c = b.config.as_ref();
    json!({
        "v": super::VERSION,
        "site": site,
        "id": id,
        "name": c.map_or_else(|| format!("Beacon {id}"), |c| c.name.clone()),
        "east_m": c.map(|c| round2(c.east_m)),
        "north_m": c.map(|c| round2(c.north_m)),
        "relayed": b.relayed,
        "battery_mv": b.battery_mv,
        "mains": b.mains,
        "last_heard_unix_s": b.last_heard_s.map(round2),
        "alerts": open_alerts(st, |s| s == Subject::Beacon(id)),
    })
}

/// The station's retained status (its last will says `"online": false`).
#[must_use]
pub fn status(session: &Session, st: &Station, site: &str, name: &str) -> Value {
    json!({
        "v": super::VERSION,
        "site": site,
        "name": name,
        "online": true,
        "source": session.feed.describe(),
        "timezone": st.zone().name(),
        "wearers": st.wearers.len(),
        "beacons": st.beacons.len(),
        // Which are the site's: a viewer forgets any other it still holds (one whose clear
        // it missed).
        "wearer_ids": st.wearers.keys().collect::<Vec<_>>(),
        "beacon_ids": st.beacons.keys().collect::<Vec<_>>(),
        "problems": session.problems(),
        "alerts": open_alerts(st, |s| matches!(s, Subject::Site | Subject::Room(_))),
    })
}

/// The station's last will: published by the broker when the station is gone.
#[must_use]
pub fn offline(site: &str) -> Value {
    json!({"v": super::VERSION, "site": site, "online": false})
}

/// The config state in a word.
fn sync_word(s: ConfigSync) -> &'static str {
    match s {
        ConfigSync::Unknown => "unit's own",
        ConfigSync::Pending { .. } => "sent",
        ConfigSync::InSync => "applied",
        ConfigSync::Rejected => "rejected",
        ConfigSync::Undelivered(_) => "undelivered",
    }
}

/// An alert's event: its id (the same whenever and however often it is made) and JSON.
#[must_use]
pub fn alert_event(st: &Station, site: &str, a: &Alert, event: JournalEvent) -> (String, Value) {
    let t = match event {
        JournalEvent::Raised => Some(a.raised_s),
        JournalEvent::Cleared => a.cleared_s,
        JournalEvent::Acknowledged => a.acked_s,
        JournalEvent::Reminded => Some(st.now_s),
        JournalEvent::Escalated => a.fall.as_ref().and_then(|f| f.escalated_s),
    };
    let id = alert_event_id(site, a, event);
    let v = json!({
        "v": super::VERSION,
        "site": site,
        "id": id,
        "event": event_word(event),
        "t_unix_s": t.map(round2),
        "alert": alert(st, a),
    });
    (id, v)
}

/// The id of [`alert_event`], without making the event: the site, the event and the key.
#[must_use]
pub fn alert_event_id(site: &str, a: &Alert, event: JournalEvent) -> String {
    let key = serde_json::to_string(&a.key()).unwrap_or_default();
    format!("{site}/{}/{key}", event_word(event))
}

fn event_word(event: JournalEvent) -> &'static str {
    match event {
        JournalEvent::Raised => "raised",
        JournalEvent::Cleared => "cleared",
        JournalEvent::Acknowledged => "acknowledged",
        JournalEvent::Reminded => "reminded",
        JournalEvent::Escalated => "escalated",
    }
}

/// A configuration event of a wearer: `word` (`config_sent`, `config_applied`,
/// `config_rejected`, `config_undelivered`) of the configuration the station sent at
/// `sent_unix_s` (which, with the word and wearer, makes its id), happening at `t_unix_s`.
#[must_use]
pub fn config_event(
    site: &str,
    w: &WearerState,
    word: &str,
    sent_unix_s: f64,
    t_unix_s: f64,
) -> (String, Value) {
    let id = format!(
        "{site}/{word}/{}/{}",
        w.config.id,
        (sent_unix_s * 1000.0).round() as i64
    );
    let v = json!({
        "v": super::VERSION,
        "site": site,
        "id": id,
        "event": word,
        "t_unix_s": round2(t_unix_s),
        "wearer": w.config.id,
        "name": w.config.name,
        "stride_m": w.config.stride_m,
    });
    (id, v)
}

/// The word for what became of the configuration last sent (`None` while it is on its way).
#[must_use]
pub fn config_outcome(s: ConfigSync) -> Option<&'static str> {
    match s {
        ConfigSync::Unknown | ConfigSync::Pending { .. } => None,
        ConfigSync::InSync => Some("config_applied"),
        ConfigSync::Rejected => Some("config_rejected"),
        ConfigSync::Undelivered(_) => Some("config_undelivered"),
    }
}

/// Home Assistant's MQTT discovery messages for a wearer (retained, under `homeassistant/`):
/// battery, room, activity and steps as sensors of one device, read from the wearer's state
/// topic, available while the station's status says online.
#[must_use]
pub fn home_assistant(site: &str, w: &WearerState) -> Vec<(String, Value)> {
    let id = w.config.id;
    let unique = format!("pns_{}_{id}", site.replace('-', "_"));
    let state = super::topic(site, &format!("wearers/{id}/state"));
    let sensors = [
        (
            "battery",
            "Battery",
            "{{ (value_json.battery_mv / 1000) | round(2, 'floor') if value_json.battery_mv is not none }}",
            Some(("V", "voltage")),
        ),
        (
            "room",
            "Room",
            "{{ value_json.room.name if value_json.room and value_json.room.name else 'none' }}",
            None,
        ),
        (
            "activity",
            "Activity",
            "{{ value_json.level or 'unknown' }}",
            None,
        ),
        ("steps", "Steps today", "{{ value_json.steps }}", None),
    ];
    sensors
        .into_iter()
        .map(|(key, name, template, unit)| {
            let mut v = json!({
                "name": name,
                "unique_id": format!("{unique}_{key}"),
                "object_id": format!("{unique}_{key}"),
                "state_topic": state,
                "value_template": template,
                "availability_topic": super::topic(site, "status"),
                "availability_template": "{{ 'online' if value_json.online else 'offline' }}",
                "device": {
                    "identifiers": [unique],
                    "name": w.config.name,
                    "manufacturer": "pns-station",
                    "model": "wearer unit",
                    "suggested_area": site,
                },
            });
            if let Some((u, class)) = unit {
                v["unit_of_measurement"] = u.into();
                v["device_class"] = class.into();
            }
            if key == "steps" {
                v["state_class"] = "total_increasing".into();
            }
            (format!("homeassistant/sensor/{unique}/{key}/config"), v)
        })
        .collect()
}
