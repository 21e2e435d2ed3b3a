//! The simulated station node's own settings, as its AT commands read and set them: how it
//! frames what it receives (`AO`: 0x90 or 0x91), whether the network is encrypted (`EE`: the
//! receive option 0x20), and the answers (0x88) to the station's AT commands (0x08).

use serde::{Deserialize, Serialize};

use crate::protocol::xbee::{
    ApiMode, DATA_CLUSTER, DATA_ENDPOINT, DIGI_PROFILE, Frame, FrameDecoder, rx_options,
};

/// Guard time around `+++`, s (`GT`, 1 s by default on XBee firmware).
pub const GUARD_S: f64 = 1.0;
/// Command mode ends after this long without a command, s (`CT`, 10 s).
pub const COMMAND_TIMEOUT_S: f64 = 10.0;

/// The station node's configuration in a scenario (every field has the value a well-set
/// coordinator has).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NodeSpec {
    /// `AO`: 0 receives as 0x90, 1 or 3 as 0x91.
    pub ao: u8,
    /// `EE`: network encryption on (1) or off (0).
    pub ee: u8,
    /// `CE`: coordinator (1) or not (0).
    pub ce: u8,
    /// `AI`: association indication (0 = network formed).
    pub ai: u8,
    /// `ID`: PAN id.
    pub id: u64,
    /// `BD`: baud code (7 = 115200).
    pub bd: u8,
    /// `NI`: node identifier.
    pub ni: String,
    /// `VR`: firmware version.
    pub vr: u16,
    /// `HV`: hardware version.
    pub hv: u16,
    /// `SH`/`SL`: the 64-bit serial number.
    pub serial: u64,
    /// `AP` = 0: the node starts in transparent mode (RF data out raw, no frames; AT
    /// commands only in command mode, after `+++` with a guard time either side). Otherwise
    /// it starts in the scenario's `api_mode`.
    pub transparent: bool,
}

impl Default for NodeSpec {
    fn default() -> Self {
        Self {
            ao: 0,
            ee: 1,
            ce: 1,
            ai: 0,
            id: 0x2026,
            bd: 7,
            ni: "PNS STATION".into(),
            vr: 0x4061,
            hv: 0x2D46,
            serial: 0x0013_A200_4100_0001,
            transparent: false,
        }
    }
}

impl NodeSpec {
    /// Checks the values a real node accepts.
    ///
    /// # Errors
    /// What is out of range, in words.
    pub fn validate(&self) -> Result<(), String> {
        if !matches!(self.ao, 0 | 1 | 3) {
            return Err(format!("node ao {} must be 0, 1 or 3", self.ao));
        }
        for (name, v) in [("ee", self.ee), ("ce", self.ce)] {
            if v > 1 {
                return Err(format!("node {name} {v} must be 0 or 1"));
            }
        }
        if self.bd > 10 {
            return Err(format!("node bd {} must be 0..=10", self.bd));
        }
        if self.ni.len() > 20 {
            return Err("node ni must be at most 20 characters".into());
        }
        Ok(())
    }

