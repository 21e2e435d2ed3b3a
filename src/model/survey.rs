//! What a site survey tells the drift correction: the radio of the site fitted from readings
//! taken where the emitter truly was ([`RadioSurvey`], `pns-station radio-fit`), and the
//! site's walls ([`Walls`], from an occupancy grid or an image).
//!
//! **The survey's model.** `rssi = P0 + o_b − 10·n·log10(d)`, `d` the 3-D distance from the
//! beacon (at its mounting height) to the unit (at the survey's median unit height), at least
//! 0.5 m; `o_b` the beacon's own offset (its antenna, its mounting, the wall behind it), zero
//! mean over the site's beacons, so P0 stays the site's. Fitted by least squares over every
//! reading; σ is the spread of the residuals, and the share of residuals beyond 2σ says how
//! heavy the tails are (a Gaussian has 4.6 %).

use serde::{Deserialize, Serialize};

/// A beacon's offset from the site's radio, as surveyed.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeaconOffset {
    /// The beacon's MAC-48 (12 hex digits), or its EUI-64 (16): see
    /// [`crate::site::mac_of_address`].
    pub beacon: String,
    /// dB above the site's P0 (a receiver that reads 5 dB low: −5).
    pub offset_db: f64,
    /// Readings it rests on.
    pub readings: u64,
    /// The spread of its readings about the fitted model, dB (one much above the site's σ
    /// does not follow the model: a beacon behind a metal door, or moved).
    #[serde(default)]
    pub residual_db: f64,
    /// How far its offset may be off, dB: one standard error, from its readings' spread and
    /// how many independent readings they amount to.
    #[serde(default)]
    pub offset_error_db: f64,
}

impl BeaconOffset {
    /// Whether this beacon stands out among `all`: its offset or its readings' spread more
    /// than 2.5 robust standard deviations (1.4826 × the median absolute deviation, at least
    /// 1 dB) from the beacons' median — the threshold Leys et al. (2013, "Detecting outliers:
    /// do not use standard deviation around the mean, use absolute deviation around the
    /// median") recommend.
    #[must_use]
    pub fn stands_out(&self, all: &[Self]) -> bool {
        let robust_far = |v: f64, of: &dyn Fn(&Self) -> f64| {
            let mut xs: Vec<f64> = all.iter().map(of).collect();
            if xs.len() < 3 {
                return false;
            }
            xs.sort_by(f64::total_cmp);
            let median = xs[xs.len() / 2];
            let mut dev: Vec<f64> = xs.iter().map(|x| (x - median).abs()).collect();
            dev.sort_by(f64::total_cmp);
            let scale = (1.4826 * dev[dev.len() / 2]).max(1.0);
            (v - median).abs() > 2.5 * scale
        };
        robust_far(self.offset_db, &|b| b.offset_db)
            || robust_far(self.residual_db, &|b| b.residual_db)
    }
}

/// A site's radio from a survey.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RadioSurvey {
    /// The site's RSSI at 1 m, dBm.
    pub p0_dbm: f64,
    /// Path-loss exponent.
    pub exponent: f64,
    /// Spread of a reading about the model, dB.
    pub sigma_db: f64,
    /// Share of readings more than 2σ off the model (a Gaussian: 0.046).
    #[serde(default)]
    pub beyond_2_sigma: f64,
    /// The unit's height above the floor the distances were taken to, m.
    pub unit_height_m: f64,
    /// How long one beacon's readings of a unit take to amount to one independent reading, s:
    /// the residuals' integrated autocorrelation time (fading and a body in the way change
    /// slowly, so readings twice a second are far from independent).
    #[serde(default = "default_correlation")]
    pub correlation_s: f64,
    /// The mean time between one beacon's readings of the unit, s.
    #[serde(default = "default_gap")]
    pub reading_gap_s: f64,
    /// Readings the fit rests on.
    pub readings: u64,
    /// What it was fitted from (file names).
    #[serde(default)]
    pub sources: Vec<String>,
    /// Per-beacon offsets.
    pub beacons: Vec<BeaconOffset>,
    /// What each beacon reads beyond the model over the floor, when the survey's walks pin it
    /// ([`super::survey_map`]).
    #[serde(default)]
    pub map: Option<super::survey_map::RadioMap>,
}

