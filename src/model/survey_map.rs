//! A survey's radio map: what each beacon reads beyond the site's model, over the floor.
//!
//! The log-distance model with a per-beacon offset leaves what a room does to one path: a
//! desk, a pillar or a metal cabinet between a beacon and a stretch of the floor makes that
//! beacon read a few dB high or low there, reading after reading, walk after walk. A survey
//! whose readings were taken on several walks can map it: each beacon's residuals, smoothed
//! over the floor with a Gaussian kernel of scale ℓ, shrunk towards zero by a prior worth `k`
//! independent readings (where few readings were taken the map says little):
//! `map(p) = Σ K(p, pᵢ)·wᵢ·rᵢ / (Σ K(p, pᵢ)·wᵢ + k)`, `wᵢ` a reading's share of an independent
//! one. ℓ and `k` are chosen by leaving each walk out in turn and scoring the map the others
//! make on it; a map that does not predict held-out walks better than none, by three standard
//! errors of the gain (counted by readings and by walks, the larger), is not kept. So
//! the map is only as detailed as the walks show it repeats.

use serde::{Deserialize, Serialize};

use super::survey::SurveyReading;
use crate::algo::fusion::RadioGrid;

/// The map's cell, m.
pub const CELL_M: f64 = 0.5;
/// Smoothing scales tried, m (multipath and a body in the way change over a metre or two).
const SCALES_M: [f64; 3] = [0.5, 1.0, 2.0];
/// Priors tried, independent readings' worth.
const PRIORS: [f64; 3] = [1.0, 3.0, 10.0];
/// A beacon further than this from where it was surveyed has moved: its map is not used, m.
pub const MOVED_M: f64 = 0.5;
/// The most cells a map may have.
const MAX_CELLS: usize = 250_000;
/// The largest value a cell may hold, tenths of a dB.
const MAX_TENTHS: i16 = 400;
/// Walks needed, each with at least [`MIN_WALK_READINGS`], to tell a map from noise.
const MIN_WALKS: usize = 3;
const MIN_WALK_READINGS: usize = 100;
/// How many standard errors the held-out squared residuals must fall by for a map to be kept.
const MIN_GAIN_SE: f64 = 3.0;

/// The map of every beacon of a survey.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RadioMap {
    /// The centre of cell (0, 0): east, north, m.
    pub origin_m: [f64; 2],
    /// The cell's side, m.
    pub cell_m: f64,
    /// Cells east and north.
    pub cols: usize,
    /// Cells north.
    pub rows: usize,
    /// The smoothing scale chosen, m.
    pub scale_m: f64,
    /// The prior chosen, independent readings' worth.
    pub prior: f64,
    /// The residuals' RMS on walks held out, without the map and with it, dB.
    pub held_out_rms_db: [f64; 2],
    /// Each beacon's map.
    pub beacons: Vec<BeaconMap>,
}

/// One beacon's map.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeaconMap {
    /// The beacon, as the survey's offsets name it.
    pub beacon: String,
    /// Where the beacon stood when it was surveyed (east, north, m): a map is of a beacon in
    /// its place, and one that has been moved since no longer has it.
    #[serde(default)]
    pub at_m: Option<[f64; 2]>,
    /// What it reads beyond the model in each cell, tenths of a dB: a line per row of cells,
    /// the southmost first, `cols` whole numbers apart by spaces, westmost first.
    pub rows: Vec<String>,
}

impl BeaconMap {
    /// The cells, row by row, tenths of a dB; or what is wrong with them.
    fn cells(&self, cols: usize, rows: usize) -> Result<Vec<i16>, String> {
        if self.rows.len() != rows {
            return Err(format!(
                "radio map of {}: {} rows, expected {rows}",
                self.beacon,
                self.rows.len()
            ));
        }
        let mut out = Vec::with_capacity(cols * rows);
        for (y, line) in self.rows.iter().enumerate() {
            let before = out.len();
            for v in line.split_whitespace() {
                out.push(v.parse::<i16>().map_err(|_| {
                    format!(
                        "radio map of {}: row {}: {v:?} is not a whole number",
                        self.beacon,
                        y + 1
                    )
                })?);
            }
            if out.len() - before != cols {
                return Err(format!(
                    "radio map of {}: row {} has {} cells, expected {cols}",
                    self.beacon,
                    y + 1,
                    out.len() - before
                ));
            }
        }
        Ok(out)
    }
}

