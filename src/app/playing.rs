//! Playing a replay, and looking back at a live feed while it keeps running.

use super::{Feed, Log, Session};

impl Session {
    /// Plays or pauses the replay (or the view back in time).
    pub fn toggle_play(&mut self) {
        if let Feed::Log(l) = &mut self.feed {
            let (t0, t1) = l.replay.span_s();
            // Play at the end plays the log again from its start, as a player does.
            let again = !l.playback.playing && l.playback.t_s >= t1 - 0.5;
            if again {
                self.seek(t0);
            }
            if let Feed::Log(l) = &mut self.feed {
                l.playback.playing = !l.playback.playing;
            }
        } else if let Some(p) = self.feed.playback_mut() {
            p.playing = !p.playing;
        }
    }

    /// Seeks the replay to `t` (Unix s).
    pub fn seek(&mut self, t: f64) {
        if let Feed::Log(l) = &mut self.feed {
            l.seek(t);
        }
        self.reapply_settings();
        self.follow_log_day();
    }

    /// Moves the replay, or the look-back at a live feed, a minute forward or back (a
    /// look-back stepped up to the present is live again).
    pub fn step_minute(&mut self, forward: bool) {
        let by = if forward { 60.0 } else { -60.0 };
        if let Feed::Log(l) = &self.feed {
            let t = l.playback.t_s + by;
            self.seek(t);
        } else if let Some(b) = self.feed.back() {
            let t = b.playback.t_s + by;
            // Within a couple of seconds of the present, as the live day ran on meanwhile.
            if t >= self.feed.live_now_unix_s() - 2.0 {
                self.live();
            } else {
                let start = self.feed.live_start_unix_s().unwrap_or(t);
                self.look_back(t.max(start));
            }
        }
    }

    /// Replay speed one notch up or down.
    pub fn faster(&mut self, up: bool) {
        if let Some(p) = self.feed.playback_mut() {
            p.faster(up);
        }
    }

    /// Sets the replay speed (looking back at a live feed, the look-back's).
    pub fn set_speed(&mut self, speed: f64) {
        if let Some(p) = self.feed.playback_mut() {
            p.speed = speed.clamp(1.0, 10_000.0);
        }
    }

    /// Looks back to `t` (Unix s) while a live feed keeps running.
    pub fn look_back(&mut self, t: f64) {
        if let Some((history, back)) = self.feed.history_and_back() {
            // A fresh snapshot when looking past the one held.
            let stale = back.as_ref().is_none_or(|b| t > b.replay.span_s().1);
            if stale && let Some(replay) = history.replay() {
                // The pace chosen, and playing or not, carry over to the fresh snapshot.
                let mut fresh = Log::of_replay(replay, "this session".into());
                if let Some(b) = back.as_ref() {
                    fresh.playback.speed = b.playback.speed;
                    fresh.playback.playing = b.playback.playing;
                }
                *back = Some(Box::new(fresh));
            }
            if let Some(b) = back {
                b.seek(t);
            }
        }
        self.reapply_settings();
    }

    /// Back to the live picture.
    pub fn live(&mut self) {
        if let Some((_, back)) = self.feed.history_and_back() {
            *back = None;
        }
    }

    /// Plays the look-back at a live feed on by `dt_s` real seconds. A look-back plays a
    /// snapshot of the day up to when it was taken: one that reaches its end takes a fresh
    /// snapshot and plays on through what came since; once nothing newer has come, or it is
    /// within a step of the present, it is live again (at 60× a look-back soon reaches the
    /// moment it began, and froze there).
    pub(super) fn play_back(&mut self, dt_s: f64) {
        let live_now = self.feed.live_now_unix_s();
        let Some(b) = self.feed.back_mut().filter(|b| b.playback.playing) else {
            return;
        };
        b.tick(dt_s);
        let (t, end) = (b.playback.t_s, b.replay.span_s().1);
        if b.playback.playing || t < end - 1e-6 {
            return;
        }
        if live_now - t >= dt_s + 1.0 {
            self.look_back(t + 1e-3);
            if let Some(b) = self.feed.back_mut()
                && b.replay.span_s().1 > end + 1e-6
            {
                b.playback.playing = true;
                return;
            }
        }
        self.live();
    }
}
