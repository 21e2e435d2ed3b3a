//! `steps`, `counts`, `compass-fit` and `track` run as a user runs them.

use std::fmt::Write as _;

use serde_json::Value;

fn run(args: &[&str]) -> (i32, Value, String) {
    let _children = crate::util::children();
    let out = crate::util::station_command()
        .args(args)
        .output()
        .expect("runs");
    let stdout = String::from_utf8(out.stdout).expect("utf-8");
    let v = serde_json::from_str(stdout.trim()).unwrap_or(Value::Null);
    (
        out.status.code().unwrap_or(-1),
        v,
        String::from_utf8(out.stderr).expect("utf-8"),
    )
}

fn temp(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("pns-measure-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let p = dir.join(name);
    std::fs::write(&p, text).expect("write");
    p
}

/// 60 steps at 2 steps/s walking east (heading 90° read as 90° + 10.2·sin 90°), in m/s².
fn walk_csv() -> String {
    let mut s = String::from("t_s,ax,ay,az,heading1_deg\n");
    for i in 0..(50 * 32) {
        let t = f64::from(i) / 50.0;
        let z = if (1.0..31.0).contains(&t) {
            1.0 + 0.4 * (std::f64::consts::TAU * 2.0 * t).sin()
        } else {
            1.0
        };
        let _ = writeln!(s, "{t:.3},0.01,0.02,{:.4},{:.1}", z * 9.80665, 90.0 + 10.2);
    }
    s
}

#[test]
fn steps_and_track_on_a_walk() {
    let p = temp("walk.csv", &walk_csv());
    let path = p.to_str().expect("utf-8");
    let (code, v, err) = run(&["steps", path]);
    assert_eq!(code, 0, "{err}");
    let n = v["steps"].as_u64().expect("steps");
    assert!((59..=61).contains(&n), "{v}");
    assert_eq!(v["method"], "default");
    assert_eq!(v["step_times_s"].as_array().expect("times").len() as u64, n);
    let (code, v, _) = run(&["steps", "--method", "paper", "--rate", "50", path]);
    assert_eq!(code, 0);
    assert_eq!(v["method"], "paper");
    let (code, v, err) = run(&["track", path, "--stride", "0.7"]);
    assert_eq!(code, 0, "{err}");
    let track = v["track"].as_array().expect("track");
    let last = track.last().expect("points");
    // Compensated heading is 90° - 10.2·sin(100.2°) ≈ 90°: the walk goes east.
    assert!(last[1].as_f64().expect("east") > 35.0, "{last}");
    assert!(last[2].as_f64().expect("north").abs() < 2.0, "{last}");
    assert!((v["distance_m"].as_f64().expect("d") - 0.7 * n as f64).abs() < 0.01);
}

#[test]
fn counts_per_minute_with_levels() {
    let p = temp("walk2.csv", &walk_csv());
    let (code, v, err) = run(&["counts", p.to_str().expect("utf-8")]);
    assert_eq!(code, 0, "{err}");
    let m = v["minutes"].as_array().expect("minutes");
    assert_eq!(m.len(), 1);
    assert_eq!(m[0]["level"], "walking", "{v}");
}

#[test]
fn compass_fit_from_a_swing() {
    let mut csv = String::from("measured_deg,true_deg\n");
    for k in 0..36 {
        let t = f64::from(k) * 10.0;
        let _ = writeln!(
            csv,
            "{:.2},{t}",
            (t + 12.5 * t.to_radians().sin()).rem_euclid(360.0)
        );
    }
    let p = temp("swing.csv", &csv);
    let (code, v, err) = run(&["compass-fit", p.to_str().expect("utf-8")]);
    assert_eq!(code, 0, "{err}");
    assert!(v["residual_max_deg"].as_f64().expect("res") < 1.0, "{v}");
    assert!(v["raw_max_deg"].as_f64().expect("raw") > 12.0, "{v}");
    assert!(
        (v["coefficients"]["b"].as_f64().expect("b") - 12.5).abs() < 1.5,
        "{v}"
    );
}

#[test]
fn bad_files_say_where_and_exit_2() {
    let cases = [
        ("steps", "t_s,ax,ay,az\n0,0,0,1\n0.02,0,x,1\n", ":3:"),
        ("steps", "t_s,ax,ay\n0,0,0\n", ":1:"),
        ("counts", "t_s,ax,ay,az\n0,0,0,1\n0.02,0,0\n", ":3:"),
        ("compass-fit", "measured_deg,true_deg\n1,2\n", "at least 5"),
        ("compass-fit", "a,b\n1,2\n", ":1:"),
        ("track", "t_s,ax,ay,az\n0,0,0,1\n1,0,0,1\n", "heading1_deg"),
    ];
    for (i, (cmd, text, want)) in cases.iter().enumerate() {
        let p = temp(&format!("bad{i}.csv"), text);
        let (code, _, err) = run(&[cmd, p.to_str().expect("utf-8")]);
        assert_eq!(code, 2, "{cmd} {text:?}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(err.contains(want), "{cmd}: {err}");
    }
    let (code, _, err) = run(&["steps", "/nonexistent.csv"]);
    assert_eq!(code, 2);
    assert!(err.contains("/nonexistent.csv"));
}

/// ActiGraph-compatible counts against the vendor's own counts (its software's) of the same raw
/// recordings, every epoch of both files at 5 s and the 60 s file: within 1 % of the vendor's
/// value or 5 counts, whichever is larger, on each axis; each epoch starts where the vendor's
/// does, in the recording's own time.
#[test]
fn actigraph_counts_match_the_vendors_per_epoch() {
    let data =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/actigraph_counts_bhelsel");
    for (raw, epoch) in [
        ("wrist100hz_3min", 5),
        ("wrist90hz_5min", 5),
        ("wrist90hz_5min", 60),
    ] {
        let file = data.join(format!("{raw}_raw_g.csv.gz"));
        let (code, v, err) = run(&[
            "counts",
            file.to_str().expect("utf-8"),
            "--method",
            "actigraph",
            "--epoch",
            &epoch.to_string(),
        ]);
        assert_eq!(code, 0, "{err}");
        let vendor = std::fs::read_to_string(data.join(format!("{raw}_counts_{epoch}s.csv")))
            .expect("vendor counts");
        let rows: Vec<Vec<f64>> = vendor
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|f| f.parse().expect("number")).collect())
            .collect();
        let epochs = v["epochs"].as_array().expect("epochs");
        assert_eq!(epochs.len(), rows.len(), "{raw} {epoch} s");
        for (e, r) in epochs.iter().zip(&rows) {
            assert!(
                (e["start_s"].as_f64().expect("start") - r[0]).abs() < 0.01,
                "{e} {r:?}"
            );
            for (k, axis) in ["axis1", "axis2", "axis3"].iter().enumerate() {
                let (got, want) = (e[axis].as_f64().expect("count"), r[k + 1]);
                assert!(
                    (got - want).abs() <= (0.01 * want).max(5.0),
                    "{raw} {epoch} s at {}: {axis} {got}, the vendor's {want}",
                    r[0]
                );
            }
            let vm = (r[1] * r[1] + r[2] * r[2] + r[3] * r[3]).sqrt();
            assert!((e["vm"].as_f64().expect("vm") - vm).abs() <= (0.01 * vm).max(5.0));
        }
    }
}
