//! The day at a glance, as a PNG: a row per wearer with the day's counts/min as bars, one
//! pixel per minute, coloured by activity level (the GUI's colours), on a square-root scale so
//! that sitting (≈50) shows as well as running (≈2100); minutes never received are shaded pink, minutes the source does not cover hatched grey;
//! alerts are red marks over the time they lasted; each row says the day's figures in words.

use ab_glyph::{Font as _, FontRef, PxScale, ScaleFont as _, point};
use image::{Rgb, RgbImage};

use super::{DAY_MIN, DayReport, WearerDay};
use crate::algo::counts::Level;

const LEFT: u32 = 200;
const RIGHT: u32 = 24;
const TOP: u32 = 84;
const ROW: u32 = 160;
/// Wearers the chart draws at most (a flood of ids must not make a picture miles high); the
/// CSV files have them all.
pub const MAX_ROWS: usize = 40;
const BARS: u32 = 92;
const BOTTOM: u32 = 40;
/// Counts/min at the top of a row.
const FULL_SCALE: f64 = 2500.0;

const BG: Rgb<u8> = Rgb([255, 255, 255]);
const INK: Rgb<u8> = Rgb([30, 30, 30]);
const GRID: Rgb<u8> = Rgb([225, 225, 225]);
const NO_DATA: Rgb<u8> = Rgb([250, 228, 228]);
/// Minutes the source does not cover (before the log starts, after it ends, not yet come).
const NOT_RECORDED: Rgb<u8> = Rgb([236, 236, 236]);
const ALERT: Rgb<u8> = Rgb([210, 30, 30]);

fn level_rgb(l: Level) -> Rgb<u8> {
    match l {
        Level::Sitting => Rgb([0x7f, 0x8c, 0x9d]),
        Level::Walking => Rgb([0x2e, 0xa0, 0x43]),
        Level::Running => Rgb([0xe0, 0x6c, 0x00]),
    }
}

struct Canvas<'f> {
    img: RgbImage,
    /// The shipped font, then the system's for other scripts ([`crate::fonts`]).
    fonts: Vec<FontRef<'f>>,
}

impl Canvas<'_> {
    fn rect(&mut self, x: u32, y: u32, width: u32, height: u32, color: Rgb<u8>) {
        let (iw, ih) = self.img.dimensions();
        for yy in y..(y + height).min(ih) {
            for xx in x..(x + width).min(iw) {
                self.img.put_pixel(xx, yy, color);
            }
        }
    }

    /// Draws `text` with its baseline at `y`; returns the x after it.
    fn text(&mut self, x: f32, y: f32, size: f32, color: Rgb<u8>, text: &str) -> f32 {
        let scale = PxScale::from(size);
        let mut pen = x;
        let mut prev = None;
        let (iw, ih) = self.img.dimensions();
        for ch in text.chars() {
            // The first font that has the letter (else the shipped one's box).
            let which = self
                .fonts
                .iter()
                .position(|f| f.glyph_id(ch).0 != 0)
                .unwrap_or(0);
            let font = &self.fonts[which];
            let scaled = font.as_scaled(scale);
            let id = font.glyph_id(ch);
            if let Some((before, p)) = prev
                && before == which
            {
                pen += scaled.kern(p, id);
            }
            let glyph = id.with_scale_and_position(scale, point(pen, y));
            pen += scaled.h_advance(id);
            prev = Some((which, id));
            let Some(outline) = font.outline_glyph(glyph) else {
                continue;
            };
            let bounds = outline.px_bounds();
            let img = &mut self.img;
            outline.draw(|gx, gy, cov| {
                let px = bounds.min.x as i64 + i64::from(gx);
                let py = bounds.min.y as i64 + i64::from(gy);
                if px < 0 || py < 0 || px >= i64::from(iw) || py >= i64::from(ih) {
                    return;
                }
                let p = img.get_pixel_mut(px as u32, py as u32);
                for k in 0..3 {
                    let v = f32::from(p.0[k]) * (1.0 - cov) + f32::from(color.0[k]) * cov;
                    p.0[k] = v.round().clamp(0.0, 255.0) as u8;
                }
            });
        }
        pen
    }
}

/// Renders the report's chart as PNG bytes.
pub fn png(report: &DayReport) -> Result<Vec<u8>, String> {
    let mut fonts = vec![
        FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT)
            .map_err(|e| format!("font: {e}"))?,
    ];
    fonts.extend(
        crate::fonts::fallbacks()
            .iter()
            .filter_map(crate::fonts::Fallback::face),
    );
    let shown = report.wearers.len().min(MAX_ROWS);
    let more = report.wearers.len() - shown;
    let rows = u32::try_from(shown.max(1) + usize::from(more > 0)).unwrap_or(1);
    let day_min = report.minutes_in_day().max(DAY_MIN) as u32;
    let width = LEFT + day_min + RIGHT;
    let height = TOP + rows * ROW + BOTTOM;
    let mut c = Canvas {
        img: RgbImage::from_pixel(width, height, BG),
        fonts,
    };
    c.text(
        16.0,
        34.0,
        26.0,
        INK,
        &format!(
            "pns-station · day report {} ({}, UTC{})",
            report.date(),
            report.zone.name(),
            report.zone.offset_label(report.day_start_s)
        ),
    );
    legend(&mut c, 16.0, 64.0);
    if report.wearers.is_empty() {
        c.text(
            LEFT as f32,
            (TOP + 40) as f32,
            18.0,
            INK,
            "No wearers in this log.",
        );
    }
    for (i, w) in report.wearers.iter().take(MAX_ROWS).enumerate() {
        let y = TOP + i as u32 * ROW;
        row(&mut c, report, w, y);
    }
    if more > 0 {
        c.text(
            LEFT as f32,
            (TOP + shown as u32 * ROW + 40) as f32,
            18.0,
            INK,
            &format!("… and {more} more wearers: see the CSV files of this report."),
        );
    }
    // Hours along the bottom.
    let axis_y = TOP + rows * ROW;
    let hours = report.minutes_in_day() as u32 / 60;
    // Every third hour, and the day's end (25 hours on the day the clocks go back).
    for h in (0..=hours)
        .step_by(3)
        .chain((!hours.is_multiple_of(3)).then_some(hours))
    {
        let x = LEFT + h * 60;
        // The hour the local clock shows there (on a day the clocks change, 03:00 may be
        // two hours after 00:00).
        let t = report.day_start_s + f64::from(h) * 3600.0;
        let label = if h == hours {
            "24:00".to_owned()
        } else {
            report.hm(t)
        };
        c.rect(x.min(width - 1), axis_y, 1, 6, INK);
        c.text(x as f32 - 16.0, (axis_y + 24) as f32, 14.0, INK, &label);
    }
    let mut out = Vec::new();
    image::DynamicImage::ImageRgb8(c.img)
        .write_to(&mut std::io::Cursor::new(&mut out), image::ImageFormat::Png)
        .map_err(|e| format!("png: {e}"))?;
    Ok(out)
}

