//! Reading the station's files: plain or gzip, found by the gzip magic rather than the name.

use std::io::Read as _;
use std::path::Path;

/// The first two bytes of every gzip member.
pub const GZIP_MAGIC: [u8; 2] = [0x1F, 0x8B];

/// Whether `bytes` begin a gzip stream.
#[must_use]
pub fn is_gzip(bytes: &[u8]) -> bool {
    bytes.starts_with(&GZIP_MAGIC)
}

/// The most a file may hold once decompressed, by default: 256 MiB (the recorder starts a
/// new log each day and at 256 MB; a busy site's day is about 25 MB). More is refused, so a
/// gzip bomb or an endless input (`/dev/zero`) costs at most about twice that in memory;
/// `PNS_STATION_MAX_INPUT_MB` sets another cap.
pub const DEFAULT_MAX_INPUT: u64 = 256 << 20;

/// The cap in force: [`DEFAULT_MAX_INPUT`], or `PNS_STATION_MAX_INPUT_MB` when set.
#[must_use]
pub fn max_input() -> u64 {
    std::env::var("PNS_STATION_MAX_INPUT_MB")
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
        .map_or(DEFAULT_MAX_INPUT, |mb| mb.saturating_mul(1 << 20))
}

/// Reads a file whole, gunzipping it as it reads if it is gzip (every member of a
/// multi-member file), refusing more than [`max_input`] bytes of content. A gzip cut short
/// yields what came before the cut (as a torn plain log does).
pub fn read_maybe_gz(path: &Path) -> std::io::Result<Vec<u8>> {
    read_maybe_gz_within(path, max_input(), None)
}

/// [`read_maybe_gz`] with a cap of `cap` bytes, and, with `magic`, the content's first bytes
/// checked before reading on (an input that is not what is asked for is refused at once).
pub fn read_maybe_gz_within(
    path: &Path,
    cap: u64,
    magic: Option<(&[u8], &str)>,
) -> std::io::Result<Vec<u8>> {
    let mut file = std::fs::File::open(path)?;
    let mut head = [0u8; 2];
    let got = read_full(&mut file, &mut head)?;
    let prefix = std::io::Cursor::new(head[..got].to_vec());
    let gzip = is_gzip(&head[..got]);
    let mut input: Box<dyn std::io::Read> = if gzip {
        Box::new(flate2::read::MultiGzDecoder::new(prefix.chain(file)))
    } else {
        Box::new(prefix.chain(file))
    };
    let mut out = Vec::new();
    if let Some((magic, what)) = magic {
        let mut first = vec![0u8; magic.len()];
        let n = read_full(&mut *input, &mut first)?;
        if first[..n] != *magic {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                format!("not {what}"),
            ));
        }
        out.extend_from_slice(&first[..n]);
    }
    let mut limited = input.take(cap.saturating_add(1).saturating_sub(out.len() as u64));
    match limited.read_to_end(&mut out) {
        Ok(_) => {}
        // A gzip cut short, or damaged past some point: what came before.
        Err(_) if gzip && !out.is_empty() => {}
        Err(e) => return Err(e),
    }
    if out.len() as u64 > cap {
        return Err(std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            format!(
                "more than {} MB{} (the cap on any input; PNS_STATION_MAX_INPUT_MB sets another)",
                cap >> 20,
                if gzip { " once decompressed" } else { "" }
            ),
        ));
    }
    Ok(out)
}

/// Reads until `buf` is full or the input ends; how many bytes.
fn read_full(input: &mut dyn std::io::Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut got = 0;
    while got < buf.len() {
        match input.read(&mut buf[got..]) {
            Ok(0) => break,
            Ok(n) => got += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(got)
}

/// Creates `dir` and its missing parents, readable by their owner only (0700 on Unix): the
/// station's files are health data, and a care-station PC is often shared.
pub fn private_dir_all(dir: &Path) -> std::io::Result<()> {
    let mut b = std::fs::DirBuilder::new();
    b.recursive(true);
    #[cfg(unix)]
    std::os::unix::fs::DirBuilderExt::mode(&mut b, 0o700);
    b.create(dir)
}

/// Options that create a file readable and writable by its owner only (0600 on Unix).
#[must_use]
pub fn private_file() -> std::fs::OpenOptions {
    let mut o = std::fs::OpenOptions::new();
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::mode(&mut o, 0o600);
    o
}

/// Reads a text file of at most `cap` bytes: a larger one is refused before it is read
/// (the error says the cap and what it is for), so a stray gigabyte freezes nothing.
pub fn read_text_capped(path: &Path, cap: u64, what: &str) -> std::io::Result<String> {
    use std::io::Read as _;
    let file = std::fs::File::open(path)?;
    let too_big = || {
        std::io::Error::new(
            std::io::ErrorKind::FileTooLarge,
            format!("more than {} MB (the cap on {what})", cap >> 20),
        )
    };
    if file.metadata().is_ok_and(|m| m.len() > cap) {
        return Err(too_big());
    }
    let mut text = String::new();
    file.take(cap.saturating_add(1)).read_to_string(&mut text)?;
    if text.len() as u64 > cap {
        return Err(too_big());
    }
    Ok(text)
}

/// Writes a set of files into `dir` whole or not at all: every file first to a temporary name
/// beside its place (written by `write`, which syncs it), and only when all are written are
/// they renamed into place, then the folder synced. A failure while writing (a disk that
/// fills) removes the temporary files and leaves what was there before whole; a rename does
/// not take space, so the set is replaced as one. Returns the files' paths.
pub fn write_set(
    dir: &Path,
    files: &[(String, Vec<u8>)],
    mut write: impl FnMut(&Path, &[u8]) -> std::io::Result<()>,
) -> std::io::Result<Vec<std::path::PathBuf>> {
    // Unique to the call: two threads of one process writing the same files (a day built
    // by the window and by the live station) never share a temporary file.
    static CALLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let stamp = format!("{}-{call}.tmp", std::process::id());
    let temps: Vec<std::path::PathBuf> = files
        .iter()
        .map(|(name, _)| dir.join(format!(".{name}.{stamp}")))
        .collect();
    let cleanup = |upto: usize| {
        for t in &temps[..upto] {
            let _ = std::fs::remove_file(t);
        }
    };
    for (k, ((_, bytes), tmp)) in files.iter().zip(&temps).enumerate() {
        if let Err(e) = write(tmp, bytes) {
            cleanup(k + 1);
            return Err(e);
        }
    }
    let mut paths = Vec::with_capacity(files.len());
    for (k, ((name, _), tmp)) in files.iter().zip(&temps).enumerate() {
        let p = dir.join(name);
        if let Err(e) = std::fs::rename(tmp, &p) {
            for t in &temps[k..] {
                let _ = std::fs::remove_file(t);
            }
            return Err(e);
        }
        paths.push(p);
    }
    sync_dir(dir);
    Ok(paths)
}

/// Writes `bytes` to a new private file at `path` and syncs it (the writer of
/// [`write_set`]).
pub fn write_synced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write as _;
    let mut f = private_file()
        .write(true)
        .create(true)
        .truncate(true)
        .open(path)?;
    f.write_all(bytes)?;
    f.sync_all()
}

/// Syncs a folder, so that the renames in it survive a crash (best effort: not every
/// platform can open a folder).
pub fn sync_dir(dir: &Path) {
    if let Ok(d) = std::fs::File::open(dir) {
        let _ = d.sync_all();
    }
}