    /// The receive frame for `data` from `src`, as this node frames it.
    #[must_use]
    pub fn rx_frame<'a>(&self, src64: u64, src16: u16, data: &'a [u8]) -> Frame<'a> {
        let options = rx_options::ACKNOWLEDGED
            | if self.ee == 1 {
                rx_options::ENCRYPTED
            } else {
                0
            };
        if self.ao == 0 {
            Frame::ZigbeeRx {
                src64,
                src16,
                options,
                data,
            }
        } else {
            Frame::ExplicitRx {
                src64,
                src16,
                src_endpoint: DATA_ENDPOINT,
                dst_endpoint: DATA_ENDPOINT,
                cluster: DATA_CLUSTER,
                profile: DIGI_PROFILE,
                options,
                data,
            }
        }
    }

    /// Runs one AT command: its status (0 OK, 2 invalid command, 3 invalid parameter) and
    /// value (a query's answer; nothing for a set).
    pub fn at(&mut self, command: [u8; 2], parameter: &[u8]) -> (u8, Vec<u8>) {
        let number = |p: &[u8]| p.iter().fold(0u64, |n, b| n << 8 | u64::from(*b));
        let p = number(parameter);
        let set = !parameter.is_empty();
        macro_rules! byte_setting {
            ($field:expr, $ok:expr) => {{
                if set {
                    let ok: fn(u64) -> bool = $ok;
                    if parameter.len() > 8 || !ok(p) {
                        return (3, Vec::new());
                    }
                    $field = p as u8;
                    (0, Vec::new())
                } else {
                    (0, vec![$field])
                }
            }};
        }
        match &command {
            b"AO" => byte_setting!(self.ao, |v| matches!(v, 0 | 1 | 3)),
            b"EE" => byte_setting!(self.ee, |v| v <= 1),
            b"CE" if set => {
                let r = byte_setting!(self.ce, |v| v <= 1);
                // A coordinator forms its network; a router alone finds none to join.
                self.ai = if self.ce == 1 { 0 } else { 0x22 };
                r
            }
            b"CE" => (0, vec![self.ce]),
            b"BD" => byte_setting!(self.bd, |v| v <= 10),
            // (The API mode itself is the running node's: see [`Node`].)
            b"AI" if !set => (0, vec![self.ai]),
            b"ID" if set => {
                self.id = p;
                (0, Vec::new())
            }
            b"ID" => (0, self.id.to_be_bytes().to_vec()),
            b"VR" if !set => (0, self.vr.to_be_bytes().to_vec()),
            b"HV" if !set => (0, self.hv.to_be_bytes().to_vec()),
            b"SH" if !set => (0, ((self.serial >> 32) as u32).to_be_bytes().to_vec()),
            b"SL" if !set => (0, (self.serial as u32).to_be_bytes().to_vec()),
            b"NI" if set => {
                self.ni = String::from_utf8_lossy(parameter)
                    .chars()
                    .take(20)
                    .collect();
                (0, Vec::new())
            }
            b"NI" => (0, self.ni.as_bytes().to_vec()),
            b"WR" | b"AC" if !set => (0, Vec::new()),
            _ => (2, Vec::new()),
        }
    }
}

/// The simulated station node as it runs: its settings, its API mode (or transparent mode and
/// its command-mode state), and the frames it reads from the station.
#[derive(Debug)]
pub struct Node {
    /// Its AT parameters, as commands leave them.
    pub spec: NodeSpec,
    /// `AP`: 0 transparent, 1 or 2.
    ap: u8,
    downlink: FrameDecoder,
    /// When the station last wrote a byte, s (the guard time before `+++`).
    last_rx_s: f64,
    /// `+++` arrived then: command mode once the guard time after it passes quietly.
    plus_at: Option<f64>,
    /// In command mode until then, s.
    command_until: Option<f64>,
    line: Vec<u8>,
    /// An `AP` set in command mode, applied at `CN`.
    pending_ap: Option<u8>,
}

/// A transmit request the station wrote: frame id, destination 64 and 16, RF data.
pub type Request = (u8, u64, u16, Vec<u8>);

impl Node {
    /// The node as a scenario starts it (`api_mode` 1 or 2 unless `spec.transparent`).
    #[must_use]
    pub fn new(mut spec: NodeSpec, api_mode: u8) -> Self {
        let ap = if spec.transparent { 0 } else { api_mode };
        if spec.ce == 0 {
            spec.ai = 0x22;
        }
        Self {
            spec,
            ap,
            downlink: FrameDecoder::new(ApiMode::from_ap(ap).unwrap_or_default()),
            last_rx_s: f64::NEG_INFINITY,
            plus_at: None,
            command_until: None,
            line: Vec::new(),
            pending_ap: None,
        }
    }

    /// The API mode it frames in; `None` in transparent mode.
    #[must_use]
    pub fn mode(&self) -> Option<ApiMode> {
        ApiMode::from_ap(self.ap)
    }

    /// Whether it is on a network (a coordinator that formed one): only then does anything
    /// reach it over the air.
    #[must_use]
    pub fn joined(&self) -> bool {
        self.spec.ai == 0
    }

