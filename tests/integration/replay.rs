//! Replay: the model a log ends in equals the one reached live; seeking gives the same model
//! as playing; a log cut anywhere replays up to the cut; `replay --summary` as a user runs it.

use std::path::PathBuf;
use std::process::Command;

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
    let out = Command::new(env!("CARGO_BIN_EXE_pns-station"))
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
    let bad = Command::new(env!("CARGO_BIN_EXE_pns-station"))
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
