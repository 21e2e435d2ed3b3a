//! How the window is shared out at any size: the source bar on top, the activity and replay
//! bar at the bottom, the wearers on the left, the side panels (settings, alerts, station
//! node) on the right, the map in what is left. A window too narrow for several side panels
//! side by side shows one at a time, with tabs; panels never take more than their share, so
//! the map keeps a usable part of the window; a long panel scrolls instead of running under
//! the bars.

use super::{App, Core, Session, bar, map, node, panels, settings, source};
use crate::app::Feed;
use egui::{Color32, RichText};

/// A panel on the right.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The selected wearer's settings.
    Settings,
    /// The alert list.
    Alerts,
    /// The station node.
    Node,
}

impl Side {
    fn title(self) -> &'static str {
        match self {
            Side::Settings => "Settings",
            Side::Alerts => "Alerts",
            Side::Node => "Station node",
        }
    }
}

/// Wide enough (points) for every side panel open at once beside the wearers and the map.
pub const WIDE_PT: f32 = 1600.0;
/// Below this height (points) the activity bars get less of the window.
const LOW_PT: f32 = 800.0;

impl App {
    /// The side panels open, in the order they are drawn.
    fn sides_open(&self) -> Vec<Side> {
        let v = &self.view;
        [
            (v.form.is_some(), Side::Settings),
            (v.show_alerts, Side::Alerts),
            (v.show_node, Side::Node),
        ]
        .into_iter()
        .filter_map(|(open, s)| open.then_some(s))
        .collect()
    }

    /// Lays out and draws the panels around the map, and the map.
    pub(super) fn panels(&mut self, ui: &mut egui::Ui, core: &mut Core) {
        let size = ui.ctx().content_rect().size();
        let low = size.y < LOW_PT;
        egui::Panel::top("source").show(ui, |ui| self.source_and_broker_rows(ui, core));
        // The live bar takes two rows (its Time slider has one of its own): the chart keeps
        // its height and its axis's name under them.
        egui::Panel::bottom("activity")
            .resizable(true)
            .min_size(if low { 195.0 } else { 255.0 })
            .default_size(if low { 225.0 } else { 305.0 })
            .max_size(size.y * 0.45)
            .show(ui, |ui| {
                bar::bottom_ui(ui, &core.session, &mut self.view, &mut self.commands);
            });
        egui::Panel::left("wearers")
            .resizable(true)
            // Never squeezed to a word a line (a source without wearers leaves it narrow).
            .min_size(190.0_f32.min(size.x * 0.25))
            .default_size(330.0_f32.min(size.x * 0.26))
            .max_size(size.x * 0.3)
            .show(ui, |ui| {
                panels::wearers_ui(ui, &core.session, &mut self.view, &mut self.commands);
            });
        self.load_floor_plan(ui.ctx(), &core.session);
        self.side_panels(ui, size.x, &core.session);
        egui::CentralPanel::default().show(ui, |ui| map::map_ui(ui, &core.session, &mut self.view));
    }

    /// Opens the site editor on the serial station's site file (a file that cannot be read
    /// is named and left as it is).
    pub(super) fn open_editor(&mut self, session: &mut Session) {
        if self.editor.is_some() {
            return;
        }
        match crate::config::site_doc::SiteDoc::open(&session.site_path) {
            Ok(doc) => self.editor = Some(super::editor::Editor::new(doc)),
            Err(e) => session.source_message = format!("The site cannot be edited: {e}"),
        }
    }

