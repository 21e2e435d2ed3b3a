//! The site map: the floor plan, beacons, every wearer's corrected and dead-reckoned track,
//! the true path beside a log that has one, and the site's radio in a line.

use egui::Color32;
use egui_plot::{Arrows, Line, MarkerShape, Plot, PlotPoint, PlotPoints, Points};

use super::map_labels;
use super::panels::wearer_color;
use super::{Session, View};
use crate::model::WearerState;

/// The site map.
pub fn map_ui(ui: &mut egui::Ui, session: &Session, view: &mut View) {
    super::map_header::map_header(ui, session, view);
    map_plot(ui, session, view);
}

fn map_plot(ui: &mut egui::Ui, session: &Session, view: &mut View) {
    let texture = floor_plan_texture(session, view);
    let Some(st) = session.feed.station() else {
        return;
    };
    let now = session.feed.now_unix_s();
    let since = if view.persisted.track_minutes == 0 {
        st.zone().day_start(now)
    } else {
        now - 60.0 * f64::from(view.persisted.track_minutes)
    };
    let selected = view.persisted.selected;
    let follow = view.persisted.follow;
    let center_on = view.center_on.take();
    let show_raw = view.persisted.show_raw;
    let show_truth = view.persisted.show_truth;
    let truth = session.feed.truth();
    let site = site_bounds(st, texture.as_ref());
    let fit = std::mem::take(&mut view.fit_map) && site.is_valid();
    // A corrected track is drawn once it reaches the time shown, or the map would put the
    // wearer where a correction not yet run leaves them: meanwhile plain dead reckoning, and
    // the map says so.
    let plot = Plot::new("map")
        .data_aspect(1.0)
        .show_crosshair(false)
        .auto_bounds(egui::Vec2b::FALSE)
        // The wheel zooms about the pointer (as map users expect); a drag pans.
        .allow_scroll(false);
    let mut dots = Vec::new();
    let shown = plot.show(ui, |p| {
        if let Some((fp, id, px)) = &texture {
            p.image(floor_plan_image(fp, *id, *px));
        }
        if fit {
            p.set_plot_bounds(fitted(&site, p.transform().frame().size()));
        }
        rooms_on_map(p, st);
        wheel_zoom(p);
        let beacons = beacons_on_map(p, st, selected);
        if let Some(truth) = truth.filter(|_| show_truth) {
            for id in st.wearers.keys() {
                let pts: PlotPoints = truth
                    .between(*id, since, now)
                    .iter()
                    .map(|q| [q.1, q.2])
                    .collect();
                p.line(
                    Line::new(format!("true path {id}"), pts)
                        .color(Color32::from_gray(95))
                        .width(1.5),
                );
            }
        }
        for (k, (id, w)) in st.wearers.iter().enumerate() {
            let view = MapView {
                since,
                fusion: session
                    .tracks
                    .get(*id)
                    .filter(|_| session.corrected_ready(*id)),
                now,
                selected: selected == Some(*id),
                rotation_deg: st.rotation_deg,
                show_raw,
            };
            let (at, bounds) = wearer_on_map(p, k, *id, w, &view);
            if (follow && selected == Some(*id)) || center_on == Some(*id) {
                p.set_plot_bounds(bounds);
            }
            dots.push((*id, k, at));
        }
        // Names last, over every line and mark.
        labels_on_map(p, session, st, std::mem::take(&mut dots), beacons, selected)
    });
    view.map_labels = shown.inner;
    let b = shown.transform.bounds();
    view.map_bounds = Some([b.min()[0], b.min()[1], b.max()[0], b.max()[1]]);
    view.map_rect = Some(shown.response.rect);
    progress_hint(ui, session, shown.response.rect);
}

