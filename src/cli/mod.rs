//! The command line: argument parsing and one module per subcommand. Errors are one line on
//! standard error and exit code 2.

mod days;
mod decode;
pub mod falls;
pub mod handover;
pub mod measure;
pub mod replay;
pub mod report;
mod serve;
pub mod simulate;

use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// Exit code for bad arguments, unreadable files and bad input files.
pub const EXIT_USAGE: i32 = 2;

/// pns-station: watch wearers of the personal navigation system live, replay their day, decode
/// serial captures.
#[derive(Debug, Parser)]
#[command(name = "pns-station", version, about)]
pub struct Cli {
    /// What to do (no command: open the GUI).
    #[command(subcommand)]
    pub command: Option<Command>,
    /// GUI: open this log instead of the built-in demo
    #[arg(long, global = false)]
    pub log: Option<PathBuf>,
    /// GUI: with --log, the site and wearers of the log (a scenario or site file; default:
    /// the LOG.site.ron beside it, or the scenario a simulated log names)
    #[arg(long, requires = "log")]
    pub site: Option<PathBuf>,
    /// GUI: with --log, start at this time of day (HH:MM or HH:MM:SS, the site's local time;
    /// the first such time at or after the log's start)
    #[arg(long)]
    pub at: Option<String>,
    /// GUI: select this wearer (node id)
    #[arg(long)]
    pub select: Option<u16>,
    /// GUI: connect to this serial port at start (a station PC that starts on its own)
    #[arg(long)]
    pub port: Option<String>,
    /// GUI: with --port, at this baud
    #[arg(long, default_value_t = 115_200)]
    pub baud: u32,
    /// GUI: with --port, the station node's API mode, 1 or 2
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(1..=2))]
    pub api_mode: u8,
    /// GUI: open the site editor at start (the serial station's site, `site.ron` in the
    /// config folder)
    #[arg(long)]
    pub edit_site: bool,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