    /// Writes a frame as the node would: framed in API mode; in transparent mode only a
    /// receive's RF data, raw (status frames do not exist there).
    pub fn emit(&self, frame: &Frame<'_>, wire: &mut Vec<u8>) {
        match self.mode() {
            Some(m) => frame.encode(m, wire),
            None => {
                if let Some(d) = frame.rf_data() {
                    wire.extend_from_slice(d);
                }
            }
        }
    }

    /// Bytes the station wrote at `t_s`: AT commands are answered into `wire` at once; the
    /// transmit requests are returned for the network to deliver.
    pub fn downlink(&mut self, t_s: f64, bytes: &[u8], wire: &mut Vec<u8>) -> Vec<Request> {
        let quiet_before = t_s - self.last_rx_s >= GUARD_S;
        self.last_rx_s = t_s;
        if self.mode().is_none() {
            self.transparent_downlink(t_s, bytes, quiet_before, wire);
            return Vec::new();
        }
        self.downlink.push(bytes);
        let mut requests = Vec::new();
        let mut answers = Vec::new();
        while let Some(r) = self.downlink.next_frame() {
            match r {
                Ok(Frame::TransmitRequest {
                    frame_id,
                    dst64,
                    dst16,
                    data,
                    ..
                }) => requests.push((frame_id, dst64, dst16, data.to_vec())),
                Ok(Frame::AtCommand {
                    frame_id,
                    command,
                    parameter,
                }) => answers.push((frame_id, command, parameter.to_vec())),
                _ => {}
            }
        }
        for (frame_id, command, parameter) in answers {
            let (status, value) = self.api_at(command, &parameter);
            if frame_id != 0 {
                self.emit(
                    &Frame::AtResponse {
                        frame_id,
                        command,
                        status,
                        value: &value,
                    },
                    wire,
                );
            }
            if let Some(ap) = self.pending_ap.take() {
                // An API frame's setting applies at once, after its answer.
                self.set_ap(ap);
            }
        }
        requests
    }

    /// An AT command in API mode: `AP` is the running node's, the rest the spec's.
    fn api_at(&mut self, command: [u8; 2], parameter: &[u8]) -> (u8, Vec<u8>) {
        if &command == b"AP" {
            return match parameter {
                [] => (0, vec![self.ap]),
                [v @ 0..=2] => {
                    self.pending_ap = Some(*v);
                    (0, Vec::new())
                }
                _ => (3, Vec::new()),
            };
        }
        self.spec.at(command, parameter)
    }

    fn set_ap(&mut self, ap: u8) {
        self.ap = ap;
        if let Some(m) = self.mode() {
            self.downlink = FrameDecoder::new(m);
        }
    }

    fn transparent_downlink(&mut self, t_s: f64, bytes: &[u8], quiet: bool, wire: &mut Vec<u8>) {
        if self.command_until.is_some_and(|u| t_s <= u) {
            self.command_until = Some(t_s + COMMAND_TIMEOUT_S);
            for &b in bytes {
                if b == b'\r' {
                    let line = std::mem::take(&mut self.line);
                    self.command_line(&line, wire);
                } else if self.line.len() < 64 {
                    self.line.push(b);
                }
            }
            return;
        }
        // Data mode: `+++` alone after a quiet guard time asks for command mode; anything else
        // is data for the air (and cancels a `+++` waiting for its guard time after).
        self.plus_at = (quiet && bytes == b"+++").then_some(t_s);
    }