/// The names of residents, beacons and rooms, placed on the screen as the bounds now are.
fn labels_on_map(
    p: &mut egui_plot::PlotUi<'_>,
    session: &Session,
    st: &crate::model::Station,
    dots: Vec<(u16, usize, PlotPoint)>,
    beacons: Vec<(PlotPoint, String)>,
    selected: Option<u16>,
) -> map_labels::Drawn {
    let t = *p.transform();
    let dots: Vec<map_labels::Dot> = dots
        .into_iter()
        .map(|(id, k, at)| map_labels::Dot {
            name: st.wearers[&id].config.name.clone(),
            color: wearer_color(k),
            at: t.position_from_point(&at),
            radius: if selected == Some(id) { 7.0 } else { 5.0 },
            selected: selected == Some(id),
            room: session
                .presence(id)
                .and_then(|p| p.current())
                .and_then(|v| v.sure_room().flatten()),
        })
        .collect();
    let beacons: Vec<(egui::Pos2, String)> = beacons
        .into_iter()
        .map(|(at, text)| (t.position_from_point(&at), text))
        .collect();
    let rooms: Vec<(egui::Rect, String)> = st
        .rooms
        .iter()
        .filter_map(|r| {
            let mut b = egui::Rect::NOTHING;
            for &(e, n) in &r.polygon {
                b.extend_with(t.position_from_point(&PlotPoint::new(e, n)));
            }
            b.is_positive().then(|| (b, r.name.clone()))
        })
        .collect();
    map_labels::draw(p, &dots, &beacons, &rooms)
}

/// What *Fit site* shows: every beacon, every wearer's start and the whole floor plan (not
/// every room: a garden around the building would make the building small).
fn site_bounds(
    st: &crate::model::Station,
    texture: Option<&(crate::model::FloorPlan, egui::TextureId, egui::Vec2)>,
) -> egui_plot::PlotBounds {
    let mut site = egui_plot::PlotBounds::NOTHING;
    for b in st.beacons.values().filter_map(|b| b.config.as_ref()) {
        site.extend_with(&PlotPoint::new(b.east_m, b.north_m));
    }
    for w in st.wearers.values() {
        site.extend_with(&PlotPoint::new(w.config.start.0, w.config.start.1));
    }
    // The whole floor plan is the site too (rooms no beacon stands in).
    if let Some((fp, _, px)) = texture {
        let c = image_center(fp, *px);
        let half = (
            f64::from(px.x) * fp.m_per_px / 2.0,
            f64::from(px.y) * fp.m_per_px / 2.0,
        );
        site.extend_with(&PlotPoint::new(c.x - half.0, c.y - half.1));
        site.extend_with(&PlotPoint::new(c.x + half.0, c.y + half.1));
    }
    site
}

/// "Computing corrected tracks … N %" over the map's corner, while they are (the app asks
/// for frames meanwhile).
fn progress_hint(ui: &egui::Ui, session: &Session, r: egui::Rect) {
    if let Some(done) = session.tracks_progress() {
        egui::Area::new(egui::Id::unique("tracks-progress"))
            .fixed_pos(r.left_top() + egui::vec2(60.0, 10.0))
            .interactable(false)
            .show(ui.ctx(), |ui| {
                egui::Frame::popup(ui.style()).show(ui, |ui| {
                    ui.label(format!(
                        "Computing corrected tracks … {:.0} % (plain dead reckoning meanwhile)",
                        done * 100.0
                    ));
                });
            });
    }
}

/// Bounds showing all of `site` with a margin in a plot `size` points big, at one metre
/// east as long as one north: the narrower side sets the scale, so nothing is cut off.
pub(super) fn fitted(site: &egui_plot::PlotBounds, px: egui::Vec2) -> egui_plot::PlotBounds {
    let (min, max) = (site.min(), site.max());
    let margin = 2.0;
    let (w, h) = (
        (max[0] - min[0]).max(1.0) + 2.0 * margin,
        (max[1] - min[1]).max(1.0) + 2.0 * margin,
    );
    let aspect = f64::from(px.x.max(1.0)) / f64::from(px.y.max(1.0));
    let (w, h) = if w / h > aspect {
        (w, w / aspect)
    } else {
        (h * aspect, h)
    };
    let c = [f64::midpoint(min[0], max[0]), f64::midpoint(min[1], max[1])];
    egui_plot::PlotBounds::from_min_max(
        [c[0] - w / 2.0, c[1] - h / 2.0],
        [c[0] + w / 2.0, c[1] + h / 2.0],
    )
}

/// The mouse wheel zooms about the pointer (Ctrl + wheel, and pinching, zoom as the plot
/// does).
pub(super) fn wheel_zoom(p: &mut egui_plot::PlotUi<'_>) {
    if !p.response().contains_pointer() {
        return;
    }
    let dy = p.ctx().input(|i| i.smooth_scroll_delta.y);
    if dy != 0.0 {
        p.zoom_bounds_around_hovered(egui::Vec2::splat((dy / 200.0).exp()));
    }
}

