//! The station node itself (the XBee the serial port reaches): what its AT answers (0x88) say,
//! in plain words, and the classic mistakes of its configuration they show.

use std::collections::BTreeMap;

use crate::protocol::AtAnswer;
use crate::protocol::xbee::{ApiMode, Frame};

/// The frame id the station's AT commands carry (nonzero: the node answers each; the answer
/// names its command, so one id serves them all).
pub const AT_FRAME_ID: u8 = 0xA7;

/// The 0x08 frames that ask the node every one of [`QUERIES`].
#[must_use]
pub fn query_frames(mode: ApiMode) -> Vec<u8> {
    let mut out = Vec::new();
    for command in QUERIES {
        Frame::AtCommand {
            frame_id: AT_FRAME_ID,
            command,
            parameter: &[],
        }
        .encode(mode, &mut out);
    }
    out
}

/// The 0x08 frames of a fix: each setting, then `WR` (kept over a power cycle), then every
/// query again so that the panel shows what the node now says.
#[must_use]
pub fn fix_frames(commands: &[([u8; 2], Vec<u8>)], mode: ApiMode) -> Vec<u8> {
    let mut out = Vec::new();
    for (command, parameter) in commands {
        Frame::AtCommand {
            frame_id: AT_FRAME_ID,
            command: *command,
            parameter,
        }
        .encode(mode, &mut out);
    }
    Frame::AtCommand {
        frame_id: AT_FRAME_ID,
        command: *b"WR",
        parameter: &[],
    }
    .encode(mode, &mut out);
    out.extend(query_frames(mode));
    out
}

/// The commands the station asks its node at connect and on request, in that order: API mode,
/// addressing, baud, PAN, coordinator, firmware, hardware, serial number, name, encryption,
/// association.
pub const QUERIES: [[u8; 2]; 12] = [
    *b"AP", *b"AO", *b"BD", *b"ID", *b"CE", *b"VR", *b"HV", *b"SH", *b"SL", *b"NI", *b"EE", *b"AI",
];

/// What the station node answered, per command (the latest answer, and when, s).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct NodeInfo {
    /// Answers by command.
    pub answers: BTreeMap<[u8; 2], (f64, AtAnswer)>,
}

/// One line of the *Station node* panel: what, and its value in words.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fact {
    /// What it is ("Firmware").
    pub label: &'static str,
    /// Its value in words ("0x4061 (Zigbee coordinator API)").
    pub value: String,
    /// The AT command it comes from.
    pub command: &'static str,
}

/// A configuration that works badly or not at all, with a sentence and the fix proposed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Finding {
    /// What is wrong, for the caregiver or installer.
    pub problem: String,
    /// What the station proposes, in words.
    pub fix: String,
    /// The AT commands that fix it (sent only after the user confirms, then `WR`), if the
    /// station can make the fix itself.
    pub commands: Vec<([u8; 2], Vec<u8>)>,
}

/// The baud rate an `BD` value stands for.
#[must_use]
pub fn baud_of(bd: u64) -> Option<u32> {
    Some(match bd {
        0 => 1200,
        1 => 2400,
        2 => 4800,
        3 => 9600,
        4 => 19_200,
        5 => 38_400,
        6 => 57_600,
        7 => 115_200,
        8 => 230_400,
        9 => 460_800,
        10 => 921_600,
        // Above 10, XBee firmware reads BD as the rate itself.
        n if n > 10 && n <= 1_000_000 => u32::try_from(n).ok()?,
        _ => return None,
    })
}

/// What an `AI` (association indication) code means.
#[must_use]
pub fn association_of(ai: u64) -> &'static str {
    match ai {
        0x00 => "joined (coordinator: network formed)",
        0x21 => "scan found no PAN",
        0x22 => "scan found no PAN that allows joining",
        0x23 => "a PAN was found, but joining is not allowed",
        0x24 => "no joinable beacon responded",
        0x25 => "unexpected state, the node should be reset",
        0x27 => "join attempt failed",
        0x2A => "coordinator start attempt failed",
        0x2B => "checking for an existing coordinator",
        0x2C => "leaving the network failed",
        0xAB => "joining a device that did not respond",
        0xAC => "unsecured key received",
        0xAD => "no network key received",
        0xAF => "the link key is wrong (preconfigured key)",
        0xFF => "scanning for a network",
        _ => "not associated",
    }
}

impl Finding {
    /// Its commands as an installer types them: "AO0, CE1".
    #[must_use]
    pub fn commands_text(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::new();
        for (k, (c, p)) in self.commands.iter().enumerate() {
            if k > 0 {
                out.push_str(", ");
            }
            out.push_str(&String::from_utf8_lossy(c));
            for b in p {
                let _ = write!(out, "{b:X}");
            }
        }
        out
    }
}

