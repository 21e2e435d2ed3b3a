//! The live serial link: a named reader thread that owns the port, decodes in the thread,
//! records every byte, and sends decoded events with their receive time over a bounded
//! channel, waking the UI through an injected closure (no egui here).
//!
//! * It opens only the port it was given (a path; `/dev/serial/by-id/...` names survive
//!   re-plugging) with 8N1 and a short read timeout, and clears stale input on open.
//! * On unplug or error it reports it and reconnects with capped exponential back-off
//!   (0.1 s doubling to [`MAX_BACKOFF`]); when the path is gone but a USB serial number was
//!   given, it finds the device again under its new name by that number (Linux sysfs).
//! * Downlink frames are written by [`LinkHandle::send`]; their 0x8B answers come back as
//!   events and the model matches them.
//! * Dropping the handle stops the thread cleanly; its last event is [`LinkEvent::Stopped`].

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant, SystemTime};

use crossbeam_channel::{Receiver, Sender, bounded};

use crate::protocol::xbee::{ApiMode, FrameStats};
use crate::protocol::{Decoder, Event};
use crate::record::writer::Recorder;

pub mod probe;

/// Longest wait between reconnection attempts.
pub const MAX_BACKOFF: Duration = Duration::from_millis(1600);
/// Read timeout: how often the thread looks up from the port.
pub const READ_TIMEOUT: Duration = Duration::from_millis(20);
/// Event batches the channel holds before the reader waits for the UI.
pub const CHANNEL_BATCHES: usize = 1024;

/// What to open.
#[derive(Clone)]
pub struct LinkConfig {
    /// Device path, as the user gave it.
    pub path: String,
    /// Baud rate.
    pub baud: u32,
    /// XBee API mode of the station node.
    pub mode: ApiMode,
    /// The adapter's USB serial number, to find it again under another name.
    pub usb_serial: Option<String>,
    /// Folder for session logs; `None` records nothing.
    pub record_dir: Option<PathBuf>,
    /// How the log files are created (the disk; tests inject one that fills up).
    pub log_opener: Option<crate::record::writer::Opener>,
    /// The receive clock, Unix s: the system's when `None`; a soak runs a simulated day's
    /// clock faster than real time.
    pub clock: Option<Arc<dyn Fn() -> f64 + Send + Sync>>,
    /// How often a port that has never opened is tried before the link stops with why
    /// (a mistyped name is not retried for ever); `None` tries for ever (a recorder started
    /// before its adapter is plugged in). A port that opened once is always tried again.
    pub tries_until_opened: Option<u32>,
}

impl std::fmt::Debug for LinkConfig {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LinkConfig")
            .field("path", &self.path)
            .field("baud", &self.baud)
            .field("mode", &self.mode)
            .field("usb_serial", &self.usb_serial)
            .field("record_dir", &self.record_dir)
            .field("log_opener", &self.log_opener.is_some())
            .field("clock", &self.clock.is_some())
            .field("tries_until_opened", &self.tries_until_opened)
            .finish()
    }
}

impl LinkConfig {
    /// 115200 baud, mode 2, no recording.
    #[must_use]
    pub fn new(path: &str) -> Self {
        Self {
            path: path.to_owned(),
            baud: 115_200,
            mode: ApiMode::Escaped,
            usb_serial: None,
            record_dir: None,
            log_opener: None,
            clock: None,
            tries_until_opened: Some(TRIES_UNTIL_OPENED),
        }
    }
}

/// How often [`LinkConfig::new`] tries a port that never opened: 0.1 s doubling, about 3 s.
pub const TRIES_UNTIL_OPENED: u32 = 6;

/// Why a port did not open, in the words of someone at the machine.
fn open_error(device: &str, e: &serialport::Error) -> String {
    use serialport::ErrorKind as K;
    use std::io::ErrorKind as Io;
    let why = match e.kind() {
        K::Io(Io::NotFound) => "no such device".to_owned(),
        K::Io(Io::PermissionDenied) => {
            "permission denied: the user must be in the port's group, often dialout".to_owned()
        }
        K::NoDevice => "in use by another program, or not a serial port".to_owned(),
        _ => e.to_string(),
    };
    format!("cannot open {device} ({why})")
}

