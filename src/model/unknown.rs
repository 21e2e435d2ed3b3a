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
                },
            );
            new = true;
        } else {
            self.more += 1;
        }
        new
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
