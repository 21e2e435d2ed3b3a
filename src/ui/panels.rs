//! The panels: each reads the session, changes only the view, and pushes commands.

use crate::model::alerts::{AlertKind, FallCause};
use egui::{Color32, RichText};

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

pub(super) fn level_color(l: Level) -> Color32 {
    match l {
        Level::Sitting => Color32::from_rgb(0x7f, 0x8c, 0x9d),
        Level::Walking => Color32::from_rgb(0x2e, 0xa0, 0x43),
        Level::Running => Color32::from_rgb(0xe0, 0x6c, 0x00),
    }
}

/// What a level on a card means, by the wearer's cut points.
fn level_hover(l: Level, cuts: crate::algo::counts::CutPoints) -> String {
    match l {
        Level::Sitting => format!(
            "The last minute was under {} counts/min: sitting, lying or standing still",
            cuts.walking
        ),
        Level::Walking => format!(
            "The last minute was {}–{} counts/min: walking",
            cuts.walking,
            cuts.running.saturating_sub(1)
        ),
        Level::Running => format!(
            "The last minute was {} counts/min or more: running",
            cuts.running
        ),
    }
}

/// The level of the wearer's latest minute.
fn current_level(w: &WearerState, now: f64) -> Option<Level> {
    w.latest_minute(now)
        .map(|m| w.config.cut_points.level(m.counts))
}

