//! Finding a station node that does not answer: the other API mode and the common bauds
//! (an AT query in each, an answer within a moment), then transparent mode (the guard-time
//! `+++` → `OK` sequence, left again with `ATCN`); and switching a transparent node to API
//! mode. Run by the link thread, which owns the port, only when the user asks.

use std::time::{Duration, Instant};

use crate::protocol::xbee::{ApiMode, Frame};
use crate::protocol::{Decoder, Event};

/// The bauds tried, the configured one first.
pub const BAUDS: [u32; 6] = [9600, 19_200, 38_400, 57_600, 115_200, 230_400];
/// How long an answer to an AT query is waited for at each baud and mode.
pub const ANSWER_WAIT: Duration = Duration::from_millis(400);
/// Silence before and after `+++` (the node's guard time is 1 s by default).
pub const GUARD: Duration = Duration::from_millis(1100);

/// What a probe found.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum ProbeResult {
    /// The node answers at this baud in this API mode.
    Api {
        /// Baud.
        baud: u32,
        /// API mode.
        mode: ApiMode,
    },
    /// The node is in transparent mode (`AP` = 0) at this baud: it answered `+++`.
    Transparent {
        /// Baud.
        baud: u32,
    },
    /// Nothing answered at any baud, in any mode.
    Nothing,
    /// A transparent node was switched to API mode (and saved it): connect with these.
    Switched {
        /// Baud.
        baud: u32,
        /// The API mode it now speaks.
        mode: ApiMode,
    },
    /// Switching failed: why.
    SwitchFailed(String),
    /// The port failed while looking: why.
    Failed(String),
}

impl ProbeResult {
    /// In words, for the *Station node* panel.
    #[must_use]
    pub fn describe(&self) -> String {
        match self {
            Self::Api { baud, mode } => {
                format!("The node answers at {baud} baud in API mode {}.", mode.ap())
            }
            Self::Transparent { baud } => format!(
                "The node is in transparent mode (AP = 0) at {baud} baud: it sends no frames, \
                 so the station cannot read it."
            ),
            Self::Nothing => "Nothing answered at 9600 to 230400 baud, in API mode 1, 2 or \
                              transparent mode. Check the cable, the power and the port."
                .into(),
            Self::Switched { baud, mode } => format!(
                "The node now speaks API mode {} (saved with WR), at {baud} baud.",
                mode.ap()
            ),
            Self::SwitchFailed(why) => format!("The node could not be switched: {why}"),
            Self::Failed(why) => format!("The search stopped: {why}"),
        }
    }
}

/// The port as the probe uses it.
pub trait ProbePort {
    /// Sets the baud.
    fn set_baud(&mut self, baud: u32) -> std::io::Result<()>;
    /// Writes all of `bytes`.
    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()>;
    /// Reads what comes (empty on a timeout).
    fn receive(&mut self, buf: &mut [u8]) -> std::io::Result<usize>;
    /// Drops input not yet read.
    fn discard_input(&mut self);
}

/// A serial port as the probe uses it.
pub struct Port<'a>(pub &'a mut dyn serialport::SerialPort);

impl ProbePort for Port<'_> {
    fn set_baud(&mut self, baud: u32) -> std::io::Result<()> {
        self.0.set_baud_rate(baud).map_err(std::io::Error::other)
    }
    fn send(&mut self, bytes: &[u8]) -> std::io::Result<()> {
        self.0.write_all(bytes)?;
        self.0.flush()
    }
    fn receive(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        match self.0.read(buf) {
            Ok(n) => Ok(n),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => Ok(0),
            Err(e) => Err(e),
        }
    }
    fn discard_input(&mut self) {
        let _ = self.0.clear(serialport::ClearBuffer::Input);
    }
}

/// Reads for `wait`, or until `enough` says so or `stop` does.
fn collect(
    port: &mut dyn ProbePort,
    wait: Duration,
    stop: &dyn Fn() -> bool,
    enough: impl Fn(&[u8]) -> bool,
) -> std::io::Result<Vec<u8>> {
    let until = Instant::now() + wait;
    let mut got = Vec::new();
    let mut buf = [0u8; 512];
    while Instant::now() < until && !stop() && !enough(&got) {
        let n = port.receive(&mut buf)?;
        got.extend_from_slice(&buf[..n]);
        if got.len() > 64 * 1024 {
            break;
        }
    }
    Ok(got)
}

