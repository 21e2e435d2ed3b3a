//! The command line: argument parsing and one module per subcommand. Errors are one line on
//! standard error and exit code 2.

mod decode;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Exit code for bad arguments, unreadable files and bad input files.
pub const EXIT_USAGE: i32 = 2;

/// pns-station: watch wearers of the personal navigation system live, replay their day, decode
/// serial captures.
#[derive(Debug, Parser)]
#[command(name = "pns-station", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Decode a raw serial capture into JSON lines (protocol.md §5); counts go to standard error
    Decode {
        /// XBee API mode of the capture: 1 (unescaped) or 2 (escaped)
        #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(1..=2))]
        api_mode: u8,
        /// The capture; standard input when absent or `-`
        file: Option<PathBuf>,
    },
}

/// Runs the program; returns the process exit code.
#[must_use]
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            let text = e.to_string();
            let line = text.lines().next().unwrap_or("bad arguments");
            let line = line.strip_prefix("error: ").unwrap_or(line);
            eprintln!("pns-station: {line} (see pns-station --help)");
            return EXIT_USAGE;
        }
        Err(e) => {
            // --help and --version.
            let _ = e.print();
            return 0;
        }
    };
    let result = match cli.command {
        Some(Command::Decode { api_mode, file }) => decode::run(api_mode, file.as_deref()),
        None => {
            use clap::CommandFactory;
            let _ = Cli::command().print_help();
            Ok(())
        }
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("pns-station: {e:#}");
            EXIT_USAGE
        }
    }
}
