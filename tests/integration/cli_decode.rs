//! `pns-station decode`, run as a user runs it: JSON lines out, counts on standard error, one
//! clear line and exit code 2 for bad input.

use std::io::Write as _;
use std::process::{Command, Stdio};

use pns_station::protocol::pns::{
    Activity, Body, Header, Message, NO_HEADING, Packet, Raw, Relay, Step,
};
use pns_station::protocol::xbee::{ApiMode, Frame};
use serde_json::{Value, json};

fn bin() -> Command {
    crate::util::station_command()
}

fn run_stdin(args: &[&str], input: &[u8]) -> (i32, String, String) {
    let _children = crate::util::children();
    let mut child = bin()
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("binary starts");
    child
        .stdin
        .take()
        .expect("stdin")
        .write_all(input)
        .expect("write");
    let out = child.wait_with_output().expect("binary ends");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8(out.stdout).expect("utf-8"),
        String::from_utf8(out.stderr).expect("utf-8"),
    )
}

fn lines(stdout: &str) -> Vec<Value> {
    stdout
        .lines()
        .map(|l| serde_json::from_str(l).expect("each line is JSON"))
        .collect()
}

/// A capture written from the contract's own example values, and the §5 lines it must give,
/// written out by hand.
fn example_capture(mode: ApiMode) -> (Vec<u8>, Vec<Value>) {
    let step = Message {
        header: Header {
            node: 3,
            seq: 0xFFFF,
            time_ms: 52_000,
        },
        body: Body::Step(Step {
            step_total: 41,
            heading1: 1234,
            heading2: NO_HEADING,
            north_cm: -150,
            east_cm: 75,
        }),
    };
    let relay = Packet::Relay(Relay {
        header: Header {
            node: 101,
            seq: 9,
            time_ms: 4_000_000_000,
        },
        rssi_dbm: -62,
        inner: step,
    });
    let mut samples = [[0i16; 3]; 8];
    samples[0] = [12, -1000, 980];
    samples[1] = [13, -999, 981];
    let raw = Packet::Message(Message {
        header: Header {
            node: 4,
            seq: 0,
            time_ms: 0,
        },
        body: Body::Raw(Raw {
            rate_hz: 50,
            heading1: 0,
            heading2: 1800,
            n: 2,
            samples,
        }),
    });
    let activity = Packet::Message(Message {
        header: Header {
            node: 3,
            seq: 1,
            time_ms: 60_000,
        },
        body: Body::Activity(Activity {
            minute: 1,
            counts: 650,
            steps: 98,
        }),
    });
    let (r1, r2, r3) = (relay.to_bytes(), raw.to_bytes(), activity.to_bytes());
    let mut wire = Vec::new();
    // Noise first, then a modem status (prints nothing), then the three messages.
    wire.extend_from_slice(&[0x00, 0x7D, 0x13, 0xFF]);
    Frame::ModemStatus { status: 6 }.encode(mode, &mut wire);
    Frame::ZigbeeRx {
        src64: 0x0013_A200_41A7_B2C3,
        src16: 0x7D33,
        options: 1,
        data: &r1,
    }
    .encode(mode, &mut wire);
    Frame::Rx64 {
        src64: 0x0013_A200_4000_0004,
        rssi_dbm: -48,
        options: 0,
        data: &r2,
    }
    .encode(mode, &mut wire);
    Frame::Rx16 {
        src16: 0x0003,
        rssi_dbm: -71,
        options: 0,
        data: &r3,
    }
    .encode(mode, &mut wire);
    let want = vec![
        json!({"frame":"zigbee_rx","src64":"0013A20041A7B2C3","src16":"7D33","rssi":null,
               "msg":{"type":"relay","node":101,"seq":9,"time_ms":4_000_000_000u32,"rssi":-62,
                      "inner":{"type":"step","node":3,"seq":65535,"time_ms":52000,"step_total":41,
                               "heading1":1234,"heading2":null,"north_cm":-150,"east_cm":75}}}),
        json!({"frame":"rx64","src64":"0013A20040000004","src16":null,"rssi":-48,
               "msg":{"type":"raw","node":4,"seq":0,"time_ms":0,"rate_hz":50,"heading1":0,
                      "heading2":1800,"n":2,"samples":[[12,-1000,980],[13,-999,981]]}}),
        json!({"frame":"rx16","src64":null,"src16":"0003","rssi":-71,
               "msg":{"type":"activity","node":3,"seq":1,"time_ms":60000,"minute":1,"counts":650,"steps":98}}),
    ];
    (wire, want)
}

