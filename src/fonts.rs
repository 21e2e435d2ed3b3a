//! Fonts for names in any script. The program ships egui's own fonts (Latin, Greek,
//! Cyrillic); a name in Korean, Chinese, Japanese, Arabic, Hebrew, Thai or Devanagari needs a
//! font of the system's. [`fallbacks`] finds, once per process, one face per script the
//! shipped fonts lack (Noto first: Debian's `fonts-noto-cjk` and `fonts-noto-core`), and the
//! GUI and the PNG chart draw with the shipped fonts, then these. [`missing`] says which
//! characters of a text no font here has, so the status can say so rather than draw boxes.

use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

use ab_glyph::{Font as _, FontRef};

/// A system font face used after the shipped fonts.
#[derive(Clone)]
pub struct Fallback {
    /// The face's family name ("Noto Sans CJK KR").
    pub family: String,
    /// Its file.
    pub path: PathBuf,
    /// The face's index in the file (a `.ttc` collection holds several).
    pub index: u32,
    /// The file's bytes (shared by the faces of one file).
    pub data: Arc<Vec<u8>>,
}

impl Fallback {
    /// The face, parsed.
    #[must_use]
    pub fn face(&self) -> Option<FontRef<'_>> {
        FontRef::try_from_slice_and_index(&self.data, self.index).ok()
    }
}

/// Scripts the shipped fonts lack: a letter of each, and the families to prefer for it.
const SCRIPTS: [(&str, char, &[&str]); 8] = [
    (
        "Korean",
        '한',
        &[
            "Noto Sans CJK KR",
            "Noto Sans KR",
            "NanumGothic",
            "Droid Sans Fallback",
        ],
    ),
    (
        "Chinese",
        '中',
        &["Noto Sans CJK SC", "Noto Sans SC", "Droid Sans Fallback"],
    ),
    ("Japanese", 'あ', &["Noto Sans CJK JP", "Noto Sans JP"]),
    ("Arabic", 'ع', &["Noto Sans Arabic", "DejaVu Sans"]),
    ("Hebrew", 'א', &["Noto Sans Hebrew", "DejaVu Sans"]),
    ("Thai", 'ก', &["Noto Sans Thai", "DejaVu Sans"]),
    ("Devanagari", 'क', &["Noto Sans Devanagari"]),
    ("Georgian", 'ა', &["Noto Sans Georgian", "DejaVu Sans"]),
];

/// The shipped fonts, in the order the GUI draws with them.
fn shipped() -> [&'static [u8]; 3] {
    [
        epaint_default_fonts::UBUNTU_LIGHT,
        epaint_default_fonts::EGUI_ICONS,
        epaint_default_fonts::HACK_REGULAR,
    ]
}

fn has(data: &[u8], index: u32, c: char) -> bool {
    FontRef::try_from_slice_and_index(data, index).is_ok_and(|f| f.glyph_id(c).0 != 0)
}

/// The system faces used after the shipped fonts, found once (the first call reads the
/// system's font list: tens of milliseconds).
pub fn fallbacks() -> &'static [Fallback] {
    static FOUND: OnceLock<Vec<Fallback>> = OnceLock::new();
    FOUND.get_or_init(find)
}

fn find() -> Vec<Fallback> {
    let mut db = fontdb::Database::new();
    db.load_system_fonts();
    let mut chosen: Vec<Fallback> = Vec::new();
    let mut files: HashMap<PathBuf, Arc<Vec<u8>>> = HashMap::new();
    for (_, sample, preferred) in SCRIPTS {
        let covered = shipped().iter().any(|d| has(d, 0, sample))
            || chosen.iter().any(|f| has(&f.data, f.index, sample));
        if covered {
            continue;
        }
        // Regular upright faces that have the letter, the preferred families first.
        let mut best: Option<(usize, fontdb::ID)> = None;
        for face in db.faces() {
            if face.style != fontdb::Style::Normal || face.weight != fontdb::Weight::NORMAL {
                continue;
            }
            let family = face.families.first().map_or("", |(n, _)| n.as_str());
            let rank = preferred
                .iter()
                .position(|p| family.eq_ignore_ascii_case(p))
                .unwrap_or(preferred.len() + usize::from(face.monospaced));
            if best.is_some_and(|(r, _)| r <= rank) {
                continue;
            }
            if db
                .with_face_data(face.id, |data, index| has(data, index, sample))
                .unwrap_or(false)
            {
                best = Some((rank, face.id));
            }
        }
        let Some((_, id)) = best else { continue };
        let Some(face) = db.face(id) else { continue };
        let fontdb::Source::File(path) = &face.source else {
            continue;
        };
        let data = match files.get(path) {
            Some(d) => d.clone(),
            None => match std::fs::read(path) {
                Ok(bytes) => {
                    let d = Arc::new(bytes);
                    files.insert(path.clone(), d.clone());
                    d
                }
                Err(_) => continue,
            },
        };
        chosen.push(Fallback {
            family: face
                .families
                .first()
                .map_or_else(|| path.display().to_string(), |(n, _)| n.clone()),
            path: path.clone(),
            index: face.index,
            data,
        });
    }
    chosen
}

/// Whether some font here (shipped or found) has this character.
#[must_use]
pub fn covers(c: char) -> bool {
    static SEEN: OnceLock<Mutex<HashMap<char, bool>>> = OnceLock::new();
    if c.is_whitespace() || c.is_control() {
        return true;
    }
    let seen = SEEN.get_or_init(Mutex::default);
    if let Some(&known) = seen.lock().ok().and_then(|m| m.get(&c).copied()).as_ref() {
        return known;
    }
    let yes = shipped().iter().any(|d| has(d, 0, c))
        || fallbacks().iter().any(|f| has(&f.data, f.index, c));
    if let Ok(mut m) = seen.lock() {
        m.insert(c, yes);
    }
    yes
}

/// The characters of `text` no font here has (each once, in order).
#[must_use]
pub fn missing(text: &str) -> Vec<char> {
    let mut out: Vec<char> = Vec::new();
    for c in text.chars() {
        if !covers(c) && !out.contains(&c) {
            out.push(c);
        }
    }
    out
}
