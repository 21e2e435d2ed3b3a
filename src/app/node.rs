//! The session and its station node: AT queries and confirmed fixes, written to the feed's
//! node (the serial port's, or the built-in simulation's).

use super::{Feed, Session};
pub use crate::link::probe::ProbeResult;
use crate::model::node;
use crate::protocol::xbee::ApiMode;

impl Feed {
    /// Whether the feed has a station node to ask (a serial port's, or the simulation's).
    #[must_use]
    pub fn has_node(&self) -> bool {
        matches!(self, Feed::Serial(_) | Feed::Demo(_))
    }

    /// The API mode the feed's station node reads and writes.
    #[must_use]
    pub fn mode(&self) -> ApiMode {
        match self {
            Feed::Serial(s) => s.mode,
            Feed::Demo(d) => d.decoder().mode(),
            Feed::Log(l) => l.replay.header.mode,
            Feed::None(_) => ApiMode::Escaped,
        }
    }

    /// Writes frames to the feed's station node.
    ///
    /// # Errors
    /// When there is no node to write to (a replay), or the link is down.
    pub fn write_frames(&mut self, frames: Vec<u8>) -> Result<(), String> {
        match self {
            Feed::Demo(d) => {
                d.write(&frames);
                Ok(())
            }
            Feed::Serial(s) => {
                if s.write(frames) {
                    Ok(())
                } else {
                    Err("the link is not running".into())
                }
            }
            Feed::Log(_) | Feed::None(_) => Err("a replay has no station node to ask".into()),
        }
    }
}

impl Session {
    /// What the node's answers show is wrong, knowing the mode a live feed reads it in.
    #[must_use]
    pub fn node_findings(&self) -> Vec<node::Finding> {
        let reader = self.feed.has_node().then(|| self.feed.mode());
        self.feed
            .station()
            .map(|st| st.node.findings_reading(reader))
            .unwrap_or_default()
    }

    /// Asks the station node for its settings (the answers fill the *Station node* panel).
    pub fn query_node(&mut self) -> String {
        let frames = node::query_frames(self.feed.mode());
        match self.feed.write_frames(frames) {
            Ok(()) => "Asked the station node".into(),
            Err(e) => format!("Not asked: {e}"),
        }
    }

    /// Looks for the baud and API mode the node answers at (a serial port only).
    pub fn probe_node(&mut self) -> String {
        match &mut self.feed {
            Feed::Serial(s) => {
                if s.probe() {
                    // (The panel shows the search while it runs, then what it found.)
                    String::new()
                } else {
                    "Not started: the link is not running".into()
                }
            }
            _ => "Only a serial port's node can be looked for".into(),
        }
    }

    /// Switches a transparent node at `baud` to API mode (the user confirmed).
    pub fn switch_node_to_api(&mut self, baud: u32) -> String {
        match &mut self.feed {
            Feed::Serial(s) => {
                if s.switch_to_api(baud) {
                    String::new()
                } else {
                    "Not sent: the link is not running".into()
                }
            }
            _ => "Not sent: the link is not running".into(),
        }
    }

    /// Sends a fix the user confirmed: its settings, `WR`, and the queries again.
    pub fn fix_node(&mut self, commands: &[([u8; 2], Vec<u8>)]) -> String {
        let frames = node::fix_frames(commands, self.feed.mode());
        let sent = self.feed.write_frames(frames);
        if sent.is_ok()
            && commands.iter().any(|(c, _)| c == b"AP")
            && let Feed::Serial(s) = &self.feed
        {
            // A log holds one API mode as the node wrote it.
            // (A link that is not running writes no log either.)
            let _ = s.new_log();
        }
        match sent {
            Ok(()) => "Sent to the station node and saved there (WR); asking it again".into(),
            Err(e) => format!("Not sent: {e}"),
        }
    }
}

/// The serial ports this machine offers (the window lists them to choose from).
#[must_use]
pub fn serial_ports() -> Vec<String> {
    crate::link::available_ports()
}
