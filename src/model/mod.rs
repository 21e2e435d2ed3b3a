//! The station's picture of the network, pure: fed `(receive time, event)`, no clock inside.
//!
//! * one processing per wearer message however many beacons relay it (key: wearer node id and
//!   sequence number, remembered for [`DEDUP_WINDOW_S`]), every (beacon, RSSI) kept;
//! * per wearer: configuration, the STEP events with their raw headings, from which the
//!   station-side track is recomputed with the configured stride and compensation (so changing
//!   them redraws the whole track at once), beside the unit's own on-board position; steps and
//!   distance; counts/min per wall-clock minute; link health; battery; configuration sync;
//! * per beacon: name and position (configured), last heard, battery, messages relayed, the
//!   RSSI at which it hears each wearer.
//!
//! **Device minutes to wall-clock time.** A unit's clock is milliseconds since it booted. Each
//! message tells the station the unit's time at (nearly) the moment it was received, so
//! `offset = receive time − device time` maps device time to wall-clock time; the station keeps
//! the offset of the latest message (radio latency is milliseconds, clock drift negligible over
//! a day). An ACTIVITY for device minute k covers device time [60k, 60k + 60) s and lands in
//! the wall-clock minute containing `offset + 60k + 30` s (its middle), so a minute re-sent an
//! hour late lands where it was measured, and a repeat overwrites itself. When device time
//! wraps (every 49.7 days) or the unit reboots, the offset jumps and is re-learned from the
//! next message.

pub mod alerts;
pub mod fusion;
pub mod node;

pub mod survey;
pub mod survey_map;
mod told;
pub mod trust;
pub mod unknown;
mod wearer;

use std::collections::BTreeMap;

pub use wearer::{ConfigSync, Heard, Minute, StepEvent, WearerConfig, WearerState};

use crate::algo::track::Position;
use crate::protocol::pns::{Body, Message, Packet};
use crate::protocol::{Event, Received};

/// How long a (wearer, sequence) pair is remembered to drop duplicate relays, s.
pub const DEDUP_WINDOW_S: f64 = 120.0;

/// A configured beacon.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BeaconConfig {
    /// PNS node id.
    pub id: u16,
    /// Name shown.
    pub name: String,
    /// 64-bit address (0 if not known).
    #[serde(default)]
    pub address: u64,
    /// Position east on the map, m.
    pub east_m: f64,
    /// Position north on the map, m.
    pub north_m: f64,
}

/// A floor-plan image under the site map.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FloorPlan {
    /// Image path, relative to the program's `assets/` folder (or absolute).
    pub image: String,
    /// Metres per image pixel.
    pub m_per_px: f64,
    /// Map position of the image's bottom-left corner, (east, north) m.
    pub origin: (f64, f64),
}

/// What the station knows of a beacon.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BeaconState {
    /// Configuration, if this beacon is configured.
    pub config: Option<BeaconConfig>,
    /// Last time anything arrived from it, s.
    pub last_heard_s: Option<f64>,
    /// Battery from its BEACON_STATUS, mV.
    pub battery_mv: Option<u16>,
    /// Mains powered, from its BEACON_STATUS.
    pub mains: Option<bool>,
    /// Wearer messages it relayed.
    pub relayed: u64,
    /// Per wearer: last RSSI (dBm) and when, s.
    pub rssi: BTreeMap<u16, (i8, f64)>,
    /// Its 64-bit address, as its last frame gave it (for placing a beacon the site lacks).
    pub address: Option<u64>,
    /// Its clock, for telling its status from an old one sent again ([`trust`]).
    pub clock: trust::UnitClock,
    /// When it was silent ([`crate::algo::rooms::SILENT_AFTER_S`] on), Unix s; see [`told`].
    pub silences: Vec<(f64, f64)>,
}

