//! The panels: each reads the session, changes only the view, and pushes commands.

use egui::{Color32, RichText};
use egui_plot::{Bar, BarChart, HLine, Plot};

use super::{Command, Feed, Session, View};
use crate::algo::counts::Level;
use crate::model::{ConfigSync, WearerState};

/// Colours of wearers' tracks, in order.
const PALETTE: [Color32; 8] = [
    Color32::from_rgb(0x1f, 0x77, 0xb4),
    Color32::from_rgb(0xd6, 0x27, 0x28),
    Color32::from_rgb(0x2c, 0xa0, 0x2c),
    Color32::from_rgb(0x94, 0x67, 0xbd),
    Color32::from_rgb(0xff, 0x7f, 0x0e),
    Color32::from_rgb(0x8c, 0x56, 0x4b),
    Color32::from_rgb(0xe3, 0x77, 0xc2),
    Color32::from_rgb(0x17, 0xbe, 0xcf),
];

pub(super) fn wearer_color(index: usize) -> Color32 {
    PALETTE[index % PALETTE.len()]
}

fn level_color(l: Level) -> Color32 {
    match l {
        Level::Sitting => Color32::from_rgb(0x7f, 0x8c, 0x9d),
        Level::Walking => Color32::from_rgb(0x2e, 0xa0, 0x43),
        Level::Running => Color32::from_rgb(0xe0, 0x6c, 0x00),
    }
}

/// The level of the wearer's latest minute.
fn current_level(w: &WearerState, now: f64) -> Option<Level> {
    let minute = (now / 60.0).floor() as i64;
    w.minutes
        .range(minute - 3..=minute)
        .next_back()
        .map(|(_, m)| w.config.cut_points.level(m.counts))
}

/// Keyboard: Space play/pause, ←/→ a minute back/forward, +/− speed.
pub fn keys(ui: &egui::Ui, session: &Session, out: &mut Vec<Command>) {
    if !matches!(session.feed, Feed::Log(_)) || ui.ctx().egui_wants_keyboard_input() {
        return;
    }
    ui.input(|i| {
        if i.key_pressed(egui::Key::Space) {
            out.push(Command::TogglePlay);
        }
        if i.key_pressed(egui::Key::ArrowRight) {
            out.push(Command::StepMinute(true));
        }
        if i.key_pressed(egui::Key::ArrowLeft) {
            out.push(Command::StepMinute(false));
        }
        if i.key_pressed(egui::Key::Plus) || i.key_pressed(egui::Key::Equals) {
            out.push(Command::Faster(true));
        }
        if i.key_pressed(egui::Key::Minus) {
            out.push(Command::Faster(false));
        }
    });
}

