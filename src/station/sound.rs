//! The fall alert's sound (`assets/sounds/fall-alert.wav`, made for the project: a two-tone
//! chime, 1.65 s), played on the desktop's default output through ALSA. The device is opened
//! on the first sound, on a thread of its own (the watch never waits on audio); a station
//! with no sound device says so once, and the notification and the window's flash still
//! alert.

use std::sync::{Arc, Mutex};

/// The chime.
pub const FALL_ALERT_WAV: &[u8] = include_bytes!("../../assets/sounds/fall-alert.wav");

/// Plays the chime, asked from any thread.
#[derive(Default)]
pub struct Sound {
    tx: Option<crossbeam_channel::Sender<()>>,
    problem: Arc<Mutex<Option<String>>>,
}

impl Sound {
    /// Plays the chime once (queued behind one already playing; more than a few asked at
    /// once are one).
    pub fn play(&mut self) {
        if self.tx.is_none() {
            let (tx, rx) = crossbeam_channel::bounded::<()>(2);
            let problem = self.problem.clone();
            let started = std::thread::Builder::new()
                .name("alert sound".into())
                .spawn(move || player(&rx, &problem));
            if let Err(e) = started {
                say(
                    &self.problem,
                    format!("No sound: cannot start its thread ({e})"),
                );
                return;
            }
            self.tx = Some(tx);
        }
        if let Some(tx) = &self.tx {
            let _ = tx.try_send(());
        }
    }

    /// Why no sound is heard, once known.
    #[must_use]
    pub fn problem(&self) -> Option<String> {
        self.problem
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .clone()
    }
}

/// Says why no sound is heard.
fn say(problem: &Mutex<Option<String>>, why: String) {
    *problem
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner) = Some(why);
}

/// Opens the default output and plays the chime each time asked, until the station ends.
fn player(rx: &crossbeam_channel::Receiver<()>, problem: &Mutex<Option<String>>) {
    let mut stream = match rodio::OutputStreamBuilder::open_default_stream() {
        Ok(s) => s,
        Err(e) => {
            say(
                problem,
                format!(
                    "No sound for falls: no audio output ({e}); the notification and the \
                     flashing badge still alert"
                ),
            );
            return;
        }
    };
    stream.log_on_drop(false);
    while rx.recv().is_ok() {
        match rodio::play(stream.mixer(), std::io::Cursor::new(FALL_ALERT_WAV)) {
            Ok(sink) => sink.sleep_until_end(),
            Err(e) => {
                say(
                    problem,
                    format!("No sound for falls: the chime does not play ({e})"),
                );
                return;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_shipped_chime_decodes() {
        let d = rodio::Decoder::new(std::io::Cursor::new(super::FALL_ALERT_WAV)).expect("wav");
        let samples = rodio::Source::total_duration(&d).expect("length");
        assert!(samples.as_secs_f64() > 1.0, "{samples:?}");
    }
}