/// The whole station.
#[derive(Clone, Debug, Default)]
pub struct Station {
    /// Beacons by node id.
    pub beacons: BTreeMap<u16, BeaconState>,
    /// Wearers by node id.
    pub wearers: BTreeMap<u16, WearerState>,
    /// Units heard that the station does not follow ([`unknown`]).
    pub unknown: unknown::Unknown,
    /// The site lists its wearers (others are not followed), and its beacons.
    listed: (bool, bool),
    /// Site rotation, degrees clockwise from magnetic north to the map's up.
    pub rotation_deg: f64,
    /// Time of the latest event, s.
    pub now_s: f64,
    /// Modem status codes seen (e.g. 0 = hardware reset), with their time.
    pub modem_status: Vec<(f64, u8)>,
    /// Downlink results: frame id → delivery status (0 = delivered).
    pub transmit_status: BTreeMap<u8, u8>,
    /// What the station node said of itself (its AT answers).
    pub node: node::NodeInfo,
    /// The site requires encrypted frames: others are not believed ([`unknown::Untrusted`]).
    pub require_encrypted: bool,
    /// What was not believed for want of encryption.
    pub untrusted: unknown::Untrusted,
    /// What was not believed for its address, its relay, as a replay or as impossible
    /// ([`trust`]).
    pub refused: trust::Refused,
    /// Duplicate relays dropped.
    pub duplicates: u64,
    /// The site's floor plan, if configured.
    pub floor_plan: Option<FloorPlan>,
    /// Caregiver alerts.
    pub alerts: alerts::Alerts,
    /// The site's radio as the drift correction models it (fitted from the data once it can be).
    pub radio: fusion::RadioModel,
    /// The calibration behind it.
    pub radio_fit: fusion::RadioCalibration,
    /// Every radio model in force so far, with the beacons' own offsets fitted at the
    /// wearers' starts then (the drift correction's inputs refer to them).
    pub radio_history: Vec<(fusion::RadioModel, std::sync::Arc<fusion::BeaconOffsets>)>,
    /// The beacons' offsets of the latest fit at the wearers' starts (dB, readings).
    pub start_offsets: std::sync::Arc<fusion::BeaconOffsets>,
    /// Configured beacons exist (set at construction: beacons heard later have no position).
    fusion_on: bool,
    /// The building's outline, (min east, min north, max east, max north) m: a wearer a beacon
    /// hears is most likely inside it.
    pub site_bounds: Option<[f64; 4]>,
    /// The site's thresholds for changes from a resident's own normal (`None`: the defaults).
    pub norms: Option<crate::history::norms::Norms>,
    /// The site's walls, when its configuration has them.
    pub walls: Option<std::sync::Arc<survey::Walls>>,
    /// The site's radio survey, when there is one: the drift correction's radio is then the
    /// survey's, with each beacon's own offset, and is not re-fitted at the wearers' starts.
    pub survey: Option<survey::RadioSurvey>,
    /// Per beacon: its surveyed offset and mounting height.
    pub beacon_radio: BTreeMap<u16, fusion::BeaconRadio>,
    /// Each configured beacon's radio map, from the site's survey (when it has one).
    pub beacon_maps: BTreeMap<u16, std::sync::Arc<fusion::RadioGrid>>,
    /// What of the site's configuration could not be used, in words (shown on the map).
    pub site_problems: Vec<String>,
    /// The site's rooms (those that can be used).
    pub rooms: std::sync::Arc<Vec<crate::algo::rooms::Room>>,
    /// The site's name (empty without a site file).
    pub site_name: String,
    /// Who may acknowledge an alert from a viewer through the broker, as the viewer names
    /// them (the site's `caregivers`); an acknowledgement naming anyone else is refused.
    pub caregivers: Vec<String>,
}

impl Station {
    /// A station with configured beacons and wearers.
    #[must_use]
    pub fn new(beacons: Vec<BeaconConfig>, wearers: Vec<WearerConfig>, rotation_deg: f64) -> Self {
        let mut s = Self {
            rotation_deg,
            ..Self::default()
        };
        for b in beacons {
            s.beacons.insert(
                b.id,
                BeaconState {
                    config: Some(b),
                    ..BeaconState::default()
                },
            );
        }
        for w in wearers {
            s.wearers.insert(w.id, WearerState::new(w, rotation_deg));
        }
        s.radio_history.push((s.radio, s.start_offsets.clone()));
        s.fusion_on = s.beacons.values().any(|b| b.config.is_some());
        s.listed = (!s.wearers.is_empty(), !s.beacons.is_empty());
        s
    }

