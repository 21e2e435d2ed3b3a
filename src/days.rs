//! Days on the station's clock: UTC days of Unix time.

/// Seconds in a day.
pub const DAY_S: f64 = 86_400.0;

/// The start (00:00 UTC) of the day holding `t_unix_s`, Unix s.
#[must_use]
pub fn day_start(t_unix_s: f64) -> f64 {
    (t_unix_s / DAY_S).floor() * DAY_S
}