/// Keyboard: Space play/pause, ←/→ a minute back/forward, +/− speed, Home/End the start and
/// end of the day shown. For a live source Home is the day's start and End live again; live,
/// ← looks back a minute; looking back, the keys play the look-back as they play a log.
pub fn keys(ui: &egui::Ui, session: &Session, out: &mut Vec<Command>) {
    if ui.ctx().egui_wants_keyboard_input() {
        return;
    }
    let zone = session.zone();
    let now = session.feed.now_unix_s();
    let (home, end) = (
        ui.input(|i| i.key_pressed(egui::Key::Home)),
        ui.input(|i| i.key_pressed(egui::Key::End)),
    );
    if let Feed::Log(l) = &session.feed {
        let (t0, t1) = l.replay.span_s();
        if home {
            out.push(Command::Seek(zone.day_start(now).max(t0)));
        }
        if end {
            // The last instant of the day (a record at midnight is the next day's).
            out.push(Command::Seek(
                (zone.next_day_start(zone.day_start(now)) - 1e-3).min(t1),
            ));
        }
    } else if let Some(start) = session.feed.live_start_unix_s() {
        if home {
            out.push(Command::LookBack(zone.day_start(now).max(start)));
        }
        if end {
            out.push(Command::Live);
        }
        if session.feed.back().is_none() {
            if !home && ui.input(|i| i.key_pressed(egui::Key::ArrowLeft)) {
                out.push(Command::LookBack((now - 60.0).max(start)));
            }
            return;
        }
    } else {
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
    if !session.alert_note.is_empty() {
        ui.label(&session.alert_note);
    }
    let Some(st) = session.feed.live_station() else {
        ui.label("No source.");
        return;
    };
    let mut list: Vec<_> = st.alerts.all().collect();
    if list.is_empty() {
        ui.label("No alerts.");
        return;
    }
    // Falls nobody has acknowledged first, then newest first; the side panel scrolls.
    let waiting_fall =
        |a: &crate::model::alerts::Alert| a.kind == AlertKind::Fall && a.acked_s.is_none();
    list.sort_by(|a, b| {
        waiting_fall(b)
            .cmp(&waiting_fall(a))
            .then(b.raised_s.total_cmp(&a.raised_s))
    });
    // Who is answering: their name goes with each acknowledgement (the journal, the
    // handover, the broker).
    if list.iter().any(|a| a.acked_s.is_none()) {
        ui.horizontal_wrapped(|ui| {
            let label = ui.label("Acknowledging as");
            let mut who = session.acknowledger.clone();
            if ui
                .add(
                    egui::TextEdit::singleline(&mut who)
                        .hint_text("your name")
                        .desired_width(140.0),
                )
                .labelled_by(label.id)
                .changed()
            {
                out.push(Command::Acknowledger(who));
            }
        });
    }
    for a in list {
        alert_card(ui, st, a, &session.acknowledger, out);
    }
}

/// "✔ acknowledged 03:04:05 by Nurse Ada as a near-miss": who, and for a fall what the
/// caregiver who came found it to be.
fn acknowledged(a: &crate::model::alerts::Alert, at: &str) -> String {
    let found = a
        .fall
        .as_ref()
        .and_then(|f| f.cause)
        .map(|c| format!(" as a {}", c.label()))
        .unwrap_or_default();
    if a.acked_by.is_empty() {
        format!("✔ acknowledged {at}{found}")
    } else {
        format!("✔ acknowledged {at} by {}{found}", a.acked_by)
    }
}

/// One alert: open ones in colour with an *Acknowledge* button; acknowledged ones faded,
/// with a tick and when; over ones with a grey badge.
fn alert_card(
    ui: &mut egui::Ui,
    st: &crate::model::Station,
    a: &crate::model::alerts::Alert,
    by: &str,
    out: &mut Vec<Command>,
) {
    let zone = st.zone();
    egui::Frame::group(ui.style()).show(ui, |ui| {
        ui.set_width(ui.available_width());
        if a.acked_s.is_some() {
            ui.set_opacity(0.6);
        }
        ui.horizontal_wrapped(|ui| {
            let color = if a.kind.urgent() {
                Color32::from_rgb(200, 30, 30)
            } else {
                Color32::from_rgb(200, 120, 0)
            };
            let open = a.active() && a.acked_s.is_none();
            ui.label(RichText::new(zone.hms(a.raised_s)).monospace());
            ui.label(
                RichText::new(a.kind.label())
                    .strong()
                    .color(Color32::WHITE)
                    .background_color(if open { color } else { Color32::GRAY }),
            );
            ui.strong(st.name_of(a.subject));
        });
        ui.label(&a.detail);
        ui.horizontal_wrapped(|ui| {
            ui.label(a.cleared_s.map_or_else(
                || "ongoing".to_owned(),
                |c| format!("over at {}", zone.hms(c)),
            ));
            if let Some(t) = a.acked_s {
                ui.label(
                    RichText::new(acknowledged(a, &zone.hms(t)))
                        .color(Color32::from_rgb(0x2e, 0xa0, 0x43)),
                );
            } else if a.kind == AlertKind::Fall {
                // A fall is acknowledged by someone who is with the wearer, by name, saying
                // what it was (the handover and the journal tell who came).
                let named = !by.trim().is_empty();
                for cause in FallCause::ALL {
                    let name = format!(
                        "Acknowledge {}'s fall as {}",
                        st.name_of(a.subject),
                        cause.label()
                    );
                    if ui
                        .add_enabled(
                            named,
                            egui::Button::new(format!("Acknowledge: {}", cause.label())),
                        )
                        .on_hover_text(&name)
                        .on_disabled_hover_text(
                            "A fall is acknowledged by whoever is with the resident: type your \
                             name in \"Acknowledging as\" first.",
                        )
                        .clicked()
                    {
                        out.push(Command::AcknowledgeFall(a.key(), cause));
                    }
                }
                // After the buttons, so that they stay where they are when it goes: a name
                // typed must not move another button under the pointer.
                if !named {
                    ui.label(
                        RichText::new("Type your name in \"Acknowledging as\" to acknowledge it")
                            .color(Color32::from_rgb(200, 120, 0)),
                    );
                }
            } else {
                let name = format!("Acknowledge {} {}", st.name_of(a.subject), a.kind.label());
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
                // As wide as the panel, whatever the figures say this second.
                ui.set_width(ui.available_width());
                ui.horizontal_wrapped(|ui| {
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
                            RichText::new(l.shown())
                                .color(Color32::WHITE)
                                .background_color(level_color(l)),
                        )
                        .on_hover_text(level_hover(l, w.config.cut_points));
                    }
                    // Ongoing alerts about this wearer.
                    for a in st
                        .alerts
                        .all()
                        .filter(|a| a.active() && a.subject.wearer() == Some(*id))
                    {
                        ui.label(
                            RichText::new(a.kind.label())
                                .strong()
                                .color(Color32::WHITE)
                                .background_color(Color32::from_rgb(200, 30, 30)),
                        );
                    }
                    waiting_ui(
                        ui,
                        session.feed.live_station(),
                        *id,
                        session.feed.live_now_unix_s(),
                    );
                });
                if let Some(v) = session.presence(*id).and_then(|p| p.current()) {
                    let zone = st.zone();
                    ui.label(RichText::new(room_words(st, v, zone)).strong());
                }
                let steps = w.steps_between(today, now);
                ui.label(format!(
                    "{steps} steps · {:.0} m today",
                    steps as f64 * w.config.stride_m
                ));
                status_ui(ui, w, now);
                weak_signal_ui(ui, w);
            });
        }
    });
}

