//! Caregiver alerts, pure: derived from what the station model knows, with the time each
//! condition became true (not the time it was noticed), so a replay or a seek raises the very
//! same alerts at the very same times as the live session did.
//!
//! | kind | condition (defaults) | clears when |
//! |---|---|---|
//! | inactivity | no steps and every minute under 35 counts/min (quieter than sitting, 50) for 60 min, 07:00–22:00 | a step or a livelier minute |
//! | not worn | every minute at most 12 counts/min and no steps for 90 min, 07:00–22:00 | a livelier minute or a step |
//! | wearer silent | no message for 120 s | any message |
//! | heard by no beacon | messages arrive (straight to the station node) but no beacon relayed one for 300 s | a relayed message |
//! | low battery | a STATUS under 3400 mV | a STATUS at or above 3500 mV |
//! | beacon silent | nothing from a beacon for 180 s (three BEACON_STATUS missed) | anything from it |
//! | configuration rejected | a CONFIG_ACK with result 1 | a CONFIG_ACK with result 0 |
//!
//! **One alert per ongoing condition.** While a condition holds its alert stays raised, however
//! long; it is raised again only after it has cleared. Inactivity and not worn are decided on
//! the per-minute counts (ACTIVITY messages): a stretch whose every minute is at most the
//! not-worn level is left to the not-worn rule (a unit on a table is not a collapsed person),
//! so one stretch does not raise both. A minute re-sent late (the unit was out of range) is
//! judged where it was measured.
//!
//! **Hours** are of the site's local day, as the station shows times; `from == to` is all
//! day, and `from > to` wraps past midnight. An inactivity stretch counts from the start of
//! the hours at the earliest: someone asleep at 06:30 is inactive from 07:00.

use std::collections::BTreeMap;

use super::{BeaconState, WearerState};
pub use crate::days::{Hours, Zone};

/// A wearer's alert thresholds. A zero duration or threshold turns its rule off.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct AlertRules {
    /// Inactivity: minutes without steps and under [`Self::inactive_counts`].
    pub inactivity_min: u32,
    /// Inactivity: a minute under this many counts is inactive (sitting gives about 50).
    pub inactive_counts: u32,
    /// Inactivity: when it applies.
    pub inactivity_hours: Hours,
    /// Not worn: minutes at or under [`Self::not_worn_counts`] and without steps.
    pub not_worn_min: u32,
    /// Not worn: at most this many counts/min is no motion at all.
    pub not_worn_counts: u32,
    /// Not worn: when it applies.
    pub not_worn_hours: Hours,
    /// Wearer silent: seconds without a message.
    pub silent_s: u32,
    /// Heard by no beacon: seconds without a relayed message while messages still arrive.
    pub no_beacon_s: u32,
    /// Low battery: a reported battery under this, mV.
    pub low_battery_mv: u16,
}

impl Default for AlertRules {
    fn default() -> Self {
        Self {
            inactivity_min: 60,
            inactive_counts: 35,
            inactivity_hours: Hours::DAY,
            not_worn_min: 90,
            not_worn_counts: 12,
            not_worn_hours: Hours::DAY,
            silent_s: 120,
            no_beacon_s: 300,
            low_battery_mv: 3400,
        }
    }
}

/// How far over the low-battery threshold a battery must be again to clear the alert, mV.
pub const BATTERY_CLEAR_MARGIN_MV: u16 = 100;

/// A battery's voltage as a caregiver reads it, to the hundredth of a volt rounded down, so
/// a cell just under its low mark reads under it ("3.39 V" for 3399 mV, not "3.40 V").
#[must_use]
pub fn volts(mv: u16) -> String {
    format!("{}.{:02} V", mv / 1000, mv % 1000 / 10)
}

/// Station-wide thresholds.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct StationRules {
    /// Beacon silent: seconds without anything from a beacon (0: off).
    pub beacon_silent_s: u32,
    /// A fall nobody acknowledged is raised again this often, minutes (0: once).
    pub fall_remind_min: u32,
    /// A fall nobody acknowledged is escalated after this long, minutes (0: never).
    pub fall_escalate_min: u32,
}

impl Default for StationRules {
    fn default() -> Self {
        Self {
            beacon_silent_s: 180,
            fall_remind_min: 2,
            fall_escalate_min: 5,
        }
    }
}

