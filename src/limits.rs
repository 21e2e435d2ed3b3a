//! Every bound on what grows with time or with what others send, in one place: a station PC
//! runs for months, and nothing it keeps may grow with the months or with a stranger's
//! messages. Each user names its bound from here.
//!
//! What grows with the day (a wearer's steps and track, the day's bytes to look back on) is
//! started anew at the site's local midnight ([`crate::model::Station::next_day`]); the days
//! before are in the logs on disk.

/// Closed alerts leave the live list this long after they closed, s (they stay in the alert
/// journal and the logs).
pub const ALERT_ARCHIVE_AFTER_S: f64 = 86_400.0;

/// Alerts the live list holds at most: past it the oldest closed ones leave it early (a unit
/// that flaps raises and clears an alert every few seconds; a day of it is tens of thousands).
pub const ALERTS_KEPT: usize = 2000;

/// A zone alert's acknowledgement is kept this long after the alert was raised, s (a zone
/// alert is worked out anew from the tracks; its acknowledgement must outlive a recompute,
/// not the months).
pub const ZONE_ACK_KEEP_S: f64 = 2.0 * 86_400.0;

/// Modem status frames kept in a day (a node that resets in a loop sends one a second).
pub const MODEM_STATUS_KEPT: usize = 1000;
/// Silences kept per beacon (the oldest go first): a beacon that fails every hour for a
/// month.
pub const BEACON_SILENCES_KEPT: usize = 1000;

/// Alerts raised and not yet taken by a reader, in words ([`crate::station::Core`]).
pub const RAISED_KEPT: usize = 1000;

/// Event ids a publisher remembers beyond those of the alerts it still holds.
pub const PUBLISHED_IDS_SLACK: usize = 1000;

/// Event ids a viewer remembers (to show each event once), over every site.
pub const VIEWER_EVENT_IDS: usize = 50_000;

/// Alerts a viewer keeps of one site (the closed ones go first, oldest first).
pub const VIEWER_ALERTS_PER_SITE: usize = 500;

/// A site or scenario file is read up to this many bytes (a real site is a few hundred KB).
pub const SITE_FILE_MAX_BYTES: u64 = 16 << 20;

/// A site's radio survey file is read up to this many bytes (a surveyed room is ~100 KB).
pub const SURVEY_FILE_MAX_BYTES: u64 = 64 << 20;

/// Rooms a site may list.
pub const SITE_ROOMS_MAX: usize = 500;

/// Caregivers a site may list (who may acknowledge from a viewer), and the characters of
/// each name.
pub const SITE_CAREGIVERS_MAX: usize = 1000;
/// The characters of a caregiver's name, at most (an acknowledgement's `by` is cut there).
pub const CAREGIVER_NAME_MAX_CHARS: usize = 80;

/// Corners a room's outline may have.
pub const ROOM_POINTS_MAX: usize = 1000;

/// Points all of a site's wall lines may have together.
pub const WALL_POINTS_MAX: usize = 100_000;

/// How far from the map's origin anything of a site may be, m (east and north): a campus is
/// a few hundred metres; 1e30 m is a typing error.
pub const SITE_EXTENT_M: f64 = 10_000.0;
