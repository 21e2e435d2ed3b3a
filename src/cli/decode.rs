//! `pns-station decode`: a raw serial capture in, the JSON lines of protocol.md §5 out.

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
    let mut dec = Decoder::new(mode);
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
        while let Some(ev) = dec.next_event() {
            if let Event::Received(r) = ev
                && !write_line(&mut out, &json::received(&r))?
            {
                // The reader went away (`| head`): stop quietly, as Unix tools do.
                return Ok(());
            }
        }
    }
    if !flush(&mut out)? {
        return Ok(());
    }
    eprintln!("{}", json::counts(dec.frame_stats(), dec.message_stats()));
    Ok(())
}

/// Writes one line; `Ok(false)` when standard output was closed.
fn write_line(out: &mut impl Write, v: &serde_json::Value) -> anyhow::Result<bool> {
    match writeln!(out, "{v}") {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(false),
        Err(e) => Err(e).context("cannot write standard output"),
    }
}

fn flush(out: &mut impl Write) -> anyhow::Result<bool> {
    match out.flush() {
        Ok(()) => Ok(true),
        Err(e) if e.kind() == io::ErrorKind::BrokenPipe => Ok(false),
        Err(e) => Err(e).context("cannot write standard output"),
    }
}
