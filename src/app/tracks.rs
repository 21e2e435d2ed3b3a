//! The corrected tracks, computed on worker threads beside the GUI's.
//!
//! The worker keeps its own copy of the model, fed the very bytes the feed delivers (and the
//! settings the user applies, in the same order), so the GUI never waits on a lock of it. Two
//! filter threads split the wearers between them (by id) and run each filter to the newest
//! input; after every slice of work they send what changed in each track (the points after
//! the last one sent, and that last one, which a still wearer's correction may move) and
//! the session applies it to its own copy, which the map draws without any lock. Filtering
//! is causal, so the map of any time shown (a replay sought back, a look back at a live feed)
//! draws the corrected track up to that time. Named threads, owned handle, bounded channels;
//! dropping the handle stops the threads.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex, RwLock};
use std::time::Duration;

use crossbeam_channel::{Receiver, Sender, bounded};

use crate::algo::track::Position;
use crate::model::fusion::{Fix, FusionCache};
use crate::model::{Station, WearerConfig};
use crate::protocol::Decoder;
use crate::protocol::xbee::ApiMode;

/// What the worker is told.
enum Job {
    /// Follow a new model: this one, as it stands, decoding further bytes with this decoder.
    Start(Box<(Station, Decoder)>),
    /// Bytes received at a time (Unix s).
    Bytes(f64, Vec<u8>),
    /// New settings of a wearer.
    Config(WearerConfig),
    /// A new day: this model from now on, the decoder kept.
    NewDay(Box<Station>),
}

/// What changed in one wearer's corrected track.
struct Change {
    /// Which model the change belongs to (changes of a model since replaced are dropped).
    epoch: u64,
    wearer: u16,
    /// The track anew (new settings, a new model): its start.
    reset: Option<Position>,
    /// Keep this many points, then add these (and when each was first added).
    keep: usize,
    points: Vec<(f64, f64, f64)>,
    added: Vec<f64>,
    spread: Vec<f32>,
    /// Marks to add.
    fixes: Vec<Fix>,
}

/// Jobs waiting at most (a live feed sends one a read; a burst waits for the worker).
const QUEUE: usize = 4096;
/// Changes waiting at most for the session to take them (a few a slice).
const CHANGES: usize = 16_384;
/// Inputs a filter thread runs between looks for jobs and sending what changed (a few
/// milliseconds' work: a STEP moves 200 particles, a reading weighs them).
const SLICE: usize = 1000;
/// Filter threads: the wearers are split between them by their work ([`Owners`]; two: this
/// machine's cores; the GUI thread needs only part of one).
const THREADS: u16 = 2;

/// The worker's state, shared by its threads.
struct Shared {
    /// The worker's own model, and the decoder of the bytes it is fed.
    model: RwLock<Option<(Station, Decoder)>>,
    /// Changes of the model: a filter thread seeing a new epoch starts its tracks anew.
    epoch: AtomicU64,
    /// Jobs sent, and taken in.
    sent: AtomicU64,
    taken: AtomicU64,
    /// Each filter thread: every one of its filters at the newest input taken in, and what
    /// changed sent.
    synced: Vec<AtomicBool>,
    /// Each wearer's filter: the model's epoch it was measured in, when the first input it
    /// has not run yet was received (Unix s; infinite when all are run), its inputs run and in
    /// all. A wearer not here has not been looked at since its settings changed.
    progress: Mutex<BTreeMap<u16, Progress>>,
    /// Rung when a job was taken in (the filter threads wait on it when synced).
    news: (Mutex<u64>, Condvar),
    stop: AtomicBool,
    /// Which thread runs each wearer's filter.
    owners: Mutex<super::owners::Owners>,
}