/// Counters of the link.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LinkStats {
    /// Bytes per second over the last second.
    pub bytes_per_s: f64,
    /// Frame counters since the link started.
    pub frames: FrameStats,
    /// Time of the last accepted frame, Unix s.
    pub last_frame_s: Option<f64>,
    /// The device actually open.
    pub device: Option<String>,
    /// The log being written.
    pub recording: Option<PathBuf>,
    /// What keeps the log from being written, while it lasts (the bytes still reach the
    /// model; see [`crate::record::writer`]).
    pub recording_problem: Option<String>,
}

/// What the link tells the rest of the program.
#[derive(Clone, Debug)]
pub enum LinkEvent {
    /// The port is open.
    Connected(String),
    /// Decoded events with their receive time (Unix s).
    Events(Vec<(f64, Event)>),
    /// The bytes of one read and its receive time (Unix s), for looking back in time.
    Bytes(f64, Vec<u8>),
    /// Counters, about once a second.
    Stats(Box<LinkStats>),
    /// The port went away or failed; reconnecting.
    Disconnected(String),
    /// The last event: the thread ended (with the error that ended it, if any).
    Stopped(Option<String>),
    /// What a probe of the station node found, or how a switch to API mode went.
    Probe(probe::ProbeResult),
}

enum Command {
    Send(Vec<u8>),
    Probe,
    SwitchToApi(u32, ApiMode),
    NewLog,
}