    /// A station with no site file: it learns wearers and beacons as they speak, and keeps
    /// the system's clock.
    #[must_use]
    pub fn unconfigured() -> Self {
        let mut s = Self::default();
        s.set_zone(crate::days::Zone::system());
        s
    }

    /// The site's clock: every time shown, typed and reported is read on it.
    #[must_use]
    pub fn zone(&self) -> &crate::days::Zone {
        &self.alerts.zone
    }

    /// Sets the site's clock.
    pub fn set_zone(&mut self, zone: crate::days::Zone) {
        self.alerts.zone = zone;
    }

    /// Whether a message from `node` is followed: a wearer or beacon already known, or a new
    /// one the site allows (it lists none, and there is room). Else it is counted among the
    /// unknown units, and the first raises an alert.
    fn admit(&mut self, node: u16, beacon: bool, rssi: Option<i8>, t_s: f64) -> bool {
        let (known, listed, full) = if beacon {
            (
                self.beacons.contains_key(&node),
                self.listed.1,
                self.beacons.len() >= unknown::MAX_BEACONS,
            )
        } else {
            (
                self.wearers.contains_key(&node),
                self.listed.0,
                self.wearers.len() >= unknown::MAX_WEARERS,
            )
        };
        if known || !(listed || full) {
            return true;
        }
        if self.unknown.heard(node, beacon, rssi, t_s)
            && let Some(what) = self.unknown.summary()
        {
            self.alerts.unknown_units(t_s, what);
        }
        false
    }

    /// A wearer's or beacon's name, as lists and reports show it.
    #[must_use]
    pub fn name_of(&self, s: alerts::Subject) -> String {
        match s {
            alerts::Subject::Wearer(id) | alerts::Subject::InRoom { wearer: id, .. } => self
                .wearers
                .get(&id)
                .map_or_else(|| format!("Wearer {id}"), |w| w.config.name.clone()),
            alerts::Subject::Beacon(id) => self
                .beacons
                .get(&id)
                .and_then(|b| b.config.as_ref())
                .map_or_else(|| format!("Beacon {id}"), |c| format!("beacon {}", c.name)),
            alerts::Subject::Site => "Site".to_owned(),
            alerts::Subject::Room(r) => self
                .rooms
                .get(usize::from(r))
                .map_or_else(|| format!("Room {r}"), |r| r.name.clone()),
        }
    }

    /// The station at the start of a new day, so that a live station running for weeks
    /// holds one day at a time (the days before are in the logs): every wearer starts the day
    /// where `origin` says it is (its corrected position, when the caller has one) or where
    /// its track ended, and keeps what is known of its unit; the alerts (acknowledged or not)
    /// and the beacons, units heard and radio model are kept as they are.
    #[must_use]
    pub fn next_day(mut self, origin: impl Fn(u16) -> Option<Position>) -> Self {
        // The alerts look back over at most a day of minutes.
        let minutes_from = (self.now_s / 60.0).floor() as i64 - alerts::LOOK_BACK_MIN;
        self.wearers = std::mem::take(&mut self.wearers)
            .into_iter()
            .map(|(id, w)| {
                // Without a corrected position, the day's dead-reckoned end: a guess.
                let at = origin(id)
                    .map_or_else(|| (w.position(), fusion::UNSURE_ORIGIN_M), |p| (p, 0.0));
                (id, w.into_next_day(at, minutes_from))
            })
            .collect();
        self.modem_status = Vec::new();
        self.radio_history = vec![(self.radio, self.start_offsets.clone())];
        self.alerts
            .archive_closed_before(self.now_s - crate::limits::ALERT_ARCHIVE_AFTER_S);
        self
    }

    /// Whether beacon-assisted correction runs: the site's beacons have positions.
    #[must_use]
    pub fn fusion_on(&self) -> bool {
        self.fusion_on
    }