/// One wearer's corrected track, as the session holds it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Corrected {
    /// Where the filter started.
    pub start: Position,
    /// (Unix s, east, north), in time order.
    pub track: Vec<(f64, f64, f64)>,
    /// When each point was first added, Unix s (a still wearer's last point is moved on in
    /// place, its time with it, for up to a minute).
    pub added: Vec<f64>,
    /// How sure the estimate was at each point: its spread, m.
    pub spread: Vec<f32>,
    /// Where beacon passes pulled the estimate back.
    pub fixes: Vec<Fix>,
}

impl Corrected {
    /// The track up to `t_s` (Unix s): the filter is causal, so this is the track as it
    /// stood then.
    #[must_use]
    pub fn track_until(&self, t_s: f64) -> &[(f64, f64, f64)] {
        &self.track[..self.added.partition_point(|a| *a <= t_s)]
    }

    /// The track up to `t_s` (Unix s), with each point's spread.
    #[must_use]
    pub fn until_sure(&self, t_s: f64) -> crate::algo::rooms::SureTrack<'_> {
        let track = self.track_until(t_s);
        (track, &self.spread[..track.len().min(self.spread.len())])
    }

    /// The marks up to `t_s` (Unix s).
    #[must_use]
    pub fn fixes_until(&self, t_s: f64) -> &[Fix] {
        &self.fixes[..self.fixes.partition_point(|x| x.t_s <= t_s)]
    }

    /// The corrected position at `t_s` (Unix s).
    #[must_use]
    pub fn position_at(&self, t_s: f64) -> Position {
        self.track_until(t_s)
            .last()
            .map_or(self.start, |&(_, e, n)| Position::new(e, n))
    }
}

/// How far one wearer's filter has got: the epoch, the time of its first input not yet run,
/// its inputs run and in all.
type Progress = (u64, f64, usize, usize);

/// The owner of the corrected-tracks worker, and the session's copy of its tracks.
pub struct Tracks {
    jobs: Sender<Job>,
    changes: Receiver<Change>,
    shared: Arc<Shared>,
    threads: Vec<std::thread::JoinHandle<()>>,
    /// The epoch of the newest model sent.
    epoch: u64,
    by_wearer: BTreeMap<u16, Corrected>,
}