    /// The site editor's panels: its bar, its lists and its map.
    pub(super) fn editor_panels(&mut self, ui: &mut egui::Ui, core: &mut Core) {
        let Some(e) = self.editor.as_mut() else {
            return;
        };
        let size = ui.ctx().content_rect().size();
        let mut close = false;
        // The station goes on watching: its source bar, status and alerts stay in sight.
        egui::Panel::top("source").show(ui, |ui| {
            source::source_ui(ui, &core.session, &mut self.view, &mut self.commands);
        });
        if self.view.show_alerts {
            egui::Panel::right("editor alerts")
                .resizable(true)
                .default_size(300.0_f32.min(size.x * 0.25))
                .max_size(size.x * 0.3)
                .show(ui, |ui| {
                    egui::ScrollArea::vertical().show(ui, |ui| {
                        panels::alerts_ui(ui, &core.session, &mut self.commands);
                    });
                });
        }
        // The demo runs on a site of its own, built in: what it hears (offered for placing,
        // surveyed with, to learn how) is not your station's radio.
        let demo = matches!(core.session.feed, Feed::Demo(_));
        egui::Panel::top("editor tools").show(ui, |ui| {
            close = super::editor_bar::tools_ui(ui, e);
            if demo {
                ui.label(
                    RichText::new(
                        "The demo is running: what is heard here comes from its own built-in \
                         site, not from your station's radio. This edits your station's site, \
                         the one the serial port's network uses.",
                    )
                    .color(Color32::from_rgb(200, 120, 0)),
                );
            }
        });
        egui::Panel::left("editor lists")
            .resizable(true)
            .default_size(470.0_f32.min(size.x * 0.4))
            .max_size(size.x * 0.5)
            .show(ui, |ui| {
                super::editor::lists_ui(ui, e, core.session.feed.station());
            });
        egui::CentralPanel::default().show(ui, |ui| super::editor_map::map_ui(ui, e));
        if close {
            self.editor = None;
            self.view.fit_map = true;
        }
    }

    /// The side panels: side by side in a wide window, else one at a time with tabs (the
    /// one opened last in front).
    fn side_panels(&mut self, ui: &mut egui::Ui, width: f32, session: &Session) {
        let waiting = self.new_alerts_to_the_front(session);
        let open = self.sides_open();
        // A wearer's settings, opened by selecting them to read their activity, do not hide
        // alerts that wait for a caregiver: the Settings tab is one click away.
        let keep_alerts = waiting > 0 && self.view.side_tab == Some(Side::Alerts);
        if let Some(new) = open.iter().find(|s| !self.view.sides_before.contains(s))
            && !(keep_alerts && *new == Side::Settings)
        {
            self.view.side_tab = Some(*new);
        }
        if self.view.side_tab.is_none_or(|t| !open.contains(&t)) {
            self.view.side_tab = open.last().copied();
        }
        self.view.sides_before.clone_from(&open);
        let wide = width >= WIDE_PT;
        let shown: Vec<Side> = if wide {
            open.clone()
        } else {
            self.view.side_tab.into_iter().collect()
        };
        let max = if wide { width * 0.22 } else { width * 0.34 };
        for side in shown {
            let id = if wide { side.title() } else { "side" };
            egui::Panel::right(id)
                .resizable(true)
                .default_size(320.0_f32.min(max))
                .max_size(max)
                .show(ui, |ui| {
                    if !wide && open.len() > 1 {
                        ui.horizontal_wrapped(|ui| {
                            for s in &open {
                                // The alerts' tab says how many wait, in red, from behind.
                                let title = if *s == Side::Alerts && waiting > 0 {
                                    RichText::new(format!("Alerts ({waiting} waiting)"))
                                        .strong()
                                        .color(Color32::from_rgb(220, 40, 40))
                                } else {
                                    RichText::new(s.title())
                                };
                                if ui
                                    .selectable_label(self.view.side_tab == Some(*s), title)
                                    .clicked()
                                {
                                    self.view.side_tab = Some(*s);
                                }
                            }
                        });
                        ui.separator();
                    }
                    egui::ScrollArea::vertical()
                        .id_salt(side.title())
                        .auto_shrink([false, false])
                        .show(ui, |ui| self.side(ui, side, session));
                });
        }
    }

    /// The alerts waiting for a caregiver, as the badge counts them. One more than last
    /// frame, of a live source (also while looking back), opens the alert list and brings it
    /// in front of a wearer's settings or the station node: a caregiver reading one resident
    /// must not miss another's. The first count seen of a source opens nothing.
    fn new_alerts_to_the_front(&mut self, session: &Session) -> usize {
        let waiting = session
            .feed
            .live_station()
            .map_or(0, |st| st.alerts.unacknowledged().count());
        let live = session.feed.is_live();
        let before = std::mem::replace(&mut self.view.waiting_before, live.then_some(waiting));
        if live && before.is_some_and(|b| waiting > b) {
            self.view.show_alerts = true;
            self.view.side_tab = Some(Side::Alerts);
        }
        waiting
    }

    fn side(&mut self, ui: &mut egui::Ui, side: Side, s: &Session) {
        let (v, out) = (&mut self.view, &mut self.commands);
        match side {
            Side::Settings => settings::settings_ui(ui, s, v, out),
            Side::Alerts => panels::alerts_ui(ui, s, out),
            Side::Node => node::node_ui(ui, s, v, out),
        }
    }
}
