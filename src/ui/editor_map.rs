//! The site editor's map: the floor plan at its scale, the beacons, walls and rooms as the
//! site holds them, what is being drawn; a click does what the tool in hand does, and a
//! beacon can be dragged with *Move*.

use egui::{Color32, RichText};
use egui_plot::{Line, MarkerShape, Plot, PlotPoint, PlotPoints, Points, Polygon, Text};

use super::editor::{Editor, Tool};
use super::map::{fitted, wheel_zoom, with_alpha};

/// How near a press must be to a beacon to drag it, points.
const GRAB_PT: f32 = 14.0;

/// Loads the floor plan's texture when the site's image changed.
fn texture(ctx: &egui::Context, e: &mut Editor) -> Option<(egui::TextureId, egui::Vec2)> {
    let image = e.doc.site().site.floor_plan.as_ref()?.image.clone();
    if e.texture.as_ref().is_none_or(|(i, _)| *i != image) {
        e.texture = Some((image.clone(), super::load_floor_plan(ctx, &image)));
    }
    match &e.texture {
        Some((_, Ok(t))) => Some((t.id(), t.size_vec2())),
        _ => None,
    }
}

/// The occupancy grid's walls as an image (loaded when the site's grid changed).
fn grid_image(ctx: &egui::Context, e: &mut Editor) {
    let Some(spec) = e.doc.site().site.walls.clone() else {
        e.walls_texture = None;
        return;
    };
    if e.walls_texture.as_ref().is_some_and(|(s, _)| *s == spec) {
        return;
    }
    let image = crate::model::survey::Walls::load(&spec).ok().map(|w| {
        let (cols, rows) = w.size;
        let mut pixels = vec![Color32::TRANSPARENT; cols * rows];
        for (k, walkable) in w.cells().iter().enumerate() {
            if !walkable {
                let (i, j) = (k % cols, k / cols);
                pixels[(rows - 1 - j) * cols + i] =
                    Color32::from_rgba_unmultiplied(120, 60, 30, 150);
            }
        }
        let img = egui::ColorImage::new([cols, rows], pixels);
        super::editor::GridImage {
            texture: ctx.load_texture("walls grid", img, egui::TextureOptions::NEAREST),
            origin: w.origin,
            size_m: (cols as f64 * w.cell_m, rows as f64 * w.cell_m),
        }
    });
    e.walls_texture = Some((spec, image));
}

/// The site's extent: plan, beacons, rooms and walls (and a 10 m square when empty).
fn extent(e: &Editor, px: Option<egui::Vec2>) -> egui_plot::PlotBounds {
    let s = &e.doc.site().site;
    let mut b = egui_plot::PlotBounds::NOTHING;
    if let (Some(f), Some(px)) = (&s.floor_plan, px) {
        b.extend_with(&PlotPoint::new(f.origin.0, f.origin.1));
        b.extend_with(&PlotPoint::new(
            f.origin.0 + f64::from(px.x) * f.m_per_px,
            f.origin.1 + f64::from(px.y) * f.m_per_px,
        ));
    }
    let points = s
        .beacons
        .iter()
        .map(|b| (b.east_m, b.north_m))
        .chain(s.rooms.iter().flat_map(|r| r.polygon.iter().copied()))
        .chain(s.wall_lines.iter().flatten().copied());
    for (x, y) in points {
        b.extend_with(&PlotPoint::new(x, y));
    }
    if !b.is_valid() {
        b = egui_plot::PlotBounds::from_min_max([0.0, 0.0], [10.0, 10.0]);
    }
    b
}

/// The editor's map.
pub fn map_ui(ui: &mut egui::Ui, e: &mut Editor) {
    let tex = texture(ui.ctx(), e);
    grid_image(ui.ctx(), e);
    super::editor_coverage::refresh(ui.ctx(), e, tex.map(|t| t.1));
    let fit = std::mem::take(&mut e.fit);
    let site = extent(e, tex.map(|t| t.1));
    let plot = Plot::new("site editor map")
        .data_aspect(1.0)
        .show_crosshair(true)
        .auto_bounds(egui::Vec2b::FALSE)
        .allow_scroll(false)
        .allow_drag(e.tool != Tool::Move);
    let shown = plot.show(ui, |p| {
        if fit {
            p.set_plot_bounds(fitted(&site, p.transform().frame().size()));
        }
        wheel_zoom(p);
        draw_site(p, e, tex);
        p.pointer_coordinate()
    });
    e.transform = Some(shown.transform);
    let r = &shown.response;
    let at = shown.inner.map(|q| (q.x, q.y));
    // Dragging a beacon with Move: grabbed on press near it, moved on release (one change).
    if e.tool == Tool::Move {
        if r.drag_started()
            && let Some(pos) = r.interact_pointer_pos()
        {
            let grab_m = f64::from(GRAB_PT)
                / f64::from(shown.transform.dpos_dvalue_x().abs().max(1e-6) as f32);
            let q = shown.transform.value_from_position(pos);
            if let Some(id) = e.beacon_near((q.x, q.y), grab_m) {
                e.dragging = Some((id, (q.x, q.y)));
                e.selected = Some(id);
            }
        }
        if let (Some((id, _)), Some(p)) = (e.dragging, at) {
            e.dragging = Some((id, p));
        }
        if r.drag_stopped()
            && let Some((id, p)) = e.dragging.take()
        {
            let moved = e
                .doc
                .move_beacon(id, p)
                .map(|()| format!("Beacon {id} moved to {:.2}, {:.2}.", p.0, p.1));
            e.said(moved);
            return;
        }
    }
    if r.clicked()
        && let Some(pos) = r.interact_pointer_pos()
    {
        let q = shown.transform.value_from_position(pos);
        e.click((q.x, q.y));
    }
}

