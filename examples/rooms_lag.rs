//! Where the room changes' delay comes from on the shared BLE tracks: how far behind the true
//! path the estimate runs, and which stage puts it there. Every walk, seeds 1–5 (the issue's
//! errors), the station's filter on a survey of the other six walks, as `real_rooms` runs it.
//! Per walk and over all:
//!
//! * **steps**: how late the station has each step after the unit took it (the relay), s;
//! * **lag**: the time shift τ that minimises the mean distance between a track and the true
//!   path τ earlier (`|track(t) − truth(t − τ)|`, 10 Hz, while the walker walks), for the
//!   station's dead reckoning (steps only, from the start), the filter's track at its own
//!   times, and as shown (each point from when it was first shown); with the error at τ = 0
//!   and at τ;
//! * **along**: the mean of the estimate's error along the direction of travel while walking,
//!   m (negative: behind), and across it (absolute);
//! * **rooms**: for each true room change, how late the estimate's position first lies in the
//!   new room, and how late the presence shows it, s (medians).
//!
//! `cargo run --release --example rooms_lag`

use std::path::PathBuf;

use pns_station::algo::rooms::{LEVEL, Told, room_at};
use pns_station::cli::simulate::{RecordedArgs, recorded_simulation};
use pns_station::model::fusion::FusionCache;
use pns_station::replay::Replay;
use pns_station::sim::recorded::load_devices;
use pns_station::sim::scenario::station_for;

#[path = "common/mod.rs"]
mod common;

/// A track as a step function: the position of the last point at or before `t`.
fn held(track: &[(f64, f64, f64)], t: f64) -> Option<(f64, f64)> {
    let k = track.partition_point(|p| p.0 <= t);
    k.checked_sub(1).map(|i| (track[i].1, track[i].2))
}

/// The true path, linearly between its points.
fn truth_at(path: &[(f64, f64, f64)], t: f64) -> (f64, f64) {
    let next = path.partition_point(|p| p.0 <= t);
    match (next.checked_sub(1).map(|i| path[i]), path.get(next)) {
        (Some(a), Some(b)) if b.0 > a.0 => {
            let share = (t - a.0) / (b.0 - a.0);
            (a.1 + share * (b.1 - a.1), a.2 + share * (b.2 - a.2))
        }
        (Some(a), _) => (a.1, a.2),
        (None, Some(b)) => (b.1, b.2),
        _ => (0.0, 0.0),
    }
}

/// Times (10 Hz) at which the walker walks (over 0.3 m/s), with the true velocity then.
fn walking(path: &[(f64, f64, f64)]) -> Vec<(f64, (f64, f64))> {
    let (t0, t1) = (path[0].0 + 3.0, path[path.len() - 1].0);
    let mut out = Vec::new();
    let mut t = t0;
    while t < t1 - 0.5 {
        let (a, b) = (truth_at(path, t - 0.5), truth_at(path, t + 0.5));
        let v = (b.0 - a.0, b.1 - a.1);
        if v.0.hypot(v.1) > 0.3 {
            out.push((t, v));
        }
        t += 0.1;
    }
    out
}

/// Mean error of `track` against the truth `tau` earlier, over the walking times.
fn error_at(
    track: &[(f64, f64, f64)],
    path: &[(f64, f64, f64)],
    when: &[(f64, (f64, f64))],
    tau: f64,
) -> f64 {
    let mut sum = 0.0;
    let mut n = 0;
    for &(t, _) in when {
        if let Some(p) = held(track, t) {
            let q = truth_at(path, t - tau);
            sum += (p.0 - q.0).hypot(p.1 - q.1);
            n += 1;
        }
    }
    sum / f64::from(n.max(1))
}

/// (τ minimising the error, error at 0, error at τ).
fn lag(
    track: &[(f64, f64, f64)],
    path: &[(f64, f64, f64)],
    when: &[(f64, (f64, f64))],
) -> (f64, f64, f64) {
    let e0 = error_at(track, path, when, 0.0);
    let (mut best, mut at) = (e0, 0.0);
    for k in -30..=60 {
        let tau = f64::from(k) * 0.1;
        let e = error_at(track, path, when, tau);
        if e < best {
            (best, at) = (e, tau);
        }
    }
    (at, e0, best)
}