/// What an alert is about.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum AlertKind {
    /// The wearer's unit detected a fall (0x05 FALL).
    Fall,
    /// No steps and very low counts for long.
    Inactivity,
    /// No motion at all for long: the unit is off the body.
    NotWorn,
    /// No message from the wearer.
    WearerSilent,
    /// Messages arrive, but no beacon relays them.
    NoBeacon,
    /// The wearer's battery is low.
    LowBattery,
    /// Nothing from a beacon.
    BeaconSilent,
    /// The wearer refused a configuration.
    ConfigRejected,
    /// Units the site does not list are heard (a neighbour's system, or someone sending).
    UnknownUnits,
    /// The session log cannot be written (a full or read-only disk); the station still sees
    /// everything.
    RecordingStopped,
    /// Frames arrive unencrypted at a site that requires encryption: someone may be sending
    /// forged messages; they are not believed.
    Untrusted,
    /// The station node's port went away (the receiver unplugged, its cable or hub failed):
    /// nobody is watched until it is back.
    ReceiverLost,
    /// The port is open, but nothing in it decodes (a wrong baud or API mode): nobody is
    /// watched.
    NoFrames,
    /// A wearer came into a zone whose rule watches for that (an exit at night).
    Entered,
    /// A wearer went out of a zone whose rule watches for that (the building).
    Left,
    /// A wearer has been in a zone for longer than its rule allows (a bathroom).
    StayedLong,
    /// Nobody has been in a zone for as long as its rule allows.
    NobodyIn,
    /// A wearer in a zone has not moved for as long as its rule allows: a possible collapse
    /// (fainting in a chair has no fall in it).
    Collapse,
    /// A resident's day departed from their own normal (fewer steps, up later, more night
    /// visits, longer in the bathroom, less out of their room): a gentle note, once a day at
    /// most per resident and figure ([`crate::history::norms`]).
    Changed,
}

impl AlertKind {
    /// Every kind, in display order.
    pub const ALL: [Self; 19] = [
        Self::Fall,
        Self::Inactivity,
        Self::NotWorn,
        Self::WearerSilent,
        Self::NoBeacon,
        Self::LowBattery,
        Self::BeaconSilent,
        Self::ConfigRejected,
        Self::UnknownUnits,
        Self::RecordingStopped,
        Self::Untrusted,
        Self::ReceiverLost,
        Self::NoFrames,
        Self::Entered,
        Self::Left,
        Self::StayedLong,
        Self::NobodyIn,
        Self::Collapse,
        Self::Changed,
    ];

    /// A short name for lists.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::Fall => "FALL",
            Self::Inactivity => "inactive",
            Self::NotWorn => "not worn",
            Self::WearerSilent => "silent",
            Self::NoBeacon => "no beacon",
            Self::LowBattery => "low battery",
            Self::BeaconSilent => "beacon silent",
            Self::ConfigRejected => "config rejected",
            Self::UnknownUnits => "unknown units",
            Self::RecordingStopped => "recording stopped",
            Self::Untrusted => "untrusted frames",
            Self::ReceiverLost => "receiver unplugged",
            Self::NoFrames => "no frames",
            Self::Entered => "entered",
            Self::Left => "left",
            Self::StayedLong => "long stay",
            Self::NobodyIn => "nobody in",
            Self::Collapse => "not moving",
            Self::Changed => "changed",
        }
    }

    /// Whether a zone rule raises it.
    #[must_use]
    pub fn of_zone(self) -> bool {
        matches!(
            self,
            Self::Entered | Self::Left | Self::StayedLong | Self::NobodyIn | Self::Collapse
        )
    }

    /// Whether it may be someone in danger (shown first, flashed).
    #[must_use]
    pub fn urgent(self) -> bool {
        matches!(
            self,
            Self::Fall
                | Self::Inactivity
                | Self::WearerSilent
                | Self::Entered
                | Self::Left
                | Self::StayedLong
                | Self::Collapse
                | Self::ReceiverLost
                | Self::NoFrames
        )
    }
}

/// Who an alert is about.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum Subject {
    /// A wearer, by node id.
    Wearer(u16),
    /// A beacon, by node id.
    Beacon(u16),
    /// The site as a whole.
    Site,
    /// A wearer in a room or zone of the site (its index in the site's rooms).
    InRoom {
        /// The wearer's node id.
        wearer: u16,
        /// The room's index.
        room: u16,
    },
    /// A room or zone of the site, by its index.
    Room(u16),
}

impl Subject {
    /// The wearer it is about, if it is about one.
    #[must_use]
    pub fn wearer(self) -> Option<u16> {
        match self {
            Self::Wearer(w) | Self::InRoom { wearer: w, .. } => Some(w),
            _ => None,
        }
    }