    /// Configures the site's survey: the radio the drift correction models, and each
    /// configured beacon's offset (by its address, as the survey names it) and height.
    pub fn set_survey(
        &mut self,
        survey: Option<survey::RadioSurvey>,
        heights: &BTreeMap<u16, f64>,
    ) {
        self.beacon_radio.clear();
        self.beacon_maps.clear();
        let unit_h = survey
            .as_ref()
            .map_or(fusion::UNIT_HEIGHT_M, |s| s.unit_height_m);
        for (id, b) in &self.beacons {
            let Some(c) = &b.config else { continue };
            let surveyed = survey.as_ref().and_then(|s| {
                let b = s.beacon(&crate::site::mac_of_address(c.address))?;
                // Its readings as independent ones: a beacon reads a unit every `gap` s, and
                // readings are independent over the correlation time.
                let independent = (s.reading_gap_s / s.correlation_s).min(1.0);
                Some((b.offset_db, b.readings as f64 * independent))
            });
            let (offset, evidence) = surveyed.unwrap_or((0.0, 0.0));
            let mac = crate::site::mac_of_address(c.address);
            if let Some(map) = survey.as_ref().and_then(|s| s.map.as_ref()) {
                let moved = map
                    .beacon(&mac)
                    .and_then(|b| b.at_m)
                    .map(|[e, n]| (e - c.east_m).hypot(n - c.north_m));
                match (map.grid(&mac), moved) {
                    (Some(_), Some(d)) if d > survey_map::MOVED_M => {
                        self.site_problems.push(format!(
                            "beacon {id} is {d:.1} m from where the survey mapped it: its map \
                             of the floor is not used (survey it again)"
                        ));
                    }
                    (Some(grid), _) => {
                        self.beacon_maps.insert(*id, std::sync::Arc::new(grid));
                    }
                    (None, _) => {}
                }
            }
            let dz = heights.get(id).map_or(0.0, |h| h - unit_h);
            self.beacon_radio.insert(
                *id,
                fusion::BeaconRadio {
                    offset_db: offset,
                    dz_m: dz,
                    evidence,
                },
            );
        }
        if let Some(s) = &survey {
            self.radio = fusion::RadioModel {
                p0_dbm: s.p0_dbm,
                exponent: s.exponent,
                sigma_db: s.sigma_db,
                sensitivity_dbm: self.radio.sensitivity_dbm,
                correlation_s: s.correlation_s,
            };
            self.radio_history = vec![(self.radio, self.start_offsets.clone())];
        }
        self.survey = survey;
    }

    /// Decodes wire bytes received at `t_s` with `decoder` and applies every event they
    /// complete: the one decode-and-apply path of every source of bytes.
    pub fn ingest(&mut self, decoder: &mut crate::protocol::Decoder, t_s: f64, bytes: &[u8]) {
        decoder.decode(bytes, |ev| self.apply(t_s, &ev));
    }

    /// Feeds one event received at `t_s` (seconds on the station's clock).
    pub fn apply(&mut self, t_s: f64, event: &Event) {
        self.alerts.seen_event(t_s);
        self.tick(t_s);
        match event {
            Event::Received(r) => self.received(t_s, r),
            Event::ModemStatus(code) => {
                if self.modem_status.len() >= crate::limits::MODEM_STATUS_KEPT {
                    self.modem_status.remove(0);
                }
                self.modem_status.push((t_s, *code));
            }
            Event::TransmitStatus {
                frame_id, delivery, ..
            } => {
                self.transmit_status.insert(*frame_id, *delivery);
                for w in self.wearers.values_mut() {
                    w.transmit_status(*frame_id, *delivery);
                }
            }
            Event::TxStatus { frame_id, status } => {
                self.transmit_status.insert(*frame_id, *status);
            }
            Event::AtResponse(a) => self.node.answer(t_s, a),
        }
    }

    /// Moves the station's clock to `t_s` (no event): raises the alerts of silence that have
    /// become due. Events call it themselves; a live view calls it every frame.
    pub fn tick(&mut self, t_s: f64) {
        self.now_s = self.now_s.max(t_s);
        self.alerts.tick(t_s, &self.wearers, &self.beacons);
    }

