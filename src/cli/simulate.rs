//! `pns-station simulate`: a scenario's bytes to a log (as fast as it goes) or to a
//! pseudo-terminal (in real time × speed), with the ground truth beside the log.

use std::io::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

use anyhow::{Context as _, bail};

use crate::record::{LogHeader, VERSION, write_atomically, write_record};
use crate::sim::network::Simulation;
use crate::sim::scenario::Scenario;

mod dir;
pub use dir::to_dir;

/// Loads a scenario and applies a seed override. A name that is no file ("care-home-day",
/// "square-walk.ron") is a shipped scenario's, found wherever the program's assets are (an
/// installed program has no `assets/` in the working folder).
pub fn load_scenario(path: &Path, seed: Option<u64>) -> anyhow::Result<Scenario> {
    let shipped = |name: &str| {
        let file = if Path::new(name)
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("ron"))
        {
            name.to_owned()
        } else {
            format!("{name}.ron")
        };
        crate::assets::find(&format!("scenarios/{file}"))
    };
    let bare = path.components().count() == 1;
    let path = match path.to_str() {
        Some(name) if bare && !path.exists() => shipped(name).ok_or_else(|| {
            let names: Vec<String> = crate::assets::names_in("scenarios", ".ron")
                .iter()
                .map(|n| {
                    n.trim_start_matches("scenarios/")
                        .trim_end_matches(".ron")
                        .to_owned()
                })
                .collect();
            anyhow::anyhow!(
                "no scenario file {name:?} here, nor a shipped scenario of that name (shipped: {})",
                names.join(", ")
            )
        })?,
        _ => path.to_owned(),
    };
    let mut s = Scenario::load(&path)?;
    if let Some(seed) = seed {
        s.seed = seed;
    }
    Ok(s)
}

/// Runs a whole scenario and returns the log bytes and the truth.
#[must_use]
pub fn simulate_to_log(scenario: Scenario) -> (Vec<u8>, crate::sim::truth::Truth) {
    let header = LogHeader {
        version: VERSION,
        mode: crate::protocol::xbee::ApiMode::from_ap(scenario.api_mode).unwrap_or_default(),
        start_unix_us: scenario.start_unix_s * 1_000_000,
        source: format!("simulation {} seed {}", scenario.name, scenario.seed),
    };
    let mut log = header.to_bytes();
    let mut sim = Simulation::new(scenario);
    // One record per 100 ms of serial traffic, stamped when its last byte "arrived".
    let slice_s = 0.1;
    let mut t = 0.0;
    while !sim.is_done() {
        t += slice_s;
        sim.run_until(t);
        let bytes = sim.take_wire();
        if !bytes.is_empty() {
            write_record(&mut log, (sim.time_s() * 1e6).round() as u64, &bytes);
        }
    }
    (log, sim.into_truth())
}

/// Whether a path asks for gzip (ends in `.gz`).
fn is_gz(p: &Path) -> bool {
    p.extension().is_some_and(|e| e == "gz")
}

/// Gzip-compresses bytes (for `.gz` outputs).
fn gzip(bytes: &[u8]) -> Vec<u8> {
    use flate2::write::GzEncoder;
    let mut e = GzEncoder::new(
        Vec::with_capacity(bytes.len() / 3),
        flate2::Compression::best(),
    );
    // Writing to a Vec cannot fail.
    let _ = e.write_all(bytes);
    e.finish().unwrap_or_default()
}

/// `--out LOG` (gzip-compressed, log and truth, when LOG ends in `.gz`).
pub fn to_log(scenario: Scenario, out: &Path) -> anyhow::Result<()> {
    let name = scenario.name.clone();
    // The site beside the log, whole (its survey in it): the log opens with its wearers'
    // names and its map wherever it goes.
    let site_text =
        ron::ser::to_string_pretty(&scenario, ron::ser::PrettyConfig::default()).context("site")?;
    let (log, truth) = simulate_to_log(scenario);
    let json = serde_json::to_vec(&truth).context("truth")?;
    let truth_path = truth_path(out);
    let site_path = site_path(out);
    let (log, json) = if is_gz(out) {
        (gzip(&log), gzip(&json))
    } else {
        (log, json)
    };
    write_together(&[
        (&site_path, site_text.as_bytes()),
        (&truth_path, &json),
        (out, &log),
    ])?;
    super::print_line(serde_json::json!({
        "scenario": name,
        "log": out.display().to_string(),
        "log_bytes": log.len(),
        "truth": truth_path.display().to_string(),
        "site": site_path.display().to_string(),
    }))
}

