//! A log replayed: its clock, the acknowledgements made live that day and in review, the
//! true tracks beside it, and the station at the end of any of its days (for the report).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::model::Station;
use crate::replay::{Playback, Replay};

/// A log being replayed.
pub struct Log {
    /// The replay.
    pub replay: Replay,
    /// Its clock.
    pub playback: Playback,
    /// The log (or the folder of logs) as it was given.
    pub path: PathBuf,
    /// Acknowledgements from the journal beside the log, made live that day: when, and which
    /// alert. Applied as the replay passes their time (at 12:11 an alert acknowledged at 12:20
    /// was waiting).
    /// Who, when they gave their name (else empty).
    pub acks: Vec<(f64, crate::model::alerts::AlertKey, String)>,
    /// Acknowledgements made while replaying (now, or in an earlier replay of this log): facts
    /// of the review, kept whatever the playhead (a seek back does not make them wait again).
    /// The time is the playhead's when it was made.
    pub reviewed: Vec<(f64, crate::model::alerts::AlertKey, String)>,
    /// Who acknowledged each fall and what they found, from the journals (live and review).
    pub fall_answers: Vec<(
        f64,
        crate::model::alerts::AlertKey,
        String,
        crate::model::alerts::FallCause,
    )>,
    /// The true tracks from the truth file beside the log (a simulated or recorded walk),
    /// if any.
    pub truth: Option<std::sync::Arc<TrueTracks>>,
    /// Where acknowledgements made while replaying are journaled: a file of the user's own,
    /// named by the log's identity ([`Self::journal_in`]), never beside a log the user did
    /// not ask to write to. `None`: not saved.
    pub journal: Option<PathBuf>,
    /// What it was opened from: the logs given and the site (none: found beside them), to
    /// open another of their days on its own (a handover's evening before).
    pub opened: (Vec<PathBuf>, Option<PathBuf>),
    /// The changes from each resident's own normal the days kept beside the logs show
    /// ([`crate::history::norms`]): when the live station raised each (the end of its day),
    /// who, and in words. Raised as the replay passes them, as the live station did.
    pub changes: Vec<(f64, u16, String)>,
}

/// The changes the days kept in `days/` beside `folder` show, as the live station raised
/// them: at the end of each one's day, "DATE — what".
#[must_use]
pub fn changes_beside(
    folder: &Path,
    norms: &crate::history::norms::Norms,
    zone: &crate::days::Zone,
) -> Vec<(f64, u16, String)> {
    let (days, _) = crate::history::load_dir(&crate::station::days::days_dir(folder));
    crate::history::norms::changes(&days, norms)
        .into_iter()
        .filter_map(|c| {
            let day = days.iter().find(|d| d.date == c.date)?;
            Some((
                zone.next_day_start(day.day_start_s),
                c.wearer,
                format!("{} — {}", c.date, c.text),
            ))
        })
        .collect()
}

/// Each wearer's true track, (Unix s, east, north) in time order, grouped once when a log
/// opens (the map draws a time window of it every frame).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrueTracks(pub BTreeMap<u16, Vec<(f64, f64, f64)>>);

impl TrueTracks {
    /// The tracks of a truth file.
    #[must_use]
    pub fn of(truth: &crate::sim::truth::Truth) -> Self {
        let t0 = truth.start_unix_s as f64;
        let mut by: BTreeMap<u16, Vec<(f64, f64, f64)>> = BTreeMap::new();
        for p in &truth.track {
            by.entry(p.wearer)
                .or_default()
                .push((t0 + p.t_s, p.east_m, p.north_m));
        }
        for v in by.values_mut() {
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        Self(by)
    }

    /// A wearer's true track from `since` to `until` (Unix s).
    #[must_use]
    pub fn between(&self, wearer: u16, since: f64, until: f64) -> &[(f64, f64, f64)] {
        let Some(v) = self.0.get(&wearer) else {
            return &[];
        };
        let a = v.partition_point(|p| p.0 < since);
        let b = v.partition_point(|p| p.0 <= until);
        &v[a..b.max(a)]
    }
}

impl Log {
    /// Opens a log, with its site if it names one.
    pub fn open(path: &Path) -> anyhow::Result<Self> {
        Self::open_many(std::slice::from_ref(&path.to_path_buf()), None)
    }

