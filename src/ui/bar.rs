//! The bottom bar: the selected wearer's activity bars, and the replay or live bar.

use egui::RichText;
use egui_plot::{Bar, BarChart, HLine, Plot};

use super::panels::{level_color, wearer_color};
use super::{Command, Feed, Session, View};
use crate::algo::counts::Level;

/// Activity bars for the selected wearer, and the replay bar.
pub fn bottom_ui(ui: &mut egui::Ui, session: &Session, view: &mut View, out: &mut Vec<Command>) {
    replay_bar_ui(ui, session, &mut view.goto, out);
    ui.separator();
    let now = session.feed.now_unix_s();
    let Some(st) = session.feed.station() else {
        return;
    };
    let Some((k, w)) = view.persisted.selected.and_then(|id| {
        st.wearers
            .iter()
            .enumerate()
            .find(|(_, (i, _))| **i == id)
            .map(|(k, (_, w))| (k, w))
    }) else {
        ui.label("Select a wearer to see their activity.");
        return;
    };
    let zone = st.zone();
    let today = zone.day_start(now);
    let levels = w.minutes_per_level(today, now);
    let mut whole_day = view.persisted.activity_day;
    activity_header(ui, wearer_color(k), &w.config.name, levels, &mut whole_day);
    let minute_now = (now / 60.0).floor() as i64;
    let day_minute = (today / 60.0).floor() as i64;
    // 23, 24 or 25 hours: the day the clocks change is as long as it is.
    let day_hours = (zone.next_day_start(today) - today) / 3600.0;
    let range = if whole_day {
        day_minute..=day_minute + (day_hours * 60.0).round() as i64 - 1
    } else {
        minute_now - 60..=minute_now
    };
    let bars = activity_bars(w, range, whole_day, day_minute, minute_now);
    let cuts = w.config.cut_points;
    let presence = view.persisted.selected.and_then(|id| session.presence(id));
    let hour_label = format!("hour of the day ({})", zone.abbreviation(now));
    let (x0, x1, label) = if whole_day {
        (0.0, day_hours, hour_label.as_str())
    } else {
        (-60.0, 0.5, "minutes before now")
    };
    Plot::new(if whole_day {
        "activity-day"
    } else {
        "activity-hour"
    })
    // (The panel's own margin is below it: a plot as tall as all the room left had its
    // axis's name cut in half.)
    .height((ui.available_height() - 12.0).clamp(80.0, 400.0))
    .include_x(x0)
    .include_x(x1)
    .include_y(0.0)
    .include_y(f64::from(cuts.running) * 1.3)
    // Below the bars, the rooms the wearer was in.
    .include_y(if presence.is_some() {
        -0.16 * f64::from(cuts.running) * 1.3
    } else {
        0.0
    })
    .allow_drag(false)
    .allow_zoom(false)
    .allow_scroll(false)
    .show_crosshair(false)
    .x_axis_label(label)
    // Hours since midnight, written as the local clock shows them (on the day the clocks
    // go back, 03:00 comes twice).
    .x_axis_formatter(move |mark, _| {
        if whole_day {
            zone.hm(today + mark.value * 3600.0)
        } else {
            format!("{:.0}", mark.value)
        }
    })
    .y_axis_label("counts/min")
    .show(ui, |p| {
        p.bar_chart(BarChart::new("counts", bars));
        cut_lines(p, cuts, x0);
        if let Some(presence) = presence {
            let span = Span {
                whole_day,
                today,
                minute_now,
                x: (x0, x1),
            };
            room_strip(p, st, presence, &span, f64::from(cuts.running) * 1.3);
        }
    });
    view.persisted.activity_day = whole_day;
}

/// The activity's title line: whose, last hour or whole day, the minutes at each level.
fn activity_header(
    ui: &mut egui::Ui,
    color: egui::Color32,
    name: &str,
    levels: [u32; 3],
    whole_day: &mut bool,
) {
    ui.horizontal(|ui| {
        ui.colored_label(color, RichText::new(name).strong());
        ui.selectable_value(whole_day, false, "Last hour");
        ui.selectable_value(whole_day, true, "Whole day");
        ui.label(format!(
            "counts/min · today: resting {} min, walking {} min, running {} min",
            levels[0], levels[1], levels[2]
        ));
    });
}