    /// The wearer, beacon and room (its index in the site's rooms) it names, each if any.
    #[must_use]
    pub fn parts(self) -> (Option<u16>, Option<u16>, Option<u16>) {
        match self {
            Self::Wearer(id) => (Some(id), None, None),
            Self::Beacon(id) => (None, Some(id), None),
            Self::Site => (None, None, None),
            Self::InRoom { wearer, room } => (Some(wearer), None, Some(room)),
            Self::Room(r) => (None, None, Some(r)),
        }
    }
}

/// Identifies an alert across sessions (live, replay, the journal): kind, subject and the
/// millisecond it was raised at.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub struct AlertKey {
    /// Kind.
    pub kind: AlertKind,
    /// Subject.
    pub subject: Subject,
    /// When raised, Unix milliseconds.
    pub raised_ms: i64,
}

/// One alert.
#[derive(Clone, Debug, PartialEq)]
pub struct Alert {
    /// Kind.
    pub kind: AlertKind,
    /// Who.
    pub subject: Subject,
    /// When the condition became true, Unix s.
    pub raised_s: f64,
    /// When it ended, Unix s.
    pub cleared_s: Option<f64>,
    /// When a caregiver acknowledged it, Unix s.
    pub acked_s: Option<f64>,
    /// Who acknowledged it, as they gave their name (empty: not given).
    pub acked_by: String,
    /// What was seen, in words ("no steps, hardly moving since 10:02 (every minute under 35
    /// counts/min)").
    pub detail: String,
    /// A fall's own facts (fall alerts only).
    pub fall: Option<FallAlert>,
}

/// What a caregiver found a fall to be, when acknowledging it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FallCause {
    /// The wearer fell.
    Fall,
    /// Nearly fell, or went down on purpose and could not get up.
    NearMiss,
    /// Nothing happened (the unit was dropped, knocked).
    FalseAlarm,
}

impl FallCause {
    /// Every cause, in the order offered.
    pub const ALL: [Self; 3] = [Self::Fall, Self::NearMiss, Self::FalseAlarm];

    /// In words.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::Fall => "fall",
            Self::NearMiss => "near-miss",
            Self::FalseAlarm => "false alarm",
        }
    }
}

/// A fall alert's facts beside its words.
#[derive(Clone, Debug, PartialEq)]
pub struct FallAlert {
    /// The station's number for the fall ([`crate::model::wearer::falls::FallSeen::serial`]).
    pub serial: u64,
    /// The unit's number for the fall.
    pub fall_id: u16,
    /// Peak of the impact, g.
    pub impact_g: f64,
    /// How far the unit turned, degrees.
    pub tilt_deg: f64,
    /// When the station first heard of it, Unix s (reminders and escalation count from it).
    pub heard_s: f64,
    /// Lying still for, s, as of the latest look.
    pub still_s: f64,
    /// When the wearer moved again (the unit said so), Unix s.
    pub moved_again_s: Option<f64>,
    /// Times raised again while nobody acknowledged it.
    pub reminders: u32,
    /// When it was escalated (nobody acknowledged it in time), Unix s.
    pub escalated_s: Option<f64>,
    /// Who acknowledged it, and what they found.
    pub by: String,
    /// What it was, as the caregiver who acknowledged it said.
    pub cause: Option<FallCause>,
    /// Where it happened in words ("in Bathroom", "near 3.2 m east, 4.0 m north"), once
    /// the station has worked it out.
    pub place: Option<String>,
    /// Its words were written after it was acknowledged (an acknowledged fall that is over
    /// is worded once more, without "nobody has acknowledged it", then left alone).
    pub worded_acked: bool,
}

impl Alert {
    /// Its key.
    #[must_use]
    pub fn key(&self) -> AlertKey {
        AlertKey {
            kind: self.kind,
            subject: self.subject,
            raised_ms: (self.raised_s * 1000.0).round() as i64,
        }
    }

    /// Whether the condition still holds.
    #[must_use]
    pub fn active(&self) -> bool {
        self.cleared_s.is_none()
    }

    /// Whether it still needs a caregiver: raised and not acknowledged.
    #[must_use]
    pub fn needs_attention(&self) -> bool {
        self.acked_s.is_none()
    }
}

