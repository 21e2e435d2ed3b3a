//! Falls: the detector on every real recording (none may be a fall), the `falls` command on
//! the waist-worn layout, and the FALL and `FALL_ACK` messages on the wire.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use pns_station::cli::falls::{FallsFormat, falls_json};
use pns_station::protocol::pns::{
    Body, Fall, FallAck, Header, Message, MessageError, Packet, msg_type,
};

/// Every accelerometer recording the project keeps.
fn recordings() -> Vec<PathBuf> {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let mut out = Vec::new();
    let mut walk = vec![data];
    while let Some(dir) = walk.pop() {
        for e in std::fs::read_dir(&dir).expect("data dir").flatten() {
            let p = e.path();
            let name = p
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or_default()
                .to_owned();
            if p.is_dir() {
                walk.push(p);
            } else if (dir.ends_with("validation") && name.ends_with(".csv.gz"))
                || name == "accelerometer.csv.gz"
                || name == "imu_sample.csv.gz"
                || name.ends_with("_raw_g.csv.gz")
                || (dir.ends_with("broad") && name.ends_with(".csv.gz"))
            {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

#[test]
fn no_real_walk_hand_wrist_foot_or_handled_imu_recording_is_a_fall() {
    let files = recordings();
    // 6 Oxford validation walks, 11 optimisation walks, the foot IMU, 2 ActiGraph wrists,
    // 4 BROAD trials.
    assert_eq!(files.len(), 24, "{files:?}");
    let mut found = Vec::new();
    for f in &files {
        let v = falls_json(f, FallsFormat::Auto).expect("reads");
        assert!(v["seconds"].as_f64().expect("seconds") > 30.0, "{f:?}: {v}");
        for fall in v["falls"].as_array().expect("falls") {
            found.push(format!("{}: {fall}", f.display()));
        }
    }
    assert!(found.is_empty(), "false alarms:\n{}", found.join("\n"));
}

/// A waist-worn recording at 200 Hz in ADXL345 counts (256 a g): standing, then `event`,
/// then lying or standing for `after_s`.
fn waist_file(name: &str, fall: bool) -> PathBuf {
    let mut s = String::new();
    let mut line = |g: [f64; 3]| {
        let c = g.map(|v| (v * 256.0).round() as i64);
        let _ = writeln!(s, "{},{},{},0,0,0,0,0,0;", c[0], c[1], c[2]);
    };
    // Upright: gravity on -y, as the unit sits on a belt.
    for i in 0..1000 {
        line([0.0, -1.0 + 0.02 * (f64::from(i) * 0.3).sin(), 0.01]);
    }
    if fall {
        // 0.5 s falling (weight drops to 0.3 g, turning), a 4 g impact, lying face up.
        for i in 0..100 {
            let f = f64::from(i) / 100.0;
            let (sn, cs) = (f * std::f64::consts::FRAC_PI_2).sin_cos();
            line([0.0, -0.3 * cs, 0.3 * sn]);
        }
        for _ in 0..8 {
            line([0.0, 0.0, 4.0]);
        }
        for i in 0..2000 {
            line([0.01, 0.01 * (f64::from(i) * 0.2).sin(), 1.0]);
        }
    } else {
        for i in 0..2000 {
            line([0.0, -1.0 + 0.3 * (f64::from(i) * 0.06).sin(), 0.02]);
        }
    }
    let dir = std::env::temp_dir().join(format!("pns-falls-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let p = dir.join(name);
    std::fs::write(&p, s).expect("write");
    p
}

#[test]
fn the_falls_command_reads_the_waist_worn_layout_and_reports_the_fall() {
    let _children = crate::util::children();
    let file = waist_file("fall.txt", true);
    let out = crate::util::station_command()
        .args(["falls", file.to_str().expect("path"), "--format", "sisfall"])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert!(
        (v["rate_hz"].as_f64().expect("rate") - 200.0).abs() < 0.01,
        "{v}"
    );
    assert!(
        (v["seconds"].as_f64().expect("s") - 15.535).abs() < 0.01,
        "{v}"
    );
    let falls = v["falls"].as_array().expect("falls");
    assert_eq!(falls.len(), 1, "{v}");
    let f = &falls[0];
    assert!((f["t_s"].as_f64().expect("t") - 5.5).abs() < 0.05, "{f}");
    assert!(
        (f["impact_g"].as_f64().expect("g") - 4.0).abs() < 0.01,
        "{f}"
    );
    assert!(
        (f["tilt_deg"].as_f64().expect("tilt") - 90.0).abs() < 5.0,
        "{f}"
    );
    assert!(f["still_s"].as_f64().expect("still") > 9.0, "{f}");
    // Auto finds the layout; standing on is no fall.
    let none = waist_file("standing.txt", false);
    let v = falls_json(&none, FallsFormat::Auto).expect("reads");
    assert_eq!(v["falls"].as_array().map(Vec::len), Some(0), "{v}");
    // A line cut short is named and skipped; the rest is kept.
    let mut text = std::fs::read_to_string(&file).expect("read");
    text.insert_str(0, "12,-250,\n");
    std::fs::write(&file, text).expect("write");
    let out = crate::util::station_command()
        .args(["falls", file.to_str().expect("path")])
        .output()
        .expect("runs");
    assert!(out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("fall.txt:1: not nine"), "{err}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["falls"].as_array().map(Vec::len), Some(1), "{v}");
    assert_eq!(v["skipped_lines"], 1, "{v}");
}

fn fall_bytes(tilt_ddeg: u16, flags: u8) -> Vec<u8> {
    Message {
        header: Header {
            node: 3,
            seq: 9,
            time_ms: 123_456,
        },
        body: Body::Fall(Fall {
            fall_id: 0x0102,
            impact_mg: 3456,
            tilt_ddeg,
            still_s: 17,
            flags,
        }),
    }
    .to_bytes()
}

#[test]
fn fall_and_fall_ack_are_the_bytes_of_the_contract_and_bad_ones_are_refused() {
    let b = fall_bytes(873, 1);
    assert_eq!(
        crate::util::hex(&b),
        "01050003000900 01E240 0102 0D80 0369 11 01".replace(' ', "")
    );
    let Ok(Packet::Message(m)) = Packet::decode(&b) else {
        panic!("decodes");
    };
    let Body::Fall(f) = m.body else {
        panic!("a fall")
    };
    assert!(f.moved_again());
    assert_eq!(
        (f.fall_id, f.impact_mg, f.tilt_ddeg, f.still_s),
        (258, 3456, 873, 17)
    );
    assert_eq!(Packet::decode(&fall_bytes(1800, 0)).map(|_| ()), Ok(()));
    assert_eq!(
        Packet::decode(&fall_bytes(1801, 0)),
        Err(MessageError::BadFall)
    );
    assert_eq!(
        Packet::decode(&fall_bytes(10, 2)),
        Err(MessageError::BadFall)
    );
    assert_eq!(
        Packet::decode(&fall_bytes(10, 0x80)),
        Err(MessageError::BadFall)
    );
    let mut short = fall_bytes(10, 0);
    short.pop();
    assert_eq!(Packet::decode(&short), Err(MessageError::BadLength));
    let ack = Message {
        header: Header {
            node: 3,
            seq: 1,
            time_ms: 0,
        },
        body: Body::FallAck(FallAck { fall_id: 0xBEEF }),
    };
    let b = ack.to_bytes();
    assert_eq!(b[1], msg_type::FALL_ACK);
    assert_eq!(&b[10..], &[0xBE, 0xEF]);
    assert_eq!(Packet::decode(&b), Ok(Packet::Message(ack)));
    // In a relay, a bad fall makes the relay's inner message invalid.
    let mut relay = vec![1, msg_type::RELAY, 0, 100, 0, 1, 0, 0, 0, 0, 0xC2];
    let inner = fall_bytes(1801, 0);
    relay.push(inner.len() as u8);
    relay.extend_from_slice(&inner);
    assert_eq!(Packet::decode(&relay), Err(MessageError::BadInner));
}

/// The simulator's body at the waist: `before` s upright, the movement, `after` s in the
/// state it ends in; the high-g accelerometer's samples at the unit's 50 Hz.
fn moved(
    m: pns_station::sim::moves::Move,
    seed: u64,
    before: f64,
    after: f64,
) -> Vec<pns_station::algo::Sample> {
    use pns_station::sim::body::{Body, Motion, Placement};
    let mut body = Body::new(Placement::Waist, seed);
    body.set_motion(Motion::Sitting);
    let mut out = Vec::new();
    let rate = 50.0;
    let mut t = 0.0;
    let mut push = |body: &mut Body, t: f64| {
        body.sample(t);
        out.push(pns_station::algo::Sample {
            t_s: t,
            a_g: body.high_g(),
        });
    };
    while t < before {
        push(&mut body, t);
        t += 1.0 / rate;
    }
    body.start_move(t, m);
    let end = t + m.duration_s() + after;
    while t < end {
        push(&mut body, t);
        t += 1.0 / rate;
    }
    out
}

#[test]
fn every_simulated_fall_is_found_and_no_near_miss_is() {
    use pns_station::algo::falls::{Params, detect};
    use pns_station::sim::moves::Move;
    let mut wrong = Vec::new();
    for m in Move::ALL {
        for seed in 1..=12 {
            let s = moved(m, seed, 6.0, 15.0);
            let found = detect(&s, Params::default());
            let want = usize::from(m.is_fall());
            if found.len() != want {
                wrong.push(format!("{m:?} seed {seed}: {found:?}"));
            }
            if let Some(f) = found.first() {
                // The impact is placed where the movement hit, and the lying is timed.
                let hit = 6.0 + m.duration_s() - 0.48;
                assert!((f.t_s - hit).abs() < 0.6, "{m:?} {seed}: {f:?} vs {hit}");
                assert!(f.still_s > 12.0, "{m:?} {seed}: {f:?}");
            }
        }
    }
    assert!(wrong.is_empty(), "{}", wrong.join("\n"));
}
