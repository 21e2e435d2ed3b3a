//! Help, in the program (F1, or *Help* in the top bar): a page for the caregiver (what the
//! colours, levels and alerts mean, what counts/min is, what to do when an alert comes, a
//! beacon fails or the receiver is unplugged) and one for the installer (the station node,
//! the site editor, the broker).

use egui::RichText;

use crate::model::alerts::AlertKind;

/// Which page of the help is open.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Page {
    /// For the caregiver watching.
    #[default]
    Caregiver,
    /// For whoever sets the station up.
    Installer,
}

/// What a "changed" alert means.
const CHANGED: &str = "A resident's day was unlike their own usual days: fewer steps, up \
     later, more bathroom visits at night, longer in the bathroom or less time out of their \
     room, with the figure and their usual range. Nothing is wrong now: mention it at the \
     handover, and to their nurse or doctor if it goes on.";

/// What an alert means and what to do, in a caregiver's words.
#[must_use]
pub fn meaning(kind: AlertKind) -> &'static str {
    match kind {
        AlertKind::Fall => {
            "The wearer's unit felt a fall: a drop, a hard impact and the body turned. Go to \
             them now (the alert names the room and the time). \"Lying still for\" counts up \
             while they have not moved; \"moved again\" means the unit felt them move or they walked (they may still be on the floor). Do not \
             lift someone who may be hurt: check, call for help. Acknowledge when you are \
             with them, saying who you are and what it was: a fall, a near-miss or a false \
             alarm. Until then it is raised again every few minutes, and escalated."
        }
        AlertKind::Collapse => {
            "A resident in a room whose rule watches for it has not moved for as long as it \
             allows (no step, hardly any movement): they may have fainted or collapsed, with \
             no fall for the unit to feel. Go and see them. The alert says whether the unit \
             still feels slight movement (probably worn) or nothing at all (probably taken off and \
             left there): go either way."
        }
        AlertKind::Inactivity => {
            "No steps and very little movement for longer than the wearer's limit (in the \
             hours it applies). Go and see them: they may be unwell, or have fallen."
        }
        AlertKind::NotWorn => {
            "No movement at all: the unit is probably off the body (on a table, in a drawer). \
             Ask the wearer to put it back on."
        }
        AlertKind::WearerSilent => {
            "Nothing heard from the wearer's unit for a while: a flat battery, the unit \
             switched off, or the wearer out of the building. Find the wearer first, then the \
             unit."
        }
        AlertKind::NoBeacon => {
            "The unit is heard, but no beacon relays it: the wearer may be outside the \
             beacons' reach (the garden, another wing). Their position is dead reckoning only."
        }
        AlertKind::LowBattery => "The unit's battery is low: charge or change it today.",
        AlertKind::BeaconSilent => {
            "A beacon has gone quiet (unplugged, a flat battery, broken): positions near it \
             are less certain. Check its power; tell the installer if it stays silent."
        }
        AlertKind::ConfigRejected => {
            "The wearer's unit refused the settings sent to it. Send them again; if it \
             refuses again, tell the installer."
        }
        AlertKind::UnknownUnits => {
            "Units that this site does not list are heard: a neighbour's system, or a new unit \
             not yet added. Tell the installer."
        }
        AlertKind::RecordingStopped => {
            "The station cannot write its log (the disk is full or read-only). It still \
             watches and alerts, but the day is not being kept: tell the installer today."
        }
        AlertKind::Untrusted => {
            "Messages arrive that are not believed: without the site's encryption, from \
             another radio using a resident's or a beacon's id, or old ones sent again. \
             Someone may be sending false ones; what they say is not shown. Tell the \
             installer."
        }
        AlertKind::ReceiverLost => {
            "The receiver (the USB stick of the station node) is unplugged or its cable has \
             failed: NOBODY IS WATCHED until it is back. Plug it in again; the day goes on."
        }
        AlertKind::NoFrames => {
            "The receiver's port is open but nothing in it can be read (a wrong speed or \
             mode): NOBODY IS WATCHED. The installer's panel (Station node) can find the \
             right setting."
        }
        AlertKind::Entered => {
            "A wearer went into a zone that is watched (an exit at night): go and see."
        }
        AlertKind::Left => "A wearer left a zone that is watched (the building): go and see.",
        AlertKind::StayedLong => {
            "A wearer has been in a zone (a bathroom) longer than its rule allows: go and see."
        }
        AlertKind::NobodyIn => {
            "Nobody has been in a zone for as long as its rule allows (a lounge at lunch)."
        }
        AlertKind::Changed => CHANGED,
    }
}

/// The help window, while open.
pub fn help_ui(ctx: &egui::Context, open: &mut bool, page: &mut Page) {
    egui::Window::new("Help")
        .open(open)
        .default_size([560.0, 520.0])
        .vscroll(true)
        .show(ctx, |ui| {
            ui.horizontal(|ui| {
                ui.selectable_value(page, Page::Caregiver, "For caregivers");
                ui.selectable_value(page, Page::Installer, "For installers");
            });
            ui.separator();
            match page {
                Page::Caregiver => caregiver(ui),
                Page::Installer => installer(ui),
            }
        });
}

