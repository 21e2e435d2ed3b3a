//! The site editor's frame cost, headless (logic, layout and tessellation; no GPU):
//! `cargo run --release --example editor_bench`.
//!
//! A site of 20 beacons, 200 wall segments (40 walls of five) and 30 zones on the care-home
//! floor plan, the editor open on it at 1400 × 880 points: 300 frames with the pointer
//! moving over the map, then 300 with a room being drawn (its corners following clicks).
//! Prints one JSON object with the median, p99 and max frame time of each.

use std::time::Instant;

use pns_station::app::Feed;
use pns_station::config::site_doc::{SiteDoc, empty_site};
use pns_station::sim::scenario::FloorPlan;
use pns_station::ui::{App, Command, Persisted};

fn stats(mut v: Vec<f64>) -> serde_json::Value {
    v.sort_by(f64::total_cmp);
    let p = |q: f64| v[((v.len() as f64 - 1.0) * q) as usize];
    serde_json::json!({"median_ms": p(0.5), "p99_ms": p(0.99), "max_ms": p(1.0)})
}

fn frame(ctx: &egui::Context, app: &mut App, t: f64, events: Vec<egui::Event>) -> f64 {
    let input = egui::RawInput {
        screen_rect: Some(egui::Rect::from_min_size(
            egui::Pos2::ZERO,
            egui::vec2(1400.0, 880.0),
        )),
        time: Some(t),
        events,
        ..egui::RawInput::default()
    };
    let start = Instant::now();
    let out = ctx.run_ui(input, |ui| {
        app.step_core(ui);
        app.ui(ui);
    });
    let prims = ctx.tessellate(out.shapes, out.pixels_per_point);
    std::hint::black_box(prims);
    start.elapsed().as_secs_f64() * 1000.0
}

/// The site: 20 beacons on a grid, 40 walls of five segments, 30 rooms of 4 × 3 m.
fn big_site(path: &std::path::Path) -> SiteDoc {
    let mut s = empty_site("bench");
    s.site.floor_plan = Some(FloorPlan {
        image: "floorplans/care-home.png".into(),
        m_per_px: 0.1,
        origin: (-1.0, -1.0),
    });
    let mut doc = SiteDoc::of(path, s);
    for k in 0..20u16 {
        let p = (f64::from(k % 5) * 9.0 + 2.0, f64::from(k / 5) * 5.0 + 1.0);
        doc.add_beacon(p, None, None).expect("beacon");
    }
    for k in 0..40 {
        let y = f64::from(k) * 0.5;
        let line: Vec<(f64, f64)> = (0..6)
            .map(|i| (f64::from(i) * 8.0, y + f64::from(i % 2) * 0.2))
            .collect();
        doc.add_wall(line).expect("wall");
    }
    for k in 0..30 {
        let (x, y) = (f64::from(k % 10) * 4.0, f64::from(k / 10) * 3.0 + 10.0);
        doc.add_room(
            &format!("Room {k}"),
            pns_station::algo::rooms::RoomKind::Room,
            vec![(x, y), (x + 4.0, y), (x + 4.0, y + 3.0), (x, y + 3.0)],
        )
        .expect("room");
    }
    doc.save().expect("saved");
    doc
}

fn main() {
    let dir = std::env::temp_dir().join("pns-editor-bench");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    big_site(&dir.join("site.ron"));
    let mut app = App::new(
        Persisted::default(),
        Feed::None("bench".into()),
        dir.join("wearers.ron"),
    );
    let ctx = egui::Context::default();
    let mut t = 0.0;
    // Open the editor (a frame applies the command), and let it settle.
    for _ in 0..10 {
        app.commands.push(Command::EditSite);
        frame(&ctx, &mut app, t, Vec::new());
        t += 1.0 / 60.0;
        if app.editor.is_some() {
            break;
        }
    }
    assert!(app.editor.is_some(), "the editor opened");
    for _ in 0..30 {
        frame(&ctx, &mut app, t, Vec::new());
        t += 1.0 / 60.0;
    }
    let mut hover = Vec::new();
    for k in 0..300 {
        let pos = egui::pos2(700.0 + (f64::from(k) * 0.7).sin() as f32 * 200.0, 450.0);
        hover.push(frame(
            &ctx,
            &mut app,
            t,
            vec![egui::Event::PointerMoved(pos)],
        ));
        t += 1.0 / 60.0;
    }
    if let Some(e) = &mut app.editor {
        e.use_tool(pns_station::ui::editor::Tool::Room);
    }
    let mut drawing = Vec::new();
    for k in 0..300 {
        if let Some(e) = &mut app.editor
            && k % 30 == 0
        {
            e.click((f64::from(k / 30) * 2.0, 25.0 + f64::from(k % 60) / 30.0));
        }
        let pos = egui::pos2(600.0 + f64::from(k % 50) as f32 * 4.0, 400.0);
        drawing.push(frame(
            &ctx,
            &mut app,
            t,
            vec![egui::Event::PointerMoved(pos)],
        ));
        t += 1.0 / 60.0;
    }
    let site = app
        .editor
        .as_ref()
        .map(|e| e.doc.site().clone())
        .expect("editor");
    println!(
        "{}",
        serde_json::json!({
            "beacons": site.site.beacons.len(),
            "wall_segments": site.site.wall_lines.iter().map(|w| w.len() - 1).sum::<usize>(),
            "zones": site.site.rooms.len(),
            "pointer_over_map": stats(hover),
            "drawing_a_room": stats(drawing),
        })
    );
}