impl RadioSurvey {
    /// The offset of the beacon with this MAC (or EUI-64) name, dB.
    #[must_use]
    pub fn offset_of(&self, beacon: &str) -> Option<f64> {
        self.beacon(beacon).map(|b| b.offset_db)
    }

    /// The surveyed beacon with this MAC (or EUI-64) name.
    #[must_use]
    pub fn beacon(&self, name: &str) -> Option<&BeaconOffset> {
        self.beacons
            .iter()
            .find(|b| b.beacon.eq_ignore_ascii_case(name))
    }

    /// Reads a survey (RON); errors name the file and where.
    pub fn load(path: &std::path::Path) -> Result<Self, String> {
        let text = crate::files::read_text_capped(
            path,
            crate::limits::SURVEY_FILE_MAX_BYTES,
            "a survey file",
        )
        .map_err(|e| format!("cannot read {}: {e}", path.display()))?;
        if let Some((line, col, token)) = crate::ron_text::first_non_finite(&text) {
            return Err(format!(
                "{}:{line}:{col}: {token} is not a finite number",
                path.display()
            ));
        }
        let s: Self =
            ron::from_str(&text).map_err(|e| crate::ron_text::ron_error(path, &text, &e))?;
        s.check().map_err(|m| format!("{}: {m}", path.display()))?;
        Ok(s)
    }

    /// Every rule a survey must follow.
    pub fn check(&self) -> Result<(), String> {
        if let Some(m) = &self.map {
            m.check()?;
        }
        let ok = self.p0_dbm.is_finite()
            && (0.3..=6.0).contains(&self.exponent)
            && (0.5..=20.0).contains(&self.sigma_db)
            && (0.0..=5.0).contains(&self.unit_height_m)
            && self
                .beacons
                .iter()
                .all(|b| b.offset_db.is_finite() && b.offset_db.abs() <= 40.0);
        if ok {
            Ok(())
        } else {
            Err(
                "survey out of range: exponent 0.3..=6, sigma_db 0.5..=20, unit_height_m \
                 0..=5, offsets within ±40 dB"
                    .into(),
            )
        }
    }

    /// The survey as RON text.
    #[must_use]
    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default()).unwrap_or_default()
    }
}

/// One surveyed reading: the beacon (an index), its position, the unit's true position, RSSI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurveyReading {
    /// The beacon, an index into the fit's beacons.
    pub beacon: usize,
    /// The beacon's position (x, y, z), m.
    pub beacon_pos: [f64; 3],
    /// The unit's true position (x, y, z), m.
    pub unit_pos: [f64; 3],
    /// RSSI, dBm.
    pub rssi_dbm: f64,
    /// When, s (any origin).
    pub t_s: f64,
    /// The recording it belongs to (readings of different recordings are not compared in
    /// time).
    pub session: usize,
}