    /// One `AT…` line in command mode, answered in text.
    fn command_line(&mut self, line: &[u8], wire: &mut Vec<u8>) {
        let text = String::from_utf8_lossy(line).trim().to_ascii_uppercase();
        let Some(rest) = text.strip_prefix("AT") else {
            wire.extend_from_slice(b"ERROR\r");
            return;
        };
        // (By characters: a byte that is not ASCII must not split one.)
        let (cmd, arg) = match rest.char_indices().nth(2) {
            Some((i, _)) => rest.split_at(i),
            None => (rest, ""),
        };
        let answer = match (cmd, arg.trim()) {
            ("CN", "") => {
                self.command_until = None;
                if let Some(ap) = self.pending_ap.take() {
                    self.set_ap(ap);
                }
                "OK".to_owned()
            }
            ("AP", "") => format!("{:X}", self.ap),
            ("AP", v) => match u8::from_str_radix(v, 16) {
                Ok(ap @ 0..=2) => {
                    self.pending_ap = Some(ap);
                    "OK".to_owned()
                }
                _ => "ERROR".to_owned(),
            },
            (c, v) => {
                let command = [
                    c.as_bytes().first().copied().unwrap_or(0),
                    c.as_bytes().get(1).copied().unwrap_or(0),
                ];
                let parameter = if v.is_empty() {
                    Vec::new()
                } else if c == "NI" {
                    v.as_bytes().to_vec()
                } else if let Ok(n) = u64::from_str_radix(v, 16) {
                    let b = n.to_be_bytes();
                    let first = b.iter().position(|x| *x != 0).unwrap_or(7);
                    b[first..].to_vec()
                } else {
                    wire.extend_from_slice(b"ERROR\r");
                    return;
                };
                match self.spec.at(command, &parameter) {
                    (0, value) if parameter.is_empty() && c == "NI" => {
                        String::from_utf8_lossy(&value).into_owned()
                    }
                    (0, value) if parameter.is_empty() && !value.is_empty() => {
                        format!(
                            "{:X}",
                            value.iter().fold(0u64, |n, b| n << 8 | u64::from(*b))
                        )
                    }
                    (0, _) => "OK".to_owned(),
                    _ => "ERROR".to_owned(),
                }
            }
        };
        wire.extend_from_slice(answer.as_bytes());
        wire.push(b'\r');
    }

    /// Time passes: a `+++` whose guard time after it passed quietly enters command mode
    /// ("OK"); command mode ends after [`COMMAND_TIMEOUT_S`] without a command.
    pub fn tick(&mut self, t_s: f64, wire: &mut Vec<u8>) {
        if let Some(p) = self.plus_at
            && t_s - p >= GUARD_S
        {
            self.plus_at = None;
            if self.last_rx_s <= p {
                self.command_until = Some(t_s + COMMAND_TIMEOUT_S);
                self.line.clear();
                wire.extend_from_slice(b"OK\r");
            }
        }
        if self.command_until.is_some_and(|u| t_s > u) {
            self.command_until = None;
            self.pending_ap = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn queries_answer_and_sets_take_effect() {
        let mut n = NodeSpec::default();
        assert_eq!(n.at(*b"AO", &[]), (0, vec![0]));
        assert_eq!(n.at(*b"AO", &[1]), (0, vec![]));
        assert_eq!(n.at(*b"AO", &[]), (0, vec![1]));
        assert_eq!(n.at(*b"AO", &[2]), (3, vec![]), "AO 2 is not a value");
        assert_eq!(n.at(*b"SH", &[]), (0, vec![0x00, 0x13, 0xA2, 0x00]));
        assert_eq!(n.at(*b"ZZ", &[]).0, 2);
        assert!(matches!(
            n.rx_frame(1, 2, b"x"),
            Frame::ExplicitRx { options: 0x21, .. }
        ));
    }

    #[test]
    fn transparent_mode_takes_commands_only_between_guard_times() {
        let mut n = Node::new(
            NodeSpec {
                transparent: true,
                ..NodeSpec::default()
            },
            2,
        );
        let mut wire = Vec::new();
        // Too soon after other bytes: data, not a request for command mode.
        n.downlink(0.0, b"hello", &mut wire);
        n.downlink(0.5, b"+++", &mut wire);
        n.tick(2.0, &mut wire);
        assert!(wire.is_empty());
        n.downlink(3.0, b"+++", &mut wire);
        n.tick(3.5, &mut wire);
        assert!(wire.is_empty(), "not before the guard time after");
        n.tick(4.1, &mut wire);
        assert_eq!(wire, b"OK\r");
        wire.clear();
        n.downlink(4.2, b"ATAP\rATAP2\rATWR\rATCN\r", &mut wire);
        assert_eq!(wire, b"0\rOK\rOK\rOK\r");
        assert_eq!(n.mode(), Some(ApiMode::Escaped));
    }
}
