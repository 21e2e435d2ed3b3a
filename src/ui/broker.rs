//! The MQTT broker in the window (`docs/mqtt.md`): a row under the source bar to publish
//! this station to a broker, and the broker view, which watches every station under it:
//! a site selector, the wearers grouped by site with each site's "stale since …", and the
//! alerts of all sites in one list, acknowledged from here.

use egui::{Color32, RichText};

use super::{App, Command, Core, Feed, Session, View};
use crate::mqtt::BrokerUrl;
use crate::mqtt::watch::{ViewAlert, Watcher};
use crate::station::{PublishChoice, Publishing};

/// The window's broker state (publishing and the broker view's watcher are the core's:
/// [`crate::station::Publishing`], [`Core::viewing`]).
#[derive(Default)]
pub struct Broker {
    /// Why the broker view could not open.
    pub watch_error: String,
    /// The site shown in the broker view (`None`: all).
    pub site: Option<String>,
}

impl App {
    /// Tells the core what the window's choices ask it to publish (it publishes on its own
    /// thread, drawn or not): a serial station while *Publish this station* is ticked, the
    /// demo only while *Publish the demo* is; a viewer-only window asks for nothing.
    pub(super) fn choose_publishing(&self, core: &mut Core) {
        let p = &self.view.persisted;
        // Each kind of source only by its own box (the core checks the source it steps).
        let wanted = p.publish || p.publish_demo;
        core.publishing
            .choose((wanted && !self.view.viewer_only).then(|| PublishChoice {
                url: p.broker_url.trim().to_owned(),
                raw: p.publish_raw,
                home_assistant: p.publish_home_assistant,
                serial: p.publish,
                demo: p.publish_demo,
                insecure: p.insecure_broker,
            }));
    }