impl RadioMap {
    /// Whether the map is whole: every beacon's cells `cols × rows`, a cell of 0.05–10 m.
    pub fn check(&self) -> Result<(), String> {
        let ok = (0.05..=10.0).contains(&self.cell_m)
            && self.origin_m.iter().all(|v| v.is_finite())
            && self.cols.saturating_mul(self.rows) <= MAX_CELLS;
        if !ok {
            return Err(format!(
                "radio map: cell_m 0.05..=10, a finite origin, at most {MAX_CELLS} cells"
            ));
        }
        for b in &self.beacons {
            if b.cells(self.cols, self.rows)?
                .iter()
                .any(|v| v.abs() > MAX_TENTHS)
            {
                return Err(format!(
                    "radio map of {}: a cell beyond ±{} dB",
                    b.beacon,
                    MAX_TENTHS / 10
                ));
            }
        }
        Ok(())
    }

    /// The beacon with this name's map, as surveyed.
    #[must_use]
    pub fn beacon(&self, beacon: &str) -> Option<&BeaconMap> {
        self.beacons
            .iter()
            .find(|b| b.beacon.eq_ignore_ascii_case(beacon))
    }

    /// The map of the beacon with this name, for the filter.
    #[must_use]
    pub fn grid(&self, beacon: &str) -> Option<RadioGrid> {
        let b = self.beacon(beacon)?;
        let cells = b.cells(self.cols, self.rows).ok()?;
        Some(RadioGrid {
            origin: (self.origin_m[0], self.origin_m[1]),
            cell_m: self.cell_m,
            cols: self.cols,
            rows: self.rows,
            db: cells.iter().map(|v| f32::from(*v) / 10.0).collect(),
        })
    }
}

/// Per beacon, the weights and weighted residuals of its readings, cell by cell.
#[derive(Clone)]
struct Sums {
    w: Vec<Vec<f64>>,
    wr: Vec<Vec<f64>>,
}

impl Sums {
    fn new(nb: usize, cells: usize) -> Self {
        Self {
            w: vec![vec![0.0; cells]; nb],
            wr: vec![vec![0.0; cells]; nb],
        }
    }
}

/// The floor the readings cover, padded by the widest kernel: (origin, cols, rows).
fn extent(readings: &[SurveyReading]) -> ([f64; 2], usize, usize) {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for r in readings {
        for k in 0..2 {
            lo[k] = lo[k].min(r.unit_pos[k]);
            hi[k] = hi[k].max(r.unit_pos[k]);
        }
    }
    let pad = 2.0 * SCALES_M[SCALES_M.len() - 1];
    let origin = [lo[0] - pad, lo[1] - pad];
    let n = |k: usize| (((hi[k] - lo[k] + 2.0 * pad) / CELL_M).ceil() as usize + 1).min(2000);
    (origin, n(0), n(1))
}

/// A Gaussian blur of `v` (rows × cols) with scale `sd` cells, unnormalised (a reading adds
/// its full weight at its own cell).
fn blur(v: &[f64], cols: usize, rows: usize, sd: f64) -> Vec<f64> {
    let reach = (3.0 * sd).ceil() as isize;
    let kernel: Vec<f64> = (-reach..=reach)
        .map(|i| (-0.5 * (i as f64 / sd).powi(2)).exp())
        .collect();
    let pass = |src: &[f64], along_rows: bool| {
        let mut out = vec![0.0; src.len()];
        for row in 0..rows {
            for col in 0..cols {
                let here = src[row * cols + col];
                if here == 0.0 {
                    continue;
                }
                for (j, weight) in kernel.iter().enumerate() {
                    let d = j as isize - reach;
                    let (tc, tr) = if along_rows {
                        (col as isize + d, row as isize)
                    } else {
                        (col as isize, row as isize + d)
                    };
                    if tc >= 0 && tr >= 0 && (tc as usize) < cols && (tr as usize) < rows {
                        out[tr as usize * cols + tc as usize] += here * weight;
                    }
                }
            }
        }
        out
    };
    pass(&pass(v, true), false)
}