/// The site's rooms: a faint fill and outline each (their names are placed with the
/// other labels).
fn rooms_on_map(p: &mut egui_plot::PlotUi<'_>, st: &crate::model::Station) {
    for (i, r) in st.rooms.iter().enumerate() {
        let c = super::panels::room_color(Some(i));
        let pts: PlotPoints = r.polygon.iter().map(|&(e, n)| [e, n]).collect();
        p.polygon(
            egui_plot::Polygon::new(format!("room {}", r.name), pts)
                .fill_color(with_alpha(c, 40))
                .stroke(egui::Stroke::new(1.0, with_alpha(c, 120))),
        );
    }
}

/// The beacons: where each is and its name (with the RSSI at which it last heard the
/// selected wearer), to place over everything else.
fn beacons_on_map(
    p: &mut egui_plot::PlotUi<'_>,
    st: &crate::model::Station,
    selected: Option<u16>,
) -> Vec<(PlotPoint, String)> {
    let mut labels = Vec::new();
    for (id, b) in &st.beacons {
        let Some(c) = &b.config else { continue };
        p.points(
            Points::new(format!("beacon {id}"), vec![[c.east_m, c.north_m]])
                .shape(MarkerShape::Square)
                .radius(6.0)
                .color(Color32::DARK_GRAY),
        );
        let mut label = c.name.clone();
        if let Some((rssi, _)) = selected.and_then(|w| b.rssi.get(&w)) {
            label = format!("{label}\n{rssi} dBm");
        }
        labels.push((PlotPoint::new(c.east_m, c.north_m), label));
    }
    labels
}

/// The floor plan's texture (loaded by the app before drawing).
fn floor_plan_texture(
    session: &Session,
    view: &View,
) -> Option<(crate::model::FloorPlan, egui::TextureId, egui::Vec2)> {
    let plan = session
        .feed
        .station()
        .and_then(|st| st.floor_plan.clone())?;
    match &view.floor_texture {
        Some((image, Ok(t))) if *image == plan.image => Some((plan, t.id(), t.size_vec2())),
        _ => None,
    }
}

/// The middle of the floor plan on the map, m.
fn image_center(fp: &crate::model::FloorPlan, px: egui::Vec2) -> PlotPoint {
    PlotPoint::new(
        fp.origin.0 + f64::from(px.x) * fp.m_per_px / 2.0,
        fp.origin.1 + f64::from(px.y) * fp.m_per_px / 2.0,
    )
}

/// The floor plan placed on the map at its scale and origin.
fn floor_plan_image(
    fp: &crate::model::FloorPlan,
    id: egui::TextureId,
    px: egui::Vec2,
) -> egui_plot::PlotImage {
    let extent = egui::vec2(
        (f64::from(px.x) * fp.m_per_px) as f32,
        (f64::from(px.y) * fp.m_per_px) as f32,
    );
    egui_plot::PlotImage::new("floor plan", id, image_center(fp, px), extent)
}

/// One wearer on the map: the fading track since `since`, the position, the heading arrow and
/// the name. Returns the bounds that keep the wearer in the middle (for "follow").
/// What of a wearer the map draws.
struct MapView<'a> {
    since: f64,
    /// The time shown, Unix s.
    now: f64,
    fusion: Option<&'a crate::app::tracks::Corrected>,
    selected: bool,
    rotation_deg: f64,
    show_raw: bool,
}

pub(super) fn with_alpha(c: Color32, alpha: u8) -> Color32 {
    Color32::from_rgba_unmultiplied(c.r(), c.g(), c.b(), alpha)
}

/// Track points nearer than this to the last one drawn are left out of the drawing, m.
const MIN_SEPARATION_M: f64 = 0.25;

