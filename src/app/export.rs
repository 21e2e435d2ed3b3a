//! The day report of the day shown, as the window's *Export day report* writes it (with the
//! handover of the night that ended on its morning).

use std::path::{Path, PathBuf};

use super::handover::HandoverJob;
use super::{Feed, Session, settings_onto};
use crate::handover::{Part, Shift};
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
        self.day_part().map(|p| p.report)
    }

    /// The day shown as a share of a shift's handover: its day report ([`Self::day_report`])
    /// and every alert the station knows of at its end (a replay's: at the day's end; live:
    /// now).
    pub fn day_part(&mut self) -> Option<Part> {
        if let Some((st, end)) = self.replay_day() {
            let Feed::Log(l) = &self.feed else {
                return None;
            };
            let covered = l.replay.covered();
            let (first, _) = l.replay.day_shown();
            let tracks = &self.tracks;
            let report = DayReport::of(&st, first).covering_all(&covered).with_rooms(
                &st.rooms,
                &st.told(),
                |id| tracks.day_track_sure(&st, end, id),
            );
            return Some(Part {
                report,
                alerts: known_alerts(&st),
            });
        }
        let now = self.feed.report_now_unix_s();
        self.live_part(now)
    }

    /// A live source's report of the local day holding `t_s` (today, or yesterday as far as
    /// the station still holds it), until now, with the alerts known now.
    pub(super) fn live_part(&mut self, t_s: f64) -> Option<Part> {
        let tracks = &self.tracks;
        let feed = &mut self.feed;
        let now = feed.report_now_unix_s();
        let from = feed
            .history_and_back()
            .map_or(now, |(h, _)| h.start_unix_s());
        let st = feed.live_station()?;
        let report =
            DayReport::of(st, t_s)
                .covering(from, now)
                .with_rooms(&st.rooms, &st.told(), |id| {
                    Some(
                        tracks
                            .get(id)
                            .map_or((st.wearers.get(&id)?.track.as_slice(), &[][..]), |c| {
                                c.until_sure(now)
                            }),
                    )
                });
        Some(Part {
            report,
            alerts: known_alerts(st),
        })
    }

    /// Writes the day report of the day shown ([`Self::day_report`]) into `dir`; the report,
    /// the files written, and the handover to write beside it: the night that ended on that
    /// day's morning (22:00 the day before to 07:00, what a caregiver reading the morning's
    /// report wants), worked out by [`HandoverJob::write`] (seconds on a month of logs: the
    /// window runs it on a thread of its own).
    ///
    /// # Errors
    /// No source, or the report's files cannot be written: in words.
    pub fn write_day_report(
        &mut self,
        dir: &Path,
    ) -> Result<(DayReport, Vec<PathBuf>, Option<HandoverJob>), String> {
        let Some(part) = self.day_part() else {
            return Err("No source to report on.".into());
        };
        let report = part.report.clone();
        let files = report
            .write(dir)
            .map_err(|e| format!("Day report not written into {}: {e}", dir.display()))?;
        let job = self.handover_job(Shift::NIGHT, Some(part), true).ok();
        Ok((report, files, job))
    }

    /// Writes the day report of the day shown ([`Self::day_report`]) into `dir` (remembered
    /// as the report folder). Returns the files written and the handover still to write
    /// beside them; [`Self::report_message`] says what happened.
    pub fn export_report(&mut self, dir: &Path) -> (Vec<PathBuf>, Option<HandoverJob>) {
        if matches!(self.feed, Feed::None(_)) {
            self.report_message = "No source to report on.".into();
            return (Vec::new(), None);
        }
        dir.clone_into(&mut self.report_dir);
        match self.write_day_report(dir) {
            Ok((report, files, job)) => {
                // (The handover's page is added to the list when its thread is done.)
                self.report_message =
                    format!("Day report {} written to {}:", report.date(), dir.display());
                (files, job)
            }
            Err(e) => {
                self.report_message = e;
                (Vec::new(), None)
            }
        }
    }
}

/// Every alert a station knows of, with whom each concerns.
fn known_alerts(st: &Station) -> Vec<(String, crate::model::alerts::Alert)> {
    st.alerts
        .all()
        .map(|a| (st.name_of(a.subject), a.clone()))
        .collect()
}