#[allow(clippy::doc_markdown)] // these lines are the --help text, shown as written
pub enum Command {
    /// Decode a raw serial capture into JSON lines (protocol.md §5); counts go to standard error
    Decode {
        /// XBee API mode of the capture: 1 (unescaped) or 2 (escaped)
        #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(1..=2))]
        api_mode: u8,
        /// The capture; standard input when absent or `-`
        file: Option<PathBuf>,
    },
    /// Count steps in an accelerometer recording (CSV t_s,ax,ay,az, plain or .gz, or an Oxford or gaitmap file)
    Steps {
        /// The recording
        file: PathBuf,
        /// paper: eq. (2) as published; default: rate- and placement-independent
        #[arg(long, value_enum, default_value_t = measure::Method::Default)]
        method: measure::Method,
        /// Rate the input is resampled to before the paper method, Hz
        #[arg(long = "rate", default_value_t = 50.0)]
        rate_hz: f64,
        /// Paper method: moving-average window W, samples
        #[arg(long, default_value_t = 10)]
        window: usize,
        /// Paper method: threshold Th, g²
        #[arg(long = "threshold", default_value_t = 1.3)]
        threshold_g2: f64,
        /// Acceleration units of a t_s,ax,ay,az file (recognised when absent)
        #[arg(long, value_enum)]
        units: Option<crate::recording::Units>,
    },
    /// Falls in a recording (the unit's fall detector), as JSON
    Falls {
        /// The recording
        file: PathBuf,
        /// Its layout (recognised when auto)
        #[arg(long, value_enum, default_value_t = falls::FallsFormat::Auto)]
        format: falls::FallsFormat,
    },
    /// Activity counts per minute and level of a recording
    Counts {
        /// The recording
        file: PathBuf,
        /// Rate the input is resampled to, Hz (the unit's counts)
        #[arg(long = "rate", default_value_t = 50.0)]
        rate_hz: f64,
        /// The unit's own counts per minute (the paper's eq. 1), or ActiGraph-compatible
        /// counts per epoch (the open agcounts method), comparable with published cut points
        #[arg(long, value_enum, default_value_t = measure::CountsMethod::Unit)]
        method: measure::CountsMethod,
        /// With --method actigraph: the epoch, s
        #[arg(long, default_value_t = 60)]
        epoch: u32,
        /// Acceleration units (recognised when absent)
        #[arg(long, value_enum)]
        units: Option<crate::recording::Units>,
    },
    /// Fit the five-coefficient compass deviation curve to a calibration swing
    CompassFit {
        /// CSV measured_deg,true_deg or measured1_deg,measured2_deg,true_deg
        file: PathBuf,
    },
    /// Dead-reckon a track from a recording with compass headings
    Track {
        /// CSV t_s,ax,ay,az,heading1_deg[,heading2_deg]
        file: PathBuf,
        /// Stride, m (default 0.714, the paper's)
        #[arg(long = "stride")]
        stride_m: Option<f64>,
        /// Compass mode
        #[arg(long, value_enum, default_value_t = CompassArg::Single)]
        compass: CompassArg,
        /// Compensation A of eq. (5), degrees (default 10.2 single, 5 dual)
        #[arg(long = "comp-a", allow_negative_numbers = true)]
        comp_a_deg: Option<f64>,
        /// A calibration: the JSON compass-fit printed, or its CSV input
        #[arg(long)]
        calibration: Option<PathBuf>,
        /// Acceleration units (recognised when absent)
        #[arg(long, value_enum)]
        units: Option<crate::recording::Units>,
    },
    /// Keep watch on a serial port without the GUI, as a service: logs, alerts (journaled,
    /// and published with --mqtt), the wearers' settings and the site, as the GUI does
    /// (`record` is its old name)
    #[command(alias = "record")]
    Serve(serve::ServeArgs),
    /// Watch every station under an MQTT broker: the GUI's broker view, or with --summary
    /// the retained state as JSON
    Watch {
        /// The broker (docs/mqtt.md): `mqtts://USER@host[:port]?password_file=FILE&key_file=FILE`
        url: String,
        /// Use a broker with no login, or plain text over a network (anyone who reaches it
        /// can read the alerts and forge them)
        #[arg(long)]
        insecure_broker: bool,
        /// Print the state of every site (or of --site) as JSON and exit
        #[arg(long)]
        summary: bool,
        /// With --summary: only this site (its topic name, as in pns/<site>/…)
        #[arg(long, requires = "summary")]
        site: Option<String>,
        /// With --summary: how long to collect, s
        #[arg(long, default_value_t = 3.0, requires = "summary")]
        seconds: f64,
    },
    /// Print a new line for a broker key file, `SITE SECRET` (32 random bytes as hex), for
    /// signing and checking every broker message of the site (docs/mqtt.md)
    BrokerKey {
        /// The site's topic name (as in pns/<site>/…), or * for any site
        site: String,
    },
    /// Fit a site's radio (P0, exponent, spread, each beacon's offset) from recorded walks
    /// with truth, or from a survey's readings (CSV), for the drift correction
    RadioFit {
        /// The recorded walks (.mbd or .mbd.gz)
        #[arg(required_unless_present = "survey_csv")]
        tracks: Vec<PathBuf>,
        /// The receivers file (.dev) of the recorded walks
        #[arg(long, required_unless_present = "survey_csv")]
        devices: Option<PathBuf>,
        /// A survey's readings: CSV east_m,north_m,beacon,rssi_dbm (site coordinates; beacon
        /// the node id or the 64-bit address in hex); needs --site
        #[arg(long, requires = "site", conflicts_with = "tracks")]
        survey_csv: Option<PathBuf>,
        /// With --survey-csv: the site (a scenario or site file) whose beacons were read
        #[arg(long)]
        site: Option<PathBuf>,
        /// With --survey-csv: the unit's height above the floor while surveying, m
        #[arg(long, default_value_t = 1.0)]
        unit_height: f64,
        /// Write the survey here (RON)
        #[arg(long)]
        out: PathBuf,
    },
    /// Replay a session log; with --summary print the state it ends in as JSON
    Replay {
        /// The log (.pnslog, or .pnslog.gz), or a folder of logs (a month of daily files)
        log: PathBuf,
        /// Print the final state as one JSON object
        #[arg(long)]
        summary: bool,
        /// The site and wearers (a scenario or site file; default: LOG.site.ron beside it, or
        /// the scenario a simulated log names)
        #[arg(long)]
        site: Option<PathBuf>,
        /// With --summary: the wearers' settings (default: wearers.ron in the config
        /// folder, as the window's)
        #[arg(long, requires = "summary")]
        settings: Option<PathBuf>,
    },
    /// The day report of session logs: per-wearer figures, counts/min per minute (CSV) and a
    /// PNG chart
    Report {
        /// The logs (.pnslog or .pnslog.gz): one, a day split over several, or folders of
        /// them (a month of daily files)
        #[arg(required = true)]
        logs: Vec<PathBuf>,
        /// The day, YYYY-MM-DD (the site's local day; default: the day the first log starts)
        #[arg(long)]
        day: Option<String>,
        /// Folder for the report's files
        #[arg(long, default_value = ".")]
        out: PathBuf,
        /// The site and wearers (a scenario file); a simulated log finds its own
        #[arg(long)]
        site: Option<PathBuf>,
        /// The wearers' settings (default: wearers.ron in the config folder, as the window's)
        #[arg(long)]
        settings: Option<PathBuf>,
    },
    /// The shift handover of session logs: per resident and for the site, as a printable
    /// HTML page (handover-DATE.html)
    Handover(handover::Args),
    /// Keep a summary of each resident's day (steps, rooms, nights, alerts) in a folder of
    /// days, one file a day: the days of the logs not there yet are built, the others kept
    Days {
        /// The logs (.pnslog or .pnslog.gz), or folders of them
        #[arg(required = true)]
        logs: Vec<PathBuf>,
        /// The folder of days (YYYY-MM-DD.json)
        #[arg(long)]
        out: PathBuf,
        /// The site and wearers (a scenario file); a simulated log finds its own
        #[arg(long)]
        site: Option<PathBuf>,
        /// The wearers' settings (default: wearers.ron in the config folder, as the window's)
        #[arg(long)]
        settings: Option<PathBuf>,
    },
    /// Simulate wearers, beacons and the station node: to a log, or live on a pseudo-terminal;
    /// or turn a recorded walk with real RSSI (--recorded-track) into a log
    #[command(group = clap::ArgGroup::new("sink").required(true).args(["out", "out_dir", "pty"]))]
    #[command(group = clap::ArgGroup::new("source").required(true).args(["scenario", "recorded_track"]))]
    Simulate {
        /// The scenario: a RON file, or the name of a shipped one (care-home-day, square-walk, alerts-day, …)
        #[arg(long)]
        scenario: Option<PathBuf>,
        /// A recorded walk (.mbd or .mbd.gz, the format of ble_tracks/): its receivers become
        /// the beacons, its emitter a wearer, each reading a relay at the recorded RSSI
        #[arg(long, requires = "devices", conflicts_with = "pty")]
        recorded_track: Option<PathBuf>,
        /// With --recorded-track: the receivers file (.dev)
        #[arg(long)]
        devices: Option<PathBuf>,
        /// With --recorded-track: the unit's stride error, a signed fraction (-0.08: its
        /// strides are 8 % short; default drawn from the seed within ±0.10)
        #[arg(long, allow_hyphen_values = true)]
        stride_error: Option<f64>,
        /// With --recorded-track: the compass's fixed bias, degrees (default drawn from the
        /// seed within ±8)
        #[arg(long, allow_hyphen_values = true)]
        heading_bias_deg: Option<f64>,
        /// With --recorded-track: the site's radio survey (from radio-fit); default the
        /// shipped survey of the room whose receivers match the devices file, if any
        #[arg(long)]
        radio_calibration: Option<PathBuf>,
        /// Write the log here as fast as possible (the truth goes to LOG.truth.json)
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write one log a day into this folder (new or empty), as the station's recorder
        /// does: a new file at each UTC midnight, named pns-YYYYMMDD-HHMMSS.mmm.pnslog, each
        /// with that day's truth (LOG.truth.json) and the site and wearers (LOG.site.ron); for
        /// a scenario of many days (`days` in its file)
        #[arg(long, conflicts_with = "recorded_track")]
        out_dir: Option<PathBuf>,
        /// Open a pseudo-terminal, print its path, and stream in real time
        #[arg(long)]
        pty: bool,
        /// With --pty: simulated seconds per real second
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Override the scenario's seed
        #[arg(long)]
        seed: Option<u64>,
    },
}