/// A track since `since`, older parts fading in four segments; long tracks are thinned for
/// drawing only.
fn draw_track(
    plot: &mut egui_plot::PlotUi<'_>,
    name: &str,
    track: &[(f64, f64, f64)],
    since: f64,
    color: Color32,
    width: f32,
    style: egui_plot::LineStyle,
) {
    let start = track.partition_point(|q| q.0 < since);
    let part = &track[start..];
    let len = part.len();
    for seg in 0..4 {
        let (a, b) = (len * seg / 4, (len * (seg + 1) / 4 + 1).min(len));
        if b <= a + 1 {
            continue;
        }
        let stride = ((b - a) / 250).max(1);
        // Points closer than a few centimetres to the last one drawn add nothing visible (a
        // still wearer's corrected estimate trembles about one place).
        let mut last = [f64::NAN, f64::NAN];
        let pts: PlotPoints = part[a..b]
            .iter()
            .step_by(stride)
            .map(|q| [q.1, q.2])
            .filter(|p| {
                let keep = !((p[0] - last[0]).abs() < MIN_SEPARATION_M
                    && (p[1] - last[1]).abs() < MIN_SEPARATION_M);
                if keep {
                    last = *p;
                }
                keep
            })
            .chain(std::iter::once([part[b - 1].1, part[b - 1].2]))
            .collect();
        let alpha = [60u8, 110, 170, 255][seg];
        let faded = with_alpha(color, (u16::from(alpha) * u16::from(color.a()) / 255) as u8);
        plot.line(
            Line::new(name.to_owned(), pts)
                .color(faded)
                .width(width)
                .style(style),
        );
    }
}

/// Where beacon passes pulled the estimate back: a ring at the corrected place and the pull
/// as a line from where the estimate was (the newest few; more for the selected wearer).
fn marks_on_map(
    plot: &mut egui_plot::PlotUi<'_>,
    id: u16,
    f: &crate::app::tracks::Corrected,
    view: &MapView<'_>,
    color: Color32,
) {
    let fixes = f.fixes_until(view.now);
    let from = fixes.partition_point(|x| x.t_s < view.since);
    let marks = &fixes[from..];
    let keep = if view.selected { 150 } else { 15 };
    let marks = &marks[marks.len().saturating_sub(keep)..];
    if !marks.is_empty() {
        for x in marks {
            plot.line(
                Line::new(
                    format!("pull {id}"),
                    vec![[x.from.east_m, x.from.north_m], [x.to.east_m, x.to.north_m]],
                )
                .color(color)
                .width(1.0),
            );
        }
        plot.points(
            Points::new(
                format!("beacon pass {id}"),
                marks
                    .iter()
                    .map(|x| [x.to.east_m, x.to.north_m])
                    .collect::<Vec<_>>(),
            )
            .shape(MarkerShape::Circle)
            .filled(false)
            .radius(4.0)
            .color(color),
        );
    }
}

fn wearer_on_map(
    plot: &mut egui_plot::PlotUi<'_>,
    index: usize,
    id: u16,
    w: &WearerState,
    view: &MapView<'_>,
) -> (PlotPoint, egui_plot::PlotBounds) {
    let color = wearer_color(index);
    let width = if view.selected { 2.5 } else { 1.5 };
    let corrected = view.fusion;
    // Beside a correction, only the selected wearer's plain dead reckoning is drawn (twenty
    // dashed tracks are clutter, and slow to draw).
    if corrected.is_none() || (view.show_raw && view.selected) {
        // With a correction beside it, the plain dead reckoning is a thin dashed line.
        let (c, wd, style) = if corrected.is_some() {
            (
                with_alpha(color, 150),
                1.0,
                egui_plot::LineStyle::dashed_dense(),
            )
        } else {
            (color, width, egui_plot::LineStyle::Solid)
        };
        draw_track(
            plot,
            &format!("dead reckoning {id}"),
            &w.track,
            view.since,
            c,
            wd,
            style,
        );
    }
    if let Some(f) = corrected {
        draw_track(
            plot,
            &format!("track {id}"),
            f.track_until(view.now),
            view.since,
            color,
            width,
            egui_plot::LineStyle::Solid,
        );
        marks_on_map(plot, id, f, view, color);
    }
    let at = corrected.map_or_else(|| w.position(), |f| f.position_at(view.now));
    let (east, north) = (at.east_m, at.north_m);
    plot.points(
        Points::new(w.config.name.clone(), vec![[east, north]])
            .radius(if view.selected { 7.0 } else { 5.0 })
            .color(color)
            .filled(true),
    );
    if let Some(h) = w.heading_deg() {
        let map_h = (h - view.rotation_deg).to_radians();
        plot.arrows(
            Arrows::new(
                format!("heading {id}"),
                vec![[east, north]],
                vec![[east + 1.5 * map_h.sin(), north + 1.5 * map_h.cos()]],
            )
            .color(color),
        );
    }
    (
        PlotPoint::new(east, north),
        egui_plot::PlotBounds::from_min_max(
            [east - 15.0, north - 15.0],
            [east + 15.0, north + 15.0],
        ),
    )
}
