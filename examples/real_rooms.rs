//! Rooms on real radio: every shared BLE track (real RSSI, synthesised steps), five seeds
//! each with the errors (stride ±0.08, compass ±6°), through the station as
//! `simulate --recorded-track` and `replay --summary` run them, the corrected track's room
//! shown (causally: each point from when it was first shown, with its estimate's spread)
//! against the room of the true position, once a second from when the station first heard the
//! wearer (the recording's first reading of the unit, a fraction of a second into the walk:
//! before it no station can know anything of it), with the lab's four quadrants
//! (`assets/sites/ble-lab.ron`). Twice: with the room's shipped survey (fitted on all seven
//! walks), and with a survey of the other six walks only (one that never saw the scored walk).
//! Per run and over all: the share of seconds right, the delay of each room change after the
//! true crossing (median, 90th percentile; a change never followed counts as never), and the
//! room changes shown against the truth's (flapping).
//!
//! The presence's level ([`pns_station::algo::rooms::LEVEL`]) is tried at several values and
//! chosen for each walk on the other six (the most seconds right with the room changes shown
//! within 1.2× the truth's); that walk is then scored at it.
//!
//! `cargo run --release --example real_rooms`

use std::path::PathBuf;

use pns_station::cli::simulate::{RecordedArgs, recorded_simulation};
use pns_station::model::fusion::FusionCache;
use pns_station::replay::Replay;
use pns_station::sim::recorded::load_devices;
use pns_station::sim::scenario::station_for;
use pns_station::sim::truth::RoomScore;

#[path = "common/mod.rs"]
mod common;

/// The levels the presence is tried at, for choosing it by leaving each walk out.
const LEVELS: [f64; 6] = [0.6, 2.0 / 3.0, 0.7, 0.8, 0.9, 0.95];

/// One run's shown track, ready to score at any level.
struct Shown {
    truth: pns_station::sim::truth::Truth,
    rooms: Vec<pns_station::algo::rooms::Room>,
    wearer: u16,
    track: Vec<(f64, f64, f64)>,
    spread: Vec<f32>,
    end_s: f64,
    /// When the station first heard the wearer (the recording's first reading of the unit).
    first_heard_s: f64,
}

impl Shown {
    fn score(&self, level: f64) -> RoomScore {
        self.truth
            .room_score(
                level,
                self.wearer,
                (&self.rooms, &pns_station::algo::rooms::Told::default()),
                (&self.track, &self.spread),
                |t| t >= self.first_heard_s,
                self.end_s,
            )
            .expect("scored")
    }
}

fn run(
    track: &std::path::Path,
    devices: &std::path::Path,
    seed: (u64, f64, f64),
    survey: Option<&std::path::Path>,
) -> Shown {
    let args = RecordedArgs {
        seed: seed.0,
        stride_error: Some(seed.1),
        heading_bias_deg: Some(seed.2),
        radio_calibration: survey.map(std::path::Path::to_path_buf),
    };
    let (sim, _) = recorded_simulation(track, devices, &args).expect("simulate");
    let mut replay = Replay::from_bytes(sim.log, station_for(&sim.site)).expect("log");
    replay.run_to_end();
    let st = replay.station();
    let fusion = FusionCache::of(st);
    let (_, t1) = replay.span_s();
    let w = st.wearers.values().next().expect("wearer");
    let f = fusion.get(w.config.id).expect("filter");
    // Each point from when it was first shown, as the GUI and `replay --summary` show it.
    Shown {
        truth: sim.truth.clone(),
        rooms: st.rooms.to_vec(),
        wearer: w.config.id,
        track: f
            .track
            .iter()
            .zip(&f.track_added)
            .map(|(p, a)| (*a, p.1, p.2))
            .collect(),
        spread: f.track_spread.clone(),
        end_s: t1,
        first_heard_s: w.first_seen_s.unwrap_or(f64::NEG_INFINITY),
    }
}

fn quantile(mut v: Vec<f64>, q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * q).round() as usize]
}

/// Seconds right, samples, changes shown and true over some runs' scores.
fn totals<'a>(scores: impl Iterator<Item = &'a RoomScore>) -> (f64, usize, usize, usize) {
    scores.fold((0.0, 0, 0, 0), |(h, n, s, t), r| {
        (
            h + r.share * r.samples as f64,
            n + r.samples,
            s + r.shown_changes,
            t + r.true_changes,
        )
    })
}

/// scores[walk][level][seed].
type Scores = Vec<Vec<Vec<RoomScore>>>;

/// Seconds right and changes shown / true over every walk but `left`, at level `k`.
fn others(scores: &Scores, left: usize, k: usize) -> (f64, usize, usize, usize) {
    totals(
        scores
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != left)
            .flat_map(|(_, w)| w[k].iter()),
    )
}

