//! Replay: the model a log ends in equals the one reached live; seeking gives the same model
//! as playing; a log cut anywhere replays up to the cut; `replay --summary` as a user runs it.

use std::path::PathBuf;

use pns_station::cli::replay::summary_json;
use pns_station::cli::simulate::simulate_to_log;
use pns_station::protocol::Decoder;
use pns_station::replay::Replay;
use pns_station::sim::network::Simulation;
use pns_station::sim::scenario::Scenario;
use pns_station::sim::scenario::station_for;

use crate::util::scenario;

/// The model fed live: the simulator's bytes straight into decoder and station, in 100 ms
/// slices stamped as the log stamps them.
fn live(s: &Scenario) -> pns_station::model::Station {
    let mut station = station_for(s);
    let mut sim = Simulation::new(s.clone());
    let mut dec =
        Decoder::new(pns_station::protocol::xbee::ApiMode::from_ap(s.api_mode).expect("mode"));
    let mut t = 0.0;
    while !sim.is_done() {
        t += 0.1;
        sim.run_until(t);
        let bytes = sim.take_wire();
        let wall = s.start_unix_s as f64 + (sim.time_s() * 1e6).round() / 1e6;
        dec.push(&bytes);
        while let Some(ev) = dec.next_event() {
            station.apply(wall, &ev);
        }
    }
    station
}

#[test]
fn replay_ends_in_the_state_reached_live() {
    let sc = scenario("square-walk");
    let (log, _) = simulate_to_log(sc.clone());
    let mut replay = Replay::from_bytes(log, station_for(&sc)).expect("log");
    replay.run_to_end();
    assert_eq!(summary_json(replay.station()), summary_json(&live(&sc)));
    let w = &replay.station().wearers[&1];
    // The station-side track equals the unit's own when their configurations agree.
    let p = w.position();
    let (e, n) = (p.east_m, p.north_m);
    let (oe, on) = w.onboard_position().expect("steps");
    assert!(
        (e - oe).abs() < 0.02 && (n - on).abs() < 0.02,
        "{e},{n} vs {oe},{on}"
    );
    assert_eq!(w.total_steps(), 112);
}

#[test]
fn seeking_gives_the_same_model_as_playing() {
    let s = scenario("care-home-day");
    let log = pns_station::files::read_maybe_gz(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sample-logs/care-home-day.pnslog.gz"),
    )
    .expect("sample log");
    let mut played = Replay::from_bytes(log.clone(), station_for(&s)).expect("log");
    let mut seeker = Replay::from_bytes(log, station_for(&s)).expect("log");
    let (t0, t1) = played.span_s();
    // Forward in steps by playing, and jumping about by seeking, to the same times.
    for frac in [0.1, 0.35, 0.5, 0.9, 1.0] {
        let t = t0 + frac * (t1 - t0);
        played.advance_to(t);
        seeker.seek(t1);
        seeker.seek(t0);
        seeker.seek(t);
        assert_eq!(
            summary_json(seeker.station()),
            summary_json(played.station()),
            "at {frac}"
        );
        assert_eq!(seeker.position_s().to_bits(), played.position_s().to_bits());
    }
}

#[test]
fn a_log_cut_anywhere_replays_up_to_the_cut() {
    let s = scenario("square-walk");
    let (log, _) = simulate_to_log(s.clone());
    let full = {
        let mut r = Replay::from_bytes(log.clone(), station_for(&s)).expect("log");
        r.run_to_end();
        r.station().wearers[&1].total_steps()
    };
    let mut last = 0;
    let (_, header_len) = pns_station::record::parse_header(&log).expect("header");
    for cut in (header_len..log.len())
        .step_by(97)
        .chain([log.len() - 1, log.len()])
    {
        let mut r = Replay::from_bytes(log[..cut].to_vec(), station_for(&s))
            .unwrap_or_else(|e| panic!("cut {cut} of {}: {e}", log.len()));
        r.run_to_end();
        let steps = r
            .station()
            .wearers
            .get(&1)
            .map_or(0, pns_station::model::WearerState::total_steps);
        assert!(steps >= last && steps <= full, "cut {cut}: {steps}");
        last = steps;
        assert_eq!(
            r.damage.0 > 0,
            r.damage.1,
            "cut {cut}: only a torn tail is skipped"
        );
    }
    assert_eq!(last, full);
}