/// `got` has every key of `want` with the same value (extra keys are allowed by §5).
fn assert_contains(got: &Value, want: &Value, path: &str) {
    match (got, want) {
        (Value::Object(g), Value::Object(w)) => {
            for (k, wv) in w {
                let gv = g
                    .get(k)
                    .unwrap_or_else(|| panic!("{path}.{k} missing in {got}"));
                assert_contains(gv, wv, &format!("{path}.{k}"));
            }
        }
        _ => assert_eq!(got, want, "at {path}"),
    }
}

#[test]
fn decodes_standard_input_in_both_modes() {
    for (mode, args) in [
        (ApiMode::Escaped, vec!["decode"]),
        (ApiMode::Escaped, vec!["decode", "--api-mode", "2", "-"]),
        (ApiMode::Unescaped, vec!["decode", "--api-mode", "1"]),
    ] {
        let (wire, want) = example_capture(mode);
        let (code, stdout, stderr) = run_stdin(&args, &wire);
        assert_eq!(code, 0, "{stderr}");
        let got = lines(&stdout);
        assert_eq!(got.len(), want.len(), "{stdout}");
        for (g, w) in got.iter().zip(&want) {
            assert_contains(g, w, "line");
        }
        let counts: Value =
            serde_json::from_str(stderr.trim()).expect("counts are one JSON object");
        assert_eq!(counts["frames_accepted"]["modem_status"], 1);
        assert_eq!(counts["frames_accepted"]["zigbee_rx"], 1);
        assert_eq!(counts["messages_accepted"]["relay"], 1);
        assert_eq!(counts["messages_accepted"]["raw"], 1);
        assert_eq!(counts["bytes"], wire.len());
    }
}

#[test]
fn wrong_mode_decodes_nothing_but_still_counts() {
    // An escaped capture read as mode 1: frames whose data held escapes fail their checksum.
    let (wire, _) = example_capture(ApiMode::Escaped);
    let (code, _, stderr) = run_stdin(&["decode", "--api-mode", "1"], &wire);
    assert_eq!(code, 0);
    let counts: Value = serde_json::from_str(stderr.trim()).expect("JSON");
    let rejected: u64 = counts["frames_rejected"]
        .as_object()
        .expect("object")
        .values()
        .filter_map(Value::as_u64)
        .sum();
    assert!(rejected > 0, "{counts}");
}

#[test]
fn decodes_a_file_and_counts_rejections() {
    let dir = std::env::temp_dir().join(format!("pns-decode-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("capture.bin");
    let (mut wire, packets) = pns_station::sample::stream(5, 20_000, ApiMode::Escaped);
    // A frame with a bad checksum and a message with a bad version, at the end.
    wire.extend_from_slice(&[0x7E, 0x00, 0x02, 0x8A, 0x00, 0x00]);
    let bad = [2u8, 1, 0, 0, 0, 0, 0, 0, 0, 0];
    Frame::ZigbeeRx {
        src64: 1,
        src16: 1,
        options: 0,
        data: &bad,
    }
    .encode(ApiMode::Escaped, &mut wire);
    std::fs::write(&path, &wire).expect("write capture");
    let _children = crate::util::children();
    let out = bin()
        .args(["decode", path.to_str().expect("utf-8 path")])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(0));
    let got = lines(std::str::from_utf8(&out.stdout).expect("utf-8"));
    assert_eq!(got.len(), packets.len());
    let counts: Value = serde_json::from_slice(&out.stderr).expect("JSON");
    assert_eq!(counts["frames_rejected"]["bad_checksum"], 1);
    assert_eq!(counts["messages_rejected"]["bad_version"], 1);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn unreadable_file_is_one_line_and_exit_2() {
    let _children = crate::util::children();
    let out = bin()
        .args(["decode", "/nonexistent/capture.bin"])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8(out.stderr).expect("utf-8");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("/nonexistent/capture.bin"), "{err}");
    assert!(out.stdout.is_empty());
}

#[test]
fn bad_arguments_are_one_line_and_exit_2() {
    for args in [
        &["decode", "--api-mode", "3"][..],
        &["decode", "--api-mode", "x"],
        &["decode", "--bogus"],
        &["frobnicate"],
        &["decode", "a", "b"],
    ] {
        let _children = crate::util::children();
        let out = bin().args(args).output().expect("runs");
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let err = String::from_utf8(out.stderr).expect("utf-8");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: {err}");
    }
}