/// Compass mode on the command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum CompassArg {
    /// One compass.
    Single,
    /// Two compasses, 180° apart.
    Dual,
}

/// Parses `HH:MM[:SS]` into seconds of the day.
fn parse_at(at: Option<&str>) -> anyhow::Result<Option<f64>> {
    let Some(at) = at else { return Ok(None) };
    crate::days::parse_time_of_day(at)
        .map(Some)
        .map_err(|_| anyhow::anyhow!("--at {at:?}: expected HH:MM or HH:MM:SS"))
}

/// `simulate`: a scenario to a log or a pseudo-terminal, or a recorded walk to a log.
fn simulate_command(c: Command) -> anyhow::Result<()> {
    let Command::Simulate {
        scenario,
        recorded_track,
        devices,
        stride_error,
        heading_bias_deg,
        radio_calibration,
        out,
        out_dir,
        pty,
        speed,
        seed,
    } = c
    else {
        return Ok(());
    };
    if let (Some(scenario), Some(dir)) = (&scenario, &out_dir) {
        return simulate::load_scenario(scenario, seed).and_then(|s| simulate::to_dir(s, dir));
    }
    match (scenario, recorded_track, devices, out) {
        (None, Some(track), Some(devices), Some(out)) => simulate::recorded_to_log(
            &track,
            &devices,
            &out,
            &simulate::RecordedArgs {
                seed: seed.unwrap_or(0),
                stride_error,
                heading_bias_deg,
                radio_calibration,
            },
        ),
        (Some(scenario), None, _, out) => {
            simulate::load_scenario(&scenario, seed).and_then(|s| match (out, pty) {
                (Some(out), false) => simulate::to_log(s, &out),
                (None, true) => simulate::to_pty(s, speed),
                _ => anyhow::bail!("give --out LOG, --out-dir DIR or --pty"),
            })
        }
        _ => Err(anyhow::anyhow!(
            "give --scenario FILE, or --recorded-track TRACK --devices DEV --out LOG"
        )),
    }
}