/// A query's name as a static string.
fn command_name(c: [u8; 2]) -> &'static str {
    match &c {
        b"AP" => "AP",
        b"AO" => "AO",
        b"BD" => "BD",
        b"ID" => "ID",
        b"CE" => "CE",
        b"VR" => "VR",
        b"HV" => "HV",
        b"SH" | b"SL" => "SH/SL",
        b"NI" => "NI",
        b"EE" => "EE",
        b"AI" => "AI",
        _ => "",
    }
}

/// A numeric answer in words: its label and value.
fn in_words(c: [u8; 2], v: u64) -> Option<(&'static str, String)> {
    Some(match &c {
        b"AP" => (
            "API mode",
            match v {
                0 => "transparent (no API frames)".to_owned(),
                1 => "API mode 1 (unescaped)".to_owned(),
                2 => "API mode 2 (escaped)".to_owned(),
                other => format!("{other} (unknown)"),
            },
        ),
        b"AO" => (
            "Receive frames",
            match v {
                0 => "0x90 (standard)".to_owned(),
                1 | 3 => format!("{v}: 0x91 explicit (works; 0x90 is usual)"),
                other => format!("{other} (unknown)"),
            },
        ),
        b"BD" => (
            "Baud",
            baud_of(v).map_or_else(|| format!("{v} (unknown)"), |b| format!("{b} baud")),
        ),
        b"ID" => ("PAN id", format!("0x{v:X}")),
        b"CE" => (
            "Role",
            if v == 0 {
                "router or end device (not a coordinator)"
            } else {
                "coordinator"
            }
            .to_owned(),
        ),
        b"VR" => ("Firmware", format!("0x{v:04X}")),
        b"HV" => ("Hardware", format!("0x{v:04X}")),
        b"EE" => ("Encryption", if v == 0 { "off" } else { "on" }.to_owned()),
        b"AI" => ("Network", format!("{} (0x{v:02X})", association_of(v))),
        _ => return None,
    })
}

impl NodeInfo {
    /// Takes in one answer received at `t_s`.
    pub fn answer(&mut self, t_s: f64, a: &AtAnswer) {
        self.answers.insert(a.command, (t_s, *a));
    }

    /// The numeric value the node answered `OK` to `command` with.
    #[must_use]
    pub fn number(&self, command: [u8; 2]) -> Option<u64> {
        self.answers
            .get(&command)
            .filter(|(_, a)| a.status == 0)
            .and_then(|(_, a)| a.number())
    }

