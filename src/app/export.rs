//! The day report of the day shown, as the window's *Export day report* writes it.

use std::path::PathBuf;

use super::{Feed, Session, settings_onto};
use crate::model::Station;
use crate::report::DayReport;

impl Session {
    /// The day shown by a replay, as its report and its summary show it: the model at the end
    /// of the local day it has loaded (or at the logs' end, if sooner), with the
    /// settings in force, the acknowledgements, and each wearer's zone alerts from its
    /// corrected track where that reaches the day's end (else from dead reckoning); and that
    /// end, Unix s. `None` for a live source. The replay is back at its playhead after.
    pub fn replay_day(&mut self) -> Option<(Station, f64)> {
        let Feed::Log(l) = &mut self.feed else {
            return None;
        };
        let (_, t1) = l.replay.span_s();
        let (first, _) = l.replay.day_shown();
        let settings = &self.settings.wearers;
        let mut st = l.day_station(|st| {
            settings_onto(settings, st);
        });
        let end = st.zone().next_day_start(st.zone().day_start(first)).min(t1);
        let tracks = &self.tracks;
        let zone_alerts = crate::model::alerts::zones::alerts_of_tracks_with(
            &st.rooms,
            // As live: a wearer's zone alerts from the corrected track only (dead reckoning
            // drifts into zones nobody entered).
            st.wearers
                .keys()
                .filter(|&&id| !st.fusion_on() || tracks.complete_until(id, end - 2.0))
                .filter_map(|&id| {
                    let (track, spread) = tracks.day_track_sure(&st, end, id)?;
                    Some((id, track, spread))
                }),
            end,
            st.zone(),
            &std::collections::BTreeMap::new(),
            &st.told(),
        );
        st.alerts.set_zones(zone_alerts);
        // The replay is back at its playhead, from a checkpoint with the log's settings.
        self.reapply_settings();
        Some((st, end))
    }

    /// The day report of the day shown: from a replay, the whole local day the logs hold,
    /// whatever the playhead ([`Self::replay_day`]); from a live source, the day until now.
    /// `None` without a source.
    pub fn day_report(&mut self) -> Option<DayReport> {
        if let Some((st, end)) = self.replay_day() {
            let Feed::Log(l) = &self.feed else {
                return None;
            };
            let covered = l.replay.covered();
            let (first, _) = l.replay.day_shown();
            let tracks = &self.tracks;
            return Some(DayReport::of(&st, first).covering_all(&covered).with_rooms(
                &st.rooms,
                &st.told(),
                |id| tracks.day_track_sure(&st, end, id),
            ));
        }
        let tracks = &self.tracks;
        let feed = &mut self.feed;
        let now = feed.report_now_unix_s();
        let from = feed
            .history_and_back()
            .map_or(now, |(h, _)| h.start_unix_s());
        let st = feed.live_station()?;
        Some(
            DayReport::of(st, now)
                .covering(from, now)
                .with_rooms(&st.rooms, &st.told(), |id| {
                    Some(
                        tracks
                            .get(id)
                            .map_or((st.wearers.get(&id)?.track.as_slice(), &[][..]), |c| {
                                c.until_sure(now)
                            }),
                    )
                }),
        )
    }

    /// Writes the day report of the day shown ([`Self::day_report`]) into `dir` (remembered
    /// as the report folder). Returns the files written; [`Self::report_message`] says what
    /// happened.
    pub fn export_report(&mut self, dir: &std::path::Path) -> Vec<PathBuf> {
        let Some(report) = self.day_report() else {
            self.report_message = "No source to report on.".into();
            return Vec::new();
        };
        dir.clone_into(&mut self.report_dir);
        match report.write(dir) {
            Ok(files) => {
                self.report_message = format!(
                    "Day report {} written to {} ({} files)",
                    report.date(),
                    dir.display(),
                    files.len()
                );
                files
            }
            Err(e) => {
                self.report_message = format!("Day report not written into {}: {e}", dir.display());
                Vec::new()
            }
        }
    }
}
