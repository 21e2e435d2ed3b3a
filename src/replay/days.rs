//! Reading a replay's logs by day: the records of a stretch of them, their wall-clock times,
//! and which local day a record is in.

use super::stream::LogFile;
use crate::record::LogHeader;

/// Reads `n` records from log `from.0`, content offset `from.1`, running on into the logs
/// after it; gives each its log, that log's API mode, its wall-clock time (Unix µs) and its
/// bytes (and where it starts in its log). Returns how many were read.
pub(super) fn each_record(
    files: &[LogFile],
    from: (usize, u64),
    n: usize,
    mut f: impl FnMut(usize, u64, crate::protocol::xbee::ApiMode, i64, &[u8]),
) -> std::io::Result<usize> {
    let (mut file, mut offset) = from;
    let mut done = 0;
    while done < n
        && let Some(log) = files.get(file)
    {
        let mut records = log.source.records_from(offset)?;
        while done < n
            && let Some(r) = records.next_record()
        {
            f(
                file,
                r.offset,
                log.header.mode,
                wall_us(&log.header, r.t_us),
                records.bytes(&r),
            );
            done += 1;
        }
        if let Some(e) = records.problem.take() {
            return Err(e);
        }
        file += 1;
        offset = files.get(file).map_or(0, |l| l.records_at);
    }
    Ok(done)
}

/// Wall-clock time of a log's record, Unix µs.
pub(super) fn wall_us(header: &LogHeader, t_us: u64) -> i64 {
    header
        .start_unix_us
        .saturating_add(i64::try_from(t_us).unwrap_or(i64::MAX))
}

/// Unix s as µs, rounded as the records' times are.
pub(super) fn to_us(t_s: f64) -> i64 {
    (t_s * 1e6).floor() as i64
}

/// Which local day the records are in, reckoned only when one crosses the day's end.
#[derive(Default)]
pub(super) struct DayClock {
    /// The day's end, Unix µs (`None` before the first record).
    ends_us: Option<i64>,
}

impl DayClock {
    /// Whether a record at `wall_us` begins a new local day (a record back in time does not
    /// go back a day). The first record begins the first.
    pub(super) fn is_new_day(&mut self, zone: &crate::days::Zone, wall_us: i64) -> bool {
        match self.ends_us {
            Some(end) if wall_us < end => false,
            was => {
                let t = wall_us as f64 / 1e6;
                self.ends_us = Some(to_us(zone.next_day_start(t)));
                was.is_some()
            }
        }
    }
}