/// The floor plan and the occupancy grid's walls.
fn draw_images(
    plot: &mut egui_plot::PlotUi<'_>,
    ed: &Editor,
    tex: Option<(egui::TextureId, egui::Vec2)>,
) {
    let held = &ed.doc.site().site;
    if let (Some(plan), Some((id, px))) = (&held.floor_plan, tex) {
        let size = egui::vec2(
            (f64::from(px.x) * plan.m_per_px) as f32,
            (f64::from(px.y) * plan.m_per_px) as f32,
        );
        let centre = PlotPoint::new(
            plan.origin.0 + f64::from(size.x) / 2.0,
            plan.origin.1 + f64::from(size.y) / 2.0,
        );
        plot.image(egui_plot::PlotImage::new("floor plan", id, centre, size));
    }
    if let Some((_, Some(g))) = &ed.walls_texture {
        let centre = PlotPoint::new(g.origin.0 + g.size_m.0 / 2.0, g.origin.1 + g.size_m.1 / 2.0);
        plot.image(egui_plot::PlotImage::new(
            "walls grid",
            g.texture.id(),
            centre,
            egui::vec2(g.size_m.0 as f32, g.size_m.1 as f32),
        ));
    }
}

/// The plan, rooms, walls, beacons and what is being drawn.
fn draw_site(
    plot: &mut egui_plot::PlotUi<'_>,
    ed: &Editor,
    tex: Option<(egui::TextureId, egui::Vec2)>,
) {
    draw_images(plot, ed, tex);
    // The survey's reach while one is taken (or has readings): the floor still to walk.
    if ed.tool == Tool::Survey || !ed.survey.taken.is_empty() {
        super::editor_coverage::draw(plot, ed);
    }
    let held = &ed.doc.site().site;
    for (i, r) in held.rooms.iter().enumerate() {
        let c = super::panels::room_color(Some(i));
        let pts: PlotPoints = r.polygon.iter().map(|&(x, y)| [x, y]).collect();
        plot.polygon(
            Polygon::new(format!("room {i}"), pts)
                .fill_color(with_alpha(c, 45))
                .stroke(egui::Stroke::new(1.5, with_alpha(c, 160))),
        );
        let (x, y) = r.middle();
        plot.text(Text::new(
            format!("room label {i}"),
            PlotPoint::new(x, y),
            RichText::new(format!("{} ({})", r.name, r.kind.label()))
                .small()
                .color(Color32::from_gray(60)),
        ));
    }
    for (i, w) in held.wall_lines.iter().enumerate() {
        let pts: PlotPoints = w.iter().map(|&(x, y)| [x, y]).collect();
        plot.line(
            Line::new(format!("wall {i}"), pts)
                .color(Color32::from_rgb(90, 60, 40))
                .width(3.0),
        );
    }
    for b in &held.beacons {
        let (x, y) = match ed.dragging {
            Some((id, q)) if id == b.id => q,
            _ => (b.east_m, b.north_m),
        };
        let selected = ed.selected == Some(b.id);
        plot.points(
            Points::new(format!("beacon {}", b.id), vec![[x, y]])
                .shape(MarkerShape::Square)
                .radius(if selected { 8.0 } else { 6.0 })
                .color(if selected {
                    Color32::from_rgb(30, 110, 200)
                } else {
                    Color32::DARK_GRAY
                }),
        );
        plot.text(Text::new(
            format!("beacon label {}", b.id),
            PlotPoint::new(x, y + 0.8),
            RichText::new(&b.name)
                .color(Color32::DARK_GRAY)
                .background_color(Color32::from_white_alpha(200)),
        ));
    }
    if !ed.drawing.is_empty() {
        let mut pts: Vec<[f64; 2]> = ed.drawing.iter().map(|&(x, y)| [x, y]).collect();
        if ed.tool == Tool::Room && pts.len() > 2 {
            pts.push(pts[0]);
        }
        let color = Color32::from_rgb(220, 90, 20);
        plot.line(
            Line::new("drawing", PlotPoints::from(pts.clone()))
                .color(color)
                .width(2.0),
        );
        plot.points(Points::new("drawing corners", pts).radius(4.0).color(color));
    }
}