/// Standard output was closed under a command (its reader left: `| head`): the command ends
/// quietly, with success.
#[derive(Debug, thiserror::Error)]
#[error("standard output is closed")]
pub struct ClosedOutput;

/// Writes one line to standard output. A closed output ends the command quietly
/// ([`ClosedOutput`]); any other failure (a full disk) is an error that names it.
pub fn print_line(line: impl std::fmt::Display) -> anyhow::Result<()> {
    use std::io::Write as _;
    let mut out = std::io::stdout().lock();
    match writeln!(out, "{line}").and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(ClosedOutput.into()),
        Err(e) => Err(anyhow::anyhow!("cannot write standard output: {e}")),
        Ok(()) => Ok(()),
    }
}

/// clap's message in one line: its first, with the argument it names when that is on the
/// lines below ("the following required arguments were not provided: --out <OUT>").
fn one_line(text: &str) -> String {
    let mut lines = text
        .lines()
        .map(str::trim)
        .take_while(|l| !l.starts_with("Usage:"));
    let first = lines.next().unwrap_or("bad arguments");
    let first = first.strip_prefix("error: ").unwrap_or(first);
    let rest: Vec<&str> = lines
        .filter(|l| !l.is_empty() && !l.starts_with("tip:"))
        .collect();
    if rest.is_empty() {
        first.to_owned()
    } else {
        format!("{first} {}", rest.join(", "))
    }
}

/// Runs the program; returns the process exit code.
#[must_use]
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if e.use_stderr() => {
            let line = one_line(&e.to_string());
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
        Some(c) => run(c),
        None => parse_at(cli.at.as_deref()).and_then(|at| {
            crate::ui::run(crate::ui::Start {
                log: cli.log,
                site: cli.site,
                at_s: at,
                select: cli.select,
                port: cli.port.map(|p| (p, cli.baud, cli.api_mode)),
                edit_site: cli.edit_site,
                broker: None,
                insecure_broker: false,
            })
        }),
    };
    match result {
        Ok(()) => 0,
        Err(e) if e.chain().any(<dyn std::error::Error>::is::<ClosedOutput>) => 0,
        Err(e) => {
            eprintln!("pns-station: {e:#}");
            EXIT_USAGE
        }
    }
}

