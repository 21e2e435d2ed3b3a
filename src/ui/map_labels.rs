//! Where the map's names go: every label placed on the screen so that none covers another
//! or a mark (a wearer's dot, a beacon's square), the way a cartographer places names.
//!
//! The residents in one room share one label, a name a line, each in their colour, beside
//! their dots; a beacon's name goes beside its square; a room's name goes inside the room,
//! where no dot is; a room too small for its name at this zoom (a bathroom with the whole
//! floor shown) has it over its middle, after every other label is placed, where that covers
//! nothing; else it is left out (the room is still drawn; zooming in brings its name
//! back). A resident's or a beacon's label is
//! never left out: when every place beside the marks is taken (a crowd at a small zoom), it
//! goes where it covers least.
//!
//! Placement is greedy in the order given (residents first, then beacons, then rooms): for
//! each label a ring of places around its marks, nearest first (right, left, above, below,
//! the corners), then rings further out, the first place inside the map and clear of what is
//! placed and of every mark taken. All of it works in screen points, so a label's clearance
//! is the same at every zoom and every window size.

use egui::{Pos2, Rect, Vec2, vec2};

/// Where a label may go.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Place {
    /// Beside these marks (a box around them): always shown.
    Beside(Rect),
    /// Inside this area (a room's box on the screen), from its middle outwards; for an area
    /// smaller than the label, over its middle; left out when no such place is clear.
    Inside(Rect),
}

/// Points between a mark and its label.
const GAP: f32 = 3.0;
/// Points between two rings of places.
const RING: f32 = 10.0;
/// Rings of places tried around a mark.
const RINGS: usize = 4;

/// The places tried for a label of `size` beside `around`, nearest first.
fn beside(around: Rect, size: Vec2) -> impl Iterator<Item = Rect> {
    (0..RINGS).flat_map(move |ring| {
        let gap = GAP + RING * ring as f32;
        let (right, left) = (around.right() + gap, around.left() - gap - size.x);
        let (top, bottom) = (around.top() - gap, around.bottom() + gap);
        let mid_y = around.center().y - size.y / 2.0;
        let mid_x = around.center().x - size.x / 2.0;
        [
            Pos2::new(right, mid_y),
            Pos2::new(left, mid_y),
            Pos2::new(mid_x, top - size.y),
            Pos2::new(mid_x, bottom),
            Pos2::new(right, top - size.y / 2.0),
            Pos2::new(right, bottom - size.y / 2.0),
            Pos2::new(left, top - size.y / 2.0),
            Pos2::new(left, bottom - size.y / 2.0),
        ]
        .into_iter()
        .map(move |min| Rect::from_min_size(min, size))
    })
}

/// The places tried for a label of `size` inside `area`: its middle, then steps of half
/// the label's height up and down and of a quarter of its width sideways, nearest first.
fn inside(area: Rect, size: Vec2) -> Vec<Rect> {
    let c = area.center();
    let (sy, sx) = ((size.y / 2.0).max(1.0), (size.x / 4.0).max(1.0));
    let ny = ((area.height() / sy) as i32 / 2).min(12);
    let nx = ((area.width() / sx) as i32 / 2).min(12);
    let mut offsets: Vec<(i32, i32)> = (-ny..=ny)
        .flat_map(|j| (-nx..=nx).map(move |i| (i, j)))
        .collect();
    offsets.sort_by(|a, b| {
        let d = |o: &(i32, i32)| (o.0 as f32 * sx).hypot(o.1 as f32 * sy);
        d(a).total_cmp(&d(b))
    });
    offsets
        .into_iter()
        .map(|(i, j)| {
            Rect::from_center_size(Pos2::new(c.x + i as f32 * sx, c.y + j as f32 * sy), size)
        })
        .filter(|r| area.contains_rect(*r))
        .collect()
}

/// How much of `r` is covered by `others`, square points.
fn covered(r: &Rect, others: &[Rect]) -> f32 {
    others
        .iter()
        .map(|o| {
            let i = r.intersect(*o);
            if i.is_positive() { i.area() } else { 0.0 }
        })
        .sum()
}