/// Fits the survey's model to readings taken where the unit truly was. `beacons` names the
/// beacons by index. `None` with fewer than 50 readings, fewer than three beacons heard, or
/// distances too alike to tell the exponent.
#[must_use]
pub fn fit(readings: &[SurveyReading], beacons: &[String]) -> Option<RadioSurvey> {
    let nb = beacons.len();
    if readings.len() < 50 || nb == 0 {
        return None;
    }
    let unit_h = median_height(readings);
    let x_of = |r: &SurveyReading| {
        let d = ((r.beacon_pos[0] - r.unit_pos[0]).powi(2)
            + (r.beacon_pos[1] - r.unit_pos[1]).powi(2)
            + (r.beacon_pos[2] - unit_h).powi(2))
        .sqrt()
        .max(0.5);
        -10.0 * d.log10()
    };
    // Unknowns: one intercept per beacon, then n. Normal equations, solved by elimination.
    let unknowns = nb + 1;
    let mut normal = vec![vec![0.0; unknowns + 1]; unknowns];
    let mut count = vec![0u64; nb];
    for r in readings {
        if r.beacon >= nb {
            continue;
        }
        count[r.beacon] += 1;
        let x = x_of(r);
        let (i, j) = (r.beacon, nb);
        normal[i][i] += 1.0;
        normal[i][j] += x;
        normal[j][i] += x;
        normal[j][j] += x * x;
        normal[i][unknowns] += r.rssi_dbm;
        normal[j][unknowns] += x * r.rssi_dbm;
    }
    if count.iter().filter(|&&c| c > 0).count() < 3 {
        return None;
    }
    // A beacon never heard keeps the site's P0 (its row says intercept = mean of the others).
    for i in 0..nb {
        if count[i] == 0 {
            normal[i][i] = 1.0;
        }
    }
    let sol = crate::algo::solve::solve(normal)?;
    let exponent = sol[nb];
    let heard: Vec<usize> = (0..nb).filter(|&i| count[i] > 0).collect();
    let p0 = heard.iter().map(|&i| sol[i]).sum::<f64>() / heard.len() as f64;
    let residual = |r: &SurveyReading| r.rssi_dbm - (sol[r.beacon] + exponent * x_of(r));
    let mut res: Vec<f64> = readings
        .iter()
        .filter(|r| r.beacon < nb)
        .map(residual)
        .collect();
    // Readings without times (a survey typed in, one reading a row) are each their own.
    let (correlation_s, gap_s) = match correlation_time(readings, nb, &residual) {
        (_, g) if g <= 0.0 => (1.0, 1.0),
        t => t,
    };
    let spread = spread_per_beacon(readings, &count, &residual);
    let independent = (gap_s / correlation_s).min(1.0);
    let sigma = (res.iter().map(|v| v * v).sum::<f64>() / res.len() as f64).sqrt();
    res.retain(|v| v.abs() > 2.0 * sigma);
    let beyond = res.len() as f64 / readings.len() as f64;
    (exponent.is_finite() && sigma.is_finite()).then_some(())?;
    Some(RadioSurvey {
        p0_dbm: round2(p0),
        exponent: round2(exponent),
        sigma_db: round2(sigma),
        beyond_2_sigma: round2(beyond * 100.0) / 100.0,
        unit_height_m: round2(unit_h),
        correlation_s: round2(correlation_s),
        reading_gap_s: round2(gap_s),
        readings: readings.len() as u64,
        sources: Vec::new(),
        map: super::survey_map::fit_map(readings, beacons, &residual, independent),
        beacons: heard
            .iter()
            .map(|&i| BeaconOffset {
                beacon: beacons[i].clone(),
                offset_db: round2(sol[i] - p0),
                readings: count[i],
                residual_db: round2(spread[i]),
                offset_error_db: round2(spread[i] / (count[i] as f64 * independent).sqrt()),
            })
            .collect(),
    })
}

/// A beacon of the site, as a survey's readings name it.
#[derive(Clone, Debug, PartialEq)]
pub struct SurveyBeacon {
    /// Its node id.
    pub id: u16,
    /// Its 64-bit address.
    pub address: u64,
    /// Where it is, (east, north, height) m.
    pub pos: [f64; 3],
}

