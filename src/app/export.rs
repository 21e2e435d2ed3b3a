//! The day report of the day shown, as the window's *Export day report* writes it.

use std::path::PathBuf;

use super::{Feed, Session, settings_onto};

impl Session {
    /// Writes the day report of the day shown into `dir` (remembered as the report folder):
    /// from a replay, the whole local day the log holds, whatever the playhead; from a live
    /// source, the day until now. Returns the files written; [`Self::report_message`] says
    /// what happened.
    pub fn export_report(&mut self, dir: &std::path::Path) -> Vec<PathBuf> {
        let tracks = &self.tracks;
        let report = match &mut self.feed {
            Feed::Log(l) => {
                let now = l.playback.t_s;
                let (t0, t1) = l.replay.span_s();
                let settings = &self.settings.wearers;
                let mut st = l.day_station(now, |st| {
                    settings_onto(settings, st);
                });
                let end = st.zone().next_day_start(st.zone().day_start(now)).min(t1);
                // The corrected track where it reaches the day's end, else dead reckoning.
                let zone_alerts = crate::model::alerts::zones::alerts_of_tracks(
                    &st.rooms,
                    // As live: a wearer's zone alerts from the corrected track only (dead
                    // reckoning drifts into zones nobody entered).
                    st.wearers
                        .keys()
                        .filter(|&&id| !st.fusion_on() || tracks.complete_until(id, end - 2.0))
                        .filter_map(|&id| Some((id, tracks.day_track(&st, end, id)?))),
                    end,
                    st.zone(),
                );
                st.alerts.set_zones(zone_alerts);
                crate::report::DayReport::of(&st, now)
                    .covering(t0, t1)
                    .with_rooms(&st.rooms, |id| tracks.day_track(&st, end, id))
            }
            feed => {
                let now = feed.report_now_unix_s();
                let from = feed
                    .history_and_back()
                    .map_or(now, |(h, _)| h.start_unix_s());
                let Some(st) = feed.live_station() else {
                    self.report_message = "No source to report on.".into();
                    return Vec::new();
                };
                crate::report::DayReport::of(st, now)
                    .covering(from, now)
                    .with_rooms(&st.rooms, |id| {
                        Some(
                            tracks
                                .get(id)
                                .map_or(st.wearers.get(&id)?.track.as_slice(), |c| {
                                    c.track_until(now)
                                }),
                        )
                    })
            }
        };
        // The replay is back at its playhead, from a checkpoint with the log's settings.
        self.reapply_settings();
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
