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
//! **Hours** are of the day in UTC, as the station shows times; `from == to` is all day, and
//! `from > to` wraps past midnight. An inactivity stretch counts from the start of the hours at
//! the earliest: someone asleep at 06:30 is inactive from 07:00.

use std::collections::BTreeMap;

use super::{BeaconState, WearerState};

/// Hours of the day when a rule applies, minutes since midnight UTC.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Hours {
    /// Start, minutes after midnight (0..1440).
    pub from_min: u16,
    /// End, minutes after midnight (0..1440); equal to `from_min` for all day.
    pub to_min: u16,
}

impl Hours {
    /// All day.
    pub const ALL_DAY: Self = Self {
        from_min: 0,
        to_min: 0,
    };
    /// The day hours, 07:00–22:00.
    pub const DAY: Self = Self {
        from_min: 7 * 60,
        to_min: 22 * 60,
    };

    /// Whether these are all day.
    #[must_use]
    pub fn all_day(self) -> bool {
        self.from_min % 1440 == self.to_min % 1440
    }

    /// Whether time `t_s` (Unix seconds) falls within the hours.
    #[must_use]
    pub fn contains(self, t_s: f64) -> bool {
        self.window_at(t_s).is_some()
    }

    /// The window of these hours that contains `t_s`: its start and end, Unix seconds.
    #[must_use]
    pub fn window_at(self, t_s: f64) -> Option<(f64, f64)> {
        if self.all_day() {
            return Some((f64::NEG_INFINITY, f64::INFINITY));
        }
        let day = crate::days::day_start(t_s);
        [day - crate::days::DAY_S, day]
            .into_iter()
            .map(|d| self.window_of_day(d))
            .find(|&(a, b)| a <= t_s && t_s < b)
    }

    fn window_of_day(self, day_s: f64) -> (f64, f64) {
        let from = day_s + f64::from(self.from_min) * 60.0;
        let mut to = day_s + f64::from(self.to_min) * 60.0;
        if to <= from {
            to += crate::days::DAY_S;
        }
        (from, to)
    }

    /// The first time a condition that has held since `since_s` has held for `need_s` within
    /// one window of these hours (counting from the window's start at the earliest), if that is
    /// no later than `until_s`.
    #[must_use]
    pub fn due(self, since_s: f64, need_s: f64, until_s: f64) -> Option<f64> {
        if self.all_day() {
            let due = since_s + need_s;
            return (due <= until_s).then_some(due);
        }
        let mut day = crate::days::day_start(since_s) - crate::days::DAY_S;
        while day <= until_s {
            let (a, b) = self.window_of_day(day);
            let due = a.max(since_s) + need_s;
            if due <= b && b > since_s {
                return (due <= until_s).then_some(due);
            }
            day += crate::days::DAY_S;
        }
        None
    }

    /// "07:00–22:00", or "all day".
    #[must_use]
    pub fn label(self) -> String {
        if self.all_day() {
            return "all day".into();
        }
        let hm = |m: u16| format!("{:02}:{:02}", m / 60, m % 60);
        format!("{}–{}", hm(self.from_min), hm(self.to_min))
    }
}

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

/// Station-wide thresholds.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default)]
pub struct StationRules {
    /// Beacon silent: seconds without anything from a beacon (0: off).
    pub beacon_silent_s: u32,
}

impl Default for StationRules {
    fn default() -> Self {
        Self {
            beacon_silent_s: 180,
        }
    }
}

/// What an alert is about.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "snake_case")]
pub enum AlertKind {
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
}

impl AlertKind {
    /// Every kind, in display order.
    pub const ALL: [Self; 7] = [
        Self::Inactivity,
        Self::NotWorn,
        Self::WearerSilent,
        Self::NoBeacon,
        Self::LowBattery,
        Self::BeaconSilent,
        Self::ConfigRejected,
    ];