/// Source choice and status line.
pub fn source_ui(ui: &mut egui::Ui, session: &Session, view: &mut View, out: &mut Vec<Command>) {
    ui.horizontal_wrapped(|ui| {
        ui.strong("Source");
        if ui
            .selectable_label(matches!(session.feed, Feed::Demo(_)), "Demo")
            .clicked()
        {
            out.push(Command::OpenDemo);
        }
        ui.separator();
        let label = ui.label("Serial port");
        let combo = egui::ComboBox::from_id_salt("ports")
            .selected_text(if view.persisted.port_path.is_empty() {
                "pick…"
            } else {
                "present"
            })
            .show_ui(ui, |ui| {
                if view.ports.is_empty() {
                    ui.label("no serial ports found; type a path");
                }
                for p in &view.ports {
                    ui.selectable_value(&mut view.persisted.port_path, p.clone(), p);
                }
            });
        if combo.response.clicked() {
            out.push(Command::RefreshPorts);
        }
        ui.add(
            egui::TextEdit::singleline(&mut view.persisted.port_path)
                .hint_text("/dev/ttyUSB0")
                .desired_width(170.0),
        )
        .labelled_by(label.id);
        let baud = ui.label("Baud");
        ui.add(egui::DragValue::new(&mut view.persisted.baud).range(1200..=921_600))
            .labelled_by(baud.id);
        api_mode_ui(ui, view);
        let connected = matches!(session.feed, Feed::Serial(_));
        if ui
            .add_enabled(
                !view.persisted.port_path.trim().is_empty(),
                egui::Button::new(if connected { "Reconnect" } else { "Connect" }),
            )
            .clicked()
        {
            out.push(Command::ConnectSerial);
        }
        if connected && ui.button("Disconnect").clicked() {
            out.push(Command::OpenDemo);
        }
        ui.separator();
        let log_label = ui.label("Log");
        ui.add(
            egui::TextEdit::singleline(&mut view.log_field)
                .hint_text("sample-logs/care-home-day.pnslog.gz")
                .desired_width(240.0),
        )
        .labelled_by(log_label.id);
        if ui.button("Open log").clicked() && !view.log_field.trim().is_empty() {
            out.push(Command::OpenLog(view.log_field.trim().into()));
        }
        ui.separator();
        alert_badge(ui, session, view, out);
        node_button(ui, session, view, out);
        if ui
            .button("Export day report…")
            .on_hover_text("CSV files and a PNG chart of the day shown")
            .clicked()
        {
            out.push(Command::ExportReport);
        }
        if !session.report_message.is_empty() {
            ui.label(&session.report_message);
        }
    });
    status_ui(ui, session);
}

/// The status line: the clock, the source, its counters, and what is wrong with the files.
fn status_ui(ui: &mut egui::Ui, session: &Session) {
    ui.horizontal_wrapped(|ui| {
        let now = session.feed.now_unix_s();
        let zone = session.zone();
        ui.label(RichText::new(zone.hms(now)).monospace().strong())
            .on_hover_text(format!(
                "{} {}, {} (UTC{})",
                zone.date(now),
                zone.hms(now),
                zone.name(),
                zone.offset_label(now)
            ));
        ui.label(session.feed.describe());
        if let Feed::Serial(s) = &session.feed {
            ui.label(format!(
                "{:.0} B/s · frames ok {} · rejected {}",
                s.stats.bytes_per_s,
                s.stats.frames.accepted_total(),
                s.stats.frames.rejected_total()
            ));
        }
        let decoder = match &session.feed {
            Feed::Demo(d) => Some(d.decoder()),
            Feed::Log(l) => Some(l.replay.decoder()),
            _ => None,
        };
        if let Some(d) = decoder {
            ui.label(format!(
                "frames ok {} · rejected {} · messages {}",
                d.frame_stats().accepted_total(),
                d.frame_stats().rejected_total(),
                d.message_stats().accepted_total()
            ));
        }
    });
    for problem in session.problems() {
        ui.colored_label(Color32::from_rgb(200, 40, 40), problem);
    }
    if let Some(st) = session.feed.station()
        && let Some(words) = unshown_names(st)
    {
        ui.colored_label(Color32::from_rgb(200, 120, 0), words);
    }
    if let Some(unknown) = session.feed.station().and_then(|st| st.unknown.summary()) {
        ui.colored_label(Color32::from_rgb(200, 120, 0), unknown);
    }
    if let Some(st) = session.feed.station()
        && st.untrusted.messages > 0
    {
        ui.colored_label(Color32::from_rgb(200, 120, 0), st.untrusted.summary());
    }
}

