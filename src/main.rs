//! The pns-station binary.

fn main() {}
