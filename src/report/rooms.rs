//! The day report's rooms: each wearer's stays in the site's rooms that day (from their
//! corrected track, with the presence hysteresis), and the minutes in each room.

use std::fmt::Write as _;

use super::{DayReport, csv_field};
use crate::algo::rooms::{Room, Told, presence_of_told};

/// One stay in the day report.
#[derive(Clone, Debug, PartialEq)]
pub struct Stay {
    /// The wearer's node id.
    pub wearer: u16,
    /// The room's name ("outside" when in none; "unknown, near" it when the beacon that would
    /// tell was silent).
    pub room: String,
    /// The room's kind, in words ("outside" when in none, "unknown" for an unknown stay).
    pub kind: String,
    /// From, to: Unix s, within the day.
    pub from_s: f64,
    /// To.
    pub to_s: f64,
}

impl Stay {
    /// Its length, min.
    #[must_use]
    pub fn minutes(&self) -> f64 {
        (self.to_s - self.from_s) / 60.0
    }
}

impl DayReport {
    /// The same report with each wearer's stays in `rooms` that day, along the tracks
    /// `track_of` gives (a wearer's corrected track, time order), where the beacons could
    /// `told` them (a stay on a silent beacon's account is "unknown, near" its room).
    #[must_use]
    pub fn with_rooms<'a>(
        mut self,
        rooms: &[Room],
        told: &Told,
        track_of: impl Fn(u16) -> Option<crate::algo::rooms::SureTrack<'a>>,
    ) -> Self {
        self.stays.clear();
        self.has_rooms = !rooms.is_empty();
        if rooms.is_empty() {
            return self;
        }
        for w in &self.wearers {
            let Some((track, spread)) = track_of(w.id) else {
                continue;
            };
            let p = presence_of_told(rooms, (track, spread), told);
            for v in p.visits() {
                let (a, b) = (v.from_s.max(self.day_start_s), v.to_s.min(self.day_end_s));
                if b <= a {
                    continue;
                }
                let room = v.room.and_then(|i| rooms.get(i));
                let name = room.map_or_else(|| "outside".to_owned(), |r| r.name.clone());
                let (room, kind) = if v.known {
                    let kind = room.map_or_else(|| "outside".to_owned(), |r| r.kind.label().into());
                    (name, kind)
                } else {
                    (
                        format!("{}{name}", crate::algo::rooms::presence::UNKNOWN_NEAR),
                        "unknown".to_owned(),
                    )
                };
                self.stays.push(Stay {
                    wearer: w.id,
                    room,
                    kind,
                    from_s: a,
                    to_s: b,
                });
            }
        }
        self
    }

    /// A wearer's minutes in each room that day, most first.
    #[must_use]
    pub fn room_minutes(&self, wearer: u16) -> Vec<(String, f64)> {
        let mut by: Vec<(String, f64)> = Vec::new();
        for s in self.stays.iter().filter(|s| s.wearer == wearer) {
            match by.iter_mut().find(|(r, _)| *r == s.room) {
                Some((_, m)) => *m += s.minutes(),
                None => by.push((s.room.clone(), s.minutes())),
            }
        }
        by.sort_by(|a, b| b.1.total_cmp(&a.1));
        by
    }

    /// One row per stay: who, where, from, to, minutes (local times with their offset).
    #[must_use]
    pub fn stays_csv(&self) -> String {
        let mut out = String::from("who,room,kind,from,to,minutes\n");
        for s in &self.stays {
            let who = self
                .wearers
                .iter()
                .find(|w| w.id == s.wearer)
                .map_or_else(|| s.wearer.to_string(), |w| w.name.clone());
            let _ = writeln!(
                out,
                "{},{},{},{},{},{:.1}",
                csv_field(&who),
                csv_field(&s.room),
                s.kind,
                self.zone.iso(s.from_s),
                self.zone.iso(s.to_s),
                s.minutes()
            );
        }
        out
    }

    /// One row per wearer and room: the minutes spent there that day.
    #[must_use]
    pub fn room_minutes_csv(&self) -> String {
        let mut out = String::from("who,room,minutes\n");
        for w in &self.wearers {
            for (room, m) in self.room_minutes(w.id) {
                let _ = writeln!(out, "{},{},{m:.1}", csv_field(&w.name), csv_field(&room));
            }
        }
        out
    }
}