/// `serve` (publishing to a broker with `--mqtt`) and `watch`.
fn broker_command(c: Command) -> anyhow::Result<()> {
    match c {
        Command::Serve(a) => serve::run(&a),
        Command::Watch {
            url,
            insecure_broker,
            summary,
            site,
            seconds,
        } => {
            if summary {
                serve::watch_summary(&url, insecure_broker, site.as_deref(), seconds)
            } else {
                crate::ui::run(crate::ui::Start {
                    broker: Some(url),
                    insecure_broker,
                    ..crate::ui::Start::default()
                })
            }
        }
        _ => Ok(()),
    }
}

/// `broker-key SITE`: a new line for a key file (`docs/mqtt.md`).
fn broker_key(site: &str) -> anyhow::Result<()> {
    if site != "*" && crate::mqtt::topic_safe(site) != site {
        anyhow::bail!(
            "{site} is not a site's topic name (it would be {})",
            crate::mqtt::topic_safe(site)
        );
    }
    let secret = crate::mqtt::sign::new_secret().map_err(anyhow::Error::msg)?;
    println!("{site} {secret}");
    Ok(())
}

/// `radio-fit`: to recorded walks, or to a survey's readings.
fn radio_fit_command(c: Command) -> anyhow::Result<()> {
    let Command::RadioFit {
        tracks,
        devices,
        survey_csv,
        site,
        unit_height,
        out,
    } = c
    else {
        return Ok(());
    };
    match (survey_csv, site, devices) {
        (Some(csv), Some(site), _) => simulate::survey_fit(&csv, &site, unit_height, &out),
        (_, _, Some(devices)) => simulate::radio_fit(&tracks, &devices, &out),
        _ => Err(anyhow::anyhow!(
            "radio-fit needs recorded walks and --devices, or --survey-csv and --site"
        )),
    }
}

/// Runs one command.
fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Decode { api_mode, file } => decode::run(api_mode, file.as_deref()),
        Command::Steps {
            file,
            method,
            rate_hz,
            window,
            threshold_g2,
            units,
        } => measure::steps(&file, method, rate_hz, window, threshold_g2, units),
        Command::Counts {
            file,
            rate_hz,
            method,
            epoch,
            units,
        } => match method {
            measure::CountsMethod::Actigraph => measure::actigraph_counts(&file, epoch, units),
            measure::CountsMethod::Unit => measure::counts(&file, rate_hz, units),
        },
        Command::CompassFit { file } => measure::compass_fit(&file),
        Command::Falls { file, format } => falls::run(&file, format),
        c @ (Command::Serve(_) | Command::Watch { .. }) => broker_command(c),
        Command::BrokerKey { site } => broker_key(&site),
        Command::Replay {
            log,
            summary: true,
            site,
            settings,
        } => replay::summary(&log, site.as_deref(), settings.as_deref()),
        Command::Replay { log, site, .. } => crate::ui::run(crate::ui::Start {
            log: Some(log),
            site,
            ..crate::ui::Start::default()
        }),
        Command::Handover(a) => handover::run(&a),
        Command::Days {
            logs,
            out,
            site,
            settings,
        } => days::run(&logs, &out, site.as_deref(), settings.as_deref()),
        Command::Report {
            logs,
            day,
            out,
            site,
            settings,
        } => report::run(
            &logs,
            day.as_deref(),
            &out,
            site.as_deref(),
            settings.as_deref(),
        ),
        c @ Command::Simulate { .. } => simulate_command(c),
        c @ Command::RadioFit { .. } => radio_fit_command(c),
        Command::Track {
            file,
            stride_m,
            compass,
            comp_a_deg,
            calibration,
            units,
        } => measure::track(
            &file,
            stride_m,
            match compass {
                CompassArg::Single => crate::algo::heading::CompassMode::Single,
                CompassArg::Dual => crate::algo::heading::CompassMode::Dual,
            },
            comp_a_deg,
            calibration.as_deref(),
            units,
        ),
    }
}
