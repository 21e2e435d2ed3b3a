//! Each message a station or viewer publishes carries an HMAC-SHA256 of its topic and body
//! under its site's key, so that a client who may publish at the broker but has not the key
//! cannot make a station's alert, state or event, nor a viewer's acknowledgement
//! (`docs/mqtt.md`, "Keys").
//!
//! The mark is the payload's last member, `"mac":"<64 hex>"`: the payload stays one JSON
//! object any client reads as before. What is marked is the topic, a zero byte, and the
//! payload as it would be without that member (`…,"mac":"…"}` → `…}`), exactly as sent:
//! nothing is parsed or re-encoded to check it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ring::hmac;

/// A key's secret, at least this many characters (128 bits as hex).
pub const MIN_SECRET_CHARS: usize = 32;
/// A key file, at most this many bytes.
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// `,"mac":"` … 64 hex … `"}`.
const HEAD: &[u8] = b",\"mac\":\"";
const MARK_LEN: usize = HEAD.len() + 64 + 2;

/// The keys of a key file: each site's, and one for any site not named.
#[derive(Clone)]
pub struct Keys {
    /// Where they were read from.
    pub path: PathBuf,
    by_site: BTreeMap<String, hmac::Key>,
    any: Option<hmac::Key>,
}

impl std::fmt::Debug for Keys {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        // Never the secrets.
        f.debug_struct("Keys")
            .field("path", &self.path)
            .field("sites", &self.by_site.keys().collect::<Vec<_>>())
            .field("any", &self.any.is_some())
            .finish()
    }
}

impl PartialEq for Keys {
    fn eq(&self, other: &Self) -> bool {
        self.path == other.path
    }
}
impl Eq for Keys {}

/// What is wrong with a message's mark.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bad {
    /// No mark at all.
    Unsigned,
    /// A mark that is not this site's key's (forged, altered, or moved to another topic).
    Forged,
    /// No key for the message's site here.
    NoKey,
}

impl Bad {
    /// In a few words.
    #[must_use]
    pub fn words(self) -> &'static str {
        match self {
            Self::Unsigned => "not signed",
            Self::Forged => "signed with another key or altered",
            Self::NoKey => "of a site this key file has no key for",
        }
    }
}

impl Keys {
    /// Reads a key file: lines `SITE SECRET` (a site's topic name, or `*` for any site);
    /// `#` starts a comment. The error names the file and line.
    pub fn load(path: &Path) -> Result<Self, String> {
        let text = crate::files::read_text_capped(path, MAX_FILE_BYTES, "a key file")
            .map_err(|e| format!("{}: {e}", path.display()))?;
        Self::parse(path, &text)
    }

    /// [`Self::load`] of a text.
    pub fn parse(path: &Path, text: &str) -> Result<Self, String> {
        let mut keys = Self {
            path: path.to_owned(),
            by_site: BTreeMap::new(),
            any: None,
        };
        for (n, line) in text.lines().enumerate() {
            let at = || format!("{} line {}", path.display(), n + 1);
            let line = line.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let mut words = line.split_whitespace();
            let (Some(site), Some(secret), None) = (words.next(), words.next(), words.next())
            else {
                return Err(format!("{}: not `SITE SECRET`", at()));
            };
            if secret.chars().count() < MIN_SECRET_CHARS {
                return Err(format!(
                    "{}: the secret of {site} is {} characters; at least {MIN_SECRET_CHARS} \
                     (make one with `pns-station broker-key {site}`)",
                    at(),
                    secret.chars().count()
                ));
            }
            let key = hmac::Key::new(hmac::HMAC_SHA256, secret.as_bytes());
            if site == "*" {
                if keys.any.replace(key).is_some() {
                    return Err(format!("{}: a second key for any site (*)", at()));
                }
            } else if site != super::topic_safe(site) {
                return Err(format!(
                    "{}: {site} is not a site's topic name (it would be {})",
                    at(),
                    super::topic_safe(site)
                ));
            } else if keys.by_site.insert(site.to_owned(), key).is_some() {
                return Err(format!("{}: a second key for {site}", at()));
            }
        }
        if keys.by_site.is_empty() && keys.any.is_none() {
            return Err(format!("{}: no key in it", path.display()));
        }
        Ok(keys)
    }

    /// The key of `site`, if this file has one.
    #[must_use]
    pub fn of(&self, site: &str) -> Option<&hmac::Key> {
        self.by_site.get(site).or(self.any.as_ref())
    }

    /// `body` (a JSON object's text) marked for `topic` with `site`'s key; unchanged when
    /// there is none.
    #[must_use]
    pub fn sign(&self, site: &str, topic: &str, body: Vec<u8>) -> Vec<u8> {
        match self.of(site) {
            Some(k) => sign(k, topic, body),
            None => body,
        }
    }

    /// The body of a payload whose mark is `site`'s key's for `topic`.
    pub fn verify(&self, site: &str, topic: &str, payload: &[u8]) -> Result<Vec<u8>, Bad> {
        let key = self.of(site).ok_or(Bad::NoKey)?;
        verify(key, topic, payload)
    }
}

/// What a mark is of: the topic, a zero byte, the body.
fn marked(topic: &str, body: &[u8]) -> Vec<u8> {
    let mut m = Vec::with_capacity(topic.len() + 1 + body.len());
    m.extend_from_slice(topic.as_bytes());
    m.push(0);
    m.extend_from_slice(body);
    m
}