fn legend(c: &mut Canvas<'_>, x: f32, y: f32) {
    let mut x = x;
    for (label, color) in [
        (Level::Sitting.shown(), level_rgb(Level::Sitting)),
        ("walking", level_rgb(Level::Walking)),
        ("running", level_rgb(Level::Running)),
        ("nothing received", NO_DATA),
        ("not recorded", NOT_RECORDED),
        ("alert", ALERT),
    ] {
        c.rect(x as u32, (y - 11.0) as u32, 14, 12, color);
        x = c.text(x + 20.0, y, 15.0, INK, label) + 22.0;
    }
    c.text(
        x + 10.0,
        y,
        15.0,
        Rgb([110, 110, 110]),
        "bars: counts/min, square-root scale to 2500",
    );
}

fn row(canvas: &mut Canvas<'_>, report: &DayReport, w: &WearerDay, row_y: u32) {
    let base = row_y + ROW - 22;
    let top = base - BARS;
    canvas.text(16.0, (row_y + 34) as f32, 20.0, INK, &w.name);
    canvas.text(
        16.0,
        (row_y + 56) as f32,
        14.0,
        Rgb([90, 90, 90]),
        &format!("id {}", w.id),
    );
    let inactive = w.longest_inactive.map_or_else(
        || "no inactive stretch".to_owned(),
        |(n, t)| format!("longest inactive {n} min from {}", report.hm(t)),
    );
    let words = format!(
        "{} steps · {:.0} m · active {} min (walking {}, running {}) · {inactive} · {} alert{}",
        w.steps,
        w.distance_m,
        w.active_min,
        w.minutes[1],
        w.minutes[2],
        w.alerts,
        if w.alerts == 1 { "" } else { "s" }
    );
    canvas.text(LEFT as f32, (row_y + 24) as f32, 15.0, INK, &words);
    // Hour grid.
    for h in 0..=report.minutes_in_day() as u32 / 60 {
        canvas.rect(LEFT + h * 60, top, 1, BARS, GRID);
    }
    for (m, minute) in w.by_minute.iter().enumerate() {
        let col = LEFT + m as u32;
        match minute {
            None if !report.recorded(report.day_start_s + m as f64 * 60.0) => {
                // Hatched: every other pixel, so it reads as "no record", not as a colour.
                for y in (top..base).step_by(2) {
                    canvas.rect(col, y + (m as u32 % 2), 1, 1, NOT_RECORDED);
                }
            }
            None => canvas.rect(col, top, 1, BARS, NO_DATA),
            Some(r) => {
                let f = (f64::from(r.counts) / FULL_SCALE).clamp(0.0, 1.0).sqrt();
                let h = ((f * f64::from(BARS)).round() as u32).max(1);
                canvas.rect(col, base - h, 1, h, level_rgb(r.level));
            }
        }
    }
    canvas.rect(LEFT, base, report.minutes_in_day() as u32, 1, INK);
    // Alerts: a red bar over the time each lasted (to the day's end if it goes on), and a
    // tick where it was raised.
    let day_end = report.day_end_s;
    let mut label_end = [0.0f32; 2];
    for (_, a) in report
        .alerts
        .iter()
        .filter(|(_, a)| a.subject.wearer() == Some(w.id))
    {
        let from = ((a.raised_s - report.day_start_s) / 60.0).max(0.0) as u32;
        let to = ((a.cleared_s.unwrap_or(day_end).min(day_end) - report.day_start_s) / 60.0)
            .max(0.0) as u32;
        canvas.rect(
            LEFT + from,
            top - 8,
            (to.saturating_sub(from)).max(2),
            5,
            ALERT,
        );
        canvas.rect(LEFT + from, top - 12, 2, 12 + BARS, ALERT);
        // Labels that would overlap the one before go a line lower, inside the bars; one with
        // room on neither line is left to its tick (the alerts CSV lists every alert).
        let x = (LEFT + from + 4) as f32;
        let Some(line) = (0..2).find(|l| x >= label_end[*l]) else {
            continue;
        };
        let y = if line == 0 { top - 12 } else { top + 10 };
        label_end[line] = canvas.text(x, y as f32, 12.0, ALERT, a.kind.label()) + 4.0;
    }
}
