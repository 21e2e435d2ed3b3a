//! The simulated station node on a real pseudo-terminal: what the station writes to the
//! slave reaches the node, what the node says reaches the station. A pseudo-terminal carries
//! any baud, so the node reads the speed the station set on the slave (termios is the
//! terminal's, shared by every open of it) and, when it is not the node's own `BD`, both
//! directions arrive garbled, as they do on a real UART at the wrong speed.

use std::io::{Read as _, Write as _};

use serialport::SerialPort as _;

use super::network::Simulation;
use crate::model::node::baud_of;

/// A simulated node behind a pseudo-terminal pair (the station opens [`Self::path`]).
pub struct PtyNode {
    master: serialport::TTYPort,
    /// Held so that the terminal's settings can be read, and the slave stays open.
    slave: serialport::TTYPort,
    /// The network behind the node.
    pub sim: Simulation,
    buf: Vec<u8>,
    /// What the node said and the station has not read yet, in the node's own buffer.
    pending: std::collections::VecDeque<u8>,
    /// Bytes lost because nobody read them and the node's buffer was full.
    pub dropped: u64,
}

/// What the node holds for a station that does not read, bytes: a few kilobytes, as a
/// radio module's UART buffer does. Past it, what the radio hears is lost (counted in
/// [`PtyNode::dropped`]), and the node goes on: a real node never stops for its reader.
pub const NODE_BUFFER: usize = 4096;

/// A byte as a UART at another speed reads it: a fixed scramble, so that no frame survives.
#[must_use]
pub fn garble(b: u8) -> u8 {
    (b ^ 0xA5).rotate_left(3)
}

impl PtyNode {
    /// Opens a pair for `sim`.
    ///
    /// # Errors
    /// When the system has no pseudo-terminal to give.
    pub fn open(sim: Simulation) -> serialport::Result<Self> {
        let (mut master, slave) = serialport::TTYPort::pair()?;
        master.set_timeout(std::time::Duration::from_millis(1))?;
        Ok(Self {
            master,
            slave,
            sim,
            buf: vec![0; 4096],
            pending: std::collections::VecDeque::new(),
            dropped: 0,
        })
    }

    /// The device the station opens.
    #[must_use]
    pub fn path(&self) -> String {
        self.slave.name().unwrap_or_default()
    }

    /// Whether the speed the station set is the node's `BD`.
    #[must_use]
    pub fn speeds_match(&self) -> bool {
        let node = baud_of(u64::from(self.sim.node().spec.bd));
        self.slave.baud_rate().ok() == node
    }

    /// Takes what the station wrote, runs the network to `until_s` and writes what the node
    /// says, as much as the terminal takes now (the rest waits in the node's buffer, or is
    /// lost when that is full); returns the bytes the network said.
    ///
    /// # Errors
    /// When the pseudo-terminal fails (not when it is merely full).
    pub fn step(&mut self, until_s: f64) -> std::io::Result<usize> {
        let same = self.speeds_match();
        loop {
            match self.master.read(&mut self.buf) {
                Ok(n) if n > 0 => {
                    let mut got = self.buf[..n].to_vec();
                    if !same {
                        for b in &mut got {
                            *b = garble(*b);
                        }
                    }
                    self.sim.write_downlink(&got);
                }
                _ => break,
            }
        }
        self.sim.run_until(until_s);
        let mut out = self.sim.take_wire();
        if !same {
            for b in &mut out {
                *b = garble(*b);
            }
        }
        let said = out.len();
        let room = NODE_BUFFER.saturating_sub(self.pending.len());
        if out.len() > room {
            self.dropped += (out.len() - room) as u64;
            out.truncate(room);
        }
        self.pending.extend(out);
        self.flush()?;
        Ok(said)
    }

    /// Bytes waiting in the node's buffer.
    #[must_use]
    pub fn waiting(&self) -> usize {
        self.pending.len()
    }

    /// Writes what the terminal takes now.
    fn flush(&mut self) -> std::io::Result<()> {
        use std::io::ErrorKind as K;
        while !self.pending.is_empty() {
            let (head, _) = self.pending.as_slices();
            match self.master.write(head) {
                Ok(0) => break,
                Ok(n) => {
                    self.pending.drain(..n);
                }
                Err(e) if matches!(e.kind(), K::TimedOut | K::WouldBlock | K::Interrupted) => {
                    break;
                }
                Err(e) => return Err(e),
            }
        }
        Ok(())
    }
}