/// Places each label (its size and where it may go) in `frame`, clear of `marks`: the
/// screen rectangle of each, or `None` for a room name with no clear place.
#[must_use]
pub fn place(labels: &[(Vec2, Place)], marks: &[Rect], frame: Rect) -> Vec<Option<Rect>> {
    let mut taken: Vec<Rect> = marks.to_vec();
    let mut out = Vec::with_capacity(labels.len());
    // Rooms too small for their names, for after every other label has its place.
    let mut small = Vec::new();
    for (k, &(size, where_)) in labels.iter().enumerate() {
        let fits = |r: &Rect| frame.contains_rect(*r) && covered(r, &taken) == 0.0;
        let chosen = match where_ {
            Place::Beside(around) => beside(around, size).find(|r| fits(r)).or_else(|| {
                // Nowhere clear: where it covers least, inside the map if it can be.
                beside(around, size)
                    .map(|r| {
                        let off = if frame.contains_rect(r) { 0.0 } else { 1e9 };
                        (covered(&r, &taken) + off, r)
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0))
                    .map(|(_, r)| r)
            }),
            Place::Inside(area) => {
                let found = inside(area, size).into_iter().find(|r| fits(r));
                if found.is_none() && (area.width() < size.x || area.height() < size.y) {
                    small.push((k, area, size));
                }
                found
            }
        };
        if let Some(r) = chosen {
            taken.push(r);
        }
        out.push(chosen);
    }
    // A room too small for its name (a bathroom at a zoom showing the whole floor) still
    // gets it, over its middle, where that covers nothing, and takes no other room's place.
    for (k, area, size) in small {
        let middle = Rect::from_center_size(area.center(), size);
        if frame.contains_rect(middle) && covered(&middle, &taken) == 0.0 {
            taken.push(middle);
            out[k] = Some(middle);
        }
    }
    out
}

/// A mark's box on the screen: `radius` points about `at`.
#[must_use]
pub fn mark(at: Pos2, radius: f32) -> Rect {
    Rect::from_center_size(at, vec2(2.0 * radius, 2.0 * radius))
}

/// Groups of nearby points: each point joins the first group whose box, grown by `reach`
/// points, holds it. Returns the groups' members (indices into `points`), in order.
#[must_use]
pub fn clusters(points: &[Pos2], reach: f32) -> Vec<Vec<usize>> {
    let mut groups: Vec<(Rect, Vec<usize>)> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        match groups
            .iter_mut()
            .find(|(r, _)| r.expand(reach).contains(*p))
        {
            Some((r, members)) => {
                *r = r.union(Rect::from_min_max(*p, *p));
                members.push(i);
            }
            None => groups.push((Rect::from_min_max(*p, *p), vec![i])),
        }
    }
    groups.into_iter().map(|(_, m)| m).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> Rect {
        Rect::from_min_size(Pos2::ZERO, vec2(800.0, 500.0))
    }

    fn overlaps(a: &Rect, b: &Rect) -> bool {
        a.intersect(*b).is_positive()
    }

    #[test]
    fn labels_of_crowded_marks_cover_neither_each_other_nor_a_mark() {
        // Twelve beacons in a tight row, each with a long name: the naive place (right of
        // each) overlaps the next ones.
        let marks: Vec<Rect> = (0..12)
            .map(|i| mark(Pos2::new(200.0 + 18.0 * i as f32, 250.0), 6.0))
            .collect();
        let labels: Vec<_> = marks
            .iter()
            .map(|m| (vec2(70.0, 14.0), Place::Beside(*m)))
            .collect();
        let placed = place(&labels, &marks, frame());
        let rects: Vec<Rect> = placed.iter().map(|r| r.expect("shown")).collect();
        for (i, a) in rects.iter().enumerate() {
            assert!(frame().contains_rect(*a));
            for m in &marks {
                assert!(!overlaps(a, m), "label {i} {a:?} covers mark {m:?}");
            }
            for (j, b) in rects.iter().enumerate().skip(i + 1) {
                assert!(!overlaps(a, b), "labels {i} and {j} overlap");
            }
        }
    }

    #[test]
    fn a_label_stays_near_its_mark() {
        let m = mark(Pos2::new(400.0, 250.0), 5.0);
        let r = place(&[(vec2(50.0, 14.0), Place::Beside(m))], &[m], frame())[0].expect("shown");
        assert!(r.left() >= m.right() && r.left() - m.right() <= GAP + 0.01);
        // At the right edge of the map it goes to the left of its mark.
        let m = mark(Pos2::new(795.0, 250.0), 5.0);
        let r = place(&[(vec2(50.0, 14.0), Place::Beside(m))], &[m], frame())[0].expect("shown");
        assert!(r.right() <= m.left());
    }

    #[test]
    fn a_room_name_moves_off_a_dot_in_its_middle_and_is_left_out_of_a_full_room_not_a_small_one() {
        let room = Rect::from_min_size(Pos2::new(100.0, 100.0), vec2(120.0, 80.0));
        let dot = mark(room.center(), 6.0);
        let r = place(&[(vec2(40.0, 12.0), Place::Inside(room))], &[dot], frame())[0]
            .expect("a clear place");
        assert!(room.contains_rect(r) && !overlaps(&r, &dot));
        // Nearest the middle that is clear: just above or below the dot.
        assert!((r.center().y - room.center().y).abs() <= 12.0);
        // A room full of dots: no name rather than one over a dot.
        let dots: Vec<Rect> = (0..6)
            .flat_map(|i| (0..4).map(move |j| (i, j)))
            .map(|(i, j)| {
                mark(
                    Pos2::new(110.0 + 20.0 * i as f32, 110.0 + 20.0 * j as f32),
                    6.0,
                )
            })
            .collect();
        assert_eq!(
            place(&[(vec2(40.0, 12.0), Place::Inside(room))], &dots, frame()),
            vec![None]
        );
        // A name wider than its room (a bathroom at a zoom showing the whole floor) goes
        // over its middle; but not over a mark there.
        let r = place(&[(vec2(200.0, 12.0), Place::Inside(room))], &[], frame())[0]
            .expect("over the middle");
        assert_eq!(r.center(), room.center());
        assert_eq!(
            place(&[(vec2(200.0, 12.0), Place::Inside(room))], &[dot], frame()),
            vec![None]
        );
    }

    #[test]
    fn with_no_clear_place_a_resident_still_gets_a_label_where_it_covers_least() {
        // A mark walled in by other marks on every ring.
        let center = Pos2::new(400.0, 250.0);
        let mut marks = vec![mark(center, 5.0)];
        for x in (-200..=200).step_by(8) {
            for y in (-120..=120).step_by(8) {
                if (x, y) != (0, 0) {
                    marks.push(mark(center + vec2(x as f32, y as f32), 3.0));
                }
            }
        }
        let placed = place(
            &[(vec2(40.0, 12.0), Place::Beside(marks[0]))],
            &marks,
            frame(),
        );
        assert!(placed[0].is_some());
    }

    #[test]
    fn nearby_points_cluster_and_far_ones_do_not() {
        let pts = [
            Pos2::new(10.0, 10.0),
            Pos2::new(20.0, 12.0),
            Pos2::new(300.0, 10.0),
            Pos2::new(28.0, 18.0),
        ];
        assert_eq!(clusters(&pts, 15.0), vec![vec![0, 1, 3], vec![2]]);
    }
}