/// Writes files, each atomically, in order (the log last): a failure takes back what was
/// written of them, so no log is left without its site and truth.
fn write_together(files: &[(&Path, &[u8])]) -> anyhow::Result<()> {
    let mut written: Vec<&Path> = Vec::new();
    for (path, bytes) in files {
        if let Err(e) = write_atomically(path, bytes) {
            for p in written {
                let _ = std::fs::remove_file(p);
            }
            bail!("cannot write {}: {e}", path.display());
        }
        written.push(path);
    }
    Ok(())
}

/// Where the truth of a log goes: `LOG.truth.json` (`X.truth.json.gz` for `X.gz`).
#[must_use]
pub fn truth_path(log: &Path) -> std::path::PathBuf {
    if is_gz(log) {
        let mut s = log.with_extension("").into_os_string();
        s.push(".truth.json.gz");
        return s.into();
    }
    let mut s = log.as_os_str().to_owned();
    s.push(".truth.json");
    s.into()
}

/// `--pty`: opens a pseudo-terminal pair, prints the device path to open, streams in real time
/// × `speed` until the scenario ends (or forever, looping, with `repeat`).
pub fn to_pty(scenario: Scenario, speed: f64) -> anyhow::Result<()> {
    if !(speed > 0.0 && speed <= 100_000.0) {
        bail!("--speed must be in (0, 100000], got {speed}");
    }
    let mut node = crate::sim::pty::PtyNode::open(Simulation::new(scenario))
        .context("cannot open a pseudo-terminal pair")?;
    super::print_line(serde_json::json!({ "pty": node.path() }))?;
    let started = Instant::now();
    let mut said_dropped = 0;
    while !node.sim.is_done() {
        let target = started.elapsed().as_secs_f64() * speed;
        node.step(target)
            .context("cannot write the pseudo-terminal")?;
        // Nobody reading is no reason to stop, as for a real node: what was lost is said.
        if node.dropped > said_dropped && started.elapsed().as_secs_f64() >= 1.0 {
            eprintln!(
                "pns-station: nobody reads {}: {} bytes lost so far",
                node.path(),
                node.dropped
            );
            said_dropped = node.dropped + 64 * 1024;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    // Keep the slave open until the bytes have been read.
    std::thread::sleep(Duration::from_millis(200));
    Ok(())
}

/// `simulate --recorded-track`'s options beyond the files.
#[derive(Clone, Debug, Default)]
pub struct RecordedArgs {
    /// Seed of the unit's randomness.
    pub seed: u64,
    /// The unit's stride error (drawn when absent).
    pub stride_error: Option<f64>,
    /// The compass's bias, degrees (drawn when absent).
    pub heading_bias_deg: Option<f64>,
    /// The survey to use instead of the matching shipped room's.
    pub radio_calibration: Option<std::path::PathBuf>,
}

pub use crate::app::site_path;

/// A site the project ships (`assets/sites/NAME.ron`, as the site editor saved it: the
/// beacons, floor plan, walls, rooms and radio survey of a room that recordings were made
/// in), whose beacons are every one of `devices`' receivers, by address.
#[must_use]
pub fn shipped_room(devices: &crate::sim::recorded::Devices) -> Option<crate::sim::scenario::Site> {
    use crate::sim::recorded::eui64_of_mac;
    let wanted: std::collections::BTreeSet<u64> = devices
        .receivers
        .iter()
        .filter_map(|r| eui64_of_mac(&r.mac))
        .collect();
    let files: Vec<_> = crate::assets::names_in("sites", ".ron")
        .iter()
        .filter_map(|n| crate::assets::find(n))
        .collect();
    files.into_iter().find_map(|f| {
        // A site file as the editor saves it (its survey named in it).
        let site = Scenario::load(&f).ok()?.site;
        let have: std::collections::BTreeSet<u64> =
            site.beacons.iter().map(|b| b.address).collect();
        (!wanted.is_empty() && wanted == have).then_some(site)
    })
}

/// A recorded walk simulated with the site it was recorded in: the receivers as beacons,
/// and the shipped room's floor plan, walls and survey when its receivers match (the survey
/// given by `args.radio_calibration` instead, if any). Returns it and the readings used.
pub fn recorded_simulation(
    track: &Path,
    devices: &Path,
    args: &RecordedArgs,
) -> anyhow::Result<(crate::sim::recorded::Simulated, usize)> {
    use crate::sim::recorded;
    let dev = recorded::load_devices(devices).map_err(anyhow::Error::msg)?;
    let (readings, notes) = recorded::load_track(track, &dev).map_err(anyhow::Error::msg)?;
    for n in &notes {
        eprintln!("pns-station: {n}");
    }
    for (what, v, limit) in [
        ("--stride-error", args.stride_error, 0.5),
        ("--heading-bias-deg", args.heading_bias_deg, 90.0),
    ] {
        if let Some(v) = v
            && !(v.is_finite() && v.abs() <= limit)
        {
            bail!("{what} {v} must be within ±{limit}");
        }
    }
    let room = shipped_room(&dev);
    let survey = match &args.radio_calibration {
        Some(p) => Some(crate::model::survey::RadioSurvey::load(p).map_err(anyhow::Error::msg)?),
        None => room.as_ref().and_then(|r| r.survey.clone()),
    };
    let name = track
        .file_name()
        .and_then(|n| n.to_str())
        .map_or("track", |n| n.split('.').next().unwrap_or(n))
        .to_owned();
    let mut sim = recorded::simulate(
        &dev,
        &readings,
        &recorded::Options {
            seed: args.seed,
            stride_error: args.stride_error,
            heading_bias_deg: args.heading_bias_deg,
            stride_m: crate::algo::stride::DEFAULT_STRIDE_M,
            name,
        },
    );
    sim.site.site.survey = survey;
    if let Some(room) = room {
        sim.site.site.floor_plan = room.floor_plan;
        sim.site.site.walls = room.walls;
        sim.site.site.wall_lines = room.wall_lines;
        sim.site.site.rooms = room.rooms;
    }
    Ok((sim, readings.len()))
}

/// `simulate --recorded-track TRACK --devices DEV --out LOG`: the log, `LOG.truth.json` and
/// `LOG.site.ron`. Bad input writes nothing.
pub fn recorded_to_log(
    track: &Path,
    devices: &Path,
    out: &Path,
    args: &RecordedArgs,
) -> anyhow::Result<()> {
    let (sim, readings) = recorded_simulation(track, devices, args)?;
    let site = sim.site;
    let name = site.name.clone();
    let ron_text =
        ron::ser::to_string_pretty(&site, ron::ser::PrettyConfig::default()).context("site")?;
    let json = serde_json::to_vec(&sim.truth).context("truth")?;
    let (log, json) = if is_gz(out) {
        (gzip(&sim.log), gzip(&json))
    } else {
        (sim.log, json)
    };
    let truth_path = truth_path(out);
    let site_path = site_path(out);
    write_together(&[
        (&site_path, ron_text.as_bytes()),
        (&truth_path, &json),
        (out, &log),
    ])?;
    super::print_line(serde_json::json!({
        "recorded_track": name,
        "readings": readings,
        "stride_error": (sim.errors.0 * 1000.0).round() / 1000.0,
        "heading_bias_deg": (sim.errors.1 * 10.0).round() / 10.0,
        "surveyed": site.site.survey.is_some(),
        "log": out.display().to_string(),
        "log_bytes": log.len(),
        "truth": truth_path.display().to_string(),
        "site": site_path.display().to_string(),
    }))
}

/// `radio-fit TRACK... --devices DEV --out FILE`: the site's radio fitted to recorded walks.
pub fn radio_fit(tracks: &[std::path::PathBuf], devices: &Path, out: &Path) -> anyhow::Result<()> {
    use crate::model::survey::fit;
    use crate::sim::recorded;
    let dev = recorded::load_devices(devices).map_err(anyhow::Error::msg)?;
    let mut all = Vec::new();
    let mut sources = Vec::new();
    for (session, t) in tracks.iter().enumerate() {
        let (readings, notes) = recorded::load_track(t, &dev).map_err(anyhow::Error::msg)?;
        for n in &notes {
            eprintln!("pns-station: {n}");
        }
        all.extend(readings.iter().map(|r| r.survey(&dev, session)));
        sources.push(
            t.file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
        );
    }
    let macs: Vec<String> = dev.receivers.iter().map(|r| r.mac.clone()).collect();
    let Some(mut survey) = fit(&all, &macs) else {
        bail!(
            "{} readings from {} tracks are too few to fit (at least 50, from three receivers)",
            all.len(),
            tracks.len()
        );
    };
    survey.sources = sources;
    write_survey(&survey, out)
}

/// `radio-fit --survey-csv CSV --site SITE --out FILE`: the site's radio fitted to readings
/// taken at known points.
pub fn survey_fit(csv: &Path, site: &Path, unit_height_m: f64, out: &Path) -> anyhow::Result<()> {
    use crate::config::site_doc::survey::{Survey, survey_beacons};
    if !(0.0..=5.0).contains(&unit_height_m) {
        bail!("--unit-height {unit_height_m} m: a unit is carried 0 to 5 m above the floor");
    }
    let sc = Scenario::load(site)?;
    let text =
        std::fs::read_to_string(csv).with_context(|| format!("cannot read {}", csv.display()))?;
    let name = csv.display().to_string();
    // The editor's survey, its readings typed in: one fit for both.
    let mut taken = Survey::default();
    let notes = taken
        .import_csv(&text, &name, &sc)
        .map_err(anyhow::Error::msg)?;
    for n in &notes {
        eprintln!("pns-station: {n}");
    }
    let mut survey = taken
        .fit(&sc, unit_height_m)
        .map_err(|m| anyhow::anyhow!("{name}: {m}"))?;
    let beacons = survey_beacons(&sc, unit_height_m);
    let names: Vec<String> = beacons
        .iter()
        .map(|b| crate::sim::recorded::mac_of_address(b.address))
        .collect();
    survey.sources = vec![
        csv.file_name()
            .map_or_else(String::new, |n| n.to_string_lossy().into_owned()),
    ];
    write_survey(&survey, out)?;
    for b in &survey.beacons {
        let id = names
            .iter()
            .position(|n| *n == b.beacon)
            .map_or(0, |i| beacons[i].id);
        eprintln!(
            "pns-station: beacon {id} ({}): offset {:+.1} ± {:.1} dB, readings spread {:.1} dB, \
             {} readings{}",
            b.beacon,
            b.offset_db,
            b.offset_error_db,
            b.residual_db,
            b.readings,
            if b.stands_out(&survey.beacons) {
                "  <- stands out: look at where it is and what is around it"
            } else {
                ""
            }
        );
    }
    Ok(())
}

/// Checks a fitted survey and writes it atomically, saying what it found.
fn write_survey(survey: &crate::model::survey::RadioSurvey, out: &Path) -> anyhow::Result<()> {
    survey.check().map_err(|m| {
        anyhow::anyhow!("the fit is not physical, so nothing was written ({m}): {survey:?}")
    })?;
    write_atomically(out, survey.to_ron().as_bytes())
        .with_context(|| format!("cannot write {}", out.display()))?;
    eprintln!(
        "pns-station: radio of {} readings: P0 {:.1} dBm, exponent {:.2}, sigma {:.1} dB \
         ({:.1} % beyond 2 sigma), readings independent over {:.1} s, offsets {:+.1}..{:+.1} \
         dB; survey in {}",
        survey.readings,
        survey.p0_dbm,
        survey.exponent,
        survey.sigma_db,
        survey.beyond_2_sigma * 100.0,
        survey.correlation_s,
        survey
            .beacons
            .iter()
            .map(|b| b.offset_db)
            .fold(f64::INFINITY, f64::min),
        survey
            .beacons
            .iter()
            .map(|b| b.offset_db)
            .fold(f64::NEG_INFINITY, f64::max),
        out.display()
    );
    match &survey.map {
        Some(m) => eprintln!(
            "pns-station: radio map of the floor ({} × {} cells of {} m, smoothed over {} m, a prior \
             of {} readings): held-out walks' residuals {:.2} dB RMS without it, {:.2} dB with it",
            m.cols,
            m.rows,
            m.cell_m,
            m.scale_m,
            m.prior,
            m.held_out_rms_db[0],
            m.held_out_rms_db[1]
        ),
        None => eprintln!(
            "pns-station: no radio map (it needs three walks of 100 readings or more, and must \
             predict a walk left out better than none)"
        ),
    }
    Ok(())
}
