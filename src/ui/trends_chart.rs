//! The *Trends* chart: the chosen resident's figure on each day shown, their usual range as
//! a band (median, and a spread either side), the days a change was raised on marked, and the
//! day chosen; a click chooses the day under the pointer.

use egui::{Color32, RichText};
use egui_plot::{Bar, BarChart, FilledArea, Line, LineStyle, Plot, PlotPoints, Points, VLine};

use super::trends::TrendsView;
use crate::history::norms::Usual;
use crate::history::trend::Figure;

const VALUE: Color32 = Color32::from_rgb(0x3b, 0x7d, 0xd8);
const OUT: Color32 = Color32::from_rgb(0xe0, 0x8a, 0x00);
const CHANGE: Color32 = Color32::from_rgb(0xd0, 0x20, 0x20);
const BAND: Color32 = Color32::from_rgba_premultiplied(0x20, 0x80, 0x40, 0x38);

/// "usually 2050 (1850–2250)", or "still learning".
fn usual_words(t: &TrendsView, u: &Usual) -> String {
    match u.usual {
        Some((m, sd)) => format!(
            "usually {} ({}–{})",
            t.figure.show(m),
            t.figure.show((m - sd).max(0.0)),
            t.figure.show(m + sd)
        ),
        None => "no usual range yet (learning)".to_owned(),
    }
}

/// What the chart draws, worked out from the days.
#[derive(Default)]
struct Drawn {
    /// The usual range: x, low, high.
    band: (Vec<f64>, Vec<f64>, Vec<f64>),
    median: Vec<[f64; 2]>,
    bars: Vec<Bar>,
    dots: Vec<[f64; 2]>,
    marks: Vec<([f64; 2], Color32)>,
}

fn drawn(t: &TrendsView, series: &[Usual], dates: &[String], changed: &[String]) -> Drawn {
    let mut d = Drawn::default();
    for u in series {
        let Some(x) = dates.iter().position(|d| d == &u.date).map(|i| i as f64) else {
            continue;
        };
        if let Some((m, sd)) = u.usual {
            d.band.0.push(x);
            d.band.1.push((m - sd).max(0.0));
            d.band.2.push(m + sd);
            d.median.push([x, m]);
        }
        let Some(v) = u.value else { continue };
        let color = if changed.contains(&u.date) {
            CHANGE
        } else if u.z.is_some_and(|z| z >= t.norms.z_clear) {
            OUT
        } else {
            VALUE
        };
        if t.figure.is_clock() {
            d.dots.push([x, v]);
            if color != VALUE {
                d.marks.push(([x, v], color));
            }
        } else {
            d.bars
                .push(Bar::new(x, v).width(0.7).fill(color).name(&u.date));
        }
    }
    d
}

/// The chart and, under it, the chosen day's figure in words.
pub fn chart_ui(ui: &mut egui::Ui, t: &mut TrendsView) {
    let Some(wearer) = t.wearer else {
        ui.label("Choose a resident.");
        return;
    };
    let dates: Vec<String> = t.shown().iter().map(|d| d.date.clone()).collect();
    let first = dates.first().cloned().unwrap_or_default();
    // Against the ranges of every day kept (the days before those shown taught them).
    let series: Vec<Usual> = crate::history::trend::trend(&t.days, wearer, t.figure, &t.norms)
        .into_iter()
        .filter(|u| u.date >= first)
        .collect();
    let standing = t.standings.iter().find(|s| s.wearer == wearer);
    let name = standing.map(|s| s.name.clone()).unwrap_or_default();
    let changed: Vec<String> = standing
        .into_iter()
        .flat_map(|s| &s.changes)
        .filter(|c| t.figure.rule() == Some(c.rule))
        .map(|c| c.date.clone())
        .collect();
    ui.label(RichText::new(format!("{name} · {}", t.figure.label())).strong());
    let chosen_x = t
        .day
        .as_deref()
        .and_then(|day| dates.iter().position(|d| d == day))
        .map(|i| i as f64);
    let d = drawn(t, &series, &dates, &changed);
    if let Some(i) = plot_ui(ui, t.figure, dates, d, chosen_x) {
        t.day = t.shown().get(i).map(|d| d.date.clone());
    }
    let figure = t.figure;
    let words = t
        .day
        .as_ref()
        .and_then(|d| series.iter().find(|u| &u.date == d))
        .map_or_else(
            || "not heard that day".to_owned(),
            |u| {
                let v = u.value.map_or_else(|| "—".to_owned(), |v| figure.show(v));
                format!("{}: {v}, {}", u.date, usual_words(t, u))
            },
        );
    ui.label(words);
    legend_ui(ui);
}

