//! Small helpers shared by the tests.

use pns_station::protocol::xbee::{ApiMode, Frame, FrameDecoder, Reject};

/// What a frame decoder made of a stream: every frame's data (type byte first) or rejection,
/// in order.
#[derive(Debug, PartialEq, Eq)]
pub enum Item {
    Frame(Vec<u8>),
    Rejected(Reject),
}

/// Decodes `wire` pushed in chunks of `chunk` bytes, then finishes the stream.
pub fn frame_items(mode: ApiMode, wire: &[u8], chunk: usize) -> Vec<Item> {
    let mut dec = FrameDecoder::new(mode);
    let mut items = Vec::new();
    let drain = |dec: &mut FrameDecoder, items: &mut Vec<Item>| {
        while let Some(r) = dec.next_frame() {
            items.push(match r {
                Ok(f) => Item::Frame(frame_data(&f)),
                Err(e) => Item::Rejected(e),
            });
        }
    };
    for c in wire.chunks(chunk.max(1)) {
        dec.push(c);
        drain(&mut dec, &mut items);
        assert!(
            dec.buffered() <= pns_station::protocol::xbee::MAX_CANDIDATE_WIRE_BYTES,
            "decoder holds {} bytes after draining",
            dec.buffered()
        );
    }
    dec.finish();
    drain(&mut dec, &mut items);
    items
}

/// A frame's data, type byte first.
pub fn frame_data(f: &Frame<'_>) -> Vec<u8> {
    let mut d = Vec::new();
    f.write_frame_data(&mut d);
    d
}

/// Upper-case hex.
pub fn hex(b: &[u8]) -> String {
    use std::fmt::Write as _;
    b.iter().fold(String::new(), |mut s, x| {
        let _ = write!(s, "{x:02X}");
        s
    })
}

/// Bytes from hex.
pub fn unhex(s: &str) -> Vec<u8> {
    (0..s.len() / 2)
        .map(|i| u8::from_str_radix(&s[2 * i..2 * i + 2], 16).expect("hex"))
        .collect()
}

/// The framing corpus folder in this repository.
pub fn corpus_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/xbee")
}

/// Child processes inherit every file descriptor not marked close-on-exec, and serialport
/// opens its pseudo-terminals without that flag: a child started while a test holds a PTY
/// master keeps that "device" alive after the test drops it, so an unplugged port is not
/// unplugged. Tests that start the program hold this for reading while their child runs; a
/// test that unplugs a PTY holds it for writing.
pub static CHILDREN: std::sync::RwLock<()> = std::sync::RwLock::new(());

/// Held while a child process runs.
pub fn children() -> std::sync::RwLockReadGuard<'static, ()> {
    CHILDREN
        .read()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// A shipped scenario, by name (`assets/scenarios/NAME.ron`).
pub fn scenario(name: &str) -> pns_station::sim::scenario::Scenario {
    pns_station::sim::scenario::Scenario::load(
        &std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join(format!("assets/scenarios/{name}.ron")),
    )
    .expect("scenario")
}

/// Runs the station's command line with `args`, asserts it succeeded (saying its stderr),
/// and reads the JSON it printed.
pub fn station_json<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> serde_json::Value {
    let out = station_command().args(args).output().expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON")
}

/// The program, with a config folder of its own (empty): no settings, site or review
/// journals of this machine's user reach a test. A test that wants one sets
/// `XDG_CONFIG_HOME` again.
pub fn station_command() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_pns-station"));
    c.env(
        "XDG_CONFIG_HOME",
        std::env::temp_dir().join(format!("pns-no-config-{}", std::process::id())),
    );
    c
}