    /// Whether the node has answered anything.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.answers.is_empty()
    }

    /// Everything known, in plain words, in the order of [`QUERIES`].
    #[must_use]
    pub fn facts(&self) -> Vec<Fact> {
        let mut out = Vec::new();
        for c in &QUERIES {
            let said = match c {
                b"SL" => continue,
                b"SH" => self
                    .number(*b"SH")
                    .zip(self.number(*b"SL"))
                    .map(|(sh, sl)| ("Serial number", format!("{:016X}", sh << 32 | sl))),
                b"NI" => self
                    .answers
                    .get(b"NI")
                    .filter(|(_, a)| a.status == 0)
                    .map(|(_, a)| {
                        let name = String::from_utf8_lossy(a.value()).trim().to_owned();
                        (
                            "Name",
                            if name.is_empty() {
                                "(none)".into()
                            } else {
                                name
                            },
                        )
                    }),
                _ => self.number(*c).and_then(|v| in_words(*c, v)),
            };
            if let Some((label, value)) = said {
                out.push(Fact {
                    label,
                    value,
                    command: command_name(*c),
                });
            }
        }
        for (c, (_, a)) in &self.answers {
            if a.status != 0 && QUERIES.contains(c) {
                out.push(Fact {
                    label: "Refused",
                    value: format!(
                        "{}: {}",
                        String::from_utf8_lossy(c),
                        match a.status {
                            1 => "error",
                            2 => "invalid command (not on this firmware)",
                            3 => "invalid parameter",
                            _ => "unknown status",
                        }
                    ),
                    command: "",
                });
            }
        }
        out
    }

    /// The classic mistakes the answers show, each with its fix.
    #[must_use]
    pub fn findings(&self) -> Vec<Finding> {
        self.findings_reading(None)
    }

    /// Like [`Self::findings`], knowing the API mode the station reads the node in.
    #[must_use]
    pub fn findings_reading(&self, reader: Option<ApiMode>) -> Vec<Finding> {
        let mut out = Vec::new();
        if let (Some(ap), Some(r)) = (self.number(*b"AP"), reader)
            && matches!(ap, 1 | 2)
            && ap != u64::from(r.ap())
        {
            out.push(Finding {
                problem: format!(
                    "The station node writes API mode {ap} but the station reads mode {}: \
                     every frame holding a 0x7D, 0x7E, 0x11 or 0x13 byte is lost.",
                    r.ap()
                ),
                fix: format!("Set the node to API mode {} (AP = {})", r.ap(), r.ap()),
                commands: vec![(*b"AP", vec![r.ap()])],
            });
        }
        if let Some(ao) = self.number(*b"AO").filter(|v| *v != 0) {
            out.push(Finding {
                problem: format!(
                    "The station node reports every receive as an explicit frame (AO = {ao}). \
                     The station reads them, but AO = 0 is the usual setting."
                ),
                fix: "Set AO to 0".into(),
                commands: vec![(*b"AO", vec![0])],
            });
        }
        if self.number(*b"CE") == Some(0) {
            out.push(Finding {
                problem: "The station node is not a coordinator (CE = 0): it joins another \
                          network instead of forming the site's, so beacons and wearers may \
                          never reach it."
                    .into(),
                fix: "Make it the coordinator (CE = 1)".into(),
                commands: vec![(*b"CE", vec![1])],
            });
        }
        if let Some(ai) = self.number(*b"AI").filter(|v| *v != 0) {
            out.push(Finding {
                problem: format!(
                    "The station node is not on a network: {} (AI = 0x{ai:02X}). Nothing \
                     from the beacons can arrive.",
                    association_of(ai)
                ),
                fix: "Check the PAN id (ID) matches the beacons', and that the node is the \
                      coordinator; the station asks again after any change"
                    .into(),
                commands: Vec::new(),
            });
        }
        if self.number(*b"EE") == Some(0) {
            out.push(Finding {
                problem: "The network is not encrypted (EE = 0): anyone in radio range can \
                          read the residents' data and send frames the station would believe."
                    .into(),
                // Not one click: a coordinator that encrypts alone cuts off every beacon and
                // unit without the key.
                fix: "Turn encryption on (EE = 1) with one network key (KY) on every beacon and \
                      unit, then on this node (on this node alone it would cut them all off)"
                    .into(),
                commands: Vec::new(),
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(answers: &[(&[u8; 2], &[u8])]) -> NodeInfo {
        let mut n = NodeInfo::default();
        for (k, (c, v)) in answers.iter().enumerate() {
            n.answer(k as f64, &AtAnswer::new(1, **c, 0, v));
        }
        n
    }

    #[test]
    fn a_well_set_coordinator_has_nothing_to_fix() {
        let n = node(&[
            (b"AP", &[2]),
            (b"AO", &[0]),
            (b"CE", &[1]),
            (b"EE", &[1]),
            (b"AI", &[0]),
            (b"BD", &[7]),
            (b"SH", &[0x00, 0x13, 0xA2, 0x00]),
            (b"SL", &[0x41, 0xA7, 0xB2, 0xC3]),
            (b"NI", b"STATION "),
        ]);
        assert!(n.findings().is_empty());
        let facts = n.facts();
        let value = |l: &str| facts.iter().find(|f| f.label == l).map(|f| f.value.clone());
        assert_eq!(value("Baud").as_deref(), Some("115200 baud"));
        assert_eq!(value("Serial number").as_deref(), Some("0013A20041A7B2C3"));
        assert_eq!(value("Name").as_deref(), Some("STATION"));
        assert_eq!(value("Role").as_deref(), Some("coordinator"));
    }

    #[test]
    fn each_classic_mistake_is_named_with_its_fix() {
        let n = node(&[
            (b"AO", &[1]),
            (b"CE", &[0]),
            (b"EE", &[0]),
            (b"AI", &[0x22]),
        ]);
        let f = n.findings();
        assert_eq!(f.len(), 4, "{f:?}");
        assert!(f[0].problem.contains("AO = 1"));
        assert_eq!(f[1].commands, vec![(*b"CE", vec![1])]);
        assert!(f[2].problem.contains("allows joining"));
        assert!(f[3].problem.contains("not encrypted"));
        assert!(f[3].commands.is_empty(), "no one-click encryption");
    }

    #[test]
    fn an_error_answer_is_no_value() {
        let mut n = NodeInfo::default();
        n.answer(0.0, &AtAnswer::new(1, *b"EE", 2, &[]));
        assert_eq!(n.number(*b"EE"), None);
        assert!(n.findings().is_empty());
        assert!(n.facts()[0].value.contains("invalid command"));
    }
}