#[test]
fn summary_command_prints_the_day() {
    let _children = crate::util::children();
    let out = crate::util::station_command()
        .args(["replay", "--summary"])
        .arg(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("sample-logs/square-walk.pnslog"))
        .output()
        .expect("runs");
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let w = &v["wearers"][0];
    assert_eq!(w["id"], 1);
    assert_eq!(w["steps"], 112);
    for key in [
        "name",
        "distance_m",
        "east_m",
        "north_m",
        "minutes",
        "loss_pct",
        "battery_mv",
    ] {
        assert!(!w[key].is_null(), "{key}");
    }
    assert_eq!(v["beacons"].as_array().expect("beacons").len(), 4);
    let _children = crate::util::children();
    let bad = crate::util::station_command()
        .args(["replay", "--summary", "/nonexistent.pnslog"])
        .output()
        .expect("runs");
    assert_eq!(bad.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&bad.stderr)
            .trim_end()
            .lines()
            .count(),
        1
    );
}

#[test]
fn minutes_lost_out_of_range_are_complete_after_re_sends() {
    use pns_station::sim::scenario::Activity;
    let mut sc = scenario("square-walk");
    sc.wearers[0].schedule = vec![
        Activity::Sit { s: 90.0 },
        Activity::Walk {
            path: vec![(0.0, 100.0), (0.0, 0.0)],
            laps: 1,
        },
        Activity::Sit { s: 400.0 },
    ];
    sc.duration_s = 900.0;
    // Receivers of a shorter range than the default's (about 37 m at −86 dBm), so that 100 m
    // away is out of range.
    sc.radio.sensitivity_dbm = -86.0;
    let (log, truth) = simulate_to_log(sc.clone());
    assert!(truth.messages.iter().any(|m| m.relayed_by.is_empty()));
    let mut r = Replay::from_bytes(log, station_for(&sc)).expect("log");
    r.run_to_end();
    let w = &r.station().wearers[&1];
    let got: std::collections::BTreeSet<u32> = w.minutes.values().map(|m| m.device_index).collect();
    let sent: std::collections::BTreeSet<u32> =
        truth.minutes_sent.iter().map(|m| m.minute).collect();
    assert_eq!(got, sent);
    // Each device minute sits in its own wall-clock minute, late or not.
    assert_eq!(w.minutes.len(), sent.len());
    assert!(w.loss_pct() > 0.0);
}

/// The square walk's log again on each of `days` days, one day apart, in one log.
fn days_log(days: u32) -> (Vec<u8>, Scenario) {
    let sc = scenario("square-walk");
    let (one, _) = simulate_to_log(sc.clone());
    let (header, start) = pns_station::record::parse_header(&one).expect("header");
    let mut log = header.to_bytes();
    for d in 0..days {
        for r in pns_station::record::Records::new(&one, start) {
            pns_station::record::write_record(
                &mut log,
                r.t_us + u64::from(d) * 86_400_000_000,
                r.bytes,
            );
        }
    }
    (log, sc)
}

/// A log of several days is held a day at a time, as the live station holds it: each day
/// starts anew at local midnight, a day sought is the day played to, and a day deep in the
/// log is the same wherever the replay came from.
#[test]
fn a_log_of_days_is_held_a_day_at_a_time_and_a_day_sought_is_the_day_played() {
    let (log, sc) = days_log(3);
    let t0 = sc.start_unix_s as f64;
    let mut sought = Replay::from_bytes(log.clone(), station_for(&sc)).expect("log");
    let days = sought.days();
    assert_eq!(days.len(), 3, "{days:?}");
    for (k, d) in days.iter().enumerate() {
        assert!((d.0 - (t0 + k as f64 * 86_400.0)).abs() < 1.0, "{days:?}");
    }
    // Each day's own steps, not the log's.
    for k in [2, 0, 1] {
        sought.seek(days[k].1);
        assert_eq!(sought.station().wearers[&1].total_steps(), 112, "day {k}");
    }
    // Played from the start through both midnights, or sought: the same model.
    let mut played = Replay::from_bytes(log, station_for(&sc)).expect("log");
    for t in [
        days[0].1,
        days[1].0 - 1.0,
        days[1].1,
        days[2].0 + 30.0,
        days[2].1,
    ] {
        played.advance_to(t);
        sought.seek(t);
        assert_eq!(
            summary_json(played.station()),
            summary_json(sought.station()),
            "at {t}"
        );
    }
    assert!(played.at_end());
    // The third day starts where the second day's track ended, the second day modelled from
    // the site's configuration (as a log of that one day ends).
    let w = &played.station().wearers[&1];
    assert_eq!(w.total_steps(), 112);
    let mut second = Replay::from_bytes(days_log(1).0, station_for(&sc)).expect("log");
    second.run_to_end();
    let end = second.station().wearers[&1].position();
    assert!(
        end.east_m.hypot(end.north_m) > 0.5,
        "the walk ends away from its start"
    );
    assert!(
        (w.origin().east_m - end.east_m).abs() < 1e-9
            && (w.origin().north_m - end.north_m).abs() < 1e-9,
        "{:?} vs {end:?}",
        w.origin()
    );
}

