//! Units the station does not follow: anyone in radio range can send frames, so a station
//! keeps state only for the wearers and beacons its site lists (or, when it lists none, for
//! the first [`MAX_WEARERS`] and [`MAX_BEACONS`] heard); the rest are counted here, in a list
//! bounded by [`MAX_UNKNOWN`], and raise one alert.

use std::collections::BTreeMap;

/// Wearers followed at most when the site lists none.
pub const MAX_WEARERS: usize = 256;
/// Beacons followed at most when the site lists none.
pub const MAX_BEACONS: usize = 64;
/// Unknown units remembered at most (more are only counted).
pub const MAX_UNKNOWN: usize = 256;

/// One unit heard that the station does not follow.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UnknownUnit {
    /// It spoke as a beacon (relayed or sent a beacon status).
    pub beacon: bool,
    /// Messages heard from it.
    pub heard: u64,
    /// The RSSI it was last heard at, dBm (when a beacon relayed it).
    pub last_rssi_dbm: Option<i8>,
    /// When it was last heard, s.
    pub last_s: f64,
    /// Its 64-bit address, when its frames gave it.
    pub address: Option<u64>,
}

/// The units heard that the station does not follow.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Unknown {
    /// By node id, at most [`MAX_UNKNOWN`].
    pub units: BTreeMap<u16, UnknownUnit>,
    /// Messages from units beyond the list's room.
    pub more: u64,
}

impl Unknown {
    /// Notes a message from `node`; whether the list changed (a unit new to it).
    pub fn heard(&mut self, node: u16, beacon: bool, rssi: Option<i8>, t_s: f64) -> bool {
        let mut new = false;
        if let Some(u) = self.units.get_mut(&node) {
            u.heard += 1;
            u.beacon |= beacon;
            u.last_rssi_dbm = rssi.or(u.last_rssi_dbm);
            u.last_s = t_s;
        } else if self.units.len() < MAX_UNKNOWN {
            self.units.insert(
                node,
                UnknownUnit {
                    beacon,
                    heard: 1,
                    last_rssi_dbm: rssi,
                    last_s: t_s,
                    address: None,
                },
            );
            new = true;
        } else {
            self.more += 1;
        }
        new
    }

    /// Notes the 64-bit address a unit's frame came from.
    pub fn address(&mut self, node: u16, src64: Option<u64>) {
        if let (Some(u), Some(a)) = (self.units.get_mut(&node), src64) {
            u.address = Some(a);
        }
    }

    /// The list in a line: "3 units not followed (ids 901, 902, 77000…)".
    #[must_use]
    pub fn summary(&self) -> Option<String> {
        if self.units.is_empty() {
            return None;
        }
        let ids: Vec<String> = self.units.keys().take(5).map(u16::to_string).collect();
        let more = if self.units.len() > 5 || self.more > 0 {
            "…"
        } else {
            ""
        };
        Some(format!(
            "{} unit{} heard that the site does not list (ids {}{more})",
            self.units.len(),
            if self.units.len() == 1 { "" } else { "s" },
            ids.join(", ")
        ))
    }
}

/// Messages a site that requires encrypted frames did not believe: they came in a frame
/// without the APS-encrypted receive option (0x20), or in an 802.15.4 frame (0x80, 0x81),
/// which cannot say. For a relay the bit describes the last hop, beacon to station, so the
/// inner message is not believed either.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Untrusted {
    /// Messages not believed.
    pub messages: u64,
    /// The last one: the frame's 64-bit source (where the frame carries it) and the
    /// message's node id.
    pub last: Option<(Option<u64>, u16)>,
}

impl Untrusted {
    /// Counts one; whether the alert's words should be renewed (the first ten, then every
    /// hundredth: a flood costs no formatting).
    pub fn count(&mut self, src64: Option<u64>, node: u16) -> bool {
        self.messages += 1;
        self.last = Some((src64, node));
        self.messages <= 10 || self.messages.is_multiple_of(100)
    }

    /// In words.
    #[must_use]
    pub fn summary(&self) -> String {
        let from = match self.last {
            Some((Some(a), node)) => format!(" (the last from {a:016X}, as node {node})"),
            Some((None, node)) => format!(" (the last as node {node})"),
            None => String::new(),
        };
        format!(
            "{} message{} arrived without encryption and {} not believed{from}",
            self.messages,
            if self.messages == 1 { "" } else { "s" },
            if self.messages == 1 { "was" } else { "were" },
        )
    }
}
