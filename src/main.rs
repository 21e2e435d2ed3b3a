//! The `pns-station` binary: parses the command line and runs a subcommand.

fn main() {
    std::process::exit(pns_station::cli::main());
}