/// The floor's cells.
#[derive(Clone, Copy)]
struct Floor {
    origin: [f64; 2],
    cols: usize,
    rows: usize,
}

impl Floor {
    fn cell_of(&self, r: &SurveyReading) -> Option<usize> {
        let x = ((r.unit_pos[0] - self.origin[0]) / CELL_M).round();
        let y = ((r.unit_pos[1] - self.origin[1]) / CELL_M).round();
        (x >= 0.0 && y >= 0.0 && (x as usize) < self.cols && (y as usize) < self.rows)
            .then(|| y as usize * self.cols + x as usize)
    }

    /// One beacon's map from its sums, in dB per cell.
    fn map(&self, w: &[f64], wr: &[f64], scale_m: f64, prior: f64) -> Vec<f64> {
        let (bw, bwr) = (
            blur(w, self.cols, self.rows, scale_m / CELL_M),
            blur(wr, self.cols, self.rows, scale_m / CELL_M),
        );
        bw.iter()
            .zip(&bwr)
            .map(|(w, wr)| wr / (w + prior))
            .collect()
    }
}

/// Each setting's (scale, prior) squared residuals on the walks left out, the sums of squares
/// of each reading's gain, and each walk's gain (for the gain's standard error, counted by
/// readings and by walks); `base` without a map.
struct Scores {
    base: f64,
    sse: Vec<f64>,
    gain_sq: Vec<f64>,
    by_walk: Vec<Vec<f64>>,
}

impl Scores {
    /// The standard error of setting `i`'s total gain: the larger of the readings' (each worth
    /// `independent` of an independent one) and the walks' (their gains as alike draws: the
    /// twelve beacons heard at one instant, and a walk's own path, are one draw).
    fn gain_se(&self, i: usize, independent: f64) -> f64 {
        let by_readings = (self.gain_sq[i] / independent.max(1e-3)).sqrt();
        let g = &self.by_walk[i];
        let w = g.len() as f64;
        let mean = g.iter().sum::<f64>() / w.max(1.0);
        let spread = g.iter().map(|x| (x - mean).powi(2)).sum::<f64>();
        let by_walks = (w / (w - 1.0).max(1.0) * spread).sqrt();
        by_readings.max(by_walks)
    }
}

/// Leaves each walk out in turn and scores, on it, every setting's map of the other walks.
fn cross_validate(
    readings: &[SurveyReading],
    walks: &[usize],
    floor: Floor,
    sums: (&Sums, &[Sums]),
    residual: &dyn Fn(&SurveyReading) -> f64,
) -> Scores {
    let (total, by_walk) = sums;
    let settings = SCALES_M.len() * PRIORS.len();
    let mut scores = Scores {
        base: 0.0,
        sse: vec![0.0; settings],
        gain_sq: vec![0.0; settings],
        by_walk: vec![vec![0.0; walks.len()]; settings],
    };
    let nb = total.w.len();
    for (k, walk) in walks.iter().enumerate() {
        let held: Vec<(&SurveyReading, f64)> = readings
            .iter()
            .filter(|r| r.beacon < nb && r.session == *walk)
            .map(|r| (r, residual(r)))
            .collect();
        scores.base += held.iter().map(|(_, res)| res * res).sum::<f64>();
        for beacon in 0..nb {
            let rest = |v: &[Vec<f64>], o: &[Vec<f64>]| -> Vec<f64> {
                v[beacon]
                    .iter()
                    .zip(&o[beacon])
                    .map(|(a, x)| a - x)
                    .collect()
            };
            let (w, wr) = (
                rest(&total.w, &by_walk[k].w),
                rest(&total.wr, &by_walk[k].wr),
            );
            for (si, scale) in SCALES_M.iter().enumerate() {
                let (bw, bwr) = (
                    blur(&w, floor.cols, floor.rows, scale / CELL_M),
                    blur(&wr, floor.cols, floor.rows, scale / CELL_M),
                );
                for (r, res) in held.iter().filter(|(r, _)| r.beacon == beacon) {
                    let Some(c) = floor.cell_of(r) else { continue };
                    for (pi, prior) in PRIORS.iter().enumerate() {
                        let m = bwr[c] / (bw[c] + prior);
                        let i = si * PRIORS.len() + pi;
                        scores.sse[i] += (res - m).powi(2);
                        let gain = res * res - (res - m).powi(2);
                        scores.gain_sq[i] += gain * gain;
                        scores.by_walk[i][k] += gain;
                    }
                }
            }
        }
    }
    scores
}