/// A month of daily logs, given in any order, replays as the one log they make; so does a
/// gzip of it, read again for each day shown.
#[test]
fn daily_logs_given_in_any_order_and_gzip_replay_as_one_log() {
    let (log, sc) = days_log(3);
    let dir = std::env::temp_dir().join(format!("pns-replay-days-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let (header, start) = pns_station::record::parse_header(&log).expect("header");
    // One file a day, each with its own header starting at its day.
    let mut files: Vec<Vec<u8>> = Vec::new();
    for r in pns_station::record::Records::new(&log, start) {
        let day = (r.t_us / 86_400_000_000) as usize;
        if files.len() <= day {
            let mut h = header.clone();
            h.start_unix_us += day as i64 * 86_400_000_000;
            files.push(h.to_bytes());
        }
        pns_station::record::write_record(&mut files[day], r.t_us % 86_400_000_000, r.bytes);
    }
    assert_eq!(files.len(), 3);
    let mut paths = Vec::new();
    for (k, f) in files.iter().enumerate() {
        let p = dir.join(format!("day-{k}.pnslog"));
        std::fs::write(&p, f).expect("write");
        paths.push(p);
    }
    paths.reverse();
    let gz = dir.join("all.pnslog.gz");
    {
        use std::io::Write as _;
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        e.write_all(&log).expect("gzip");
        std::fs::write(&gz, e.finish().expect("gzip")).expect("write");
    }
    let mut one = Replay::from_bytes(log, station_for(&sc)).expect("log");
    let mut split = Replay::open_many(&paths, |_| station_for(&sc)).expect("daily logs");
    let mut zipped = Replay::open(&gz, station_for(&sc)).expect("gzip");
    assert_eq!(split.days(), one.days());
    assert_eq!(zipped.days(), one.days());
    for (k, d) in one.days().into_iter().enumerate().rev() {
        for t in [d.0 + 40.0, d.1] {
            one.seek(t);
            split.seek(t);
            zipped.seek(t);
            let want = summary_json(one.station());
            assert_eq!(summary_json(split.station()), want, "day {k} at {t}");
            assert_eq!(summary_json(zipped.station()), want, "day {k} at {t}");
        }
    }
    assert_eq!(split.problem(), None);
}

/// Local days across the changes of the clock: the replay's days and the live station's
/// new days begin at the same local midnights, a 23-hour day in spring and a 25-hour one in
/// autumn (Berlin), over months.
#[test]
fn days_begin_at_local_midnight_across_the_clock_changes() {
    let zone = pns_station::days::Zone::named("Europe/Berlin").expect("zone");
    let mut initial = pns_station::model::Station::unconfigured();
    initial.set_zone(zone.clone());
    let mode = pns_station::protocol::xbee::ApiMode::default();
    // A record every 30 minutes from 27 March to 27 October 2026 (UTC).
    let start = 1_774_569_600_i64; // 2026-03-27T00:00:00Z
    let end = 1_793_059_200_i64; // 2026-10-28T00:00:00Z
    let header = pns_station::record::LogHeader {
        version: pns_station::record::VERSION,
        mode,
        start_unix_us: start * 1_000_000,
        source: "clock changes".into(),
    };
    let mut log = header.to_bytes();
    let mut history = pns_station::app::History::new(mode, start as f64, "x", initial.clone());
    let mut live_days = vec![start as f64];
    let mut t = start;
    while t < end {
        pns_station::record::write_record(&mut log, ((t - start) * 1_000_000) as u64, b"~");
        if history.day_ends_before(t as f64) {
            history.new_day(t as f64, initial.clone());
            live_days.push(t as f64);
        }
        t += 1800;
    }
    let replay = Replay::from_bytes(log, initial).expect("log");
    let days: Vec<f64> = replay.days().iter().map(|d| d.0).collect();
    assert_eq!(days, live_days);
    // Every day but the first begins at a local midnight, each on a date of its own.
    for d in &days[1..] {
        assert_eq!(zone.hms(*d), "00:00:00", "{}", zone.iso(*d));
    }
    // Whole hours (the records are on the half hour, the days begin on the hour).
    let lengths: Vec<i64> = days
        .windows(2)
        .map(|w| ((w[1] - w[0]) / 3600.0).round() as i64)
        .collect();
    let date = |t: f64| zone.date(t);
    let len_of = |day: &str| {
        days.iter()
            .position(|d| date(*d) == day)
            .map_or_else(|| panic!("no day {day}"), |i| lengths[i])
    };
    assert_eq!(len_of("2026-03-29"), 23);
    assert_eq!(len_of("2026-03-30"), 24);
    assert_eq!(len_of("2026-10-25"), 25);
    assert_eq!(len_of("2026-07-01"), 24);
    let mut dates: Vec<String> = (0..(end - start) / 1800)
        .map(|k| date((start + k * 1800) as f64))
        .collect();
    dates.dedup();
    assert_eq!(days.len(), dates.len());
}

/// Played through midnight, the next day keeps the caregiver's settings (its model starts
/// from the site's configuration, and the settings go onto it again).
#[test]
fn the_caregivers_settings_hold_on_the_next_day_played_into() {
    let (log, _) = days_log(2);
    let dir = std::env::temp_dir().join(format!("pns-replay-settings-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("two-days.pnslog");
    std::fs::write(&path, log).expect("write");
    let l = pns_station::app::Log::open(&path).expect("log");
    let mut c = l.replay.station().wearers[&1].config.clone();
    c.stride_m = 0.8;
    let mut settings = pns_station::config::WearerSettings::load(dir.join("wearers.ron"));
    settings.set(c).expect("saved");
    let mut s = pns_station::app::Session::new(
        pns_station::app::Feed::Log(Box::new(l)),
        dir.join("wearers.ron"),
    );
    let stride = |s: &pns_station::app::Session| match &s.feed {
        pns_station::app::Feed::Log(l) => l.replay.station().wearers[&1].config.stride_m,
        _ => f64::NAN,
    };
    assert!((stride(&s) - 0.8).abs() < 1e-9);
    if let pns_station::app::Feed::Log(l) = &mut s.feed {
        l.playback.speed = 10_000.0;
        l.playback.playing = true;
    }
    let mut days_seen = std::collections::BTreeSet::new();
    for _ in 0..200 {
        s.tick(1.0);
        if let pns_station::app::Feed::Log(l) = &s.feed {
            days_seen.insert(l.replay.loads());
        }
        assert!(
            (stride(&s) - 0.8).abs() < 1e-9,
            "the stride went back to the site's"
        );
    }
    assert!(
        days_seen.len() >= 2,
        "played into the second day: {days_seen:?}"
    );
}

/// A log rewritten after it was opened: the day that cannot be read again says so, rather
/// than showing another day's records or half of one.
#[test]
fn a_log_changed_since_it_was_opened_is_said_not_shown() {
    let (log, sc) = days_log(3);
    let dir = std::env::temp_dir().join(format!("pns-replay-changed-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("days.pnslog");
    std::fs::write(&path, &log).expect("write");
    let mut r = Replay::open(&path, station_for(&sc)).expect("log");
    let days = r.days();
    assert_eq!(r.problem(), None);
    // Cut to its first day and a half.
    std::fs::write(&path, &log[..log.len() / 2]).expect("rewrite");
    r.seek(days[2].0 + 10.0);
    assert!(
        r.problem().is_some_and(|p| p.contains("changed")),
        "{:?}",
        r.problem()
    );
    // Another log of the same name: refused too.
    let (other, _) = days_log(1);
    std::fs::write(&path, other).expect("rewrite");
    r.seek(days[1].0 + 10.0);
    assert!(r.problem().is_some(), "another log read as this one");
}
