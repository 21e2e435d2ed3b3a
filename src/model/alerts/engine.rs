//! How alerts are raised and cleared as the station's state changes.
use super::{
    Alert, AlertKey, AlertKind, AlertRules, Alerts, BATTERY_CLEAR_MARGIN_MV, BTreeMap, BeaconState,
    StationRules, Subject, WearerState,
};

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

    /// Every alert: the station's, then the zone rules'.
    #[must_use]
    pub fn all(&self) -> impl DoubleEndedIterator<Item = &Alert> + Clone {
        self.list.iter().chain(&self.zones)
    }

    /// The zone rules' alerts.
    #[must_use]
    pub fn zone_alerts(&self) -> &[Alert] {
        &self.zones
    }

    /// The zone rules' alerts anew (worked out again from where the wearers were); those
    /// already there keep their acknowledgement.
    pub fn set_zones(&mut self, mut fresh: Vec<Alert>) {
        for a in &mut fresh {
            if let Some((t, by)) = self.zone_acks.get(&a.key())
                && a.acked_s.is_none()
            {
                a.acked_s = Some(*t);
                by.clone_into(&mut a.acked_by);
            }
        }
        self.zones = fresh;
    }

    /// Alerts raised and not yet acknowledged.
    pub fn unacknowledged(&self) -> impl Iterator<Item = &Alert> {
        self.all().filter(|a| a.needs_attention())
    }

    /// Acknowledges the alert with this key at `t_s`; false when there is no such alert.
    /// A zone alert's acknowledgement is kept even while the alert is not there.
    pub fn acknowledge(&mut self, key: AlertKey, t_s: f64) -> bool {
        self.acknowledge_by(key, t_s, "")
    }

    /// [`Self::acknowledge`], by a caregiver who gave their name (`by`, empty: not given).
    /// The first acknowledgement stands: its time and who.
    pub fn acknowledge_by(&mut self, key: AlertKey, t_s: f64, by: &str) -> bool {
        let by = by.trim();
        if key.kind.of_zone() {
            self.zone_acks.entry(key).or_insert((t_s, by.to_owned()));
        }
        let mut all = self.list.iter_mut().chain(&mut self.zones);
        match all.find(|a| a.key() == key) {
            Some(a) => {
                if a.acked_s.is_none() {
                    a.acked_s = Some(t_s);
                    by.clone_into(&mut a.acked_by);
                }
                self.next_fall_s = f64::NEG_INFINITY;
                true
            }
            None => false,
        }
    }

    /// The session log cannot be written (`Some`: why, kept up to date), or can again.
    pub fn recording(&mut self, t_s: f64, problem: Option<String>) {
        self.site_condition(AlertKind::RecordingStopped, t_s, problem);
    }

    /// A condition of the site as a whole (the log, the receiver): `Some` while it holds
    /// (why, kept up to date), `None` once it ended.
    pub fn site_condition(&mut self, kind: AlertKind, t_s: f64, problem: Option<String>) {
        let ongoing = self.ongoing_index(Subject::Site, kind);
        match (problem, ongoing) {
            (Some(why), Some(i)) => {
                if let Some(a) = self.list.get_mut(i) {
                    a.detail = why;
                }
            }
            (Some(why), None) => self.raise(Subject::Site, kind, t_s, why),
            (None, Some(_)) => self.clear(Subject::Site, kind, t_s),
            (None, None) => {}
        }
        let deaf = [AlertKind::ReceiverLost, AlertKind::NoFrames]
            .into_iter()
            .any(|k| self.ongoing_index(Subject::Site, k).is_some());
        match (deaf, self.deaf_since) {
            (true, None) => self.deaf_since = Some(t_s),
            (false, Some(_)) => {
                // Heard again: each silence is reckoned anew from now.
                self.deaf_since = None;
                self.hears_from_s = t_s;
                self.recheck();
            }
            _ => {}
        }
    }

    /// Units the site does not list are heard: one alert, its words kept up to date.
    pub fn unknown_units(&mut self, t_s: f64, detail: String) {
        self.site_notice(AlertKind::UnknownUnits, t_s, detail);
    }

    /// Frames arrive unencrypted at a site that requires encryption: one alert, its words
    /// kept up to date.
    pub fn untrusted(&mut self, t_s: f64, detail: String) {
        self.site_notice(AlertKind::Untrusted, t_s, detail);
    }

    fn site_notice(&mut self, kind: AlertKind, t_s: f64, detail: String) {
        match self.ongoing_index(Subject::Site, kind) {
            Some(i) => {
                if let Some(a) = self.list.get_mut(i) {
                    a.detail = detail;
                }
            }
            None => self.raise(Subject::Site, kind, t_s, detail),
        }
    }

    pub(super) fn raise(&mut self, subject: Subject, kind: AlertKind, t_s: f64, detail: String) {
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
            acked_by: String::new(),
            detail,
            fall: None,
        });
        self.bound_list();
    }

    /// Lists an alert already over (an older fall heard after a newer one).
    pub(super) fn push_closed(&mut self, a: Alert) {
        self.list.push(a);
        self.bound_list();
    }

    pub(super) fn clear(&mut self, subject: Subject, kind: AlertKind, t_s: f64) {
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

    /// Takes out of the live list the alerts closed before `t_s` (they are in the journal
    /// and the logs), and the zone acknowledgements of alerts raised long before it; returns
    /// how many alerts left. Ongoing alerts always stay.
    pub fn archive_closed_before(&mut self, t_s: f64) -> usize {
        let keep_ack_from_ms = ((t_s - crate::limits::ZONE_ACK_KEEP_S
            + crate::limits::ALERT_ARCHIVE_AFTER_S)
            * 1000.0) as i64;
        self.zone_acks
            .retain(|k, _| k.raised_ms >= keep_ack_from_ms);
        let keep: Vec<bool> = self
            .list
            .iter()
            .map(|a| a.cleared_s.is_none_or(|c| c >= t_s))
            .collect();
        self.keep_only(&keep)
    }

    /// Keeps the alerts marked (every ongoing one must be); returns how many left.
    fn keep_only(&mut self, keep: &[bool]) -> usize {
        let gone = keep.iter().filter(|k| !**k).count();
        if gone == 0 {
            return 0;
        }
        // Where each kept alert moves to (the ongoing ones are kept, so found).
        let mut moved = vec![0; keep.len()];
        let mut n = 0;
        for (i, k) in keep.iter().enumerate() {
            moved[i] = n;
            n += usize::from(*k);
        }
        for o in &mut self.ongoing {
            o.2 = moved[o.2];
        }
        let mut i = 0;
        self.list.retain(|_| {
            i += 1;
            keep[i - 1]
        });
        gone
    }

    /// Holds the live list to [`crate::limits::ALERTS_KEPT`] (a unit that flaps raises and
    /// clears an alert every few seconds): past it, the oldest closed alerts leave it (the
    /// acknowledged ones first), a tenth of the bound at a time (they stay in the journal and
    /// the logs).
    fn bound_list(&mut self) {
        let cap = crate::limits::ALERTS_KEPT;
        if self.list.len() <= cap {
            return;
        }
        let mut extra = self.list.len() - cap + cap / 10;
        let mut keep = vec![true; self.list.len()];
        // The acknowledged first, then (still too many) the others closed, oldest first: an
        // alert that waits for a caregiver is the last to go.
        for acked in [true, false] {
            for (k, a) in self.list.iter().enumerate() {
                if extra > 0 && keep[k] && a.cleared_s.is_some() && (a.acked_s.is_some() || !acked)
                {
                    keep[k] = false;
                    extra -= 1;
                }
            }
        }
        self.keep_only(&keep);
    }

    /// When the first event arrived, s (a beacon never heard is silent from then).
    #[must_use]
    pub fn first_event_s(&self) -> Option<f64> {
        self.first_s
    }

    /// A resident's day departed from their normal ([`AlertKind::Changed`]): listed at `t_s`,
    /// over at once (a note for the team, not a condition that holds), with `text` saying
    /// what and the usual range. The same words for the same wearer are listed once.
    pub fn changed(&mut self, wearer: u16, t_s: f64, text: String) {
        let subject = Subject::Wearer(wearer);
        if self
            .list
            .iter()
            .any(|a| a.kind == AlertKind::Changed && a.subject == subject && a.detail == text)
        {
            return;
        }
        // Two changes of one resident on one day are two alerts: a millisecond apart.
        let mut t = t_s;
        while self.list.iter().any(|a| {
            a.subject == subject && a.kind == AlertKind::Changed && (a.raised_s - t).abs() < 5e-4
        }) {
            t += 1e-3;
        }
        self.push_closed(Alert {
            kind: AlertKind::Changed,
            subject,
            raised_s: t,
            cleared_s: Some(t),
            acked_s: None,
            acked_by: String::new(),
            detail: text,
            fall: None,
        });
    }

    /// Notes that something arrived at `t_s` (before it is processed).
    pub fn seen_event(&mut self, t_s: f64) {
        if self.first_s.is_none() {
            self.first_s = Some(t_s);
            // Beacons never heard are reckoned silent from the first event on.
            self.due_by(t_s, self.rules.beacon_silent_s);
        }
    }

    /// A silence that may become due `after_s` past `t_s` is looked for then at the latest
    /// (a station ticked before anything arrived has nothing to wait for, and must not sleep
    /// through the first silence).
    fn due_by(&mut self, t_s: f64, after_s: u32) {
        if after_s > 0 {
            self.next_check_s = self.next_check_s.min(t_s + f64::from(after_s));
        }
    }

    /// A beacon was heard at `t_s`.
    pub fn beacon_heard(&mut self, beacon: u16, t_s: f64) {
        self.clear(Subject::Beacon(beacon), AlertKind::BeaconSilent, t_s);
        self.due_by(t_s, self.rules.beacon_silent_s);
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
        rooms: &[crate::algo::rooms::Room],
    ) {
        use crate::protocol::pns::Body;
        let id = w.config.id;
        let who = Subject::Wearer(id);
        let rules = w.config.alerts;
        self.clear(who, AlertKind::WearerSilent, t_s);
        self.due_by(t_s, rules.silent_s);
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
                    format!("no beacon has relayed it since {}", self.zone.hm(since)),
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
                        super::low_battery_words(s.battery_mv, rules.low_battery_mv),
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
            Body::Fall(f) => {
                self.fall_heard(t_s, w, f.fall_id, rooms);
                self.next_fall_s = f64::NEG_INFINITY;
            }
            // A step may say a wearer who fell got up.
            Body::Step(_) if self.ongoing_index(who, AlertKind::Fall).is_some() => {
                self.next_fall_s = f64::NEG_INFINITY;
                if self.ongoing_index(who, AlertKind::Inactivity).is_some()
                    || self.ongoing_index(who, AlertKind::NotWorn).is_some()
                {
                    self.rest(w);
                }
            }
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
        // What a caregiver reads first, then the rule's own measure.
        for (kind, stretch, need_min, hours, (detail, measure)) in [
            (
                AlertKind::Inactivity,
                inactive,
                rules.inactivity_min,
                rules.inactivity_hours,
                (
                    "no steps, hardly moving",
                    format!(" (every minute under {} counts/min)", rules.inactive_counts),
                ),
            ),
            (
                AlertKind::NotWorn,
                still,
                rules.not_worn_min,
                rules.not_worn_hours,
                ("no motion at all", String::new()),
            ),
        ] {
            if rules.inactive_counts == 0 && kind == AlertKind::Inactivity {
                continue;
            }
            let since = stretch.start_s(last_step);
            let due = (need_min > 0 && since < last_end)
                .then(|| hours.due(since, f64::from(need_min) * 60.0, last_end, &self.zone))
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
                            "{detail} since {}{measure}",
                            self.zone.hm(since.max(due - f64::from(need_min) * 60.0))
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
        if t_s >= self.next_fall_s {
            self.next_fall_s = self.falls_tick(t_s, wearers);
        }
        if t_s < self.next_check_s || self.deaf_since.is_some() {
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
            let due = last.max(self.hears_from_s) + f64::from(rules.silent_s);
            if due <= t_s {
                self.raise(
                    Subject::Wearer(w.config.id),
                    AlertKind::WearerSilent,
                    due,
                    super::silent_words(&self.zone, w, last, beacons),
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
                let last = last.max(self.hears_from_s);
                let due = last + f64::from(self.rules.beacon_silent_s);
                if due <= t_s {
                    let text = b.last_heard_s.map_or_else(
                        || "never heard".to_owned(),
                        |l| format!("nothing heard since {}", self.zone.hm(l)),
                    );
                    self.raise(Subject::Beacon(id), AlertKind::BeaconSilent, due, text);
                } else {
                    next = next.min(due);
                }
            }
        }
        self.next_check_s = next;
    }

    /// Forgets that the station could not hear (for a copy that replays a day from here: a
    /// replay has no link to say when the receiver came back).
    pub fn forget_deafness(&mut self) {
        self.deaf_since = None;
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
pub const LOOK_BACK_MIN: i64 = 1440;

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
