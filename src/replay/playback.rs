//! The replay clock.

/// A replay clock: play, pause, speed, the position it has reached. Pure: pass the real
/// elapsed time in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Playback {
    /// Playing (else paused).
    pub playing: bool,
    /// Log seconds per real second, 1 ..= 10 000.
    pub speed: f64,
    /// Current log time, Unix seconds.
    pub t_s: f64,
}

impl Playback {
    /// The allowed speeds: real time to a day in under ten seconds, in steps a caregiver
    /// can tell apart.
    pub const SPEEDS: [f64; 11] = [
        1.0, 2.0, 5.0, 10.0, 30.0, 60.0, 100.0, 300.0, 1000.0, 3600.0, 10_000.0,
    ];

    /// Paused at `t_s`, 1×.
    #[must_use]
    pub fn new(t_s: f64) -> Self {
        Self {
            playing: false,
            speed: 1.0,
            t_s,
        }
    }

    /// Advances by `real_dt_s` real seconds; returns the new log time.
    pub fn tick(&mut self, real_dt_s: f64) -> f64 {
        if self.playing {
            self.t_s += real_dt_s.max(0.0) * self.speed;
        }
        self.t_s
    }

    /// One speed step up or down.
    pub fn faster(&mut self, up: bool) {
        let i = Self::SPEEDS
            .iter()
            .position(|s| *s >= self.speed)
            .unwrap_or(Self::SPEEDS.len() - 1);
        let j = if up {
            (i + 1).min(Self::SPEEDS.len() - 1)
        } else {
            i.saturating_sub(1)
        };
        self.speed = Self::SPEEDS[j];
    }
}
