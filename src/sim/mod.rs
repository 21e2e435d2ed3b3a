//! The simulated network: wearers' bodies and units, beacons, the station node, producing the
//! bytes a real station node would write, with the ground truth beside them.
//!
//! * [`scenario`]: the RON description of a site, its wearers and their day;
//! * [`body`]: what a wearer's accelerometer feels;
//! * [`unit`]: the wearer unit's firmware;
//! * [`network`]: radio, beacons and station node, in time order;
//! * [`node`]: the station node's own settings and its answers to AT commands;
//! * [`pty`]: the simulated node on a real pseudo-terminal, at its own baud;
//! * [`truth`]: what really happened;
//! * [`recorded`]: a recorded walk with real RSSI as the source instead of a scenario.

pub mod body;
pub mod fall_watch;
pub mod moves;
pub mod network;
pub mod node;
pub mod pty;
pub mod recorded;
pub mod scenario;
pub mod truth;
pub mod unit;
