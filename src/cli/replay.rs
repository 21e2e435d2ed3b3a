//! `pns-station replay LOG --summary`: the state a log ends in, as one JSON object.

use std::path::Path;

use anyhow::Context as _;
use serde_json::json;

use crate::model::Station;

/// A wearer's corrected track, from either source of it: the session's corrected tracks
/// (the command line, the window) or a drift correction run here ([`summary_json`]).
#[derive(Clone, Copy)]
pub struct Shown<'a> {
    /// Where it starts.
    pub start: crate::algo::track::Position,
    /// (Unix s, east, north), in time order.
    pub track: &'a [(f64, f64, f64)],
    /// When each point was first shown, Unix s.
    pub added: &'a [f64],
    /// Each point's spread, m (empty: not known).
    pub spread: &'a [f32],
}

impl Shown<'_> {
    fn position(&self) -> crate::algo::track::Position {
        self.track.last().map_or(self.start, |&(_, e, n)| {
            crate::algo::track::Position::new(e, n)
        })
    }
}

/// `replay LOG --summary`: on a session of the log as the window opens it, at its end, the
/// day shown as the window's day report takes it ([`crate::app::Session::replay_day`]).
pub fn summary(log: &Path, site: Option<&Path>, settings: Option<&Path>) -> anyhow::Result<()> {
    let mut l = super::report::open_logs(&[log.to_owned()], site)
        .with_context(|| format!("cannot replay {}", log.display()))?;
    let end = l.replay.span_s().1;
    l.seek(end);
    if let Some(p) = l.replay.problem() {
        anyhow::bail!("cannot replay {}: {p}", log.display());
    }
    let mut session = super::report::session_of(l, settings);
    session.wait_for_tracks();
    let (st, until) = session
        .replay_day()
        .context("the replay has no day to show")?;
    let tracks = &session.tracks;
    let corrected = |id: u16| {
        tracks.get(id).map(|c| Shown {
            start: c.start,
            track: &c.track,
            added: &c.added,
            spread: &c.spread,
        })
    };
    let mut out = summary_with(&st, &corrected);
    if let Some(truth) = crate::sim::truth::Truth::beside(log) {
        add_errors(&mut out, &st, &corrected, &truth, until);
    }
    super::print_line(format_args!("{out}"))?;
    Ok(())
}

/// Adds to each wearer of a summary its position errors against the simulator's truth:
/// `error_*` for the corrected track, `raw_error_*` for plain dead reckoning, and the distance
/// truly walked.
pub fn add_errors<'t>(
    summary: &mut serde_json::Value,
    st: &Station,
    corrected: &dyn Fn(u16) -> Option<Shown<'t>>,
    truth: &crate::sim::truth::Truth,
    until_unix_s: f64,
) {
    let Some(list) = summary["wearers"].as_array_mut() else {
        return;
    };
    for item in list {
        let Some(w) = item["id"]
            .as_u64()
            .and_then(|id| u16::try_from(id).ok())
            .and_then(|id| st.wearers.get(&id))
        else {
            continue;
        };
        let start = w.config.start;
        let raw = truth.position_errors(w.config.id, &w.track, start, until_unix_s);
        let shown_track = corrected(w.config.id);
        let corrected_errors = shown_track
            .and_then(|f| truth.position_errors(w.config.id, f.track, start, until_unix_s));
        if !st.rooms.is_empty() {
            // Each point from when the station first showed it (a still wearer's last point
            // is moved on in place, its time with it: the GUI cuts the track by that first
            // time too, so this is the room it showed).
            let shown: Vec<(f64, f64, f64)> = shown_track.map_or_else(
                || w.track.clone(),
                |f| {
                    f.track
                        .iter()
                        .zip(f.added)
                        .map(|(p, added)| (*added, p.1, p.2))
                        .collect()
                },
            );
            let track = &shown;
            // Heard in the two minutes before: a minute's record, or a step.
            let heard = |t: f64| {
                let m = (t / 60.0).floor() as i64;
                let step = w.steps.partition_point(|s| s.t_s <= t);
                w.minutes.range(m - 2..=m).next().is_some()
                    || step
                        .checked_sub(1)
                        .is_some_and(|i| w.steps[i].t_s > t - 120.0)
            };
            let spread = shown_track.map_or(&[][..], |f| f.spread);
            if let Some(r) = truth.room_score(
                crate::algo::rooms::LEVEL,
                w.config.id,
                (&st.rooms, &st.told()),
                (track, spread),
                heard,
                until_unix_s,
            ) {
                item["room_accuracy"] = json!((r.share * 1000.0).round() / 1000.0);
                item["room_samples"] = json!(r.samples);
                item["room_wrong_samples"] = json!(r.wrong);
                item["room_unknown_samples"] = json!(r.unknown);
                item["room_changes"] = json!(r.shown_changes);
                item["true_room_changes"] = json!(r.true_changes);
                item["room_changes_missed"] = json!(r.missed_changes);
                item["room_change_delays_s"] =
                    json!(r.delays_s.iter().map(|d| round2(*d)).collect::<Vec<_>>());
                item["room_hours"] = json!(r.hours);
            }
        }
        for (prefix, e) in [("", corrected_errors), ("raw_", raw)] {
            if let Some(e) = e {
                item[format!("{prefix}error_p50_m")] = json!(round2(e.p50_m));
                item[format!("{prefix}error_p75_m")] = json!(round2(e.p75_m));
                item[format!("{prefix}error_max_m")] = json!(round2(e.max_m));
                item[format!("{prefix}error_final_m")] = json!(round2(e.final_m));
                item[format!("{prefix}error_samples")] = json!(e.samples);
                item["walked_m"] = json!(round2(e.walked_m));
            }
        }
    }
}