/// `body` (a JSON object's text, `{…}`) with its mark for `topic` as its last member.
#[must_use]
pub fn sign(key: &hmac::Key, topic: &str, mut body: Vec<u8>) -> Vec<u8> {
    use std::fmt::Write as _;
    let t = hmac::sign(key, &marked(topic, &body));
    let Some(b'}') = body.last() else {
        return body;
    };
    body.pop();
    let empty = body.last() == Some(&b'{');
    let mut hex = String::with_capacity(64);
    for b in t.as_ref() {
        let _ = write!(hex, "{b:02x}");
    }
    body.extend_from_slice(if empty { &HEAD[1..] } else { HEAD });
    body.extend_from_slice(hex.as_bytes());
    body.extend_from_slice(b"\"}");
    body
}

/// The body of `payload` when its mark is `key`'s for `topic`.
pub fn verify(key: &hmac::Key, topic: &str, payload: &[u8]) -> Result<Vec<u8>, Bad> {
    let n = payload.len();
    // `{"mac":"…"}` (an empty body) has no comma before the mark.
    let (cut, head) = if n >= MARK_LEN && payload[n - MARK_LEN..].starts_with(HEAD) {
        (n - MARK_LEN, HEAD)
    } else if n == MARK_LEN && payload.starts_with(b"{\"mac\":\"") {
        (1, &HEAD[1..])
    } else {
        return Err(Bad::Unsigned);
    };
    if !payload.ends_with(b"\"}") {
        return Err(Bad::Unsigned);
    }
    let hex = &payload[cut + head.len()..n - 2];
    let mut mac = [0u8; 32];
    for (i, pair) in hex.chunks(2).enumerate() {
        let digit = |c: u8| char::from(c).to_digit(16);
        match (
            pair.first().copied().and_then(digit),
            pair.get(1).copied().and_then(digit),
        ) {
            (Some(h), Some(l)) if i < 32 => mac[i] = (h * 16 + l) as u8,
            _ => return Err(Bad::Unsigned),
        }
    }
    // `{"mac":"…"}` gives `{}`, as it was signed.
    let mut body = payload[..cut].to_vec();
    body.push(b'}');
    // Compared in constant time.
    hmac::verify(key, &marked(topic, &body), &mac).map_err(|_| Bad::Forged)?;
    Ok(body)
}

/// A new secret: 32 random bytes as hex, from the system's generator.
pub fn new_secret() -> Result<String, String> {
    use ring::rand::SecureRandom as _;
    use std::fmt::Write as _;
    let mut b = [0u8; 32];
    ring::rand::SystemRandom::new()
        .fill(&mut b)
        .map_err(|_| "the system's random generator failed".to_owned())?;
    let mut s = String::with_capacity(64);
    for x in b {
        let _ = write!(s, "{x:02x}");
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(text: &str) -> Result<Keys, String> {
        Keys::parse(Path::new("keys"), text)
    }

    const A: &str = "0123456789abcdef0123456789abcdef";
    const B: &str = "fedcba9876543210fedcba9876543210";

    #[test]
    fn a_signed_message_checks_and_any_change_is_found() {
        let k = keys(&format!("care-home {A}\n")).expect("keys");
        let body = br#"{"v":1,"site":"care-home","x":2}"#.to_vec();
        let signed = k.sign("care-home", "pns/care-home/events", body.clone());
        let v: serde_json::Value = serde_json::from_slice(&signed).expect("still JSON");
        assert_eq!(v["x"], 2);
        assert_eq!(v["mac"].as_str().map(str::len), Some(64));
        assert_eq!(
            k.verify("care-home", "pns/care-home/events", &signed),
            Ok(body.clone())
        );
        // Another topic, another site's key, a byte changed, no mark: each refused.
        assert_eq!(
            k.verify("care-home", "pns/care-home/ack", &signed),
            Err(Bad::Forged)
        );
        assert_eq!(
            k.verify("wing-b", "pns/wing-b/events", &signed),
            Err(Bad::NoKey)
        );
        let mut altered = signed.clone();
        altered[20] ^= 1;
        assert_eq!(
            k.verify("care-home", "pns/care-home/events", &altered),
            Err(Bad::Forged)
        );
        assert_eq!(
            k.verify("care-home", "pns/care-home/events", &body),
            Err(Bad::Unsigned)
        );
        let other = keys(&format!("* {B}")).expect("keys");
        let forged = other.sign("care-home", "pns/care-home/events", body.clone());
        assert_eq!(
            k.verify("care-home", "pns/care-home/events", &forged),
            Err(Bad::Forged)
        );
        // An empty object too.
        let empty = k.sign("care-home", "t", b"{}".to_vec());
        assert_eq!(k.verify("care-home", "t", &empty), Ok(b"{}".to_vec()));
        // Garbage never panics.
        for junk in [&b""[..], b"}", b"{\"mac\":\"zz\"}", &[0xff; 80]] {
            assert!(k.verify("care-home", "t", junk).is_err());
        }
    }

    #[test]
    fn a_key_file_says_what_is_wrong_and_where() {
        for (text, says) in [
            (
                "care-home short\n".to_owned(),
                "line 1: the secret of care-home is 5 characters",
            ),
            (
                format!("# c\ncare-home {A} extra"),
                "line 2: not `SITE SECRET`",
            ),
            (format!("Care_Home {A}"), "is not a site's topic name"),
            (format!("a {A}\na {B}"), "line 2: a second key for a"),
            ("# nothing\n".to_owned(), "no key in it"),
        ] {
            let text = text.as_str();
            let e = keys(text).expect_err(text);
            assert!(e.contains(says), "{text}: {e}");
            assert!(!e.contains(A) && !e.contains(B), "never the secret: {e}");
        }
        let k = keys(&format!("a {A}\n* {B}\n")).expect("keys");
        assert!(k.of("a").is_some() && k.of("z").is_some());
        assert!(!format!("{k:?}").contains(A));
        assert_eq!(new_secret().expect("random").len(), 64);
    }
}