/// Names of the site with letters no font here has, in words (else they would show as boxes).
fn unshown_names(st: &crate::model::Station) -> Option<String> {
    let names = st.wearers.values().map(|w| w.config.name.as_str()).chain(
        st.beacons
            .values()
            .filter_map(|b| b.config.as_ref().map(|c| c.name.as_str())),
    );
    let mut bad: Vec<&str> = Vec::new();
    let mut letters: Vec<char> = Vec::new();
    for name in names {
        let missing = crate::fonts::missing(name);
        if !missing.is_empty() {
            bad.push(name);
            for c in missing {
                if !letters.contains(&c) {
                    letters.push(c);
                }
            }
        }
    }
    if bad.is_empty() {
        return None;
    }
    let shown: String = letters.iter().take(8).collect();
    Some(format!(
        "No font on this computer has the letters {shown:?} of {} name{} ({}): install a font \
         for that script (on Debian, fonts-noto-cjk or fonts-noto-core).",
        bad.len(),
        if bad.len() == 1 { "" } else { "s" },
        bad.iter()
            .take(3)
            .map(|n| format!("{n:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    ))
}

/// The alert badge: how many alerts wait for a caregiver, flashing red while any does.
fn alert_badge(ui: &mut egui::Ui, session: &Session, view: &mut View, out: &mut Vec<Command>) {
    let (waiting, urgent) = session.feed.live_station().map_or((0, false), |st| {
        let mut n = 0;
        let mut urgent = false;
        for a in st.alerts.unacknowledged() {
            n += 1;
            urgent |= a.kind.urgent() || a.active();
        }
        (n, urgent)
    });
    let text = if waiting == 0 {
        RichText::new("Alerts: none waiting")
    } else {
        let on = (ui.input(|i| i.time) * 2.0).floor() as i64 % 2 == 0;
        let bg = if on && urgent {
            Color32::from_rgb(220, 30, 30)
        } else {
            Color32::from_rgb(150, 20, 20)
        };
        RichText::new(format!("Alerts: {waiting} waiting"))
            .strong()
            .color(Color32::WHITE)
            .background_color(bg)
    };
    if ui.selectable_label(view.show_alerts, text).clicked() {
        out.push(Command::ToggleAlerts);
    }
}

/// The station node's API mode, as the station reads it.
fn api_mode_ui(ui: &mut egui::Ui, view: &mut View) {
    egui::ComboBox::from_id_salt("api mode")
        .selected_text(format!("API {}", view.persisted.api_mode))
        .show_ui(ui, |ui| {
            ui.selectable_value(&mut view.persisted.api_mode, 2, "API 2 (escaped)");
            ui.selectable_value(&mut view.persisted.api_mode, 1, "API 1");
        })
        .response
        .on_hover_text("The station node's API mode (AP)");
}

/// The station node button: names what the node's answers show is wrong, if anything.
fn node_button(ui: &mut egui::Ui, session: &Session, view: &View, out: &mut Vec<Command>) {
    let problems = session.node_findings().len();
    let silent = matches!(&session.feed, Feed::Serial(s) if s.unanswered_s().is_some());
    let text = if silent {
        RichText::new("Station node: not answering").color(Color32::from_rgb(190, 100, 0))
    } else if problems == 0 {
        RichText::new("Station node")
    } else {
        RichText::new(format!("Station node: {problems} to check"))
            .color(Color32::from_rgb(190, 100, 0))
    };
    if ui.selectable_label(view.show_node, text).clicked() {
        out.push(Command::ToggleNode);
    }
}

/// The alert list, newest first: time, who, what, ongoing or cleared, acknowledge.
pub fn alerts_ui(ui: &mut egui::Ui, session: &Session, out: &mut Vec<Command>) {
    ui.horizontal(|ui| {
        ui.heading("Alerts");
        if ui.button("Acknowledge all").clicked() {
            out.push(Command::AcknowledgeAll);
        }
    });
    if !session.alert_message.is_empty() {
        ui.colored_label(Color32::from_rgb(200, 120, 0), &session.alert_message);
    }
    let Some(st) = session.feed.live_station() else {
        ui.label("No source.");
        return;
    };
    let zone = st.zone();
    if st.alerts.list.is_empty() {
        ui.label("No alerts.");
        return;
    }
    egui::ScrollArea::vertical().show(ui, |ui| {
        for a in st.alerts.list.iter().rev() {
            egui::Frame::group(ui.style()).show(ui, |ui| {
                ui.horizontal_wrapped(|ui| {
                    let color = if a.kind.urgent() {
                        Color32::from_rgb(200, 30, 30)
                    } else {
                        Color32::from_rgb(200, 120, 0)
                    };
                    ui.label(RichText::new(zone.hms(a.raised_s)).monospace());
                    ui.label(
                        RichText::new(a.kind.label())
                            .strong()
                            .color(Color32::WHITE)
                            .background_color(if a.active() { color } else { Color32::GRAY }),
                    );
                    ui.strong(st.name_of(a.subject));
                });
                ui.label(&a.detail);
                ui.horizontal(|ui| {
                    ui.label(a.cleared_s.map_or_else(
                        || "ongoing".to_owned(),
                        |c| format!("over at {}", zone.hms(c)),
                    ));
                    if let Some(t) = a.acked_s {
                        ui.label(format!("acknowledged {}", zone.hms(t)));
                    } else {
                        let name =
                            format!("Acknowledge {} {}", st.name_of(a.subject), a.kind.label());
                        if ui
                            .add(egui::Button::new("Acknowledge"))
                            .on_hover_text(&name)
                            .clicked()
                        {
                            out.push(Command::Acknowledge(a.key()));
                        }
                    }
                });
            });
        }
    });
}

pub fn wearers_ui(ui: &mut egui::Ui, session: &Session, view: &mut View, out: &mut Vec<Command>) {
    ui.heading("Wearers");
    let Some(st) = session.feed.station() else {
        ui.label("No source.");
        return;
    };
    let now = session.feed.now_unix_s();
    let today = st.zone().day_start(now);
    egui::ScrollArea::vertical().show(ui, |ui| {
        for (k, (id, w)) in st.wearers.iter().enumerate() {
            let selected = view.persisted.selected == Some(*id);
            egui::Frame::group(ui.style()).show(ui, |ui| {
                ui.horizontal(|ui| {
                    let (rect, _) =
                        ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
                    ui.painter()
                        .circle_filled(rect.center(), 5.0, wearer_color(k));
                    if ui
                        .selectable_label(selected, RichText::new(&w.config.name).strong())
                        .clicked()
                    {
                        out.push(Command::Select(*id));
                    }
                    if let Some(l) = current_level(w, now) {
                        ui.label(
                            RichText::new(l.name())
                                .color(Color32::WHITE)
                                .background_color(level_color(l)),
                        );
                    }
                    // Ongoing alerts about this wearer.
                    for a in st.alerts.list.iter().filter(|a| {
                        a.active() && a.subject == crate::model::alerts::Subject::Wearer(*id)
                    }) {
                        ui.label(
                            RichText::new(a.kind.label())
                                .strong()
                                .color(Color32::WHITE)
                                .background_color(Color32::from_rgb(200, 30, 30)),
                        );
                    }
                });
                let steps = w.steps_between(today, now);
                ui.label(format!(
                    "{steps} steps · {:.0} m today",
                    steps as f64 * w.config.stride_m
                ));
                let seen = w.last_seen_s.map_or_else(
                    || "never heard".into(),
                    |t| {
                        let ago = (now - t).max(0.0);
                        if ago < 90.0 {
                            format!("seen {ago:.0} s ago")
                        } else {
                            format!("seen {:.0} min ago", ago / 60.0)
                        }
                    },
                );
                let battery = w.battery_mv.map_or_else(
                    || "battery ?".into(),
                    |mv| format!("{:.2} V", f64::from(mv) / 1000.0),
                );
                let sync = match w.sync {
                    ConfigSync::Unknown => "settings: unit's own",
                    ConfigSync::Pending { .. } => "settings: pending",
                    ConfigSync::InSync => "settings: applied",
                    ConfigSync::Rejected => "settings: REJECTED",
                    ConfigSync::Undelivered(_) => "settings: not delivered",
                };
                let radio = match w.encrypted {
                    Some(true) => " · encrypted",
                    Some(false) => " · not encrypted",
                    None => "",
                };
                ui.label(format!(
                    "{seen} · {battery} · loss {:.1} % · {sync}{radio}",
                    w.loss_pct()
                ));
            });
        }
    });
}

/// Activity bars for the selected wearer, and the replay bar.
pub fn bottom_ui(ui: &mut egui::Ui, session: &Session, view: &mut View, out: &mut Vec<Command>) {
    replay_bar_ui(ui, session, out);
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
    ui.horizontal(|ui| {
        ui.colored_label(wearer_color(k), RichText::new(&w.config.name).strong());
        ui.selectable_value(&mut whole_day, false, "Last hour");
        ui.selectable_value(&mut whole_day, true, "Whole day");
        ui.label(format!(
            "counts/min · today: sitting {} min, walking {} min, running {} min",
            levels[0], levels[1], levels[2]
        ));
    });
    let minute_now = (now / 60.0).floor() as i64;
    let day_minute = (today / 60.0).floor() as i64;
    let range = if whole_day {
        day_minute..=day_minute + 1439
    } else {
        minute_now - 60..=minute_now
    };
    let bars: Vec<Bar> = w
        .minutes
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
        .collect();
    let cuts = w.config.cut_points;
    let hour_label = format!("hour of the day ({})", zone.abbreviation(now));
    let (x0, x1, label) = if whole_day {
        (0.0, 24.0, hour_label.as_str())
    } else {
        (-60.0, 0.5, "minutes before now")
    };
    Plot::new(if whole_day {
        "activity-day"
    } else {
        "activity-hour"
    })
    .height((ui.available_height() - 4.0).clamp(80.0, 400.0))
    .include_x(x0)
    .include_x(x1)
    .include_y(0.0)
    .include_y(f64::from(cuts.running) * 1.3)
    .allow_drag(false)
    .allow_zoom(false)
    .allow_scroll(false)
    .show_crosshair(false)
    .x_axis_label(label)
    .y_axis_label("counts/min")
    .show(ui, |p| {
        p.bar_chart(BarChart::new("counts", bars));
        p.hline(HLine::new("walking", f64::from(cuts.walking)).color(level_color(Level::Walking)));
        p.hline(HLine::new("running", f64::from(cuts.running)).color(level_color(Level::Running)));
    });
    view.persisted.activity_day = whole_day;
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
    ui.horizontal(|ui| {
        if ui
            .add_enabled(back.is_some(), egui::Button::new("Live"))
            .clicked()
        {
            out.push(Command::Live);
        }
        if let Some((_, playing)) = back
            && ui.button(if playing { "Pause" } else { "Play" }).clicked()
        {
            out.push(Command::TogglePlay);
        }
        ui.label(if back.is_some() {
            "Looking back; live goes on"
        } else {
            "Live"
        });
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

fn replay_bar_ui(ui: &mut egui::Ui, session: &Session, out: &mut Vec<Command>) {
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
        if ui.button(if playing { "Pause" } else { "Play" }).clicked() {
            out.push(Command::TogglePlay);
        }
        if ui.button("Step back").clicked() {
            out.push(Command::StepMinute(false));
        }
        if ui.button("Step").clicked() {
            out.push(Command::StepMinute(true));
        }
        let sl = ui.label("Speed");
        egui::ComboBox::from_id_salt("speed")
            .selected_text(format!("{speed}×"))
            .show_ui(ui, |ui| {
                for s in crate::replay::Playback::SPEEDS {
                    if ui
                        .selectable_label((speed - s).abs() < 1e-9, format!("{s}×"))
                        .clicked()
                    {
                        out.push(Command::Speed(s));
                    }
                }
            })
            .response
            .labelled_by(sl.id);
        let tl = ui.label("Time");
        ui.spacing_mut().slider_width = (ui.available_width() - 90.0).max(200.0);
        let r = ui
            .add(
                egui::Slider::new(&mut t, t0..=t1.max(t0 + 1.0))
                    .custom_formatter(|v, _| zone.hms(v))
                    .show_value(true),
            )
            .labelled_by(tl.id);
        if r.changed() {
            out.push(Command::Seek(t));
        }
    });
}