/// Readings typed in or exported from another tool, CSV `east_m,north_m,beacon,rssi_dbm`
/// (site coordinates; `beacon` the beacon's node id or its 64-bit address in hex), taken
/// with the unit at `unit_height_m`. Returns the readings (beacons by index into `beacons`)
/// and what was left out, each naming `name`, the line and why. An error when nothing is
/// usable.
pub fn readings_of_csv(
    text: &str,
    name: &str,
    beacons: &[SurveyBeacon],
    unit_height_m: f64,
) -> Result<(Vec<SurveyReading>, Vec<String>), String> {
    let mut out = Vec::new();
    let mut notes = Vec::new();
    let text = text.trim_start_matches('\u{feff}');
    for (i, line) in text.lines().enumerate() {
        let n = i + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cols: Vec<&str> = line.split(',').map(str::trim).collect();
        if n == 1
            && cols
                .first()
                .is_some_and(|c| c.eq_ignore_ascii_case("east_m"))
        {
            if cols != ["east_m", "north_m", "beacon", "rssi_dbm"] {
                return Err(format!(
                    "{name}:1: the columns are east_m,north_m,beacon,rssi_dbm (found {line})"
                ));
            }
            continue;
        }
        let parsed = (|| {
            let [e, no, b, r] = cols.as_slice() else {
                return Err(format!("{} columns, want 4", cols.len()));
            };
            let num = |v: &str, what: &str| {
                v.parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("{what} {v:?} is not a number"))
            };
            let (east, north, rssi) = (num(e, "east_m")?, num(no, "north_m")?, num(r, "rssi_dbm")?);
            if !(-130.0..=20.0).contains(&rssi) {
                return Err(format!("rssi_dbm {rssi} is not a received level"));
            }
            let hex = b.trim_start_matches("0x").trim_start_matches("0X");
            let beacon = beacons
                .iter()
                .position(|s| {
                    b.parse::<u16>().is_ok_and(|id| id == s.id)
                        || (hex.len() > 4 && u64::from_str_radix(hex, 16) == Ok(s.address))
                })
                .ok_or_else(|| format!("no beacon {b} in the site"))?;
            Ok(SurveyReading {
                beacon,
                beacon_pos: beacons[beacon].pos,
                unit_pos: [east, north, unit_height_m],
                rssi_dbm: rssi,
                t_s: 0.0,
                session: i,
            })
        })();
        match parsed {
            Ok(r) => out.push(r),
            Err(why) => notes.push(format!("{name}:{n}: {why} (line left out)")),
        }
    }
    if out.is_empty() {
        return Err(format!("{name}: no usable reading"));
    }
    Ok((out, notes))
}

/// The unit's median height in the readings, m.
fn median_height(readings: &[SurveyReading]) -> f64 {
    let mut heights: Vec<f64> = readings.iter().map(|r| r.unit_pos[2]).collect();
    heights.sort_by(f64::total_cmp);
    heights[heights.len() / 2]
}

/// Each beacon's RMS residual, dB (`count`: its readings).
fn spread_per_beacon(
    readings: &[SurveyReading],
    count: &[u64],
    residual: &dyn Fn(&SurveyReading) -> f64,
) -> Vec<f64> {
    let mut spread = vec![0.0; count.len()];
    for r in readings.iter().filter(|r| r.beacon < count.len()) {
        spread[r.beacon] += residual(r).powi(2);
    }
    for (s, &c) in spread.iter_mut().zip(count) {
        *s = (*s / c.max(1) as f64).sqrt();
    }
    spread
}

fn default_gap() -> f64 {
    0.5
}

fn default_correlation() -> f64 {
    crate::model::fusion::CORRELATION_S
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}

/// The residuals' integrated autocorrelation time and the mean gap between a beacon's
/// readings, s: per (recording, beacon) series in time
/// order, the correlation of residual pairs in lag bins of [`LAG_BIN_S`], summed while it
/// stays above [`CORRELATION_FLOOR`] (up to [`MAX_LAG_S`]): `τ = δ + 2·Σ ρ_b·Δ`, δ the mean
/// time between one beacon's readings. A stream of readings over time T is then worth T/τ
/// independent ones.
fn correlation_time(
    readings: &[SurveyReading],
    nb: usize,
    residual: &dyn Fn(&SurveyReading) -> f64,
) -> (f64, f64) {
    let mut series: std::collections::BTreeMap<(usize, usize), Vec<(f64, f64)>> =
        std::collections::BTreeMap::new();
    for r in readings.iter().filter(|r| r.beacon < nb) {
        series
            .entry((r.session, r.beacon))
            .or_default()
            .push((r.t_s, residual(r)));
    }
    let bins = (MAX_LAG_S / LAG_BIN_S) as usize;
    // Per bin: n, Σx, Σy, Σxx, Σyy, Σxy.
    let mut acc = vec![[0.0f64; 6]; bins];
    let (mut gaps, mut gap_n) = (0.0, 0.0);
    for s in series.values_mut() {
        s.sort_by(|a, b| a.0.total_cmp(&b.0));
        for w in s.windows(2) {
            gaps += w[1].0 - w[0].0;
            gap_n += 1.0;
        }
        for i in 0..s.len() {
            for j in i + 1..s.len() {
                let lag = s[j].0 - s[i].0;
                let b = (lag / LAG_BIN_S) as usize;
                if b >= bins {
                    break;
                }
                let (x, y) = (s[i].1, s[j].1);
                let a = &mut acc[b];
                a[0] += 1.0;
                a[1] += x;
                a[2] += y;
                a[3] += x * x;
                a[4] += y * y;
                a[5] += x * y;
            }
        }
    }
    let gap = if gap_n > 0.0 { gaps / gap_n } else { 0.0 };
    let mut tau = gap;
    for a in &acc {
        if a[0] < 30.0 {
            break;
        }
        let (mx, my) = (a[1] / a[0], a[2] / a[0]);
        let cov = a[5] / a[0] - mx * my;
        let (vx, vy) = (a[3] / a[0] - mx * mx, a[4] / a[0] - my * my);
        let rho = cov / (vx * vy).sqrt().max(1e-9);
        if rho < CORRELATION_FLOOR {
            break;
        }
        tau += 2.0 * rho * LAG_BIN_S;
    }
    (tau.clamp(0.1, MAX_LAG_S), gap)
}

