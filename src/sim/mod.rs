//! The simulated network: wearers' bodies and units, beacons, the station node.
//!
//! [`body`] synthesises what a wearer's accelerometer feels at each placement and activity.

pub mod body;