    /// A short name for lists.
    #[must_use]
    pub fn label(self) -> &'static str {
        match self {
            Self::Inactivity => "inactive",
            Self::NotWorn => "not worn",
            Self::WearerSilent => "silent",
            Self::NoBeacon => "no beacon",
            Self::LowBattery => "low battery",
            Self::BeaconSilent => "beacon silent",
            Self::ConfigRejected => "config rejected",
        }
    }

    /// Whether it may be someone in danger (shown first, flashed).
    #[must_use]
    pub fn urgent(self) -> bool {
        matches!(self, Self::Inactivity | Self::WearerSilent)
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
    /// What was seen, in words ("no steps, under 35 counts/min since 10:02").
    pub detail: String,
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
    /// Station-wide thresholds.
    pub rules: StationRules,
    /// What is ongoing: (subject, kind, index in `list`). Few at a time, so a short list is
    /// quicker than a map on the path of every message.
    ongoing: Vec<(Subject, AlertKind, usize)>,
    /// Time of the first event seen (beacons never heard count from it).
    first_s: Option<f64>,
    /// No time-based condition can become true before this.
    next_check_s: f64,
}

/// "14:05": a time of day in UTC, as the station shows it.
#[must_use]
pub fn hhmm(t_s: f64) -> String {
    chrono::DateTime::from_timestamp(t_s.floor() as i64, 0)
        .map_or_else(String::new, |d| d.format("%H:%M").to_string())
}

impl Alerts {
    /// Alerts with these station-wide thresholds.
    #[must_use]
    pub fn new(rules: StationRules) -> Self {
        Self {
            rules,
            ..Self::default()
        }
    }

    /// The ongoing alert of this kind about this subject.
    #[must_use]
    pub fn ongoing(&self, subject: Subject, kind: AlertKind) -> Option<&Alert> {
        self.ongoing_index(subject, kind).map(|i| &self.list[i])
    }

    fn ongoing_index(&self, subject: Subject, kind: AlertKind) -> Option<usize> {
        self.ongoing
            .iter()
            .find(|(s, k, _)| *s == subject && *k == kind)
            .map(|&(_, _, i)| i)
    }

    /// Alerts raised and not yet acknowledged.
    pub fn unacknowledged(&self) -> impl Iterator<Item = &Alert> {
        self.list.iter().filter(|a| a.needs_attention())
    }

    /// Acknowledges the alert with this key at `t_s`; false when there is no such alert.
    pub fn acknowledge(&mut self, key: AlertKey, t_s: f64) -> bool {
        match self.list.iter_mut().find(|a| a.key() == key) {
            Some(a) => {
                if a.acked_s.is_none() {
                    a.acked_s = Some(t_s);
                }
                true
            }
            None => false,
        }
    }

    fn raise(&mut self, subject: Subject, kind: AlertKind, t_s: f64, detail: String) {
        if self.ongoing_index(subject, kind).is_some() {
            return;
        }
        self.ongoing.push((subject, kind, self.list.len()));
        self.list.push(Alert {
            kind,
            subject,
            raised_s: t_s,
            cleared_s: None,
            acked_s: None,
            detail,
        });
    }

    fn clear(&mut self, subject: Subject, kind: AlertKind, t_s: f64) {
        if self.ongoing.is_empty() {
            return; // the usual case, on the hot path of every message
        }
        let Some(at) = self
            .ongoing
            .iter()
            .position(|(s, k, _)| *s == subject && *k == kind)
        else {
            return;
        };
        let (_, _, i) = self.ongoing.swap_remove(at);
        {
            let a = &mut self.list[i];
            a.cleared_s = Some(t_s.max(a.raised_s));
        }
    }

    /// Notes that something arrived at `t_s` (before it is processed).
    pub fn seen_event(&mut self, t_s: f64) {
        self.first_s.get_or_insert(t_s);
    }

    /// A beacon was heard at `t_s`.
    pub fn beacon_heard(&mut self, beacon: u16, t_s: f64) {
        self.clear(Subject::Beacon(beacon), AlertKind::BeaconSilent, t_s);
    }