fn lock<T>(m: &Mutex<T>) -> std::sync::MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl Tracks {
    /// Starts the worker's threads (idle until [`Self::start`]).
    ///
    /// # Panics
    /// If the system cannot start a thread.
    #[must_use]
    pub fn new() -> Self {
        let (jobs, rx) = bounded(QUEUE);
        let (tx, changes) = bounded(CHANGES);
        let shared = Arc::new(Shared {
            model: RwLock::new(None),
            epoch: AtomicU64::new(0),
            sent: AtomicU64::new(0),
            taken: AtomicU64::new(0),
            synced: (0..THREADS).map(|_| AtomicBool::new(true)).collect(),
            progress: Mutex::new(BTreeMap::new()),
            news: (Mutex::new(0), Condvar::new()),
            stop: AtomicBool::new(false),
            owners: Mutex::new(super::owners::Owners::default()),
        });
        let threads = (0..THREADS)
            .map(|k| {
                let theirs = shared.clone();
                let rx = (k == 0).then(|| rx.clone());
                let tx = tx.clone();
                std::thread::Builder::new()
                    .name(format!("pns-tracks-{k}"))
                    .spawn(move || work(k, rx.as_ref(), &tx, &theirs))
                    .expect("cannot start a corrected-tracks thread")
            })
            .collect();
        Self {
            jobs,
            changes,
            shared,
            threads,
            epoch: 0,
            by_wearer: BTreeMap::new(),
        }
    }

    fn send(&mut self, job: Job) {
        self.shared.sent.fetch_add(1, Ordering::SeqCst);
        // A full queue is a burst the worker is taking in; it never waits on the session
        // (its changes wait in its own backlog), so taking in its changes meanwhile is all
        // the wait needs.
        let mut job = job;
        loop {
            match self.jobs.try_send(job) {
                Err(crossbeam_channel::TrySendError::Full(j)) => {
                    job = j;
                    self.update();
                    std::thread::sleep(Duration::from_micros(200));
                }
                Ok(()) | Err(crossbeam_channel::TrySendError::Disconnected(_)) => return,
            }
        }
    }

    /// Follows a new model from `station` on, decoding further bytes in `mode` (its tracks
    /// are computed anew).
    pub fn start(&mut self, station: Station, mode: ApiMode) {
        self.start_with(station, Decoder::new(mode));
    }

    /// Like [`Self::start`], with the decoder as the feed left it (a frame half read goes on).
    pub fn start_with(&mut self, station: Station, decoder: Decoder) {
        self.epoch += 1;
        self.by_wearer.clear();
        self.forget_progress(None);
        self.send(Job::Start(Box::new((station, decoder))));
    }

    /// Bytes the feed received at `t_s` (Unix s).
    pub fn bytes(&mut self, t_s: f64, bytes: Vec<u8>) {
        self.send(Job::Bytes(t_s, bytes));
    }

    /// What a live feed's history handed on: bytes, or a new day (the tracks start anew from
    /// the day's model; the bytes' decoder goes on as it was, mid-frame or not).
    pub fn arrival(&mut self, a: super::feed::Arrival) {
        match a {
            super::feed::Arrival::Bytes(t, b) => self.bytes(t, b),
            super::feed::Arrival::NewDay(st) => {
                self.epoch += 1;
                self.by_wearer.clear();
                self.forget_progress(None);
                self.send(Job::NewDay(st));
            }
        }
    }

    /// Where each wearer's corrected track has got to (a new day starts there).
    #[must_use]
    pub fn positions(&self) -> BTreeMap<u16, Position> {
        self.by_wearer
            .iter()
            .filter_map(|(id, c)| c.track.last().map(|&(_, e, n)| (*id, Position::new(e, n))))
            .collect()
    }

    /// A wearer's new settings.
    pub fn config(&mut self, c: WearerConfig) {
        self.forget_progress(Some(c.id));
        self.send(Job::Config(c));
    }

    /// Whether a worker thread has stopped (it panicked: the tracks no longer follow).
    #[must_use]
    pub fn failed(&self) -> bool {
        self.threads
            .iter()
            .any(std::thread::JoinHandle::is_finished)
    }

    /// Takes in what the worker sent; whether anything changed.
    pub fn update(&mut self) -> bool {
        let mut any = false;
        while let Ok(c) = self.changes.try_recv() {
            if c.epoch != self.epoch {
                continue;
            }
            any = true;
            let t = self.by_wearer.entry(c.wearer).or_default();
            if let Some(start) = c.reset {
                *t = Corrected {
                    start,
                    ..Corrected::default()
                };
            }
            t.track.truncate(c.keep);
            t.added.truncate(c.keep);
            t.spread.truncate(c.keep);
            t.track.extend(c.points);
            t.added.extend(c.added);
            t.spread.extend(c.spread);
            t.fixes.extend(c.fixes);
        }
        any
    }

    /// A wearer's corrected track as far as the worker has got.
    #[must_use]
    pub fn get(&self, wearer: u16) -> Option<&Corrected> {
        self.by_wearer.get(&wearer)
    }

    /// Whether `wearer`'s corrected track is complete up to `t_s` (Unix s): a map of a later
    /// time would show a position the correction has not reached yet.
    #[must_use]
    pub fn complete_until(&self, wearer: u16, t_s: f64) -> bool {
        // Only what was measured on the model the session follows (a pass over the model
        // before may still report).
        self.caught_up()
            || lock(&self.shared.progress)
                .get(&wearer)
                .is_some_and(|p| p.0 == self.epoch && p.1 >= t_s)
    }

    /// A wearer's track up to `end_s` for a report, with each point's spread: the corrected
    /// one where it reaches that far, else dead reckoning (no spread).
    #[must_use]
    pub fn day_track_sure<'a>(
        &'a self,
        st: &'a Station,
        end_s: f64,
        wearer: u16,
    ) -> Option<crate::algo::rooms::SureTrack<'a>> {
        let w = st.wearers.get(&wearer)?;
        Some(match self.get(wearer) {
            Some(c) if self.complete_until(wearer, end_s - 2.0) => c.until_sure(end_s),
            _ => (w.track.as_slice(), &[][..]),
        })
    }

    /// The share of all inputs the filters have run, 0 to 1 (0 before they have said).
    #[must_use]
    pub fn done_fraction(&self) -> f64 {
        let p = lock(&self.shared.progress);
        let (done, all) = p
            .values()
            .filter(|v| v.0 == self.epoch)
            .fold((0, 0), |(d, a), v| (d + v.2, a + v.3));
        if all == 0 {
            // Not measured yet.
            0.0
        } else {
            done as f64 / all as f64
        }
    }

    /// The model changed under the filters: none is complete until they say so again.
    fn forget_progress(&self, wearer: Option<u16>) {
        let mut p = lock(&self.shared.progress);
        match wearer {
            Some(id) => {
                p.remove(&id);
            }
            None => p.clear(),
        }
    }

    /// Whether every job sent has been taken in, every filter is at the newest input and
    /// what changed has been taken in by [`Self::update`].
    #[must_use]
    pub fn caught_up(&self) -> bool {
        self.shared.taken.load(Ordering::SeqCst) == self.shared.sent.load(Ordering::SeqCst)
            && self.shared.synced.iter().all(|s| s.load(Ordering::SeqCst))
            && self.changes.is_empty()
    }
}