/// The plot; the day clicked, by its index among those shown.
fn plot_ui(
    ui: &mut egui::Ui,
    figure: Figure,
    dates: Vec<String>,
    d: Drawn,
    chosen_x: Option<f64>,
) -> Option<usize> {
    let n = dates.len();
    let hover_dates = dates.clone();
    let response = Plot::new("trend")
        .height((ui.available_height() - 60.0).clamp(160.0, 420.0))
        .allow_drag(false)
        .allow_zoom(false)
        .allow_scroll(false)
        .include_x(-0.6)
        .include_x(n as f64 - 0.4)
        .include_y(0.0)
        .show_grid([false, true])
        .x_axis_formatter(move |mark, _| {
            let i = mark.value.round();
            if (mark.value - i).abs() > 1e-6 || i < 0.0 {
                return String::new();
            }
            dates
                .get(i as usize)
                .map(|d| d.get(5..).unwrap_or(d).to_owned())
                .unwrap_or_default()
        })
        .y_axis_formatter(move |mark, _| {
            if figure.is_clock() {
                figure.show(mark.value)
            } else {
                format!("{}", mark.value)
            }
        })
        .label_formatter(move |hover| {
            let (egui_plot::HoverPosition::NearDataPoint { position: p, .. }
            | egui_plot::HoverPosition::Elsewhere { position: p }) = *hover;
            let i = p.x.round();
            let date = (i >= 0.0).then(|| hover_dates.get(i as usize)).flatten()?;
            Some(format!("{date}\n{}", figure.show(p.y)))
        })
        .show(ui, |p| {
            if d.band.0.len() >= 2 {
                p.add(
                    FilledArea::new("usual range", &d.band.0, &d.band.1, &d.band.2)
                        .fill_color(BAND)
                        .allow_hover(false),
                );
                p.add(
                    Line::new("usual", PlotPoints::from(d.median))
                        .color(Color32::from_rgb(0x20, 0x80, 0x40))
                        .style(LineStyle::dashed_loose()),
                );
            }
            if figure.is_clock() {
                p.add(Line::new("day", PlotPoints::from(d.dots.clone())).color(VALUE));
                p.add(
                    Points::new("day", PlotPoints::from(d.dots))
                        .radius(3.0)
                        .color(VALUE),
                );
            } else {
                p.add(BarChart::new("day", d.bars).color(VALUE));
            }
            for (at, color) in d.marks {
                p.add(
                    Points::new("day", PlotPoints::from(vec![at]))
                        .radius(5.0)
                        .color(color),
                );
            }
            if let Some(x) = chosen_x {
                p.add(VLine::new("chosen", x).color(Color32::GRAY));
            }
            p.pointer_coordinate().map(|c| c.x)
        });
    if response.response.clicked()
        && let Some(x) = response.inner
    {
        return Some(x.round().clamp(0.0, n.saturating_sub(1) as f64) as usize);
    }
    None
}

/// What the colours mean.
fn legend_ui(ui: &mut egui::Ui) {
    ui.horizontal_wrapped(|ui| {
        ui.spacing_mut().item_spacing.x = 4.0;
        for (color, what) in [
            (VALUE, "the day"),
            (OUT, "outside their usual range"),
            (CHANGE, "a change raised"),
            (
                Color32::from_rgb(0x20, 0x80, 0x40),
                "usual range: median ± spread",
            ),
        ] {
            ui.label(RichText::new("■").color(color));
            ui.label(RichText::new(what).small());
            ui.add_space(8.0);
        }
    });
}