/// A resident's dot on the screen, for the labels.
pub(super) struct Dot {
    pub name: String,
    pub color: egui::Color32,
    pub at: Pos2,
    pub radius: f32,
    pub selected: bool,
    /// The room the resident is in (as the wearer's card says).
    pub room: Option<usize>,
}

/// The labels the map drew last and the marks they keep clear of, in points.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Drawn {
    /// The labels.
    pub labels: Vec<Shown>,
    /// The residents' dots and the beacons' squares.
    pub marks: Vec<Rect>,
    /// The residents whose dots are off the map shown.
    pub off_map: Vec<String>,
}

/// A label the map drew last: its text and where, in points (for tests and tools).
#[derive(Clone, Debug, PartialEq)]
pub struct Shown {
    /// What it says (a group's names a line each).
    pub text: String,
    /// Where, on the screen.
    pub rect: Rect,
    /// A room's name (the others are residents' and beacons' names).
    pub room: bool,
}

/// Residents' groups: those in one room and near each other on the screen share a label
/// (a resident outside every room joins only those near them).
fn resident_groups(dots: &[&Dot]) -> Vec<Vec<usize>> {
    let mut rooms: Vec<Option<usize>> = dots.iter().map(|d| d.room).collect();
    rooms.sort_unstable();
    rooms.dedup();
    let mut groups = Vec::new();
    for room in rooms {
        let members: Vec<usize> = (0..dots.len()).filter(|&i| dots[i].room == room).collect();
        let pts: Vec<Pos2> = members.iter().map(|&i| dots[i].at).collect();
        // In a room, residents a few names' height apart are one list; outside, only those
        // whose dots nearly touch.
        let reach = if room.is_some() { 80.0 } else { 20.0 };
        for c in clusters(&pts, reach) {
            groups.push(c.into_iter().map(|k| members[k]).collect());
        }
    }
    // The selected resident's group is placed first (the best place is theirs).
    groups.sort_by_key(|g: &Vec<usize>| !g.iter().any(|&i| dots[i].selected));
    groups
}

fn paper() -> egui::Color32 {
    egui::Color32::from_rgba_unmultiplied(255, 255, 255, 200)
}

fn section(
    job: &mut egui::text::LayoutJob,
    text: &str,
    font: egui::FontId,
    fmt: (egui::Color32, egui::Color32),
) {
    job.append(
        text,
        0.0,
        egui::TextFormat {
            font_id: font,
            color: fmt.0,
            background: fmt.1,
            ..egui::TextFormat::default()
        },
    );
}

/// A label to place: its text laid out, its words, where it may go, whether a room's.
type Job = (egui::text::LayoutJob, String, Place, bool);