impl Default for Tracks {
    fn default() -> Self {
        Self::new()
    }
}

impl Drop for Tracks {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        self.shared.news.1.notify_all();
        // The threads never wait on the session (their changes wait in their own backlog):
        // each sees the stop within its 50 ms wait.
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
    }
}

/// What a filter thread has sent of each wearer's track: its settings version, its points
/// and marks, and its last point.
type Sent = BTreeMap<u16, (u64, usize, usize, Option<(f64, f64, f64)>)>;

/// Filter thread `k` (thread 0 also takes in the jobs): takes in every job waiting, then runs
/// its wearers' filters a slice at a time and sends what changed; waits for news when they
/// are at the newest input.
fn work(k: u16, jobs: Option<&Receiver<Job>>, out: &Sender<Change>, shared: &Shared) {
    let mut cache = FusionCache::default();
    let mut sent = Sent::new();
    let mut epoch = 0;
    let mut seen = 0u64;
    // Changes the session has not room for yet: the thread never waits on the session.
    let mut backlog: std::collections::VecDeque<Change> = std::collections::VecDeque::new();
    while !shared.stop.load(Ordering::SeqCst) {
        hand_over(&mut backlog, out);
        if let Some(rx) = jobs
            && !rx.is_empty()
        {
            while let Ok(job) = rx.try_recv() {
                take(job, shared);
            }
            continue;
        }
        let synced = {
            let model = shared
                .model
                .read()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            let now = shared.epoch.load(Ordering::SeqCst);
            if now != epoch {
                epoch = now;
                cache = FusionCache::default();
                sent.clear();
            }
            let owners = model
                .as_ref()
                .map(|(st, _)| lock(&shared.owners).of(epoch, st, THREADS).clone());
            let ours = |id: u16| owners.as_ref().and_then(|o| o.get(&id)) == Some(&k);
            let synced = match &*model {
                Some((st, _)) => cache.sync_share(st, Some(SLICE), &ours),
                None => true,
            };
            changes_of(&cache, &mut sent, epoch, &mut backlog);
            if let Some((st, _)) = &*model {
                let mine = cache.progress(st, &ours);
                let mut p = lock(&shared.progress);
                p.retain(|id, _| !ours(*id));
                p.extend(
                    mine.into_iter()
                        .map(|(id, t, done, all)| (id, (epoch, t, done, all))),
                );
            }
            // Said while the model is held: a job taken in after this clears it. Changes not
            // yet handed over are not caught up.
            shared.synced[usize::from(k)].store(synced && backlog.is_empty(), Ordering::SeqCst);
            synced
        };
        if !hand_over(&mut backlog, out) {
            std::thread::sleep(Duration::from_millis(1));
        }
        if !backlog.is_empty() {
            continue;
        }
        if !synced {
            continue;
        }
        if let Some(rx) = jobs {
            if let Ok(job) = rx.recv_timeout(Duration::from_millis(50)) {
                take(job, shared);
            }
        } else {
            let (news, ring) = &shared.news;
            let mut n = lock(news);
            if *n == seen && !shared.stop.load(Ordering::SeqCst) {
                n = ring
                    .wait_timeout(n, Duration::from_millis(50))
                    .unwrap_or_else(std::sync::PoisonError::into_inner)
                    .0;
            }
            seen = *n;
        }
    }
}