/// The wearer's minutes in `range` as bars coloured by level: at hours since midnight for
/// the whole day, else at minutes before now.
fn activity_bars(
    w: &crate::model::WearerState,
    range: std::ops::RangeInclusive<i64>,
    whole_day: bool,
    day_minute: i64,
    minute_now: i64,
) -> Vec<Bar> {
    w.minutes
        .range(range)
        .map(|(m, v)| {
            let l = w.config.cut_points.level(v.counts);
            let (x, width) = if whole_day {
                ((*m - day_minute) as f64 / 60.0, 1.0 / 60.0)
            } else {
                ((*m - minute_now) as f64, 0.9)
            };
            Bar::new(x, f64::from(v.counts))
                .width(width)
                .fill(level_color(l))
        })
        .collect()
}

/// What the activity plot's x axis spans.
struct Span {
    /// Hours since `today` (else minutes before `minute_now`).
    whole_day: bool,
    today: f64,
    minute_now: i64,
    /// Its ends.
    x: (f64, f64),
}

impl Span {
    /// A time, Unix s, on the x axis.
    fn x_of(&self, t: f64) -> f64 {
        if self.whole_day {
            (t - self.today) / 3600.0
        } else {
            t / 60.0 - self.minute_now as f64
        }
    }
}

/// The rooms the wearer was in, as a band of colours under the bars, each stay named where
/// it is wide enough.
fn room_strip(
    p: &mut egui_plot::PlotUi<'_>,
    st: &crate::model::Station,
    presence: &crate::algo::rooms::Presence,
    span: &Span,
    top: f64,
) {
    let (x0, x1) = span.x;
    let to_x = |t: f64| span.x_of(t);
    let (y0, y1) = (-0.15 * top, -0.04 * top);
    for (k, v) in presence.visits().iter().enumerate() {
        let (a, b) = (to_x(v.from_s).max(x0), to_x(v.to_s).min(x1));
        if b <= a {
            continue;
        }
        // An unknown stay (a beacon silent) is pale grey, whatever it was near.
        let color = if v.known {
            super::panels::room_color(v.room)
        } else {
            egui::Color32::from_gray(215)
        };
        p.polygon(
            egui_plot::Polygon::new(
                format!("stay {k}"),
                egui_plot::PlotPoints::from(vec![[a, y0], [b, y0], [b, y1], [a, y1]]),
            )
            .fill_color(color)
            .stroke(egui::Stroke::new(0.5, color)),
        );
        if (b - a) / (x1 - x0) > 0.08 {
            let name = v
                .room
                .and_then(|i| st.rooms.get(i))
                .map_or("outside", |r| r.name.as_str());
            let name = if v.known {
                name.to_owned()
            } else {
                format!("{}{name}", crate::algo::rooms::presence::UNKNOWN_NEAR)
            };
            p.text(egui_plot::Text::new(
                format!("stay name {k}"),
                egui_plot::PlotPoint::new(f64::midpoint(a, b), f64::midpoint(y0, y1)),
                RichText::new(name).small().color(egui::Color32::BLACK),
            ));
        }
    }
}

/// The cut points as lines across the bars, each saying what it divides.
fn cut_lines(p: &mut egui_plot::PlotUi<'_>, cuts: crate::algo::counts::CutPoints, x0: f64) {
    for (level, at) in [
        (Level::Walking, cuts.walking),
        (Level::Running, cuts.running),
    ] {
        let y = f64::from(at);
        p.hline(HLine::new(level.name(), y).color(level_color(level)));
        // Said on the line, at its left end: what it divides.
        p.text(
            egui_plot::Text::new(
                format!("{} cut", level.name()),
                egui_plot::PlotPoint::new(x0, y),
                RichText::new(format!("{} from {at}", level.name()))
                    .small()
                    .color(level_color(level)),
            )
            .anchor(egui::Align2::LEFT_BOTTOM),
        );
    }
}

/// The demo's pace: real time, or faster to see a day's events (07:00 is quiet).
fn demo_speed_ui(ui: &mut egui::Ui, speed: f64, out: &mut Vec<Command>) {
    let fast = speed > 1.0;
    if ui
        .selectable_label(fast, "Fast-forward")
        .on_hover_text("Run the simulated day at 60×, a minute a second (again: real time)")
        .clicked()
    {
        out.push(Command::DemoSpeed(if fast { 1.0 } else { 60.0 }));
    }
    speed_combo(
        ui,
        "demo speed",
        speed,
        &crate::app::Demo::SPEEDS,
        out,
        Command::DemoSpeed,
    );
}