/// The summary object of a station's state.
#[must_use]
pub fn summary_json(st: &Station) -> serde_json::Value {
    let fusion = crate::model::fusion::FusionCache::of(st);
    summary_with(st, &|id| {
        fusion.get(id).map(|f| Shown {
            start: f.start(),
            track: &f.track,
            added: &f.track_added,
            spread: &f.track_spread,
        })
    })
}

/// [`summary_json`] with the corrected tracks already computed.
#[must_use]
pub fn summary_with<'t>(
    st: &Station,
    corrected: &dyn Fn(u16) -> Option<Shown<'t>>,
) -> serde_json::Value {
    let wearers: Vec<_> = st
        .wearers
        .values()
        .map(|w| {
            let crate::algo::track::Position {
                east_m: east,
                north_m: north,
            } = w.position();
            let levels = w.minutes_per_level(f64::NEG_INFINITY, f64::INFINITY);
            let onboard = w.onboard_position();
            let corrected = corrected(w.config.id).map(|c| c.position());
            json!({
                "id": w.config.id,
                "name": w.config.name,
                "steps": w.total_steps(),
                "distance_m": round2(w.distance_between_m(f64::NEG_INFINITY, f64::INFINITY)),
                "east_m": round2(east),
                "north_m": round2(north),
                "onboard_east_m": onboard.map(|p| round2(p.0)),
                "onboard_north_m": onboard.map(|p| round2(p.1)),
                "corrected_east_m": corrected.map(|p| round2(p.east_m)),
                "corrected_north_m": corrected.map(|p| round2(p.north_m)),
                "minutes": {"sitting": levels[0], "walking": levels[1], "running": levels[2]},
                "loss_pct": round2(w.loss_pct()),
                "battery_mv": w.battery_mv,
                "last_seen_unix_s": w.last_seen_s,
            })
        })
        .collect();
    let beacons: Vec<_> = st
        .beacons
        .iter()
        .map(|(id, b)| {
            json!({
                "id": id,
                "name": b.config.as_ref().map_or_else(|| format!("Beacon {id}"), |c| c.name.clone()),
                "relayed": b.relayed,
                "battery_mv": b.battery_mv,
                "last_heard_unix_s": b.last_heard_s,
            })
        })
        .collect();
    json!({
        "wearers": wearers,
        "beacons": beacons,
        "radio": {
            "p0_dbm": round2(st.radio.p0_dbm),
            "exponent": round2(st.radio.exponent),
            "sigma_db": round2(st.radio.sigma_db),
            "calibrated_from": st.radio_fit.samples(),
            "surveyed": st.survey.is_some(),
            "mapped_beacons": st.beacon_maps.len(),
            "beacon_offsets_db": st
                .beacons
                .keys()
                .map(|id| {
                    let surveyed = st.beacon_radio.get(id).map_or(0.0, |b| b.offset_db);
                    let at_start = st.start_offsets.get(id).map_or(0.0, |o| o.0);
                    (id.to_string(), json!(round2(surveyed + at_start)))
                })
                .collect::<serde_json::Map<_, _>>(),
        },
        "alerts": alerts_json(st),
        "duplicates_dropped": st.duplicates,
    })
}

/// Every alert: kind, subject, when raised, cleared and acknowledged (Unix s), and in words.
#[must_use]
pub fn alerts_json(st: &Station) -> serde_json::Value {
    st.alerts
        .all()
        .map(|a| {
            let (wearer, beacon, room) = a.subject.parts();
            let room = room
                .and_then(|r| st.rooms.get(usize::from(r)))
                .map(|r| &r.name);
            json!({
                "kind": a.kind,
                "wearer": wearer,
                "beacon": beacon,
                "room": room,
                "raised_unix_s": round2(a.raised_s),
                "cleared_unix_s": a.cleared_s.map(round2),
                "acknowledged_unix_s": a.acked_s.map(round2),
                "detail": a.detail,
            })
        })
        .collect()
}

fn round2(v: f64) -> f64 {
    (v * 100.0).round() / 100.0
}