fn section(ui: &mut egui::Ui, title: &str, lines: &[&str]) {
    ui.add_space(6.0);
    ui.label(RichText::new(title).strong());
    for l in lines {
        ui.add(egui::Label::new(*l).wrap());
    }
}

fn caregiver(ui: &mut egui::Ui) {
    section(
        ui,
        "The map",
        &[
            "Each resident is a coloured dot with their name; the line behind it is where \
             they walked (the last hour, or the whole day: Track). Grey squares are the \
             beacons. A dashed line is the unit's own reckoning before the beacons corrected \
             it.",
            "Where is (above the map): type a name to find a resident.",
        ],
    );
    section(
        ui,
        "Activity",
        &[
            "Counts per minute measure how much a wearer moved in each minute, as activity \
             monitors do. The bars are coloured by level: resting, that is sitting, lying or standing still (grey), walking \
             (green), running (orange). The lines are the walking and running cut points set \
             for the wearer.",
            "Steps and metres are today's; the wearer's card says when they were last heard \
             and how their battery is.",
        ],
    );
    section(
        ui,
        "When an alert comes",
        &[
            "The Alerts badge in the top bar turns red and flashes, and a desktop \
             notification goes out. Open it: each alert says who, what was seen and since \
             when. Go and see the resident first; then type your name in Acknowledging as \
             and press Acknowledge, so the others know who has seen to it (a fall needs the \
             name, and what it was). An alert says \"ongoing\" while its condition lasts and \
             \"over at\" once it ends; either way it waits in the list, and on the \
             resident's card, until someone acknowledges it.",
        ],
    );
    alerts_table(ui);
    section(
        ui,
        "When a beacon fails",
        &[
            "A silent beacon is an alert of its own. The residents are still watched: their \
             units keep counting steps and activity, only positions near that beacon are less \
             sure. Check its power socket or battery.",
        ],
    );
    section(
        ui,
        "When the receiver is unplugged",
        &[
            "The status line turns red: \"Receiver unplugged: nobody is watched\". Plug the \
             station node's USB back in (any socket): the station finds it and the day goes \
             on where it was.",
        ],
    );
    section(
        ui,
        "Looking back",
        &[
            "The slider under the map goes back through the day; Back to live returns. Open \
             log shows an earlier day (or a folder of days: Previous day, Next day). Go to \
             takes a time (12:30, then Enter). Export day report writes the day's figures \
             for a spreadsheet, and last night's handover beside them.",
            "Shift handover shows the shift being handed over (live: the night, 22:00–07:00, \
             until 10:00, then the day, 07:00–22:00; a replay: last night): the site on top (falls, \
             alerts nobody acknowledged, beacons silent, hours not recorded), then each \
             resident (when they were up and where, bathroom visits, falls and alerts with \
             who acknowledged them and how fast, anything unusual against their normal). \
             Save as HTML writes a page to print.",
            "Keys: Space plays or pauses, ← and → a minute, + and − the speed, Home and End \
             the day's start and end, F1 this help.",
        ],
    );
}

/// Each alert's name (urgent ones in red) and what it means.
fn alerts_table(ui: &mut egui::Ui) {
    ui.add_space(6.0);
    ui.label(RichText::new("What each alert means").strong());
    egui::Grid::new("help alerts")
        .num_columns(2)
        .striped(true)
        .show(ui, |ui| {
            for kind in AlertKind::ALL {
                let name = RichText::new(kind.label()).strong();
                ui.label(if kind.urgent() {
                    name.color(egui::Color32::from_rgb(200, 30, 30))
                } else {
                    name
                });
                ui.add(egui::Label::new(meaning(kind)).wrap());
                ui.end_row();
            }
        });
}

fn installer(ui: &mut egui::Ui) {
    section(
        ui,
        "The station node",
        &[
            "The receiver is an XBee on USB: pick its serial port (top bar) and Connect. Its \
             baud and API mode are set in Station node (top bar), which asks the node what \
             it is set to, finds a wrong speed or mode, and can set it right once you confirm. On Linux the user needs \
             to be in the dialout group to open the port (sudo adduser $USER dialout, then \
             log in again).",
            "Its log, alert journal and settings are in ~/.config/pns-station (logs/, \
             alerts.jsonl, wearers.ron, site.ron).",
        ],
    );
    section(
        ui,
        "The site editor",
        &[
            "Edit site opens the floor plan: set its scale from two points, place the beacons \
             (their addresses from the station node's list), draw walls, rooms and zones \
             with their rules, name the wearers. Saving writes site.ron; the station uses it \
             at once.",
        ],
    );
    section(
        ui,
        "The broker",
        &[
            "Broker (under the top bar): an MQTT broker's address. Publish this station sends \
             its wearers, beacons and alerts there; Watch broker shows every station under \
             it, their alerts acknowledged from here; Broker options adds Home Assistant's \
             discovery messages or the raw bytes. \
             pns-station serve runs the same station without a window, as a service.",
        ],
    );
    section(
        ui,
        "When something is wrong",
        &[
            "Frames ok and rejected (and why), the site's radio model and each unit's messages \
             lost and encryption are in the Station node panel. docs/ in the source has the \
             protocol, the log format, the alerts and the broker's topics.",
        ],
    );
}