    /// Opens logs as one replay (a month of daily logs, a day split over files), with `site`
    /// or the site they name ([`crate::app::open_logs`]), the acknowledgements journaled
    /// beside each, and the truth beside the first given.
    pub fn open_many(given: &[PathBuf], site: Option<&Path>) -> anyhow::Result<Self> {
        let paths = &crate::app::open::logs_in(given)?;
        let replay = crate::app::open::open_files(paths, site)?;
        let (t0, _) = replay.span_s();
        let first = paths.first().cloned().unwrap_or_default();
        // The journal beside each log (one a folder: the recorder's logs share theirs).
        let mut folders: Vec<&Path> = Vec::new();
        for p in paths {
            let dir = p.parent().unwrap_or_else(|| Path::new(""));
            if !folders.contains(&dir) {
                folders.push(dir);
            }
        }
        let journals: Vec<_> = folders
            .iter()
            .map(|dir| crate::record::journal::read(&dir.join(crate::record::journal::FILE_NAME)))
            .collect();
        let mut acks: Vec<_> = journals
            .iter()
            .flat_map(|j| crate::record::journal::acknowledgements(j))
            .collect();
        let fall_answers = journals
            .iter()
            .flat_map(|j| crate::record::journal::fall_answers(j))
            .collect();
        acks.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut log = Self {
            replay,
            playback: Playback::new(t0),
            truth: crate::sim::truth::Truth::beside(&first)
                .map(|t| std::sync::Arc::new(TrueTracks::of(&t))),
            // What was given (a folder is opened again as a folder).
            path: given.first().cloned().unwrap_or(first),
            acks,
            reviewed: Vec::new(),
            fall_answers,
            journal: None,
            changes: Vec::new(),
            opened: (given.to_vec(), site.map(Path::to_path_buf)),
        };
        let st = log.replay.station();
        log.changes = changes_beside(
            folders.first().copied().unwrap_or_else(|| Path::new("")),
            &st.norms.unwrap_or_default(),
            &st.zone().clone(),
        );
        log.apply_acks();
        Ok(log)
    }

    /// A replay held in memory, at its start, with nothing beside it (no acknowledgements, no
    /// truth, no journal): a live session's look back, a benchmark.
    #[must_use]
    pub fn of_replay(replay: Replay, path: PathBuf) -> Self {
        let (t0, _) = replay.span_s();
        Self {
            replay,
            playback: Playback::new(t0),
            path,
            acks: Vec::new(),
            reviewed: Vec::new(),
            fall_answers: Vec::new(),
            truth: None,
            journal: None,
            changes: Vec::new(),
            opened: (Vec::new(), None),
        }
    }

    /// Journals this log's acknowledgements in `dir` (the user's folder of replay journals),
    /// in a file named by the log's identity (its start and source), and takes in those
    /// made before.
    pub fn journal_in(&mut self, dir: &Path) {
        let h = &self.replay.header;
        let name = format!(
            "replay-{}-{:08x}.jsonl",
            h.start_unix_us,
            crate::protocol::pns::crc32(h.source.as_bytes())
        );
        let path = dir.join(name);
        let earlier = crate::record::journal::read(&path);
        self.reviewed
            .extend(crate::record::journal::acknowledgements(&earlier));
        self.fall_answers
            .extend(crate::record::journal::fall_answers(&earlier));
        self.journal = Some(path);
        self.apply_acks();
    }