/// Hands the session what it has room for; whether all of it went.
fn hand_over(backlog: &mut std::collections::VecDeque<Change>, out: &Sender<Change>) -> bool {
    while let Some(c) = backlog.pop_front() {
        if let Err(crossbeam_channel::TrySendError::Full(c)) = out.try_send(c) {
            backlog.push_front(c);
            return false;
        }
    }
    true
}

/// What changed in each track since the last time, into `backlog`: the points after the
/// last one sent, and that one again (a still wearer's correction moves it), and the new
/// marks.
fn changes_of(
    cache: &FusionCache,
    sent: &mut Sent,
    epoch: u64,
    backlog: &mut std::collections::VecDeque<Change>,
) {
    for (wearer, version, f) in cache.filters() {
        let now = (
            version,
            f.track.len(),
            f.fixes.len(),
            f.track.last().copied(),
        );
        let was = sent.get(&wearer).copied();
        if was == Some(now) {
            continue;
        }
        let reset = was.is_none_or(|w| w.0 != version);
        let (points, marks) = match was {
            Some(w) if !reset => (w.1, w.2),
            _ => (0, 0),
        };
        let keep = points.saturating_sub(1).min(f.track.len());
        backlog.push_back(Change {
            epoch,
            wearer,
            reset: reset.then(|| f.start()),
            keep,
            points: f.track[keep..].to_vec(),
            added: f.track_added[keep.min(f.track_added.len())..].to_vec(),
            spread: f.track_spread[keep.min(f.track_spread.len())..].to_vec(),
            fixes: f.fixes[marks.min(f.fixes.len())..].to_vec(),
        });
        sent.insert(wearer, now);
    }
}

/// Takes in one job: the model changes, every filter thread has work again.
fn take(job: Job, shared: &Shared) {
    {
        let mut model = shared
            .model
            .write()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        match job {
            Job::Start(start) => {
                *model = Some(*start);
                shared.epoch.fetch_add(1, Ordering::SeqCst);
            }
            Job::Bytes(t, b) => {
                if let Some((st, dec)) = &mut *model {
                    st.ingest(dec, t, &b);
                }
            }
            Job::NewDay(st) => {
                if let Some((model, _)) = &mut *model {
                    *model = *st;
                }
                shared.epoch.fetch_add(1, Ordering::SeqCst);
            }
            Job::Config(c) => {
                if let Some(w) = model.as_mut().and_then(|(st, _)| st.wearers.get_mut(&c.id)) {
                    w.set_config(c);
                }
            }
        }
        for s in &shared.synced {
            s.store(false, Ordering::SeqCst);
        }
    }
    shared.taken.fetch_add(1, Ordering::SeqCst);
    *lock(&shared.news.0) += 1;
    shared.news.1.notify_all();
}