/// Lag bins of the residuals' autocorrelation, s.
const LAG_BIN_S: f64 = 0.5;
/// The longest lag looked at, s.
const MAX_LAG_S: f64 = 20.0;
/// Correlations below this are taken as none (the estimate's own noise).
const CORRELATION_FLOOR: f64 = 0.05;

pub use crate::algo::walls::Walls;

/// Where a site's walls come from, in a site file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallsSpec {
    /// An occupancy grid (`.occ` or `.occ.gz`, the format of `ble_tracks/occ/`), or an image
    /// (PNG: light walkable, dark walls), relative to `assets/` or absolute.
    pub file: String,
    /// For an image: metres per pixel.
    #[serde(default)]
    pub m_per_px: Option<f64>,
    /// For an image: the map position of its bottom-left corner, (east, north) m.
    #[serde(default)]
    pub origin: (f64, f64),
    /// For an occupancy grid: the value that marks a walkable cell (1, as the format's
    /// description says; 0 for a grid written the other way round — check it against where
    /// recorded walks went).
    #[serde(default = "one")]
    pub walkable_cell: u8,
}

fn one() -> u8 {
    1
}

impl Walls {
    /// Reads walls as a site file gives them; errors name the file and line.
    pub fn load(spec: &WallsSpec) -> Result<Self, String> {
        let path = crate::site::find_asset(&spec.file)
            .ok_or_else(|| format!("walls: cannot find {}", spec.file))?;
        let name = path.display().to_string();
        let lower = name.to_ascii_lowercase();
        #[allow(clippy::case_sensitive_file_extension_comparisons)] // lower-cased above
        let occ = lower.ends_with(".occ") || lower.ends_with(".occ.gz");
        if occ {
            let bytes = crate::files::read_maybe_gz(&path)
                .map_err(|e| format!("cannot read {name}: {e}"))?;
            let text = String::from_utf8(bytes).map_err(|e| format!("{name}: not text: {e}"))?;
            return Self::from_occ(&text, &name, spec.walkable_cell);
        }
        let m_per_px = spec
            .m_per_px
            .filter(|m| m.is_finite() && *m > 0.0)
            .ok_or_else(|| format!("walls {name}: an image needs m_per_px > 0"))?;
        let img = image::open(&path)
            .map_err(|e| format!("cannot read {name}: {e}"))?
            .to_luma8();
        let (w, h) = (img.width() as usize, img.height() as usize);
        let mut walkable = vec![false; w * h];
        for (x, y, p) in img.enumerate_pixels() {
            let row_from_south = h - 1 - y as usize;
            walkable[row_from_south * w + x as usize] = p.0[0] >= 128;
        }
        Ok(Self::from_cells(spec.origin, m_per_px, (w, h), walkable))
    }
}