/// The API mode the node says it speaks when asked `AP` at `baud` in `mode` (an `AP` query and
/// its answer hold no byte that mode 2 escapes, so both modes read them: the answer's value
/// decides), or `None` when nothing answers.
fn answers(
    port: &mut dyn ProbePort,
    baud: u32,
    mode: ApiMode,
    stop: &dyn Fn() -> bool,
) -> std::io::Result<Option<ApiMode>> {
    port.set_baud(baud)?;
    port.discard_input();
    let mut q = Vec::new();
    Frame::AtCommand {
        frame_id: crate::model::node::AT_FRAME_ID,
        command: *b"AP",
        parameter: &[],
    }
    .encode(mode, &mut q);
    port.send(&q)?;
    let said = |b: &[u8]| {
        let mut d = Decoder::new(mode);
        let mut ap = None;
        d.decode(b, |ev| {
            if let Event::AtResponse(a) = ev
                && &a.command == b"AP"
            {
                ap = Some(
                    a.number()
                        .and_then(|v| ApiMode::from_ap(v as u8))
                        .unwrap_or(mode),
                );
            }
        });
        ap
    };
    let got = collect(port, ANSWER_WAIT, stop, |b| said(b).is_some())?;
    Ok(said(&got))
}

/// Enters command mode at `baud` (guard, `+++`, guard, `OK`); whether the node said OK.
fn command_mode(
    port: &mut dyn ProbePort,
    baud: u32,
    sleep: &dyn Fn(Duration),
    stop: &dyn Fn() -> bool,
) -> std::io::Result<bool> {
    port.set_baud(baud)?;
    sleep(GUARD);
    port.discard_input();
    port.send(b"+++")?;
    let got = collect(port, GUARD * 2, stop, |b| {
        b.windows(3).any(|w| w == b"OK\r")
    })?;
    Ok(got.windows(3).any(|w| w == b"OK\r"))
}

/// Sends one command line in command mode; whether the node said OK.
fn command(port: &mut dyn ProbePort, line: &str, stop: &dyn Fn() -> bool) -> std::io::Result<bool> {
    port.discard_input();
    port.send(format!("{line}\r").as_bytes())?;
    // (A transparent node may pass the air's bytes on meanwhile: only its answer counts.)
    let said = |b: &[u8], what: &[u8]| b.windows(what.len()).any(|w| w == what);
    let got = collect(port, Duration::from_millis(800), stop, |b| {
        said(b, b"OK\r") || said(b, b"ERROR\r")
    })?;
    Ok(said(&got, b"OK\r"))
}

/// Tries the configured baud and mode first, then every other; then transparent mode.
/// Leaves the port at the configured baud.
///
/// # Errors
/// When the port fails.
pub fn probe(
    port: &mut dyn ProbePort,
    configured: (u32, ApiMode),
    sleep: &dyn Fn(Duration),
    stop: &dyn Fn() -> bool,
) -> std::io::Result<ProbeResult> {
    let (first_baud, first_mode) = configured;
    let other = match first_mode {
        ApiMode::Escaped => ApiMode::Unescaped,
        ApiMode::Unescaped => ApiMode::Escaped,
    };
    let order: Vec<u32> = std::iter::once(first_baud)
        .chain(BAUDS.iter().copied().filter(|b| *b != first_baud))
        .collect();
    let mut found = ProbeResult::Nothing;
    'api: for &baud in &order {
        for mode in [first_mode, other] {
            if stop() {
                break 'api;
            }
            if let Some(spoken) = answers(port, baud, mode, stop)? {
                found = ProbeResult::Api { baud, mode: spoken };
                break 'api;
            }
        }
    }
    if found == ProbeResult::Nothing {
        for &baud in &order {
            if stop() {
                break;
            }
            if command_mode(port, baud, sleep, stop)? {
                // Leave command mode as it was found.
                command(port, "ATCN", stop)?;
                found = ProbeResult::Transparent { baud };
                break;
            }
        }
    }
    port.set_baud(first_baud)?;
    port.discard_input();
    Ok(found)
}

/// Switches a transparent node at `baud` to API mode `mode` and saves it (`ATAP`, `ATWR`,
/// `ATCN`).
///
/// # Errors
/// When the port fails.
pub fn switch_to_api(
    port: &mut dyn ProbePort,
    baud: u32,
    mode: ApiMode,
    sleep: &dyn Fn(Duration),
    stop: &dyn Fn() -> bool,
) -> std::io::Result<ProbeResult> {
    if !command_mode(port, baud, sleep, stop)? {
        return Ok(ProbeResult::SwitchFailed(format!(
            "no OK to +++ at {baud} baud"
        )));
    }
    for line in [format!("ATAP{}", mode.ap()), "ATWR".into(), "ATCN".into()] {
        if !command(port, &line, stop)? {
            return Ok(ProbeResult::SwitchFailed(format!(
                "the node refused {line}"
            )));
        }
    }
    Ok(ProbeResult::Switched { baud, mode })
}