/// Fits the map from readings taken where the unit truly was (`residual`: each reading's
/// RSSI beyond the fitted model, `independent`: a reading's share of an independent one).
/// `None` when the readings come from fewer than three walks of 100 readings, or no map
/// predicts held-out walks better than none.
#[must_use]
pub fn fit_map(
    readings: &[SurveyReading],
    names: &[String],
    residual: &dyn Fn(&SurveyReading) -> f64,
    independent: f64,
) -> Option<RadioMap> {
    let nb = names.len();
    let mut per_walk = std::collections::BTreeMap::<usize, usize>::new();
    for r in readings.iter().filter(|r| r.beacon < nb) {
        *per_walk.entry(r.session).or_default() += 1;
    }
    let walks: Vec<usize> = per_walk
        .iter()
        .filter(|(_, n)| **n >= MIN_WALK_READINGS)
        .map(|(s, _)| *s)
        .collect();
    if walks.len() < MIN_WALKS {
        return None;
    }
    let (origin, cols, rows) = extent(readings);
    // (A floor of more than 250,000 cells, 250 m × 250 m, is not a room: a truth point far
    // off, most likely; no map rather than gigabytes of one.)
    if cols * rows > MAX_CELLS {
        return None;
    }
    let floor = Floor { origin, cols, rows };
    let mut total = Sums::new(nb, cols * rows);
    let mut by_walk: Vec<Sums> = vec![Sums::new(nb, cols * rows); walks.len()];
    for r in readings.iter().filter(|r| r.beacon < nb) {
        let Some(c) = floor.cell_of(r) else { continue };
        let res = residual(r);
        total.w[r.beacon][c] += independent;
        total.wr[r.beacon][c] += independent * res;
        if let Some(k) = walks.iter().position(|s| *s == r.session) {
            by_walk[k].w[r.beacon][c] += independent;
            by_walk[k].wr[r.beacon][c] += independent * res;
        }
    }
    let scores = cross_validate(readings, &walks, floor, (&total, &by_walk), residual);
    let (best, best_sse) = scores
        .sse
        .iter()
        .copied()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    let se = scores.gain_se(best, independent);
    if scores.base - best_sse <= MIN_GAIN_SE * se || se.is_nan() {
        return None;
    }
    let (scale, prior) = (SCALES_M[best / PRIORS.len()], PRIORS[best % PRIORS.len()]);
    let n_held: usize = walks.iter().map(|s| per_walk[s]).sum();
    let beacons = (0..nb)
        .filter(|b| total.w[*b].iter().any(|w| *w > 0.0))
        .map(|b| {
            let tenths: Vec<String> = floor
                .map(&total.w[b], &total.wr[b], scale, prior)
                .iter()
                .map(|db| {
                    let limit = f64::from(MAX_TENTHS);
                    ((10.0 * db).round().clamp(-limit, limit) as i16).to_string()
                })
                .collect();
            BeaconMap {
                beacon: names[b].clone(),
                at_m: readings
                    .iter()
                    .find(|r| r.beacon == b)
                    .map(|r| [r.beacon_pos[0], r.beacon_pos[1]]),
                rows: tenths.chunks(cols).map(|row| row.join(" ")).collect(),
            }
        })
        .collect();
    let rms = |s: f64| (100.0 * (s / n_held.max(1) as f64).sqrt()).round() / 100.0;
    Some(RadioMap {
        origin_m: origin,
        cell_m: CELL_M,
        cols,
        rows,
        scale_m: scale,
        prior,
        held_out_rms_db: [rms(scores.base), rms(best_sse)],
        beacons,
    })
}