/// Every alert so far and what is ongoing.
#[derive(Clone, Debug, Default)]
pub struct Alerts {
    /// Every alert, in the order raised.
    pub list: Vec<Alert>,
    /// The zone rules' alerts, worked out from where the wearers were ([`zones`]) and set
    /// whole ([`Self::set_zones`]), in the order raised.
    zones: Vec<Alert>,
    /// Acknowledgements of zone alerts, kept apart: a zone alert is worked out anew each time
    /// (and may be missing a while, as a wearer's track is worked out again).
    zone_acks: BTreeMap<AlertKey, (f64, String)>,
    /// Station-wide thresholds.
    pub rules: StationRules,
    /// What is ongoing: (subject, kind, index in `list`). Few at a time, so a short list is
    /// quicker than a map on the path of every message.
    ongoing: Vec<(Subject, AlertKind, usize)>,
    /// Time of the first event seen (beacons never heard count from it).
    first_s: Option<f64>,
    /// No time-based condition can become true before this.
    next_check_s: f64,
    /// Since when the station cannot hear anyone (its receiver unplugged, or nothing in the
    /// port decodes): silence is then the receiver's alert, not each wearer's and beacon's.
    deaf_since: Option<f64>,
    /// When the station last could hear again: silence is reckoned from then at the
    /// earliest.
    hears_from_s: f64,
    /// The site's clock: alert hours and the times in alert texts are read on it.
    pub zone: Zone,
    /// When a fall alert next needs a look (its reminder, escalation, "lying still for").
    next_fall_s: f64,
}

mod engine;
mod falls;
pub mod zones;
pub use engine::LOOK_BACK_MIN;

/// A low battery in volts, as the resident's card says it on hover.
fn low_battery_words(mv: u16, low_mv: u16) -> String {
    format!(
        "{}, low under {}: charge or change the battery",
        volts(mv),
        volts(low_mv)
    )
}

/// "nothing heard since 10:02, last near beacon West rooms".
fn silent_words(
    zone: &Zone,
    w: &WearerState,
    last_s: f64,
    beacons: &BTreeMap<u16, BeaconState>,
) -> String {
    format!(
        "nothing heard since {}{}",
        zone.hm(last_s),
        last_heard_by(w, beacons)
    )
}

/// Where to look first for a wearer gone silent: ", last near beacon West rooms", the
/// receiver that heard its last message loudest (the nearest; unlike the dead-reckoned
/// position it does not drift over a day), or ", last heard nearest the station's own
/// receiver" when that was the station node itself; nothing when none is known.
fn last_heard_by(w: &WearerState, beacons: &BTreeMap<u16, BeaconState>) -> String {
    // The last message: every receiver that hears one message passes it on within a second
    // or two of the others; an older reading is of where the wearer was before.
    const ONE_MESSAGE_S: f64 = 2.0;
    let Some(latest) = w.rssi.values().map(|e| e.1).max_by(f64::total_cmp) else {
        return String::new();
    };
    let loudest = w
        .rssi
        .iter()
        .filter(|(_, (_, t, _))| *t >= latest - ONE_MESSAGE_S)
        .max_by_key(|(_, (rssi, _, _))| *rssi);
    match loudest {
        Some((0, _)) => ", last heard nearest the station's own receiver".to_owned(),
        Some((id, _)) => {
            let name = beacons
                .get(id)
                .and_then(|b| b.config.as_ref())
                .map_or_else(|| format!("{id}"), |c| c.name.clone());
            format!(", last near beacon {name}")
        }
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::{BTreeMap, WearerState, last_heard_by};

    /// Where a silent wearer was last heard: by its last message's receivers only, the
    /// station's own among them.
    #[test]
    fn a_silent_wearer_was_last_near_the_loudest_receiver_of_its_last_message() {
        let mut w = WearerState::new(crate::model::WearerConfig::default(), 0.0);
        let beacons = BTreeMap::new();
        assert_eq!(last_heard_by(&w, &beacons), "", "never heard");
        // Beacon 7 heard it loudly half a minute before; its last message only beacon 9
        // (weakly, a second after the station's own receiver, weaker still).
        w.rssi.insert(7, (-50, 70.0, 3));
        w.rssi.insert(0, (-95, 99.0, 1));
        w.rssi.insert(9, (-90, 100.0, 5));
        assert_eq!(last_heard_by(&w, &beacons), ", last near beacon 9");
        // The station's receiver louder: nearest it.
        w.rssi.insert(0, (-60, 99.5, 2));
        assert_eq!(
            last_heard_by(&w, &beacons),
            ", last heard nearest the station's own receiver"
        );
    }

    #[test]
    fn a_battery_just_under_its_mark_reads_under_it() {
        assert_eq!(super::volts(3399), "3.39 V");
        assert_eq!(super::volts(3400), "3.40 V");
        assert_eq!(super::volts(4005), "4.00 V");
        assert_eq!(super::volts(950), "0.95 V");
    }
}