/// A "Speed" list of `speeds` (× real time), `speed` chosen; a pick pushes `command(s)`.
fn speed_combo(
    ui: &mut egui::Ui,
    id: &str,
    speed: f64,
    speeds: &[f64],
    out: &mut Vec<Command>,
    command: fn(f64) -> Command,
) {
    let l = ui.label("Speed");
    egui::ComboBox::from_id_salt(id)
        .selected_text(format!("{speed}×"))
        .show_ui(ui, |ui| {
            for &s in speeds {
                if ui
                    .selectable_label((speed - s).abs() < 1e-9, format!("{s}×"))
                    .clicked()
                {
                    out.push(command(s));
                }
            }
        })
        .response
        .labelled_by(l.id);
}

/// The pace beside Play. Looking back, it is the look-back's; the demo's own (the live
/// day's) is shown only while live, so a fast-forward is never taken for the other.
fn pace_ui(ui: &mut egui::Ui, session: &Session, out: &mut Vec<Command>) {
    match (session.feed.back(), &session.feed) {
        (Some(b), feed) => {
            speed_combo(
                ui,
                "look-back speed",
                b.playback.speed,
                &crate::replay::Playback::SPEEDS,
                out,
                Command::Speed,
            );
            if let Feed::Demo(d) = feed
                && d.speed > 1.0
            {
                ui.label(format!("(live runs at {}×)", d.speed))
                    .on_hover_text("The simulated day goes on meanwhile at this pace.");
            }
        }
        (None, Feed::Demo(d)) => demo_speed_ui(ui, d.speed, out),
        (None, _) => {}
    }
}

/// Play or Pause, as wide either way: what follows it keeps its place as it turns.
fn play_button(playing: bool) -> egui::Button<'static> {
    egui::Button::new(if playing { "Pause" } else { "Play" }).min_size(egui::vec2(52.0, 0.0))
}

/// For a live source: a slider back through this session and a Live button.
fn live_bar_ui(ui: &mut egui::Ui, session: &Session, out: &mut Vec<Command>) {
    let zone = session.zone();
    let (start, now) = match &session.feed {
        Feed::Demo(d) => (d.history.start_unix_s(), session.feed.live_now_unix_s()),
        Feed::Serial(s) => (s.history.start_unix_s(), session.feed.live_now_unix_s()),
        _ => return,
    };
    let back = session
        .feed
        .back()
        .map(|b| (b.playback.t_s, b.playback.playing));
    // The same controls whether looking back or not.
    let playing = back.is_some_and(|b| b.1);
    ui.horizontal(|ui| {
        if ui
            .add_enabled(back.is_some(), egui::Button::new("Back to live"))
            .clicked()
        {
            out.push(Command::Live);
        }
        if ui
            .add_enabled(back.is_some(), play_button(playing))
            .clicked()
        {
            out.push(Command::TogglePlay);
        }
        let (word, color) = match &session.feed {
            Feed::Serial(s) if s.status.starts_with("stopped") => {
                ("■ Not watching", egui::Color32::from_rgb(200, 30, 30))
            }
            Feed::Serial(s) if s.lost_at.is_some() => (
                "● Receiver unplugged: nobody is watched",
                egui::Color32::from_rgb(200, 30, 30),
            ),
            Feed::Serial(s) if s.connected_at.is_none() || !s.status.starts_with("connected") => {
                ("● Connecting…", egui::Color32::from_rgb(200, 120, 0))
            }
            Feed::Serial(s) if s.no_frames_s().is_some() => (
                "● No frames: wrong baud or API mode?",
                egui::Color32::from_rgb(200, 30, 30),
            ),
            _ if back.is_some() => ("Looking back; live goes on", ui.visuals().text_color()),
            _ => ("● Live", egui::Color32::from_rgb(0x2e, 0xa0, 0x43)),
        };
        ui.label(RichText::new(word).strong().color(color));
        pace_ui(ui, session, out);
    });
    // On a row of its own: the words and the pace before it differ looking back, and the
    // slider must not move under the pointer as a drag starts looking back (it jumped hours).
    ui.horizontal(|ui| {
        let tl = ui.label("Time");
        let mut t = back.map_or(now, |b| b.0);
        ui.spacing_mut().slider_width = (ui.available_width() - 90.0).max(200.0);
        let r = ui
            .add(
                egui::Slider::new(&mut t, start..=now.max(start + 1.0))
                    .custom_formatter(|v, _| zone.hms(v)),
            )
            .labelled_by(tl.id);
        if r.changed() {
            out.push(if t >= now - 0.5 {
                Command::Live
            } else {
                Command::LookBack(t)
            });
        }
    });
}