    /// The broker's commands.
    pub(super) fn apply_broker(
        &mut self,
        c: Command,
        viewing: &mut Option<Watcher>,
        session: &Session,
        wake: &(impl Fn() + Clone + Send + 'static),
    ) {
        match c {
            Command::WatchBroker => {
                self.broker.watch_error.clear();
                let wake = wake.clone();
                let p = &self.view.persisted;
                match BrokerUrl::parse(&p.broker_url).and_then(|mut url| {
                    url.insecure = p.insecure_broker;
                    Watcher::start(
                        &url,
                        Some(Box::new(wake)),
                        Some(crate::mqtt::watch::viewer_id(
                            session
                                .site_path
                                .parent()
                                .unwrap_or(std::path::Path::new(".")),
                        )),
                    )
                }) {
                    Ok(mut w) => {
                        self.broker.site.clone_from(&p.broker_site);
                        // The site last chosen is followed past the sites cap.
                        w.named.extend(p.broker_site.iter().cloned());
                        if !p.caregiver.trim().is_empty() {
                            p.caregiver.trim().clone_into(&mut w.caregiver);
                        }
                        *viewing = Some(w);
                    }
                    Err(e) => self.broker.watch_error = e,
                }
            }
            Command::CloseBroker => *viewing = None,
            Command::AcknowledgeRemote(site, key, cause) => {
                if let Some(w) = viewing {
                    if !self.view.persisted.caregiver.trim().is_empty() {
                        self.view
                            .persisted
                            .caregiver
                            .trim()
                            .clone_into(&mut w.caregiver);
                    }
                    w.acknowledge_as(&site, &key, cause);
                }
            }
            _ => {}
        }
    }

    /// The source bar and the Broker row under it (the main screen and the broker view).
    pub(super) fn source_and_broker_rows(&mut self, ui: &mut egui::Ui, core: &Core) {
        super::source::source_ui(ui, &core.session, &mut self.view, &mut self.commands);
        let demo = matches!(core.session.feed, Feed::Demo(_));
        broker_row(
            ui,
            (core.viewing.is_some(), &self.broker.watch_error),
            &core.publishing,
            demo,
            &mut self.view,
            &mut self.commands,
        );
    }

    /// The broker view: the source bar, the alerts of all sites, the sites' wearers.
    pub(super) fn broker_panels(&mut self, ui: &mut egui::Ui, core: &mut Core) {
        egui::Panel::top("source").show(ui, |ui| self.source_and_broker_rows(ui, core));
        let Some(w) = &core.viewing else {
            return;
        };
        let width = ui.ctx().content_rect().width();
        // Worked out once a frame, for both panels.
        let alerts = w.alerts();
        egui::Panel::right("broker alerts")
            .resizable(true)
            .default_size(380.0_f32.min(width * 0.4))
            .show(ui, |ui| {
                alerts_ui(
                    ui,
                    w,
                    &alerts,
                    self.broker.site.as_deref(),
                    &mut self.commands,
                );
            });
        egui::CentralPanel::default().show(ui, |ui| {
            sites_ui(ui, w, &alerts, &mut self.broker.site);
        });
        // Remembered: the next broker view follows it whatever the sites cap.
        if let Some(s) = &self.broker.site {
            self.view.persisted.broker_site = Some(s.clone());
        }
    }
}

/// The row under the source bar: the broker's URL, *Publish*, *Watch broker*, and how the
/// publisher is doing.
pub(super) fn broker_row(
    ui: &mut egui::Ui,
    (viewing, watch_error): (bool, &str),
    publishing: &Publishing,
    demo: bool,
    view: &mut View,
    out: &mut Vec<Command>,
) {
    ui.horizontal_wrapped(|ui| {
        let label = ui.label("Broker");
        ui.add(
            egui::TextEdit::singleline(&mut view.persisted.broker_url)
                .hint_text("mqtt://broker.local:1883")
                .desired_width(240.0),
        )
        .labelled_by(label.id)
        .on_hover_text(
            "mqtts://USER@host[:port]?password_file=FILE&key_file=FILE (docs/mqtt.md): the \
             password from a file or PNS_MQTT_PASSWORD, the site's key to sign and check every \
             message; ca=FILE to trust another CA",
        );
        if view.viewer_only {
            ui.label("Viewer only: this window publishes nothing");
        } else if demo {
            ui.checkbox(&mut view.persisted.publish_demo, "Publish the demo")
                .on_hover_text("The simulated residents, under pns/demo-<site>/… so that no viewer takes them for real ones");
        } else {
            ui.checkbox(&mut view.persisted.publish, "Publish this station")
                .on_hover_text("Wearers, beacons and alerts under pns/<site>/… (the station goes on the same without the broker)");
        }
        // The installer's choices, folded away.
        ui.menu_button("Broker options", |ui| {
            ui.checkbox(&mut view.persisted.publish_raw, "Publish the raw serial bytes too")
                .on_hover_text("pns/<site>/raw: every byte from the station node, for a remote look at the radio");
            ui.checkbox(&mut view.persisted.publish_home_assistant, "Home Assistant")
                .on_hover_text("Discovery messages: each wearer's battery, room, activity and steps as sensors in Home Assistant");
            ui.checkbox(&mut view.persisted.insecure_broker, "Insecure broker")
                .on_hover_text("Use a broker with no login, or plain text over a network: anyone who reaches it can read the residents' alerts and forge them. For a trial only.");
        });
        let red = Color32::from_rgb(200, 30, 30);
        if view.persisted.insecure_broker
            && let Ok(u) = BrokerUrl::parse(&view.persisted.broker_url)
            && let Some(why) = u.trust_problem()
        {
            ui.label(RichText::new(format!("INSECURE broker — {why}")).color(red).strong());
        }
        if viewing {
            let label = ui.label("Acknowledging as");
            ui.add(
                egui::TextEdit::singleline(&mut view.persisted.caregiver)
                    .hint_text("your name, as the site lists it")
                    .desired_width(140.0),
            )
            .labelled_by(label.id)
            .on_hover_text(
                "A station takes an acknowledgement only from a caregiver its site lists \
                 (caregivers in site.ron); empty: the broker user's name",
            );
            if ui.button("Close broker view").clicked() {
                out.push(Command::CloseBroker);
            }
        } else if ui
            .add_enabled(
                !view.persisted.broker_url.trim().is_empty(),
                egui::Button::new("Watch broker"),
            )
            .on_hover_text("Every station under the broker: their wearers and alerts")
            .clicked()
        {
            out.push(Command::WatchBroker);
        }
        if let Some(p) = &publishing.publisher {
            let text = RichText::new(p.status());
            ui.label(if p.connected() { text } else { text.color(red) });
        } else if !publishing.error.is_empty() {
            ui.label(RichText::new(format!("Not publishing: {}", publishing.error)).color(red));
        }
        if !watch_error.is_empty() {
            ui.label(RichText::new(format!("Broker view: {watch_error}")).color(red));
        }
    });
}

/// A time on this machine's clock: the time of day, with the date when it is not today.
fn when(t: f64) -> String {
    static ZONE: std::sync::LazyLock<crate::days::Zone> =
        std::sync::LazyLock::new(crate::days::Zone::system);
    if (ZONE.day_start(t) - ZONE.day_start(crate::mqtt::now_unix_s())).abs() < 1.0 {
        ZONE.hms(t)
    } else {
        ZONE.date_hm(t)
    }
}

const RED: Color32 = Color32::from_rgb(200, 30, 30);

/// The alerts of every site (or of the site chosen): the open ones to acknowledge first,
/// urgent first; then the ongoing acknowledged; the closed ones folded away.
fn alerts_ui(
    ui: &mut egui::Ui,
    w: &Watcher,
    alerts: &[ViewAlert],
    site: Option<&str>,
    out: &mut Vec<Command>,
) {
    let now = crate::mqtt::now_unix_s();
    let alerts: Vec<&ViewAlert> = alerts
        .iter()
        .filter(|a| site.is_none_or(|s| s == a.site))
        .collect();
    let to_ack = alerts
        .iter()
        .filter(|a| a.open && !a.acknowledged())
        .count();
    ui.heading(format!(
        "Alerts, {} ({to_ack} to acknowledge)",
        site.unwrap_or("all sites")
    ));
    if !w.message.is_empty() {
        ui.colored_label(RED, &w.message);
    }
    let (open, closed): (Vec<_>, Vec<_>) = alerts.into_iter().partition(|a| a.open);
    egui::ScrollArea::vertical().show(ui, |ui| {
        if open.is_empty() {
            ui.label("No open alerts.");
        }
        for a in &open {
            alert_row(ui, w, a, now, out);
        }
        if !closed.is_empty() {
            egui::CollapsingHeader::new(format!("Closed ({})", closed.len()))
                .id_salt("closed alerts")
                .show(ui, |ui| {
                    for a in &closed {
                        alert_row(ui, w, a, now, out);
                    }
                });
        }
    });
}

fn alert_row(ui: &mut egui::Ui, w: &Watcher, a: &ViewAlert, now: f64, out: &mut Vec<Command>) {
    let view = w.sites.get(&a.site);
    let stale = view.and_then(|v| v.stale(now));
    ui.horizontal_wrapped(|ui| {
        let site = view.and_then(|v| v.name()).unwrap_or(&a.site);
        let text = RichText::new(format!("{}  {site}: {}", when(a.raised_s()), a.text()));
        ui.label(if a.open && a.urgent() && !a.acknowledged() {
            text.strong().color(RED)
        } else if a.open {
            text
        } else {
            text.weak()
        });
        if a.cleared() {
            ui.weak("(over)");
        }
        if stale.is_some() && a.open {
            ui.colored_label(RED, "(site stale: may have changed)");
        }
        if a.acknowledged() {
            ui.weak("acknowledged");
        } else if a.ack_pending(now) {
            ui.weak("acknowledgement sent…");
        } else if a.open {
            let label = if a.ack_sent_s.is_some() {
                "Acknowledge again"
            } else {
                "Acknowledge"
            };
            // A fall is acknowledged saying what it was.
            let causes: Vec<Option<crate::model::alerts::FallCause>> = if a.alert["kind"] == "fall"
            {
                crate::model::alerts::FallCause::ALL.map(Some).to_vec()
            } else {
                vec![None]
            };
            for cause in causes {
                let text = match cause {
                    Some(c) => format!("{label}: {}", c.label()),
                    None => label.to_owned(),
                };
                let b = ui.button(text);
                let b = if stale.is_some() {
                    b.on_hover_text(
                        "The site is stale: its station may not get this until it is back",
                    )
                } else {
                    b
                };
                if b.clicked() {
                    out.push(Command::AcknowledgeRemote(
                        a.site.clone(),
                        a.alert["key"].clone(),
                        cause,
                    ));
                }
            }
        }
    });
    ui.separator();
}

/// The sites: the connection, a selector (with each site's alerts to acknowledge), then
/// each site's wearers.
fn sites_ui(ui: &mut egui::Ui, w: &Watcher, alerts: &[ViewAlert], selected: &mut Option<String>) {
    let now = crate::mqtt::now_unix_s();
    // Each site's alerts to acknowledge.
    let mut counts = std::collections::BTreeMap::<&str, usize>::new();
    for a in alerts {
        if a.open && !a.acknowledged() {
            *counts.entry(&a.site).or_default() += 1;
        }
    }
    let to_ack = |site: &str| counts.get(site).copied().unwrap_or(0);
    connection_banner(ui, w);
    // What this viewer does not trust, and what it refused: in red, above the sites.
    let trust = w.trust_words();
    if !trust.is_empty() {
        ui.label(RichText::new(trust).color(RED));
    }
    ui.horizontal_wrapped(|ui| {
        ui.heading("Broker");
        ui.label(w.status());
        let label = ui.label("Site");
        egui::ComboBox::from_id_salt("broker site")
            .selected_text(selected.as_deref().unwrap_or("All sites"))
            .show_ui(ui, |ui| {
                ui.selectable_value(selected, None, "All sites");
                for name in w.sites.keys() {
                    let n = to_ack(name);
                    let text = if n > 0 {
                        format!("{name} ({n} to acknowledge)")
                    } else {
                        name.clone()
                    };
                    ui.selectable_value(selected, Some(name.clone()), text);
                }
            })
            .response
            .labelled_by(label.id);
    });
    if w.sites.is_empty() {
        ui.label(if w.connected() {
            "No station publishes to this broker yet."
        } else {
            "Not connected."
        });
    }
    egui::ScrollArea::vertical().show(ui, |ui| {
        for (name, v) in &w.sites {
            if selected.as_ref().is_some_and(|s| s != name) {
                continue;
            }
            ui.separator();
            // A site out of sight is only its space (twenty sites of twenty wearers laid out
            // every frame would cost the frame most of its time).
            let row = ui.spacing().interact_size.y + ui.spacing().item_spacing.y;
            let size = egui::vec2(ui.available_width(), row * (v.wearers.len() as f32 + 2.0));
            if !ui.is_rect_visible(egui::Rect::from_min_size(ui.cursor().min, size)) {
                ui.allocate_space(size);
                continue;
            }
            let stale = v.stale(now);
            site_header(ui, name, v, stale, to_ack(name));
            // A stale site's wearers are as they were: greyed.
            ui.scope(|ui| {
                if stale.is_some() {
                    ui.set_opacity(0.5);
                }
                wearers_grid(ui, name, v);
            });
        }
    });
}

/// When the viewer has lost the broker: said above everything, with the time of the
/// picture shown.
fn connection_banner(ui: &mut egui::Ui, w: &Watcher) {
    if w.connected() {
        return;
    }
    let heard = w
        .sites
        .values()
        .filter_map(|v| v.last_heard_s)
        .reduce(f64::max);
    ui.colored_label(
        RED,
        RichText::new(format!(
            "Not connected to the broker: {}. What is shown is as of {}.",
            w.status(),
            heard.map_or_else(|| "nothing yet".to_owned(), when)
        ))
        .strong(),
    );
}

/// A site's line: its name, live or stale since when, alerts to acknowledge, its size.
fn site_header(
    ui: &mut egui::Ui,
    name: &str,
    v: &crate::mqtt::watch::SiteView,
    stale: Option<crate::mqtt::watch::Stale>,
    to_ack: usize,
) {
    ui.horizontal_wrapped(|ui| {
        // The topic's name beside the station's own when they differ.
        match v.name().filter(|n| *n != name) {
            Some(n) => ui.strong(format!("{n} ({name})")),
            None => ui.strong(name),
        };
        match stale {
            Some(x) => {
                let what = if x.offline { "offline" } else { "stale" };
                ui.colored_label(
                    RED,
                    RichText::new(match x.since_s {
                        Some(t) => format!("{what} since {}", when(t)),
                        None => what.to_owned(),
                    })
                    .strong(),
                )
            }
            // Live on the broker, but hearing nobody: said as plainly as offline.
            None => match v.deaf() {
                Some((what, since)) => ui.colored_label(
                    RED,
                    RichText::new(match since {
                        Some(t) => format!("{what} since {}: nobody is watched", when(t)),
                        None => format!("{what}: nobody is watched"),
                    })
                    .strong(),
                ),
                None => ui.label("live"),
            },
        };
        if to_ack > 0 {
            ui.colored_label(RED, format!("{to_ack} to acknowledge"));
        }
        ui.weak(format!(
            "{} wearers, {} beacons",
            v.wearers.len(),
            v.beacons.len()
        ));
    });
}

fn wearers_grid(ui: &mut egui::Ui, name: &str, v: &crate::mqtt::watch::SiteView) {
    let text = |x: &serde_json::Value| match x {
        serde_json::Value::Null => "—".to_owned(),
        serde_json::Value::String(s) => s.clone(),
        x => x.to_string(),
    };
    egui::Grid::new(("broker wearers", name))
        .striped(true)
        .num_columns(7)
        .show(ui, |ui| {
            for h in [
                "Wearer",
                "Room",
                "Activity",
                "Steps",
                "Battery",
                "Last heard",
                "Alerts",
            ] {
                ui.strong(h);
            }
            ui.end_row();
            for w in v.wearers.values() {
                ui.label(text(&w["name"]));
                ui.label(text(&w["room"]["name"]));
                ui.label(text(&w["level"]));
                ui.label(text(&w["steps"]));
                ui.label(
                    w["battery_mv"]
                        .as_u64()
                        .and_then(|mv| u16::try_from(mv).ok())
                        .map_or_else(|| "—".into(), crate::model::alerts::volts),
                );
                ui.label(
                    w["last_seen_unix_s"]
                        .as_f64()
                        .map_or_else(|| "—".into(), when),
                );
                let n = w["alerts"].as_array().map_or(0, Vec::len);
                if n > 0 {
                    ui.colored_label(Color32::from_rgb(200, 30, 30), n.to_string());
                } else {
                    ui.label("0");
                }
                ui.end_row();
            }
        });
}
