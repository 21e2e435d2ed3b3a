//! Decoder throughput: serial bytes → frames → validated PNS messages, on a realistic stream
//! (20 wearers' STEP/ACTIVITY/STATUS relayed by 5 beacons, about 8 MB), in both API modes.
//!
//! `json_lines` is the whole `decode` command after the file is read: the same stream to the JSON
//! lines of protocol.md §5, written through a 64 KiB buffer to a sink.
//!
//! `cargo bench --bench decode`. divan prints MB/s (bytes of wire input, escapes included)
//! and messages/s. Digi's Python reader on the same bytes: see README ("Speed").

use std::io::{BufWriter, Write as _};

use divan::counter::{BytesCount, ItemsCount};
use pns_station::protocol::xbee::{ApiMode, FrameDecoder};
use pns_station::protocol::{Decoder, Event, json};

const STREAM_BYTES: usize = 8 << 20;
/// Serial reads come in pieces; 4 KiB is a generous read of a USB serial adapter.
const READ: usize = 4096;

fn main() {
    // Also write the stream, so the peer script can read the same bytes.
    if let Ok(dir) = std::env::var("PNS_BENCH_STREAM_DIR") {
        for mode in [ApiMode::Unescaped, ApiMode::Escaped] {
            let (wire, _) = pns_station::sample::stream(1, STREAM_BYTES, mode);
            let path = std::path::Path::new(&dir).join(format!("bench_api{}.bin", mode.ap()));
            if let Err(e) = std::fs::write(&path, wire) {
                eprintln!("cannot write {}: {e}", path.display());
            }
        }
    }
    divan::main();
}

fn decode_messages(mode: ApiMode, wire: &[u8]) -> usize {
    let mut dec = Decoder::new(mode);
    let mut n = 0;
    for chunk in wire.chunks(READ) {
        dec.push(chunk);
        while let Some(ev) = dec.next_event() {
            if let Event::Received(r) = ev {
                n += usize::from(r.packet.header().seq != u16::MAX) | 1;
            }
        }
    }
    n
}

/// As `decode` does it: reads of 64 KiB, each line written whole into a buffered output.
fn json_lines_out(mode: ApiMode, wire: &[u8]) -> usize {
    let mut dec = Decoder::new(mode);
    let mut out = BufWriter::with_capacity(1 << 16, std::io::sink());
    let mut line = Vec::with_capacity(512);
    let mut n = 0;
    let mut drain = |dec: &mut Decoder| {
        while let Some(ev) = dec.next_event() {
            if let Event::Received(r) = ev {
                line.clear();
                json::write_received(&mut line, &r);
                line.push(b'\n');
                n += line.len();
                out.write_all(divan::black_box(&line)).ok();
            }
        }
    };
    for chunk in wire.chunks(1 << 16) {
        dec.push(chunk);
        drain(&mut dec);
    }
    dec.finish();
    drain(&mut dec);
    n
}

fn frames_only(mode: ApiMode, wire: &[u8]) -> usize {
    let mut dec = FrameDecoder::new(mode);
    let mut n = 0;
    for chunk in wire.chunks(READ) {
        dec.push(chunk);
        while let Some(f) = dec.next_frame() {
            n += usize::from(f.is_ok());
        }
    }
    n
}

#[divan::bench(args = [1, 2], sample_count = 20)]
fn messages(bencher: divan::Bencher, ap: u8) {
    let mode = ApiMode::from_ap(ap).unwrap_or_default();
    let (wire, packets) = pns_station::sample::stream(1, STREAM_BYTES, mode);
    bencher
        .counter(BytesCount::new(wire.len()))
        .counter(ItemsCount::new(packets.len()))
        .bench(|| {
            let n = decode_messages(mode, divan::black_box(&wire));
            assert_eq!(n, packets.len());
            n
        });
}

#[divan::bench(args = [1, 2], sample_count = 20)]
fn frames(bencher: divan::Bencher, ap: u8) {
    let mode = ApiMode::from_ap(ap).unwrap_or_default();
    let (wire, packets) = pns_station::sample::stream(1, STREAM_BYTES, mode);
    bencher
        .counter(BytesCount::new(wire.len()))
        .counter(ItemsCount::new(packets.len()))
        .bench(|| frames_only(mode, divan::black_box(&wire)));
}

#[divan::bench(args = [1, 2], sample_count = 20)]
fn json_lines(bencher: divan::Bencher, ap: u8) {
    let mode = ApiMode::from_ap(ap).unwrap_or_default();
    let (wire, packets) = pns_station::sample::stream(1, STREAM_BYTES, mode);
    bencher
        .counter(BytesCount::new(wire.len()))
        .counter(ItemsCount::new(packets.len()))
        .bench(|| json_lines_out(mode, divan::black_box(&wire)));
}