/// The owner of a running link. Dropping it stops the thread.
pub struct LinkHandle {
    events: Receiver<LinkEvent>,
    commands: Sender<Command>,
    stop: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl LinkHandle {
    /// Starts the reader thread. `wake` is called after each batch of events (the UI's
    /// `request_repaint`).
    pub fn start(config: LinkConfig, wake: impl Fn() + Send + 'static) -> std::io::Result<Self> {
        let (tx, events) = bounded(CHANNEL_BATCHES);
        let (commands, rx_cmd) = bounded(64);
        let stop = Arc::new(AtomicBool::new(false));
        let stop2 = Arc::clone(&stop);
        let thread = std::thread::Builder::new()
            .name(format!("pns-link {}", config.path))
            .spawn(move || {
                let mut link = Reader {
                    config,
                    tx,
                    rx_cmd,
                    stop: stop2,
                    wake: Box::new(wake),
                };
                let end = link.run();
                let _ = link
                    .tx
                    .send_timeout(LinkEvent::Stopped(end), Duration::from_millis(200));
                (link.wake)();
            })?;
        Ok(Self {
            events,
            commands,
            stop,
            thread: Some(thread),
        })
    }

    /// Takes the events waiting, without blocking.
    #[must_use]
    pub fn try_recv(&self) -> Option<LinkEvent> {
        self.events.try_recv().ok()
    }

    /// Waits up to `timeout` for an event.
    #[must_use]
    pub fn recv_timeout(&self, timeout: Duration) -> Option<LinkEvent> {
        self.events.recv_timeout(timeout).ok()
    }

    /// Writes bytes (downlink frames) to the port. False when the link is stopping.
    #[must_use]
    pub fn send(&self, bytes: Vec<u8>) -> bool {
        self.commands.try_send(Command::Send(bytes)).is_ok()
    }

    /// Looks for the node's baud and mode ([`probe::probe`]); the answer comes as
    /// [`LinkEvent::Probe`]. Reading stops meanwhile (up to about 20 s).
    #[must_use]
    pub fn probe(&self) -> bool {
        self.commands.try_send(Command::Probe).is_ok()
    }

    /// Starts a new log file with the next bytes (the node's API mode changes).
    #[must_use]
    pub fn new_log(&self) -> bool {
        self.commands.try_send(Command::NewLog).is_ok()
    }

    /// Switches a transparent node at `baud` to API mode `mode` ([`probe::switch_to_api`]);
    /// the answer comes as [`LinkEvent::Probe`].
    #[must_use]
    pub fn switch_to_api(&self, baud: u32, mode: ApiMode) -> bool {
        self.commands
            .try_send(Command::SwitchToApi(baud, mode))
            .is_ok()
    }
}

impl Drop for LinkHandle {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

struct Reader {
    config: LinkConfig,
    tx: Sender<LinkEvent>,
    rx_cmd: Receiver<Command>,
    stop: Arc<AtomicBool>,
    wake: Box<dyn Fn() + Send>,
}

fn now_unix_s() -> f64 {
    SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

impl Reader {
    fn stopping(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }

    /// Sends an event, waiting (in short steps, so a stop is noticed) while the UI is behind.
    fn emit(&self, mut ev: LinkEvent) {
        loop {
            match self.tx.send_timeout(ev, Duration::from_millis(50)) {
                Ok(()) => break,
                Err(crossbeam_channel::SendTimeoutError::Timeout(back)) => {
                    if self.stopping() {
                        return;
                    }
                    ev = back;
                }
                Err(crossbeam_channel::SendTimeoutError::Disconnected(_)) => return,
            }
        }
        (self.wake)();
    }

    fn run(&mut self) -> Option<String> {
        let mut recorder = match &self.config.record_dir {
            Some(dir) => match Recorder::with_opener(
                dir,
                self.config.mode,
                &format!("{} {} 8N1", self.config.path, self.config.baud),
                self.config
                    .log_opener
                    .clone()
                    .unwrap_or_else(crate::record::writer::disk),
            ) {
                Ok(r) => Some(r),
                Err(e) => return Some(format!("cannot record into {}: {e}", dir.display())),
            },
            None => None,
        };
        let mut decoder = Decoder::new(self.config.mode);
        let mut backoff = Duration::from_millis(100);
        let mut opened_once = false;
        let mut tries = 0_u32;
        while !self.stopping() {
            let device = self.resolve();
            let opened = serialport::new(&device, self.config.baud)
                .data_bits(serialport::DataBits::Eight)
                .parity(serialport::Parity::None)
                .stop_bits(serialport::StopBits::One)
                .flow_control(serialport::FlowControl::None)
                .timeout(READ_TIMEOUT)
                .open();
            let mut port = match opened {
                Ok(p) => p,
                Err(e) => {
                    let why = open_error(&device, &e);
                    tries += 1;
                    match self.config.tries_until_opened {
                        Some(most) if !opened_once && tries >= most => {
                            return Some(format!(
                                "{why}; tried {tries} times. Check the name and the cable, \
                                 then Connect again"
                            ));
                        }
                        Some(most) if !opened_once => self.emit(LinkEvent::Disconnected(format!(
                            "{why}; trying again in {:.1} s ({tries} of {most})",
                            backoff.as_secs_f64()
                        ))),
                        _ => self.emit(LinkEvent::Disconnected(format!(
                            "{why}; trying again in {:.1} s",
                            backoff.as_secs_f64()
                        ))),
                    }
                    self.sleep(backoff);
                    backoff = (backoff * 2).min(MAX_BACKOFF);
                    continue;
                }
            };
            let _ = port.clear(serialport::ClearBuffer::Input);
            backoff = Duration::from_millis(100);
            opened_once = true;
            self.emit(LinkEvent::Connected(device.clone()));
            let why = self.pump(&mut *port, &device, &mut decoder, recorder.as_mut());
            drop(port);
            if let Some(why) = why {
                self.emit(LinkEvent::Disconnected(format!(
                    "{why}; reconnecting in {:.1} s",
                    backoff.as_secs_f64()
                )));
                self.sleep(backoff);
            }
        }
        None
    }

    fn sleep(&self, d: Duration) {
        let until = Instant::now() + d;
        while Instant::now() < until && !self.stopping() {
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// The device to open: the configured path, or where the USB serial number is now.
    fn resolve(&self) -> String {
        if Path::new(&self.config.path).exists() {
            return self.config.path.clone();
        }
        self.config
            .usb_serial
            .as_deref()
            .and_then(find_by_usb_serial)
            .unwrap_or_else(|| self.config.path.clone())
    }

    /// Carries out one command on the port.
    fn command(&self, cmd: Command, port: &mut dyn serialport::SerialPort) -> std::io::Result<()> {
        let sleep = |d| self.sleep(d);
        let stop = || self.stopping();
        match cmd {
            Command::Send(bytes) => port.write_all(&bytes).and_then(|()| port.flush()),
            Command::NewLog => Ok(()),
            // A result is always said, so that the panel never waits for ever.
            Command::Probe => {
                let configured = (self.config.baud, self.config.mode);
                let found = probe::probe(&mut probe::Port(port), configured, &sleep, &stop);
                let said = found
                    .as_ref()
                    .map_or_else(|e| probe::ProbeResult::Failed(e.to_string()), Clone::clone);
                self.emit(LinkEvent::Probe(said));
                found.map(|_| ())
            }
            Command::SwitchToApi(baud, mode) => {
                let done = probe::switch_to_api(&mut probe::Port(port), baud, mode, &sleep, &stop);
                let _ = port.set_baud_rate(self.config.baud);
                let said = done.as_ref().map_or_else(
                    |e| probe::ProbeResult::SwitchFailed(e.to_string()),
                    Clone::clone,
                );
                self.emit(LinkEvent::Probe(said));
                done.map(|_| ())
            }
        }
    }

    /// Reads until the port fails (returns why) or the link is stopped (returns `None`).
    fn pump(
        &self,
        port: &mut dyn serialport::SerialPort,
        device: &str,
        decoder: &mut Decoder,
        mut recorder: Option<&mut Recorder>,
    ) -> Option<String> {
        let mut buf = vec![0u8; 4096];
        let mut window_start = Instant::now();
        let mut window_bytes = 0usize;
        let mut last_frame_s = None;
        let mut frames_before = decoder.frame_stats().accepted_total();
        let mut problem_before = recorder
            .as_deref()
            .and_then(|r| r.problem().map(str::to_owned));
        while !self.stopping() {
            while let Ok(cmd) = self.rx_cmd.try_recv() {
                if matches!(cmd, Command::NewLog) {
                    if let Some(r) = recorder.as_deref_mut() {
                        r.new_file();
                    }
                    continue;
                }
                if let Err(e) = self.command(cmd, port) {
                    return Some(format!("cannot write {device}: {e}"));
                }
            }
            let n = match port.read(&mut buf) {
                Ok(0) => return Some(format!("{device} closed")),
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => 0,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => 0,
                Err(e) => return Some(format!("{device}: {e}")),
            };
            let now = self.config.clock.as_ref().map_or_else(now_unix_s, |c| c());
            if n > 0 {
                let bytes = &buf[..n];
                window_bytes += n;
                // The disk never decides what the model sees: a write the disk refuses waits
                // in the recorder, which says so (below), and the bytes go on regardless.
                if let Some(r) = recorder.as_deref_mut() {
                    let _ = r.write(now, bytes);
                }
                self.emit(LinkEvent::Bytes(now, bytes.to_vec()));
                let mut batch = Vec::new();
                decoder.decode(bytes, |ev| batch.push((now, ev)));
                let frames = decoder.frame_stats().accepted_total();
                if frames != frames_before {
                    frames_before = frames;
                    last_frame_s = Some(now);
                }
                if !batch.is_empty() {
                    self.emit(LinkEvent::Events(batch));
                }
            } else if let Some(r) = recorder.as_deref_mut() {
                let _ = r.tick(now);
            }
            let problem = recorder
                .as_deref()
                .and_then(|r| r.problem().map(str::to_owned));
            let changed = problem.is_some() != problem_before.is_some();
            problem_before = problem;
            let elapsed = window_start.elapsed();
            if elapsed >= Duration::from_secs(1) || changed {
                self.emit(LinkEvent::Stats(Box::new(LinkStats {
                    bytes_per_s: window_bytes as f64 / elapsed.as_secs_f64(),
                    frames: decoder.frame_stats().clone(),
                    last_frame_s,
                    device: Some(device.to_owned()),
                    recording: recorder
                        .as_deref()
                        .and_then(|r| r.current().map(Path::to_path_buf)),
                    recording_problem: problem_before.clone(),
                })));
                window_start = Instant::now();
                window_bytes = 0;
            }
        }
        None
    }
}

/// The `/dev` path of the tty whose USB device has this serial number (Linux sysfs).
#[must_use]
pub fn find_by_usb_serial(serial: &str) -> Option<String> {
    let entries = std::fs::read_dir("/sys/class/tty").ok()?;
    for e in entries.flatten() {
        let Ok(mut dev) = std::fs::canonicalize(e.path().join("device")) else {
            continue;
        };
        // Walk up to the USB device, which has a `serial` file.
        for _ in 0..4 {
            if let Ok(s) = std::fs::read_to_string(dev.join("serial"))
                && s.trim() == serial
            {
                return Some(format!("/dev/{}", e.file_name().to_string_lossy()));
            }
            if !dev.pop() {
                break;
            }
        }
    }
    None
}

/// The serial ports present (pseudo-terminals are never listed: type their path).
#[must_use]
pub fn available_ports() -> Vec<String> {
    serialport::available_ports()
        .map(|v| v.into_iter().map(|p| p.port_name).collect())
        .unwrap_or_default()
}