/// When the unit was last heard, its battery, and its settings once some were sent.
fn status_ui(ui: &mut egui::Ui, w: &WearerState, now: f64) {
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
    ui.horizontal_wrapped(|ui| {
        ui.label(seen);
        battery_ui(ui, w);
        // Said once settings were sent: "none sent" is the usual state, and
        // nothing for a caregiver to do.
        if w.sync != ConfigSync::Unknown {
            let (sync, why) = sync_words(w.sync);
            ui.label(sync).on_hover_text(why);
        }
    });
}

/// Alerts about wearer `id` that are over but nobody has acknowledged, a badge a kind ("FALL
/// 03:00 not acknowledged", "inactive ×3 not acknowledged"), the details on hover: the card
/// of a resident whose fall at 03:00 waits since says so, not only the alert list. Of the
/// live station `live` (what waits now, as the Alerts list shows it, even while looking back),
/// its times with the date when not of today (`now`).
fn waiting_ui(ui: &mut egui::Ui, live: Option<&crate::model::Station>, id: u16, now: f64) {
    /// Alerts listed on hover at most (the rest counted).
    const LISTED: usize = 5;
    let Some(st) = live else {
        return;
    };
    let mut kinds: Vec<(AlertKind, Vec<&crate::model::alerts::Alert>)> = Vec::new();
    for a in st
        .alerts
        .all()
        .filter(|a| !a.active() && a.needs_attention() && a.subject.wearer() == Some(id))
    {
        match kinds.iter_mut().find(|(k, _)| *k == a.kind) {
            Some((_, v)) => v.push(a),
            None => kinds.push((a.kind, vec![a])),
        }
    }
    let zone = st.zone();
    let today = zone.day_start(now);
    let when = |t: f64| {
        if t >= today {
            zone.hm(t)
        } else {
            zone.date_hm(t)
        }
    };
    for (kind, list) in kinds {
        let text = match list.as_slice() {
            [one] => format!("{} {} not acknowledged", kind.label(), when(one.raised_s)),
            many => format!("{} ×{} not acknowledged", kind.label(), many.len()),
        };
        let mut details: Vec<String> = list
            .iter()
            .rev()
            .take(LISTED)
            .map(|a| format!("{}: {}", when(a.raised_s), a.detail))
            .collect();
        if list.len() > LISTED {
            details.push(format!("and {} more", list.len() - LISTED));
        }
        ui.label(
            RichText::new(text)
                .color(Color32::BLACK)
                .background_color(Color32::from_rgb(240, 170, 40)),
        )
        .on_hover_text(format!(
            "Over, and waiting for someone to acknowledge it in the Alerts list (newest \
             first):\n{}",
            details.join("\n")
        ));
    }
}

/// Reception in a caregiver's words, only when it matters (the figures and the encryption
/// are in the Station node panel).
fn weak_signal_ui(ui: &mut egui::Ui, w: &WearerState) {
    let lost = w.loss_pct();
    if lost >= WEAK_SIGNAL_LOSS_PCT {
        ui.label(
            RichText::new(format!(
                "weak signal: {lost:.0} % of its messages do not arrive"
            ))
            .color(Color32::from_rgb(200, 120, 0)),
        )
        .on_hover_text(
            "The unit is often out of the beacons' reach, or a beacon near its usual places \
             has failed. What does arrive is shown.",
        );
    }
}

