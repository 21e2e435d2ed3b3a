//! A recording's files: the `.dev` receivers file and the `.mbd` tracks of `ble_tracks/`,
//! read with every problem named by file and line.

use std::path::Path;

/// A fixed receiver of a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct Receiver {
    /// MAC-48, 12 lower-case hex digits.
    pub mac: String,
    /// Position (x, y, z), m.
    pub pos: [f64; 3],
    /// Its name.
    pub alias: String,
}

/// A recording's devices (the `.dev` file): the receivers, and the emitters' MACs.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Devices {
    /// Receivers, in the file's order.
    pub receivers: Vec<Receiver>,
    /// Emitters' MACs.
    pub emitters: Vec<String>,
}

impl Devices {
    /// The receiver with this MAC.
    #[must_use]
    pub fn index_of(&self, mac: &str) -> Option<usize> {
        self.receivers.iter().position(|r| r.mac == mac)
    }
}

/// One reading of a track.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// When, Unix s.
    pub t_unix_s: f64,
    /// The receiver (index into [`Devices::receivers`]).
    pub receiver: usize,
    /// RSSI, dBm.
    pub rssi_dbm: i8,
    /// The emitter's true position (x, y, z), m.
    pub truth: [f64; 3],
}

/// The EUI-64 of a MAC-48 (`FF FE` in the middle), as an XBee 64-bit address.
#[must_use]
pub fn eui64_of_mac(mac: &str) -> Option<u64> {
    if mac.len() != 12 || !mac.bytes().all(|b| b.is_ascii_hexdigit()) {
        return None;
    }
    let v = u64::from_str_radix(mac, 16).ok()?;
    Some(((v >> 24) << 40) | (0xFFFE << 24) | (v & 0xFF_FFFF))
}

pub use crate::site::mac_of_address;

/// Reads a `.dev` file: lines `Dongles:{MAC: [[x, y, z], colour, alias], ...}` (the receivers)
/// and `Beacons:{MAC: [...], ...}` (the emitters). Errors name the file and line.
pub fn load_devices(path: &Path) -> Result<Devices, String> {
    let name = path.display();
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {name}: {e}"))?;
    let mut d = Devices::default();
    let mut saw_dongles = false;
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        let at = |what: &str| format!("{name}:{}: {what}", i + 1);
        let (key, rest) = match line.split_once(':') {
            Some((k, r)) if k == "Dongles" || k == "Beacons" => (k, r),
            _ => continue,
        };
        let map: serde_json::Map<String, serde_json::Value> = serde_json::from_str(rest)
            .map_err(|e| at(&format!("{key}: not a JSON object: {e}")))?;
        if key == "Beacons" {
            d.emitters
                .extend(map.keys().map(|k| k.to_ascii_lowercase()));
            continue;
        }
        saw_dongles = true;
        for (mac, v) in map {
            let mac = mac.to_ascii_lowercase();
            if eui64_of_mac(&mac).is_none() {
                return Err(at(&format!(
                    "receiver {mac:?} is not a MAC-48 (12 hex digits)"
                )));
            }
            let pos: Option<Vec<f64>> = v
                .get(0)
                .and_then(serde_json::Value::as_array)
                .map(|a| a.iter().filter_map(serde_json::Value::as_f64).collect());
            let pos = match pos.as_deref() {
                Some([x, y, z]) if [x, y, z].iter().all(|v| v.is_finite()) => [*x, *y, *z],
                Some([x, y]) if x.is_finite() && y.is_finite() => [*x, *y, 0.0],
                _ => {
                    return Err(at(&format!(
                        "receiver {mac}: position is not [x, y, z] in m"
                    )));
                }
            };
            let alias = v
                .get(2)
                .and_then(serde_json::Value::as_str)
                .map_or_else(|| mac.clone(), str::to_owned);
            if d.index_of(&mac).is_some() {
                return Err(at(&format!("receiver {mac} listed twice")));
            }
            d.receivers.push(Receiver { mac, pos, alias });
        }
    }
    if !saw_dongles || d.receivers.is_empty() {
        return Err(format!(
            "{name}: no receivers (no \"Dongles:\" line with any)"
        ));
    }
    Ok(d)
}

/// Reads a track (`.mbd`, or `.mbd.gz`): one reading a line, `unix_time_s, receiver_mac,
/// emitter_mac, rssi_dbm, x_m, y_m, z_m` and optionally the nine numbers of the emitter's
/// orientation. Readings are put in time order. Every reading must come from one emitter and
/// be heard by a receiver of `devices`; errors name the file, line and problem. A reading
/// whose RSSI no receiver can report (above 0 dBm: a corrupted record) is left out, and said
/// in the returned notes.
pub fn load_track(path: &Path, devices: &Devices) -> Result<(Vec<Reading>, Vec<String>), String> {
    let name = path.display();
    let bytes =
        crate::files::read_maybe_gz(path).map_err(|e| format!("cannot read {name}: {e}"))?;
    let text = String::from_utf8(bytes).map_err(|e| format!("{name}: not text: {e}"))?;
    let mut out = Vec::new();
    let mut notes = Vec::new();
    let mut emitter: Option<String> = None;
    for (i, line) in text.lines().enumerate() {
        let at = |what: String| format!("{name}:{}: {what}", i + 1);
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        if f.len() != 7 && f.len() != 16 {
            return Err(at(format!(
                "{} fields; a reading has 7 (time, receiver, emitter, RSSI, x, y, z) or 16 \
                 (with the orientation)",
                f.len()
            )));
        }
        let num = |k: usize, what: &str| -> Result<f64, String> {
            f[k].parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| at(format!("{what} {:?} is not a number", f[k])))
        };
        let t = num(0, "time")?;
        for k in 7..f.len() {
            num(k, "orientation")?;
        }
        let rx = f[1].to_ascii_lowercase();
        let receiver = devices
            .index_of(&rx)
            .ok_or_else(|| at(format!("receiver {rx} is not in the devices file")))?;
        let tx = f[2].to_ascii_lowercase();
        match &emitter {
            None => emitter = Some(tx),
            Some(e) if *e != tx => {
                return Err(at(format!(
                    "a second emitter {tx} (the track's first is {e}); one emitter a track"
                )));
            }
            Some(_) => {}
        }
        let rssi = num(3, "RSSI")?;
        let truth = [num(4, "x")?, num(5, "y")?, num(6, "z")?];
        if !(-127.0..=0.0).contains(&rssi) {
            notes.push(at(format!(
                "RSSI {rssi} dBm is outside -127..=0 (a corrupted reading): left out"
            )));
            continue;
        }
        out.push(Reading {
            t_unix_s: t,
            receiver,
            rssi_dbm: rssi.round() as i8,
            truth,
        });
    }
    if out.is_empty() {
        return Err(format!("{name}: the track has no readings"));
    }
    out.sort_by(|a, b| a.t_unix_s.total_cmp(&b.t_unix_s));
    Ok((out, notes))
}

impl Reading {
    /// This reading as a survey reading of `session` (the radio fit's input).
    #[must_use]
    pub fn survey(&self, devices: &Devices, session: usize) -> crate::model::survey::SurveyReading {
        crate::model::survey::SurveyReading {
            beacon: self.receiver,
            beacon_pos: devices.receivers[self.receiver].pos,
            unit_pos: self.truth,
            rssi_dbm: f64::from(self.rssi_dbm),
            t_s: self.t_unix_s,
            session,
        }
    }
}