/// For each walk, the level the other walks choose: the most seconds right with the room
/// changes shown within 1.2× the truth's.
fn chosen(scores: &Scores) -> Vec<usize> {
    (0..scores.len())
        .map(|left| {
            (0..LEVELS.len())
                .filter(|k| {
                    let (_, _, s, t) = others(scores, left, *k);
                    s as f64 <= 1.2 * t as f64
                })
                .max_by(|a, b| {
                    let right = |k: usize| {
                        let (h, n, _, _) = others(scores, left, k);
                        h / n as f64
                    };
                    right(*a).total_cmp(&right(*b))
                })
                .unwrap_or(LEVELS.len() - 1)
        })
        .collect()
}

/// Each walk's runs at the level `pick` gives it, and the totals.
fn table(tracks: &[PathBuf], scores: &Scores, pick: &dyn Fn(usize) -> usize) {
    println!(
        "| walk | level | seconds right, seeds 1–5 | seconds | delays of the room changes, s \
         | room changes shown / true |"
    );
    println!("|---|---|---|---|---|---|");
    let mut delays = Vec::new();
    let mut all: Vec<&RoomScore> = Vec::new();
    for (i, track) in tracks.iter().enumerate() {
        let k = pick(i);
        let runs = &scores[i][k];
        let name = track.file_name().map_or_else(String::new, |n| {
            n.to_string_lossy().replace("_all_sensors.mbd.gz", "")
        });
        let mut d: Vec<f64> = runs
            .iter()
            .flat_map(|r| {
                r.delays_s
                    .iter()
                    .copied()
                    .chain(std::iter::repeat_n(f64::INFINITY, r.missed_changes))
            })
            .collect();
        d.sort_by(f64::total_cmp);
        let join = |v: Vec<String>| v.join(", ");
        println!(
            "| {name} | {:.2} | {} | {} | {} | {} |",
            LEVELS[k],
            join(runs.iter().map(|r| format!("{:.2}", r.share)).collect()),
            runs[0].samples,
            d.iter()
                .map(|x| format!("{x:.1}"))
                .collect::<Vec<_>>()
                .join(" "),
            join(
                runs.iter()
                    .map(|r| format!("{}/{}", r.shown_changes, r.true_changes))
                    .collect()
            )
        );
        delays.extend(d);
        all.extend(runs.iter());
    }
    let (h, n, s, t) = totals(all.iter().copied());
    println!(
        "\nall runs: {:.3} of {n} seconds right ({h:.0}); {} of {} runs at 0.90 or more; room \
         change delay median {:.1} s, p90 {:.1} s ({} changes); room changes shown {s} against \
         {t} true ({:.2}×)",
        h / n.max(1) as f64,
        all.iter().filter(|r| r.share >= 0.90).count(),
        all.len(),
        quantile(delays.clone(), 0.5),
        quantile(delays.clone(), 0.9),
        delays.len(),
        s as f64 / t.max(1) as f64
    );
}

fn main() {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/ble_tracks");
    let devices = data.join("cnf/tetam.dev");
    let tracks = common::ble_tracks(&data);
    let dev = load_devices(&devices).expect("devices");
    let station = LEVELS
        .iter()
        .position(|l| (*l - pns_station::algo::rooms::LEVEL).abs() < 1e-9)
        .expect("the station's level is tried");
    for which in ["the room's survey", "a survey of the other six walks"] {
        let mut scores: Scores = Vec::new();
        for track in &tracks {
            let survey = (which != "the room's survey").then(|| {
                common::survey_without(&dev, &tracks, std::slice::from_ref(track), "rooms")
            });
            let runs: Vec<Shown> = common::SEEDS
                .iter()
                .map(|s| run(track, &devices, *s, survey.as_deref()))
                .collect();
            if let Some(f) = &survey {
                let _ = std::fs::remove_file(f);
            }
            scores.push(
                LEVELS
                    .iter()
                    .map(|l| runs.iter().map(|r| r.score(*l)).collect())
                    .collect(),
            );
        }
        println!("\n{which}: seconds right over all runs at each level (changes shown / true)\n");
        for (k, level) in LEVELS.iter().enumerate() {
            let (h, n, s, t) = totals(scores.iter().flat_map(|w| w[k].iter()));
            println!("level {level:.2}: {:.3} ({s}/{t})", h / n as f64);
        }
        let chosen = chosen(&scores);
        println!("\n{which}, left out, each walk at the level the other six choose:\n");
        table(&tracks, &scores, &|i| chosen[i]);
        println!("\n{which}, at the station's level:\n");
        table(&tracks, &scores, &|_| station);
    }
}