/// The share of a unit's messages lost from which its card says its signal is weak, %: a
/// unit in reach loses a few (collisions), one often out of reach loses many.
const WEAK_SIGNAL_LOSS_PCT: f64 = 10.0;

/// The battery as a caregiver reads it: full, ok, low (the wearer's low-battery alert) or
/// replace (so low the unit may stop soon), with the volts on hover.
fn battery_ui(ui: &mut egui::Ui, w: &WearerState) {
    let Some(mv) = w.battery_mv else {
        ui.label("battery: not reported yet");
        return;
    };
    let low = w.config.alerts.low_battery_mv;
    let (word, color) = battery_level(mv, low);
    ui.label(RichText::new(format!("battery {word}")).color(color))
        .on_hover_text(format!(
            "{} (low under {})",
            crate::model::alerts::volts(mv),
            crate::model::alerts::volts(low)
        ));
}

/// The battery's level in words, by the wearer's low-battery threshold (a lithium cell:
/// full from 0.5 V over it, replace from 0.2 V under it).
#[must_use]
pub fn battery_level(mv: u16, low_mv: u16) -> (&'static str, Color32) {
    let mv = u32::from(mv);
    let low = u32::from(low_mv);
    if low > 0 && mv + 200 < low {
        ("replace", Color32::from_rgb(200, 30, 30))
    } else if mv < low {
        ("low", Color32::from_rgb(200, 120, 0))
    } else if mv >= low + 500 {
        ("full", Color32::from_rgb(0x2e, 0xa0, 0x43))
    } else {
        ("ok", Color32::from_rgb(0x2e, 0xa0, 0x43))
    }
}

/// The settings' state in words, and what it means.
fn sync_words(sync: ConfigSync) -> (&'static str, &'static str) {
    match sync {
        ConfigSync::Unknown => (
            "settings: none sent",
            "No settings sent to this unit this session: it uses what it had.",
        ),
        ConfigSync::Pending { .. } => (
            "settings: pending",
            "Sent; waiting for the unit to say it took them.",
        ),
        ConfigSync::InSync => (
            "settings: as sent",
            "The unit reports the settings that were sent.",
        ),
        ConfigSync::Rejected => (
            "settings: refused",
            "The unit refused the settings sent: check them, and send again.",
        ),
        ConfigSync::Undelivered(_) => (
            "settings: not delivered",
            "The station node could not deliver the settings (the unit out of range?): send \
             them again once it is heard.",
        ),
    }
}

/// "in the Lounge since 10:12", "outside every room since 02:40".
#[must_use]
pub fn room_words(
    st: &crate::model::Station,
    v: &crate::algo::rooms::Visit,
    zone: &crate::days::Zone,
) -> String {
    match (v.known, v.room.and_then(|i| st.rooms.get(i))) {
        (true, Some(r)) => format!("in {} since {}", r.name, zone.hm(v.from_s)),
        (true, None) => format!("outside every room since {}", zone.hm(v.from_s)),
        // The beacon that would tell is silent: where the position points, not a room.
        (false, Some(r)) => format!(
            "room unknown (a beacon is silent), near {} since {}",
            r.name,
            zone.hm(v.from_s)
        ),
        (false, None) => format!(
            "room unknown (a beacon is silent) since {}",
            zone.hm(v.from_s)
        ),
    }
}

/// A pale colour of its own for each room (the map's fill, the timeline's bands).
#[must_use]
pub fn room_color(index: Option<usize>) -> Color32 {
    const PALE: [Color32; 8] = [
        Color32::from_rgb(0xa6, 0xce, 0xe3),
        Color32::from_rgb(0xb2, 0xdf, 0x8a),
        Color32::from_rgb(0xfb, 0x9a, 0x99),
        Color32::from_rgb(0xfd, 0xbf, 0x6f),
        Color32::from_rgb(0xca, 0xb2, 0xd6),
        Color32::from_rgb(0xff, 0xff, 0x99),
        Color32::from_rgb(0x8d, 0xd3, 0xc7),
        Color32::from_rgb(0xfc, 0xcd, 0xe5),
    ];
    index.map_or(Color32::from_gray(120), |i| PALE[i % PALE.len()])
}