    fn received(&mut self, t_s: f64, r: &Received) {
        let encrypted = r.link.encrypted();
        // Whose message it is (a relay's inner one).
        let wearer = match &r.packet {
            Packet::Relay(relay) => relay.inner.header.node,
            Packet::Message(m) => m.header.node,
        };
        if self.require_encrypted && encrypted != Some(true) {
            if self.untrusted.count(r.link.src64, wearer) {
                self.alerts.untrusted(t_s, self.trust_words());
            }
            return;
        }
        // From the address the site gives the unit whose frame it is (a relay is the
        // beacon's frame; a wearer's own message, heard directly, is the wearer's).
        let (sender, is_beacon) = match &r.packet {
            Packet::Relay(relay) => (relay.header.node, true),
            Packet::Message(m) => (m.header.node, matches!(m.body, Body::BeaconStatus(_))),
        };
        let given = if is_beacon {
            self.beacons
                .get(&sender)
                .and_then(|b| b.config.as_ref())
                .map(|c| c.address)
        } else {
            self.wearers.get(&sender).map(|w| w.config.address)
        };
        if let Some(address) = given.filter(|a| *a != 0)
            && r.link.src64 != Some(address)
        {
            self.refuse(t_s, trust::Refusal::WrongAddress, sender, r.link.src64);
            return;
        }
        if let (Some(e), Some(w)) = (encrypted, self.wearers.get_mut(&wearer)) {
            w.encrypted = Some(e);
        }
        match &r.packet {
            Packet::Relay(relay) => {
                if !self.admit(relay.header.node, true, None, t_s) {
                    self.unknown.address(relay.header.node, r.link.src64);
                    // A site that lists its beacons believes relays only from them.
                    if self.listed.1 {
                        let node = relay.header.node;
                        self.refuse(t_s, trust::Refusal::UnlistedRelay, node, r.link.src64);
                    } else {
                        self.wearer_message(t_s, &relay.inner, None, r.link.src64);
                    }
                    return;
                }
                // The wearer's message first: a relay of a message refused (an old one sent
                // again) does not make its beacon look heard either.
                let via = Some((relay.header.node, relay.rssi_dbm));
                if !self.wearer_message(t_s, &relay.inner, via, r.link.src64) {
                    return;
                }
                let beacon = self.beacons.entry(relay.header.node).or_default();
                beacon.address = r.link.src64.or(beacon.address);
                beacon.heard(t_s, self.alerts.first_event_s());
                beacon.relayed += 1;
                beacon
                    .rssi
                    .insert(relay.inner.header.node, (relay.rssi_dbm, t_s));
                self.alerts.beacon_heard(relay.header.node, t_s);
            }
            Packet::Message(m) => {
                if let Body::BeaconStatus(s) = m.body {
                    if !self.admit(m.header.node, true, None, t_s) {
                        self.unknown.address(m.header.node, r.link.src64);
                        return;
                    }
                    let beacon = self.beacons.entry(m.header.node).or_default();
                    if !beacon.clock.admit(t_s, m.header.seq, m.header.time_ms) {
                        let node = m.header.node;
                        self.refuse(t_s, trust::Refusal::Replayed, node, r.link.src64);
                        return;
                    }
                    beacon.address = r.link.src64.or(beacon.address);
                    beacon.heard(t_s, self.alerts.first_event_s());
                    beacon.battery_mv = Some(s.battery_mv);
                    beacon.mains = Some(s.flags & crate::protocol::pns::BEACON_MAINS != 0);
                    self.alerts.beacon_heard(m.header.node, t_s);
                } else {
                    // A wearer heard directly by the station node.
                    let rssi = r.link.rssi_dbm.map(|v| (0u16, v.clamp(-128, 0) as i8));
                    self.wearer_message(t_s, m, rssi, r.link.src64);
                }
            }
        }
    }