    /// After a wearer's message was processed: `via` is the beacon that relayed it (`None` or
    /// beacon 0 when the station node heard it itself), `fresh` false for a duplicate.
    pub fn wearer_message(
        &mut self,
        t_s: f64,
        w: &WearerState,
        body: &crate::protocol::pns::Body,
        via: Option<u16>,
        fresh: bool,
    ) {
        use crate::protocol::pns::Body;
        let id = w.config.id;
        let who = Subject::Wearer(id);
        let rules = w.config.alerts;
        self.clear(who, AlertKind::WearerSilent, t_s);
        let relayed = via.is_some_and(|b| b != 0);
        if relayed {
            self.clear(who, AlertKind::NoBeacon, t_s);
        } else if rules.no_beacon_s > 0 {
            let since = w.last_relayed_s.or(w.first_seen_s).unwrap_or(t_s);
            if t_s - since >= f64::from(rules.no_beacon_s) {
                self.raise(
                    who,
                    AlertKind::NoBeacon,
                    t_s,
                    format!("no beacon has relayed it since {}", hhmm(since)),
                );
            }
        }
        if !fresh {
            return;
        }
        match body {
            Body::Status(s) if rules.low_battery_mv > 0 => {
                if s.battery_mv < rules.low_battery_mv {
                    self.raise(
                        who,
                        AlertKind::LowBattery,
                        t_s,
                        format!("battery {} mV", s.battery_mv),
                    );
                } else if s.battery_mv
                    >= rules.low_battery_mv.saturating_add(BATTERY_CLEAR_MARGIN_MV)
                {
                    self.clear(who, AlertKind::LowBattery, t_s);
                }
            }
            Body::ConfigAck(a) => {
                if a.result == 0 {
                    self.clear(who, AlertKind::ConfigRejected, t_s);
                } else {
                    self.raise(
                        who,
                        AlertKind::ConfigRejected,
                        t_s,
                        format!("the unit refused a configuration (result {})", a.result),
                    );
                }
            }
            Body::Activity(_) => self.rest(w),
            // A step only ends a stretch (a new minute decides whether one began).
            Body::Step(_)
                if self.ongoing_index(who, AlertKind::Inactivity).is_some()
                    || self.ongoing_index(who, AlertKind::NotWorn).is_some() =>
            {
                self.rest(w);
            }
            _ => {}
        }
    }

    /// Inactivity and not worn, from the wearer's minutes and steps.
    fn rest(&mut self, w: &WearerState) {
        let rules = w.config.alerts;
        let who = Subject::Wearer(w.config.id);
        let Some((&last, latest)) = w.minutes.last_key_value() else {
            return;
        };
        let quiet = latest.steps == 0
            && latest.counts < rules.inactive_counts.max(rules.not_worn_counts + 1);
        let ongoing = self.ongoing_index(who, AlertKind::Inactivity).is_some()
            || self.ongoing_index(who, AlertKind::NotWorn).is_some();
        if !quiet && !ongoing {
            return; // a lively minute, nothing to end: the usual case
        }
        let last_end = (last + 1) as f64 * 60.0;
        let last_step = w.steps.last().map(|s| s.t_s);
        let inactive = Stretch::back_from(w, last, rules.inactive_counts.saturating_sub(1));
        let still = Stretch::back_from(w, last, rules.not_worn_counts);
        for (kind, stretch, need_min, hours, detail) in [
            (
                AlertKind::Inactivity,
                inactive,
                rules.inactivity_min,
                rules.inactivity_hours,
                format!("no steps, under {} counts/min", rules.inactive_counts),
            ),
            (
                AlertKind::NotWorn,
                still,
                rules.not_worn_min,
                rules.not_worn_hours,
                "no motion at all".to_owned(),
            ),
        ] {
            if rules.inactive_counts == 0 && kind == AlertKind::Inactivity {
                continue;
            }
            let since = stretch.start_s(last_step);
            let due = (need_min > 0 && since < last_end)
                .then(|| hours.due(since, f64::from(need_min) * 60.0, last_end))
                .flatten();
            // A stretch with no motion at all until it became due (but for the minutes it
            // began in) is the not-worn rule's.
            let held = kind == AlertKind::Inactivity
                && due.is_some_and(|d| {
                    let due_min = (d / 60.0).floor() as i64;
                    w.minutes
                        .range(stretch.first_min + TRANSITION_MIN..due_min)
                        .all(|(_, m)| m.counts <= rules.not_worn_counts)
                });
            match self.ongoing_index(who, kind).map(|i| self.list[i].raised_s) {
                Some(raised) => {
                    // Over when the stretch it was raised in has been broken.
                    if since > raised - f64::from(need_min) * 60.0 + 1e-6 || since >= last_end {
                        let broke = first_lively_after(w, raised, last_step, kind, &rules);
                        self.clear(who, kind, broke.unwrap_or(since));
                    }
                }
                None => {
                    if let Some(due) = due
                        && !held
                    {
                        let text = format!(
                            "{detail} since {}",
                            hhmm(since.max(due - f64::from(need_min) * 60.0))
                        );
                        self.raise(who, kind, due, text);
                    }
                }
            }
        }
    }

