//! The one integration-test binary: every area of the program, driven from outside.
#![allow(clippy::too_many_lines)] // test tables and scripted walks read best whole

mod alerts;
mod alerts_bounds;
mod algo;
mod cli_decode;
mod cli_measure;
mod corpus;
mod fusion;
mod gui;
mod gui_caregiver;
mod gui_caregiver_more;
mod gui_replay;
mod hostile;
mod installs;
mod json_lines;
mod layers;
mod link;
mod mqtt;
mod mqtt_sites;
mod mqtt_window;
mod presence;
mod protocol;
mod recorded;
mod replay;
mod report;
mod session;
mod sim;
mod simulate;
mod site_bounds;
mod site_editor;
mod station_core;
mod station_node;
mod survey;
mod trust;
mod util;
mod zones;