fn replay_bar_ui(
    ui: &mut egui::Ui,
    session: &Session,
    goto: &mut (String, String),
    out: &mut Vec<Command>,
) {
    let Feed::Log(l) = &session.feed else {
        live_bar_ui(ui, session, out);
        return;
    };
    let zone = session.zone();
    let (t0, t1) = l.replay.span_s();
    let mut t = l.playback.t_s;
    let playing = l.playback.playing;
    let speed = l.playback.speed;
    ui.horizontal(|ui| {
        if ui.add(play_button(playing)).clicked() {
            out.push(Command::TogglePlay);
        }
        if ui.button("Step back").clicked() {
            out.push(Command::StepMinute(false));
        }
        if ui.button("Step").clicked() {
            out.push(Command::StepMinute(true));
        }
        speed_combo(
            ui,
            "speed",
            speed,
            &crate::replay::Playback::SPEEDS,
            out,
            Command::Speed,
        );
        // A replay of several days (a month of daily logs): a day at a time.
        let days = l.replay.days();
        day_steps_ui(ui, &days, t, zone, out);
        goto_ui(ui, l.replay.day_shown().0, zone, goto, out);
        let tl = ui.label("Time");
        let several = days.len() > 1;
        // Room for the value beside it: a time, or a date and time.
        let value_w = if several { 150.0 } else { 90.0 };
        ui.spacing_mut().slider_width = (ui.available_width() - value_w).max(200.0);
        let r = ui
            .add(
                egui::Slider::new(&mut t, t0..=t1.max(t0 + 1.0))
                    .custom_formatter(|v, _| {
                        if several {
                            zone.date_hm(v)
                        } else {
                            zone.hms(v)
                        }
                    })
                    .show_value(true),
            )
            .labelled_by(tl.id);
        if r.changed() {
            out.push(Command::Seek(t));
        }
    });
}

/// *Previous day*, the day shown of how many, *Next day*: for a replay of several days.
fn day_steps_ui(
    ui: &mut egui::Ui,
    days: &[(f64, f64)],
    t: f64,
    zone: &crate::days::Zone,
    out: &mut Vec<Command>,
) {
    if days.len() < 2 {
        return;
    }
    let k = days.partition_point(|d| d.0 <= t).saturating_sub(1);
    if ui
        .add_enabled(k > 0, egui::Button::new("Previous day"))
        .clicked()
    {
        out.push(Command::Seek(days[k - 1].0));
    }
    ui.label(format!(
        "{} (day {} of {})",
        zone.date(t),
        k + 1,
        days.len()
    ));
    if ui
        .add_enabled(k + 1 < days.len(), egui::Button::new("Next day"))
        .clicked()
    {
        out.push(Command::Seek(days[k + 1].0));
    }
}

/// *Go to*: a time typed for the day shown (its first record at `day_s`), "12:30", Enter;
/// a mistyped one said beside it.
fn goto_ui(
    ui: &mut egui::Ui,
    day_s: f64,
    zone: &crate::days::Zone,
    goto: &mut (String, String),
    out: &mut Vec<Command>,
) {
    let gl = ui.label("Go to");
    let field = ui
        .add(
            egui::TextEdit::singleline(&mut goto.0)
                .hint_text("12:30")
                .desired_width(56.0),
        )
        .labelled_by(gl.id)
        .on_hover_text("A time of the day shown, HH:MM or HH:MM:SS, then Enter");
    if field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter)) {
        match crate::days::parse_time_of_day(&goto.0) {
            Ok(s) => {
                goto.1.clear();
                let minute = (s / 60.0).floor() as u32;
                out.push(Command::Seek(
                    zone.at_minute(day_s, minute) + s.rem_euclid(60.0),
                ));
            }
            Err(e) => goto.1 = e,
        }
    }
    if !goto.1.is_empty() {
        ui.colored_label(egui::Color32::from_rgb(200, 30, 30), &goto.1);
    }
}
