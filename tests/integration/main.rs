//! The one integration-test binary: every area of the program, driven from outside.

mod cli_decode;
mod corpus;
mod protocol;
mod util;