    /// Time-based conditions (silence) as of `t_s`.
    pub fn tick(
        &mut self,
        t_s: f64,
        wearers: &BTreeMap<u16, WearerState>,
        beacons: &BTreeMap<u16, BeaconState>,
    ) {
        if t_s < self.next_check_s {
            return;
        }
        let mut next = f64::INFINITY;
        for w in wearers.values() {
            let rules = w.config.alerts;
            let Some(last) = w.last_seen_s else {
                continue;
            };
            if rules.silent_s == 0 {
                continue;
            }
            let due = last + f64::from(rules.silent_s);
            if due <= t_s {
                self.raise(
                    Subject::Wearer(w.config.id),
                    AlertKind::WearerSilent,
                    due,
                    format!("nothing heard since {}", hhmm(last)),
                );
            } else {
                next = next.min(due);
            }
        }
        if self.rules.beacon_silent_s > 0 {
            for (&id, b) in beacons {
                let Some(last) = b.last_heard_s.or(self.first_s) else {
                    continue;
                };
                let due = last + f64::from(self.rules.beacon_silent_s);
                if due <= t_s {
                    let text = b.last_heard_s.map_or_else(
                        || "never heard".to_owned(),
                        |l| format!("nothing heard since {}", hhmm(l)),
                    );
                    self.raise(Subject::Beacon(id), AlertKind::BeaconSilent, due, text);
                } else {
                    next = next.min(due);
                }
            }
        }
        self.next_check_s = next;
    }

    /// Makes the next [`Self::tick`] look at everything (a setting changed).
    pub fn recheck(&mut self) {
        self.next_check_s = f64::NEG_INFINITY;
    }
}

/// A run of quiet minutes ending at the latest minute.
#[derive(Clone, Copy, Debug)]
struct Stretch {
    /// First quiet minute (one past the latest when there is none).
    first_min: i64,
}

/// Minutes at the start of a stretch that may be mixed (half sitting, half still).
const TRANSITION_MIN: i64 = 2;

/// The longest run looked back over, minutes.
const LOOK_BACK_MIN: i64 = 1440;

impl Stretch {
    /// Walks back from minute `last` while minutes are at most `max` counts without steps.
    fn back_from(w: &WearerState, last: i64, max: u32) -> Self {
        let mut first = last + 1;
        for (&k, m) in w.minutes.range(last - LOOK_BACK_MIN..=last).rev() {
            if k != first - 1 || m.counts > max || m.steps > 0 {
                break;
            }
            first = k;
        }
        Self { first_min: first }
    }

    /// When it began: its first minute, or the last step if that came later.
    fn start_s(self, last_step_s: Option<f64>) -> f64 {
        let s = self.first_min as f64 * 60.0;
        last_step_s.map_or(s, |t| s.max(t))
    }
}

/// When a stretch raised at `raised_s` was first broken: the first lively minute after it, or a
/// step after it, whichever came first.
fn first_lively_after(
    w: &WearerState,
    raised_s: f64,
    last_step_s: Option<f64>,
    kind: AlertKind,
    rules: &AlertRules,
) -> Option<f64> {
    let max = match kind {
        AlertKind::NotWorn => rules.not_worn_counts,
        _ => rules.inactive_counts.saturating_sub(1),
    };
    let from = (raised_s / 60.0).floor() as i64;
    let minute = w
        .minutes
        .range(from..)
        .find(|(_, m)| m.counts > max || m.steps > 0)
        .map(|(&k, _)| k as f64 * 60.0);
    let step = last_step_s.filter(|&t| t > raised_s);
    match (minute, step) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}
