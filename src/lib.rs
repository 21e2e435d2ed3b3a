//! pns-station: the monitoring station of a personal navigation and activity-monitoring system.
//!
//! Bytes from the station node's serial port become [`protocol::Event`]s; later layers (the
//! model, recording and replay, the simulator, the GUI) build on them. See `docs/` for the
//! architecture and the wire protocol.

pub mod algo;
pub mod app;
pub mod assets;
pub mod cli;
pub mod config;
pub mod days;
pub mod files;
pub mod fonts;
pub mod handover;
pub mod history;
pub mod limits;
pub mod link;
pub mod model;
pub mod mqtt;
pub mod protocol;
pub mod record;
pub mod recording;
pub mod replay;
pub mod report;
pub mod rng;
pub mod ron_text;
pub mod sample;
pub mod sim;
pub mod site;
pub mod station;
pub mod ui;
