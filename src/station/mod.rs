//! The station core: the one owner of the watch. A [`Core`] is a [`Session`] (link, decoder,
//! model, alerts, journal, recorder, corrected tracks, wearers' settings and site) with the
//! broker publisher and the desktop's alert notifications beside it; [`Core::step`] does
//! everything a live station must do, and nothing of it waits on a window.
//!
//! [`Running`] steps a core on its own named thread, for as long as the program runs: the
//! window (`ui`) and `pns-station serve` lock it to read it or to ask for something, and let
//! go. A window that is minimised, hidden, or slow to draw changes nothing upstream: the link
//! thread writes every byte to the log before anything else looks at it, and this thread
//! drains the link whether or not a frame is drawn.

pub mod days;
mod publishing;
pub mod sound;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};

pub use publishing::{PublishChoice, Publishing};

use crate::app::Session;

/// How often the core steps when nothing wakes it, s (silence alerts, the demo's clock and
/// the broker's heartbeat need time to pass even when no byte arrives).
pub const STEP_EVERY: Duration = Duration::from_millis(50);
/// The shortest time between two steps: a link that wakes the core at each read does not
/// make it spin.
pub const MIN_STEP: Duration = Duration::from_millis(10);

/// The watch: a session and what must run beside it.
pub struct Core {
    /// What is watched, with everything about it that is not drawing.
    pub session: Session,
    /// Publishing this station to a broker.
    pub publishing: Publishing,
    /// The broker view: every station under a broker, watched (its alerts reach the desktop
    /// as this station's own do, drawn or not).
    pub viewing: Option<crate::mqtt::watch::Watcher>,
    /// Send desktop notifications of new alerts (off in tests and in `serve`).
    pub notify: bool,
    /// The program that sends them (`notify-send`).
    pub notifier: String,
    notifiers: Vec<std::process::Child>,
    /// Alerts raised since the last [`Self::take_raised`], in words.
    raised: Vec<String>,
    /// The fall alert's sound (with `notify`).
    pub sound: sound::Sound,
    /// Fall news ([`Session::fall_news`]) the sound has been played for.
    fall_news_played: u64,
    /// Steps taken.
    pub steps: u64,
    /// The days kept: each day's summaries, built once it is over.
    pub daily: days::Daily,
    waker: Waker,
}

/// Wakes a core's thread early (the link calls it when bytes arrive).
#[derive(Clone)]
pub struct Waker(crossbeam_channel::Sender<()>);

impl Waker {
    /// Asks for a step soon.
    pub fn wake(&self) {
        let _ = self.0.try_send(());
    }

    /// As a plain function, for the link.
    pub fn as_fn(&self) -> impl Fn() + Send + Clone + 'static {
        let w = self.clone();
        move || w.wake()
    }
}

impl Core {
    /// A core for `session`; stepped by the caller until [`Running::spawn`] takes it.
    #[must_use]
    pub fn new(session: Session) -> Self {
        let (tx, rx) = crossbeam_channel::bounded(1);
        // Held until a thread takes over: a wake with nobody to wake is dropped.
        drop(rx);
        Self {
            session,
            publishing: Publishing::default(),
            viewing: None,
            notify: false,
            notifier: "notify-send".into(),
            notifiers: Vec::new(),
            raised: Vec::new(),
            sound: sound::Sound::default(),
            fall_news_played: 0,
            steps: 0,
            daily: days::Daily::default(),
            waker: Waker(tx),
        }
    }

    /// What the link calls when bytes arrive (wakes the core's thread, once it has one).
    #[must_use]
    pub fn waker(&self) -> Waker {
        self.waker.clone()
    }

    /// Does what a live station must do in `dt_s` real seconds: drains the link into the
    /// model, advances the demo or the replay clock, journals and notifies alerts, publishes
    /// to the broker.
    pub fn step(&mut self, dt_s: f64) {
        self.steps += 1;
        self.session.tick(dt_s);
        let fresh = self.session.watch_alerts();
        self.notify_alerts(&fresh);
        if self.session.fall_news > self.fall_news_played {
            self.fall_news_played = self.session.fall_news;
            if self.notify {
                self.sound.play();
            }
        }
        if self.session.sound_note.is_none()
            && let Some(why) = self.sound.problem()
        {
            self.session.sound_note = Some(why);
        }
        self.raised.extend(fresh);
        // Bounded: nobody may take them (`serve` without a reader).
        if self.raised.len() > crate::limits::RAISED_KEPT {
            let extra = self.raised.len() - crate::limits::RAISED_KEPT;
            self.raised.drain(..extra);
        }
        self.publishing.tick(&mut self.session, dt_s);
        self.daily.tick(&mut self.session);
        if let Some(w) = &mut self.viewing {
            w.poll();
            let fresh = w.take_fresh();
            self.notify_alerts(&fresh);
        }
    }

