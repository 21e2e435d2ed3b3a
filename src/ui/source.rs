//! The source bar along the top: where the picture comes from, the status line, the alert
//! badge and the station node button; and the question asked before live monitoring stops.

use egui::{Color32, RichText};

use super::{Command, Feed, Session, View};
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
        serial_ui(ui, session, view, out);
        ui.separator();
        log_ui(ui, view, out);
        ui.separator();
        alert_badge(ui, session, view, out);
        node_button(ui, session, view, out);
        if ui
            .button("Edit site")
            .on_hover_text(
                "The floor plan, beacons, walls, rooms and wearers of the serial station's site",
            )
            .clicked()
        {
            out.push(Command::EditSite);
        }
        if ui
            .button("Trends")
            .on_hover_text("Each resident's days against their own normal, most changed first")
            .clicked()
        {
            out.push(Command::ShowTrends);
        }
        if ui
            .button("Export day report…")
            .on_hover_text("CSV files and a PNG chart of the day shown")
            .clicked()
        {
            out.push(Command::ShowExport);
        }
        if ui
            .button("Shift handover…")
            .on_hover_text("Last night per resident and for the site: up, bathroom, falls, alerts")
            .clicked()
        {
            out.push(Command::ShowHandover);
        }
        if ui
            .button("Help")
            .on_hover_text("What the map, the activity and each alert mean (F1)")
            .clicked()
        {
            view.help.0 = !view.help.0;
        }
    });
    status_ui(ui, session);
    // What choosing a source said (a log that could not be read): on a line of its own, so
    // the bar above keeps its place.
    if !session.source_message.is_empty() {
        ui.add(
            egui::Label::new(
                RichText::new(&session.source_message).color(Color32::from_rgb(200, 30, 30)),
            )
            .wrap(),
        );
    }
}

/// The serial port: the port list, the typed path, connect and disconnect (its baud and API
/// mode are set in the Station node panel).
fn serial_ui(ui: &mut egui::Ui, session: &Session, view: &mut View, out: &mut Vec<Command>) {
    let label = ui.label("Serial port");
    let combo = egui::ComboBox::from_id_salt("ports")
        .selected_text(if view.persisted.port_path.trim().is_empty() {
            "pick…"
        } else if view
            .ports
            .iter()
            .any(|p| p == view.persisted.port_path.trim())
        {
            "listed"
        } else {
            "not listed"
        })
        .show_ui(ui, |ui| {
            if view.ports.is_empty() {
                ui.label("no serial ports found; type a path");
            }
            for p in &view.ports {
                ui.selectable_value(&mut view.persisted.port_path, p.clone(), p);
            }
        });
    // Its name for screen readers (and tests): the ports it lists.
    let enabled = ui.is_enabled();
    combo.response.widget_info(|| {
        egui::WidgetInfo::labeled(egui::Role::ComboBox, enabled, "Serial ports found")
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
    // The baud and API mode are the installer's: in the Station node panel.
    // A link that gave up is not connected: Connect, not Reconnect (Disconnect still leaves).
    let serial = matches!(session.feed, Feed::Serial(_));
    let connected = matches!(&session.feed, Feed::Serial(s) if !s.status.starts_with("stopped"));
    if ui
        .add_enabled(
            !view.persisted.port_path.trim().is_empty(),
            egui::Button::new(if connected { "Reconnect" } else { "Connect" }),
        )
        .clicked()
    {
        out.push(Command::ConnectSerial);
    }
    if serial && ui.button("Disconnect").clicked() {
        out.push(Command::Disconnect);
    }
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
        match &session.feed {
            // A link that gave up is not watching: said in red.
            Feed::Serial(s) if s.status.starts_with("stopped") => {
                ui.colored_label(Color32::from_rgb(200, 30, 30), session.feed.describe());
            }
            _ => {
                ui.label(session.feed.describe());
            }
        }
        for note in [&session.desktop_note, &session.sound_note]
            .into_iter()
            .flatten()
        {
            ui.colored_label(Color32::from_rgb(200, 120, 0), note);
        }
        // A day of the logs that could not be read again (a log moved or rewritten since).
        if let Feed::Log(l) = &session.feed
            && let Some(p) = l.replay.problem()
        {
            ui.colored_label(Color32::from_rgb(200, 30, 30), p);
        }
        // The frame counters are the installer's (Station node panel); a caregiver is told
        // only that the radio brings what cannot be read, when it does.
        if let Some((f, _)) = frame_stats(session)
            && f.rejected_total() * 50 > f.accepted_total() + f.rejected_total()
        {
            ui.colored_label(
                Color32::from_rgb(200, 120, 0),
                "Some of what the receiver hears cannot be read: see Station node",
            );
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
        && (st.untrusted.messages > 0 || st.refused.total() > 0)
    {
        ui.colored_label(Color32::from_rgb(200, 120, 0), st.trust_words());
    }
}

/// The source's frame counters since it opened, and the messages decoded (a serial link
/// counts frames only).
pub(super) fn frame_stats(
    session: &Session,
) -> Option<(&crate::protocol::xbee::FrameStats, Option<u64>)> {
    fn decoded(d: &crate::protocol::Decoder) -> (&crate::protocol::xbee::FrameStats, Option<u64>) {
        (d.frame_stats(), Some(d.message_stats().accepted_total()))
    }
    match &session.feed {
        Feed::Serial(s) => Some((&s.stats.frames, None)),
        Feed::Demo(d) => Some(decoded(d.decoder())),
        Feed::Log(l) => Some(decoded(l.replay.decoder())),
        Feed::None(_) => None,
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

/// The log to open: its path typed, *Open log* (or Enter).
fn log_ui(ui: &mut egui::Ui, view: &mut View, out: &mut Vec<Command>) {
    let log_label = ui.label("Log");
    let log_edit = ui
        .add(
            egui::TextEdit::singleline(&mut view.log_field)
                .hint_text("path of a log or a folder of logs")
                .desired_width(240.0),
        )
        .labelled_by(log_label.id)
        .on_hover_text(
            "A session log (.pnslog or .pnslog.gz, such as sample-logs/care-home-day.pnslog.gz) \
             or a folder of the recorder's daily logs",
        );
    let enter = log_edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
    let typed = !view.log_field.trim().is_empty();
    let open = ui
        .add_enabled(typed, egui::Button::new("Open log"))
        .on_disabled_hover_text("Type the path of a log, or of a folder of logs, first")
        .clicked();
    if (open || enter) && typed {
        out.push(Command::OpenLog(view.log_field.trim().into()));
    }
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

/// "Stop watching the port live?", while a source waits for the answer.
pub fn switch_question(ctx: &egui::Context, session: &Session, out: &mut Vec<Command>) {
    let (Some(p), Feed::Serial(s)) = (&session.pending, &session.feed) else {
        return;
    };
    let modal = egui::Modal::new(egui::Id::unique("switch source")).show(ctx, |ui| {
        ui.set_max_width(420.0);
        ui.heading("Stop live monitoring?");
        ui.label(format!(
            "Showing {} stops watching {} live: while it is shown, nothing the station \
             receives is shown and no alert is raised.",
            p.what, s.path
        ));
        ui.horizontal(|ui| {
            if ui
                .button(format!("Stop live and show {}", p.what))
                .clicked()
            {
                out.push(Command::ConfirmSwitch(true));
            }
            if ui.button("Keep watching live").clicked() {
                out.push(Command::ConfirmSwitch(false));
            }
        });
    });
    // Escape, or a click beside it: keep watching.
    if modal.should_close() {
        out.push(Command::ConfirmSwitch(false));
    }
}
