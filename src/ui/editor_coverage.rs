//! The site editor's survey coverage on its map: the floor no reading has reached yet
//! ([`crate::config::site_doc::coverage`]) shaded red and what readings reached green, the
//! spots read as dots, the path being walked as a line through its waypoints. Worked out again only when the readings or the
//! rooms change.

use egui::Color32;
use egui_plot::{Line, PlotPoint, PlotPoints, Points};

use super::editor::{Editor, GridImage};
use crate::config::site_doc::coverage::{Coverage, coverage};

/// The coverage shown: what it was worked out from, the figures, the image.
pub struct Shown {
    key: u64,
    /// The floor's cells and which were not surveyed.
    pub coverage: Coverage,
    image: Option<GridImage>,
}

/// What the coverage depends on: the readings, the rooms, the site's own survey, the plan.
fn key(e: &Editor, plan_px: Option<egui::Vec2>) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    e.survey.taken.len().hash(&mut h);
    let s = &e.doc.site().site;
    for r in &s.rooms {
        for (x, y) in &r.polygon {
            x.to_bits().hash(&mut h);
            y.to_bits().hash(&mut h);
        }
    }
    s.survey.as_ref().map(|v| v.readings).hash(&mut h);
    plan_px.map(|p| (p.x.to_bits(), p.y.to_bits())).hash(&mut h);
    h.finish()
}

/// Works the coverage out again when what it depends on changed.
pub fn refresh(ctx: &egui::Context, e: &mut Editor, plan_px: Option<egui::Vec2>) {
    let wanted = key(e, plan_px);
    if e.coverage.as_ref().is_some_and(|c| c.key == wanted) {
        return;
    }
    let c = coverage(
        e.doc.site(),
        e.survey.taken.iter().map(|t| t.at),
        plan_px.map(|p| (f64::from(p.x), f64::from(p.y))),
    );
    let (cols, rows) = c.size;
    let image = (cols * rows > 0).then(|| {
        let mut pixels = vec![Color32::TRANSPARENT; cols * rows];
        for (k, cell) in c.cells.iter().enumerate() {
            let (i, j) = (k % cols, k / cols);
            pixels[(rows - 1 - j) * cols + i] = match cell {
                Some(true) => Color32::from_rgba_unmultiplied(220, 40, 40, 70),
                Some(false) => Color32::from_rgba_unmultiplied(40, 170, 70, 60),
                None => Color32::TRANSPARENT,
            };
        }
        let cell = crate::model::survey_map::CELL_M;
        GridImage {
            texture: ctx.load_texture(
                "survey coverage",
                egui::ColorImage::new([cols, rows], pixels),
                egui::TextureOptions::NEAREST,
            ),
            origin: (c.origin.0 - cell / 2.0, c.origin.1 - cell / 2.0),
            size_m: (cols as f64 * cell, rows as f64 * cell),
        }
    });
    e.coverage = Some(Shown {
        key: wanted,
        coverage: c,
        image,
    });
}

/// Draws the floor not surveyed, the spots read and the walk's path.
pub fn draw(plot: &mut egui_plot::PlotUi<'_>, e: &Editor) {
    if let Some(Shown { image: Some(g), .. }) = &e.coverage {
        let centre = PlotPoint::new(g.origin.0 + g.size_m.0 / 2.0, g.origin.1 + g.size_m.1 / 2.0);
        plot.image(egui_plot::PlotImage::new(
            "not surveyed",
            g.texture.id(),
            centre,
            egui::vec2(g.size_m.0 as f32, g.size_m.1 as f32),
        ));
    }
    let mut spots: Vec<[f64; 2]> = Vec::new();
    let mut last = None;
    for t in &e.survey.taken {
        // One dot a spot (a point's readings share theirs; a walk's are apart).
        let q = [
            (t.at.0 * 10.0).round() / 10.0,
            (t.at.1 * 10.0).round() / 10.0,
        ];
        if last != Some(q) {
            spots.push(q);
            last = Some(q);
        }
    }
    let color = Color32::from_rgb(30, 110, 200);
    if !spots.is_empty() {
        plot.points(Points::new("surveyed", spots).radius(2.0).color(color));
    }
    if let Some(w) = &e.survey.walk {
        let path: Vec<[f64; 2]> = w.waypoints.iter().map(|(p, _)| [p.0, p.1]).collect();
        // A line a leg (a path of three points or more was drawn filled).
        for (k, leg) in path.windows(2).enumerate() {
            plot.line(
                Line::new(format!("walk leg {k}"), PlotPoints::from(leg.to_vec()))
                    .color(color)
                    .width(2.0),
            );
        }
        plot.points(Points::new("waypoints", path).radius(4.0).color(color));
    }
}
