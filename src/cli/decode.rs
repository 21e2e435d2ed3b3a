//! `pns-station decode`: a raw serial capture (or a pns-station log) in, the JSON lines of
//! protocol.md §5 out.

use std::io::{self, BufWriter, Read, Write};
use std::path::Path;

use anyhow::Context as _;

use crate::protocol::xbee::ApiMode;
use crate::protocol::{Decoder, Event, json};

/// Decodes `file` (standard input for `None` or `-`) read in API mode `ap`.
pub fn run(ap: u8, file: Option<&Path>) -> anyhow::Result<()> {
    let mode = ApiMode::from_ap(ap).context("API mode must be 1 or 2")?;
    let mut input: Box<dyn Read> = match file {
        None => Box::new(io::stdin().lock()),
        Some(p) if p.as_os_str() == "-" => Box::new(io::stdin().lock()),
        Some(p) => Box::new(
            std::fs::File::open(p).with_context(|| format!("cannot open {}", p.display()))?,
        ),
    };
    let name = file.map_or_else(|| "standard input".to_owned(), |p| p.display().to_string());
    let mut out = BufWriter::with_capacity(1 << 16, io::stdout().lock());
    let mut line = Vec::with_capacity(512);
    // A pns-station log: decode the bytes of its records, in the mode it was recorded in.
    let mut head = [0u8; 8];
    let mut got =
        read_head(&mut input, &mut head).with_context(|| format!("cannot read {name}"))?;
    if crate::files::is_gzip(&head[..got]) {
        // Gzip: a compressed log or capture, decompressed as it is read.
        let read = io::Cursor::new(head[..got].to_vec()).chain(input);
        input = Box::new(flate2::read::MultiGzDecoder::new(read));
        got = read_head(&mut input, &mut head)
            .with_context(|| format!("{name}: damaged gzip data"))?;
    }
    if &head[..got] == crate::record::MAGIC {
        let mut log = head.to_vec();
        let cap = crate::files::max_input();
        if let Err(e) = input.by_ref().take(cap).read_to_end(&mut log) {
            // A gzip cut short: the records before the cut, as from a torn plain log.
            anyhow::ensure!(log.len() > head.len(), "cannot read {name}: {e}");
        }
        anyhow::ensure!(
            (log.len() as u64) < cap,
            "{name}: more than {} MB (the cap on any input; PNS_STATION_MAX_INPUT_MB sets \
             another)",
            cap >> 20
        );
        let (header, start) = crate::record::parse_header(&log).with_context(|| name.clone())?;
        let mut dec = Decoder::new(header.mode);
        for rec in crate::record::Records::new(&log, start) {
            dec.push(rec.bytes);
            if !drain(&mut dec, &mut out, &mut line)? {
                return Ok(());
            }
        }
        dec.finish();
        if !drain(&mut dec, &mut out, &mut line)? || !flush(&mut out)? {
            return Ok(());
        }
        print_counts(&dec);
        return Ok(());
    }
    let mut dec = Decoder::new(mode);
    dec.push(&head[..got]);
    let mut buf = vec![0u8; 1 << 16];
    let mut at_end = false;
    while !at_end {
        let n = match input.read(&mut buf) {
            Ok(n) => n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(e).with_context(|| format!("cannot read {name}")),
        };
        if n == 0 {
            dec.finish();
            at_end = true;
        } else {
            dec.push(&buf[..n]);
        }
        if !drain(&mut dec, &mut out, &mut line)? {
            // The reader went away (`| head`): stop quietly, as Unix tools do.
            return Ok(());
        }
    }
    if !flush(&mut out)? {
        return Ok(());
    }
    print_counts(&dec);
    Ok(())
}

/// Prints every message the decoder has ready; `Ok(false)` when standard output was closed.
/// `line` is the buffer each line is written in, kept from one call to the next.
fn drain(dec: &mut Decoder, out: &mut impl Write, line: &mut Vec<u8>) -> anyhow::Result<bool> {
    while let Some(ev) = dec.next_event() {
        if let Event::Received(r) = ev {
            line.clear();
            json::write_received(line, &r);
            line.push(b'\n');
            if !write_line(out, line)? {
                return Ok(false);
            }
        }
    }
    Ok(true)
}

/// Writes one line; `Ok(false)` when standard output was closed.
fn write_line(out: &mut impl Write, line: &[u8]) -> anyhow::Result<bool> {
    match out.write_all(line) {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(false),
        Err(e) => Err(e).context("cannot write standard output"),
    }
}

/// The counts object, on standard error.
fn print_counts(dec: &Decoder) {
    let mut line = Vec::new();
    json::write_counts(&mut line, dec.frame_stats(), dec.message_stats());
    eprintln!("{}", String::from_utf8_lossy(&line));
}

fn flush(out: &mut impl Write) -> anyhow::Result<bool> {
    match out.flush() {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(false),
        Err(e) => Err(e).context("cannot write standard output"),
    }
}

/// Reads up to `head.len()` bytes (fewer only at the end of the input); how many.
fn read_head(input: &mut dyn Read, head: &mut [u8]) -> io::Result<usize> {
    let mut got = 0;
    while got < head.len() {
        match input.read(&mut head[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}