    /// Drift correction's inputs of a wearer's message: a new step, and every relay by a
    /// placed beacon (with the site's radio refitted while wearers are at their starts).
    fn fusion_inputs(
        &mut self,
        t_s: f64,
        m: &Message,
        via: Option<(u16, i8)>,
        fresh: bool,
        at_start: bool,
    ) {
        let Some(w) = self.wearers.get_mut(&m.header.node) else {
            return;
        };
        // Drift correction's inputs: a new step, and every relay by a placed beacon.
        if fresh && at_start {
            self.radio_fit.message_at_start(w.config.id);
        }
        if fresh && matches!(m.body, Body::Step(_)) && !w.steps.is_empty() {
            let i = u32::try_from(w.steps.len() - 1).unwrap_or(u32::MAX);
            w.fusion_inputs.push(fusion::Input::Step(i));
        }
        let beacon = via.and_then(|(b, rssi)| {
            self.beacons
                .get(&b)
                .and_then(|s| s.config.as_ref())
                .map(|c| (b, (c.east_m, c.north_m), f64::from(rssi)))
        });
        if let Some((b, pos, rssi)) = beacon {
            let mut radio = fusion::RadioModel {
                sensitivity_dbm: self.radio.sensitivity_dbm.min(rssi - 0.5),
                ..self.radio
            };
            // Calibration: the wearer has not stepped yet (on its first day), so is at the
            // configured start.
            // (A surveyed site's radio is the survey's.)
            if w.steps.is_empty() && w.origin.is_none() && self.survey.is_none() {
                let (se, sn) = w.config.start;
                let d = (pos.0 - se).hypot(pos.1 - sn);
                if let Some((model, offsets)) =
                    self.radio_fit.relay_at_start(w.config.id, b, d, rssi)
                {
                    radio = fusion::RadioModel {
                        sensitivity_dbm: radio.sensitivity_dbm,
                        ..model
                    };
                    self.start_offsets = std::sync::Arc::new(offsets);
                }
            }
            if radio != self.radio
                || !std::sync::Arc::ptr_eq(
                    &self.start_offsets,
                    self.radio_history
                        .last()
                        .map_or(&self.start_offsets, |h| &h.1),
                )
            {
                self.radio = radio;
                self.radio_history.push((radio, self.start_offsets.clone()));
                let k = u32::try_from(self.radio_history.len() - 1).unwrap_or(u32::MAX);
                for other in self.wearers.values_mut() {
                    other.fusion_inputs.push(fusion::Input::Radio(k));
                }
            }
            if let Some(w) = self.wearers.get_mut(&m.header.node) {
                w.fusion_inputs.push(fusion::Input::Relay {
                    t_s,
                    pos: (pos.0 as f32, pos.1 as f32),
                    rssi_dbm: rssi as f32,
                    beacon: b,
                });
            }
        }
    }

    /// A wearer's message (relayed by `via`: beacon id and RSSI). Returns false when it was
    /// refused ([`trust`]).
    fn wearer_message(
        &mut self,
        t_s: f64,
        m: &Message,
        via: Option<(u16, i8)>,
        src64: Option<u64>,
    ) -> bool {
        if matches!(m.body, Body::Config(_)) {
            return true; // our own downlink echoed: not a wearer's word
        }
        if !self.admit(m.header.node, false, via.map(|v| v.1), t_s) {
            return true;
        }
        let rotation = self.rotation_deg;
        let fusion_on = self.fusion_on();
        let w = self.wearers.entry(m.header.node).or_insert_with(|| {
            WearerState::new(WearerConfig::unconfigured(m.header.node), rotation)
        });
        let at_start = w.steps.is_empty();
        let fresh = match w.observe(t_s, m, via) {
            Heard::Fresh => true,
            Heard::Duplicate => {
                self.duplicates += 1;
                false
            }
            Heard::Refused(why) => {
                self.refuse(t_s, why, m.header.node, src64);
                return false;
            }
        };
        if fusion_on {
            self.fusion_inputs(t_s, m, via, fresh, at_start);
        }
        if let Some(w) = self.wearers.get(&m.header.node) {
            let rooms = &self.rooms;
            self.alerts
                .wearer_message(t_s, w, &m.body, via.map(|v| v.0), fresh, rooms);
        }
        true
    }
}