/// Mean error along the direction of travel (negative: behind) and across it (absolute), m.
fn along(
    track: &[(f64, f64, f64)],
    path: &[(f64, f64, f64)],
    when: &[(f64, (f64, f64))],
) -> (f64, f64) {
    let (mut ahead, mut aside, mut n) = (0.0, 0.0, 0.0);
    for &(t, v) in when {
        if let Some(p) = held(track, t) {
            let q = truth_at(path, t);
            let speed = v.0.hypot(v.1);
            let (ux, uy) = (v.0 / speed, v.1 / speed);
            let (dx, dy) = (p.0 - q.0, p.1 - q.1);
            ahead += dx * ux + dy * uy;
            aside += (dx * uy - dy * ux).abs();
            n += 1.0;
        }
    }
    (ahead / n, aside / n)
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

#[derive(Default)]
struct Tally {
    step_late: Vec<f64>,
    lags: [Vec<f64>; 3],
    err0: [Vec<f64>; 3],
    err_best: [Vec<f64>; 3],
    along: Vec<f64>,
    across: Vec<f64>,
    reach: Vec<f64>,
    shown: Vec<f64>,
}

impl Tally {
    fn extend(&mut self, o: &Tally) {
        self.step_late.extend(&o.step_late);
        for k in 0..3 {
            self.lags[k].extend(&o.lags[k]);
            self.err0[k].extend(&o.err0[k]);
            self.err_best[k].extend(&o.err_best[k]);
        }
        self.along.extend(&o.along);
        self.across.extend(&o.across);
        self.reach.extend(&o.reach);
        self.shown.extend(&o.shown);
    }

    fn row(&self, name: &str) {
        let m = |v: &Vec<f64>| median(v.clone());
        let l = |k: usize| {
            format!(
                "{:.1} s ({:.2}→{:.2} m)",
                m(&self.lags[k]),
                m(&self.err0[k]),
                m(&self.err_best[k])
            )
        };
        println!(
            "| {name} | {:.2} | {} | {} | {} | {:+.2} / {:.2} | {:.1} | {:.1} |",
            m(&self.step_late),
            l(0),
            l(1),
            l(2),
            m(&self.along),
            m(&self.across),
            m(&self.reach),
            m(&self.shown)
        );
    }
}

fn run(
    track: &std::path::Path,
    devices: &std::path::Path,
    seed: (u64, f64, f64),
    survey: &std::path::Path,
) -> Tally {
    let args = RecordedArgs {
        seed: seed.0,
        stride_error: Some(seed.1),
        heading_bias_deg: Some(seed.2),
        radio_calibration: Some(survey.to_path_buf()),
    };
    let (sim, _) = recorded_simulation(track, devices, &args).expect("simulate");
    let mut replay = Replay::from_bytes(sim.log.clone(), station_for(&sim.site)).expect("log");
    replay.run_to_end();
    let st = replay.station();
    let fusion = FusionCache::of(st);
    let (_, t1) = replay.span_s();
    let w = st.wearers.values().next().expect("wearer");
    let f = fusion.get(w.config.id).expect("filter");
    let t0 = sim.truth.start_unix_s as f64;
    let path: Vec<(f64, f64, f64)> = sim
        .truth
        .track
        .iter()
        .filter(|p| p.wearer == w.config.id)
        .map(|p| (t0 + p.t_s, p.east_m, p.north_m))
        .collect();
    let mut out = Tally::default();
    // Steps: how long after the unit took each one (its own clock, through the offset) the
    // station had it.
    out.step_late
        .extend(w.steps.iter().map(|s| s.t_s - s.taken_s));
    let when = walking(&path);
    let shown: Vec<(f64, f64, f64)> = f
        .track
        .iter()
        .zip(&f.track_added)
        .map(|(p, a)| (*a, p.1, p.2))
        .collect();
    for (k, tr) in [&w.track, &f.track, &shown].into_iter().enumerate() {
        let (tau, e0, e1) = lag(tr, &path, &when);
        out.lags[k].push(tau);
        out.err0[k].push(e0);
        out.err_best[k].push(e1);
    }
    let (ahead, aside) = along(&shown, &path, &when);
    out.along.push(ahead);
    out.across.push(aside);
    // Room changes: when the truth's room changes, how late the estimate's position is first
    // in the new room, and the presence's delay.
    let rooms = &st.rooms;
    let mut prev = room_at(rooms, path[0].1, path[0].2);
    for p in &path {
        let room = room_at(rooms, p.1, p.2);
        if room != prev {
            if let Some(q) = shown
                .iter()
                .find(|q| q.0 >= p.0 - 3.0 && room_at(rooms, q.1, q.2) == room)
            {
                out.reach.push(q.0 - p.0);
            }
            prev = room;
        }
    }
    if let Some(r) = sim.truth.room_score(
        LEVEL,
        w.config.id,
        (rooms, &Told::default()),
        (&shown, &f.track_spread),
        |_| true,
        t1,
    ) {
        out.shown.extend(r.delays_s);
    }
    out
}

fn main() {
    let data = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/ble_tracks");
    let devices = data.join("cnf/tetam.dev");
    let tracks = common::ble_tracks(&data);
    let dev = load_devices(&devices).expect("devices");
    println!(
        "| walk | step late, s | lag: dead reckoning | lag: filter | lag: as shown | along / across, m | new room reached, s | shown, s |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let mut all = Tally::default();
    for track in &tracks {
        let survey = common::survey_without(&dev, &tracks, std::slice::from_ref(track), "lag");
        let mut walk = Tally::default();
        for s in &common::SEEDS {
            walk.extend(&run(track, &devices, *s, &survey));
        }
        let _ = std::fs::remove_file(&survey);
        let name = track.file_name().map_or_else(String::new, |n| {
            n.to_string_lossy().replace("_all_sensors.mbd.gz", "")
        });
        walk.row(&name);
        all.extend(&walk);
    }
    all.row("all (medians)");
}
