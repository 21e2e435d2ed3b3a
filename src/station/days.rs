//! The days kept by a live station ([`crate::history`]): once a local day is over, the
//! summaries of the days its logs hold and its folder of days lacks (yesterday's, and any
//! missed while the station was off, within [`LOOK_BACK_DAYS`]) are built on a thread of
//! their own, from the logs, by the very function `pns-station days` runs. The watch never
//! waits for it.

use std::path::PathBuf;

use crate::app::{Feed, Session};
use crate::history::build::{Built, Sources, build_missing};

/// How far back a station that was off builds the days it missed.
pub const LOOK_BACK_DAYS: i32 = 31;

/// The folder of days beside a station's logs.
#[must_use]
pub fn days_dir(logs_dir: &std::path::Path) -> PathBuf {
    logs_dir.join("days")
}

/// Summarising the days that are over.
#[derive(Debug, Default)]
pub struct Daily {
    /// The local day (its midnight, Unix s) the station was in at the last look.
    day: Option<f64>,
    job: Option<std::thread::JoinHandle<Result<Built, String>>>,
    /// What the last build did, or why it could not.
    pub last: Option<Result<Built, String>>,
}

impl Daily {
    /// A build is going on.
    #[must_use]
    pub fn building(&self) -> bool {
        self.job.is_some()
    }

    /// Looks whether a day has ended since the last look (a station's first look counts):
    /// if so, builds the missing days on a thread. Only a serial port's session keeps days
    /// (its logs are the station's own).
    pub fn tick(&mut self, session: &mut Session) {
        let now = session.feed.live_now_unix_s();
        self.tick_at(session, now);
    }

    /// [`Self::tick`] at `now` (Unix s) on the station's clock (tests pass a midnight).
    pub fn tick_at(&mut self, session: &mut Session, now: f64) {
        if self
            .job
            .as_ref()
            .is_some_and(std::thread::JoinHandle::is_finished)
            && let Some(job) = self.job.take()
        {
            let done = job
                .join()
                .unwrap_or_else(|_| Err("the days' builder failed".into()));
            if let Ok(built) = &done {
                raise_changes(session, built);
            }
            self.last = Some(done);
        }
        let Feed::Serial(serial) = &session.feed else {
            return;
        };
        let zone = serial.station.zone().clone();
        if !now.is_finite() || now <= 0.0 {
            return;
        }
        let day = zone.day_start(now);
        if self.day == Some(day) || self.job.is_some() {
            return;
        }
        self.day = Some(day);
        let logs_dir = session.logs_dir.clone();
        let site = session.site_path.clone();
        let settings = session.settings.path.clone();
        let from = zone.day_start_after(day, -LOOK_BACK_DAYS);
        let job = std::thread::Builder::new()
            .name("pns-days".into())
            .spawn(move || build_days(&logs_dir, &site, &settings, (from, day)));
        match job {
            Ok(j) => self.job = Some(j),
            Err(e) => self.last = Some(Err(format!("cannot start the days' builder: {e}"))),
        }
    }
}

/// The changes from each resident's own normal seen on the days just built
/// ([`crate::history::norms`]), as "changed" alerts of the live station, each at the end of
/// its day.
fn raise_changes(session: &mut Session, built: &Built) {
    if built.written.is_empty() {
        return;
    }
    let (days, _) = crate::history::load_dir(&days_dir(&session.logs_dir));
    let fresh: Vec<String> = built
        .written
        .iter()
        .filter_map(|p| p.file_stem()?.to_str().map(str::to_owned))
        .collect();
    let Some(st) = session.feed.station_mut() else {
        return;
    };
    let found =
        crate::history::norms::changes(&days, &st.norms.or(built.norms).unwrap_or_default());
    for c in found.iter().filter(|c| fresh.contains(&c.date)) {
        let Some(day) = days.iter().find(|d| d.date == c.date) else {
            continue;
        };
        let end = st.zone().next_day_start(day.day_start_s);
        st.alerts
            .changed(c.wearer, end, format!("{} — {}", c.date, c.text));
    }
}

/// Builds the days from `from_s` to `before_s` the folder of days beside `logs_dir` lacks,
/// from the logs written since (a log last written before `from_s` holds none of them):
/// what [`Daily::tick`] runs on its thread.
///
/// # Errors
/// The folder of logs cannot be read, or its logs opened: in words.
pub fn build_days(
    logs_dir: &std::path::Path,
    site: &std::path::Path,
    settings: &std::path::Path,
    (from_s, before_s): (f64, f64),
) -> Result<Built, String> {
    let since = std::time::UNIX_EPOCH + std::time::Duration::from_secs_f64(from_s.max(0.0));
    let logs: Vec<PathBuf> = std::fs::read_dir(logs_dir)
        .map_err(|e| format!("{}: {e}", logs_dir.display()))?
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            p.extension().is_some_and(|x| x == "pnslog")
                && std::fs::metadata(p)
                    .and_then(|m| m.modified())
                    .is_ok_and(|m| m >= since)
        })
        .collect();
    if logs.is_empty() {
        return Ok(Built::default());
    }
    let src = Sources {
        logs: &logs,
        site: site.is_file().then_some(site),
        settings,
    };
    build_missing(&src, &days_dir(logs_dir), before_s).map_err(|e| format!("{e:#}"))
}