    /// Raises the changes the days kept showed by the time the replay has reached, and marks
    /// the alerts acknowledged live by then, and those acknowledged in review whenever they
    /// were.
    pub fn apply_acks(&mut self) {
        let at = self.replay.position_s().max(self.playback.t_s);
        let (day_start, _) = self.replay.day_shown();
        let zone = self.replay.station().zone().clone();
        let alerts = &mut self.replay.station_mut().alerts;
        // The changes the station raised on this day (at its midnight) by now.
        let today = zone.day_start(day_start);
        for (t, wearer, text) in &self.changes {
            if *t >= today && *t <= at {
                alerts.changed(*wearer, *t, text.clone());
            }
        }
        for (t, key, by) in &self.acks {
            if *t <= at {
                alerts.acknowledge_by(*key, *t, by);
            }
        }
        for (t, key, by) in &self.reviewed {
            alerts.acknowledge_by(*key, *t, by);
        }
        for (t, key, by, cause) in &self.fall_answers {
            if *t <= at || self.reviewed.iter().any(|r| r.1 == *key) {
                alerts.fall_answered(*key, by, *cause);
            }
        }
    }

    /// Acknowledges an alert at the replay's time, and writes it to the journal beside the log
    /// (so the next replay shows it).
    pub fn acknowledge(
        &mut self,
        key: crate::model::alerts::AlertKey,
        by: &str,
    ) -> Result<(), String> {
        let t = self.playback.t_s;
        self.reviewed.push((t, key, by.trim().to_owned()));
        self.apply_acks();
        let alert = self
            .replay
            .station()
            .alerts
            .all()
            .find(|a| a.key() == key)
            .cloned()
            .ok_or("no such alert")?;
        // Who and what, kept whatever the playhead does next (a seek rebuilds the model).
        if let Some(f) = &alert.fall
            && let Some(cause) = f.cause
        {
            self.fall_answers.push((t, key, f.by.clone(), cause));
        }
        let Some(journal) = &self.journal else {
            return Err("acknowledged, but not saved (no journal for this replay)".into());
        };
        crate::record::journal::Journal::open_file(journal)
            .and_then(|mut j| {
                j.append(&crate::record::journal::JournalEntry::of(
                    &alert,
                    crate::record::journal::JournalEvent::Acknowledged,
                    t,
                ))
            })
            .map_err(|e| format!("acknowledged, but not saved: {e}"))
    }

    /// The station at the end of the day shown (the local day the replay has loaded, or at
    /// the logs' end, if sooner), with its acknowledgements: what a report of that day
    /// shows, from any playhead. The replay is back at the playhead after.
    ///
    /// `settings` puts the settings in force onto the model there (a checkpoint holds the
    /// log's own); the caller puts them back onto the model at the playhead too.
    pub fn day_station(&mut self, settings: impl FnOnce(&mut Station)) -> Station {
        let zone = self.replay.station().zone().clone();
        let (first, _) = self.replay.day_shown();
        let end = zone.next_day_start(zone.day_start(first));
        let here = self.playback.t_s;
        self.replay.run_day();
        // Acknowledged live by the day's end (a record at midnight is the next day's).
        self.playback.t_s = end - 1e-3;
        self.apply_acks();
        let mut st = self.replay.station().clone();
        settings(&mut st);
        self.seek(here);
        st
    }

    /// Advances the clock by real time and applies the log up to it.
    pub fn tick(&mut self, real_dt_s: f64) {
        let (t0, t1) = self.replay.span_s();
        let t = self.playback.tick(real_dt_s).clamp(t0, t1);
        self.playback.t_s = t;
        if t >= t1 {
            self.playback.playing = false;
        }
        self.replay.advance_to(t);
        self.apply_acks();
    }

    /// Moves to a time.
    pub fn seek(&mut self, t_s: f64) {
        let (t0, t1) = self.replay.span_s();
        let t = t_s.clamp(t0, t1);
        self.playback.t_s = t;
        self.replay.seek(t);
        self.apply_acks();
    }
}
