//! The one integration-test binary: every area of the program, driven from outside.

mod alerts;
mod algo;
mod cli_decode;
mod cli_measure;
mod corpus;
mod fusion;
mod gui;
mod json_lines;
mod link;
mod protocol;
mod recorded;
mod replay;
mod report;
mod sim;
mod simulate;
mod util;