/// The labels to place, residents first, and the marks; and the residents off the map.
fn jobs<'a>(
    p: &egui_plot::PlotUi<'_>,
    dots: &'a [Dot],
    beacons: &[(Pos2, String)],
    rooms: &[(Rect, String)],
) -> (Vec<Job>, Vec<Rect>, Vec<&'a Dot>) {
    const BEACON_R: f32 = 6.0;
    let style = p.ctx().global_style();
    let body = egui::TextStyle::Body.resolve(&style);
    let small = egui::TextStyle::Small.resolve(&style);
    let mut marks: Vec<Rect> = dots.iter().map(|d| mark(d.at, d.radius + 1.0)).collect();
    marks.extend(beacons.iter().map(|(at, _)| mark(*at, BEACON_R + 1.0)));
    let frame = *p.transform().frame();
    // A resident off the map shown (zoomed in elsewhere) has no label on it.
    let (dots, off): (Vec<&Dot>, Vec<&Dot>) = dots.iter().partition(|d| frame.contains(d.at));
    let mut jobs: Vec<Job> = Vec::new();
    for g in resident_groups(&dots) {
        let mut job = egui::text::LayoutJob::default();
        let mut text = String::new();
        let mut around = mark(dots[g[0]].at, dots[g[0]].radius + 1.0);
        for (k, &i) in g.iter().enumerate() {
            let d = &dots[i];
            around = around.union(mark(d.at, d.radius + 1.0));
            let line = if k + 1 < g.len() {
                format!("{}\n", d.name)
            } else {
                d.name.clone()
            };
            section(&mut job, &line, body.clone(), (d.color, paper()));
            text.push_str(&line);
        }
        jobs.push((job, text, Place::Beside(around), false));
    }
    // A resident off the map: their name at the map's edge, an arrow towards them.
    let inner = frame.shrink(4.0);
    for d in &off {
        let edge = inner.clamp(d.at);
        let v = d.at - frame.center();
        let arrow = if v.x.abs() * frame.height() > v.y.abs() * frame.width() {
            if v.x > 0.0 { "→" } else { "←" }
        } else if v.y > 0.0 {
            "↓"
        } else {
            "↑"
        };
        let mut job = egui::text::LayoutJob::default();
        let text = format!("{arrow} {}", d.name);
        section(&mut job, &text, body.clone(), (d.color, paper()));
        jobs.push((job, text, Place::Beside(mark(edge, 1.0)), false));
    }
    for (at, name) in beacons {
        let mut job = egui::text::LayoutJob::default();
        section(
            &mut job,
            name,
            small.clone(),
            (egui::Color32::DARK_GRAY, paper()),
        );
        jobs.push((
            job,
            name.clone(),
            Place::Beside(mark(*at, BEACON_R + 1.0)),
            false,
        ));
    }
    for (area, name) in rooms {
        let mut job = egui::text::LayoutJob::default();
        // Dark on the pale fill, quieter than the beacons' and residents' names.
        let fmt = (egui::Color32::from_gray(70), egui::Color32::TRANSPARENT);
        section(&mut job, name, small.clone(), fmt);
        jobs.push((job, name.clone(), Place::Inside(area.shrink(2.0)), true));
    }
    (jobs, marks, off)
}

/// Places and draws the map's labels over everything else: residents' names (one list per
/// group), beacons' names (with the RSSI line of the selected wearer), rooms' names.
/// `beacons` are (screen place, text); `rooms` are (screen box, name). Returns what it drew.
pub(super) fn draw(
    p: &mut egui_plot::PlotUi<'_>,
    dots: &[Dot],
    beacons: &[(Pos2, String)],
    rooms: &[(Rect, String)],
) -> Drawn {
    let frame = *p.transform().frame();
    let (jobs, marks, off) = jobs(p, dots, beacons, rooms);
    let galleys: Vec<_> = jobs
        .iter()
        .map(|(job, ..)| p.ctx().fonts_mut(|f| f.layout_job(job.clone())))
        .collect();
    let wanted: Vec<(Vec2, Place)> = jobs
        .iter()
        .zip(&galleys)
        .map(|((_, _, place, _), g)| (g.size(), *place))
        .collect();
    let placed = place(&wanted, &marks, frame);
    let mut shown = Vec::new();
    for (k, ((job, text, _, room), at)) in jobs.into_iter().zip(placed).enumerate() {
        let Some(rect) = at else { continue };
        let value = p.transform().value_from_position(rect.min);
        p.text(
            egui_plot::Text::new(format!("label {k}"), value, job)
                .anchor(egui::Align2::LEFT_TOP)
                .allow_hover(false),
        );
        shown.push(Shown { text, rect, room });
    }
    Drawn {
        labels: shown,
        marks,
        off_map: off.into_iter().map(|d| d.name.clone()).collect(),
    }
}