    /// The alerts raised since the last call, in words (the window flashes; `serve` prints).
    pub fn take_raised(&mut self) -> Vec<String> {
        std::mem::take(&mut self.raised)
    }

    /// Notifies the desktop of alerts just raised (where it offers notifications:
    /// notify-send, libnotify; else the window's badge and flash are the alert).
    pub fn notify_alerts(&mut self, fresh: &[String]) {
        self.notifiers
            .retain_mut(|c| c.try_wait().is_ok_and(|done| done.is_none()));
        if !self.notify {
            return;
        }
        for text in fresh {
            match std::process::Command::new(&self.notifier)
                .args(["--app-name=pns-station", "pns-station alert", text])
                .stdin(std::process::Stdio::null())
                .stdout(std::process::Stdio::null())
                .stderr(std::process::Stdio::null())
                .spawn()
            {
                Ok(child) => self.notifiers.push(child),
                // Said once, in the status line: the badge and its flash still alert.
                Err(_) if self.session.desktop_note.is_none() => {
                    self.session.desktop_note = Some(format!(
                        "No desktop notifications: {} is missing (Debian: libnotify-bin);                          the Alerts badge still flashes",
                        self.notifier
                    ));
                }
                Err(_) => {}
            }
        }
    }
}

/// A core shared between its thread and its readers.
#[derive(Clone)]
pub struct Shared(Arc<Mutex<Core>>);

impl Shared {
    /// Shares `core`.
    #[must_use]
    pub fn new(core: Core) -> Self {
        Self(Arc::new(Mutex::new(core)))
    }

    /// The core, to read or to change. Hold it briefly: the watch waits meanwhile (the
    /// link does not: it records and queues). A reader that panicked while holding it
    /// leaves the core as it was, and the watch goes on.
    pub fn lock(&self) -> MutexGuard<'_, Core> {
        self.0
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }
}

/// A core stepped on its own thread until dropped.
pub struct Running {
    shared: Shared,
    stop: Arc<AtomicBool>,
    waker: Waker,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Running {
    /// Starts stepping `shared` on a thread named `station core`; `after_step` is called
    /// after each step with the lock let go (the window asks for a repaint there).
    ///
    /// # Errors
    /// When the system will not start a thread.
    pub fn spawn(
        shared: Shared,
        after_step: impl Fn(&Shared) + Send + 'static,
    ) -> std::io::Result<Self> {
        let (tx, rx) = crossbeam_channel::bounded(1);
        let waker = Waker(tx);
        shared.lock().waker = waker.clone();
        let stop = Arc::new(AtomicBool::new(false));
        let thread = {
            let (shared, stop) = (shared.clone(), stop.clone());
            std::thread::Builder::new()
                .name("station core".into())
                .spawn(move || {
                    let mut last = Instant::now();
                    while !stop.load(Ordering::Relaxed) {
                        let _ = rx.recv_timeout(STEP_EVERY);
                        let since = last.elapsed();
                        if let Some(rest) = MIN_STEP.checked_sub(since) {
                            std::thread::sleep(rest);
                        }
                        let now = Instant::now();
                        let dt = now.duration_since(last).as_secs_f64();
                        last = now;
                        // A step that fails is said, loudly, and the watch goes on stepping
                        // (the link keeps recording meanwhile).
                        let stepped =
                            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                                shared.lock().step(dt);
                            }));
                        if let Err(e) = stepped {
                            let why = e
                                .downcast_ref::<&str>()
                                .map(|s| (*s).to_owned())
                                .or_else(|| e.downcast_ref::<String>().cloned())
                                .unwrap_or_default();
                            shared.lock().session.core_fault = Some(format!(
                                "The station core failed ({why}): alerts may not be raised; \
                                 restart the program (the log goes on)"
                            ));
                        }
                        after_step(&shared);
                    }
                })?
        };
        Ok(Self {
            shared,
            stop,
            waker,
            thread: Some(thread),
        })
    }

    /// The core.
    #[must_use]
    pub fn shared(&self) -> &Shared {
        &self.shared
    }
}

impl Drop for Running {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        self.waker.wake();
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
