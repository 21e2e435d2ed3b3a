//! Facility scale through an MQTT broker (`docs/mqtt.md`): each station publishes its
//! wearers, beacons and events under `pns/<site>/…`, and a viewer watches every station under
//! the broker.
//!
//! * [`BrokerUrl`]: where the broker is, `mqtt://[user[:password]@]host[:port][?ca=FILE]`,
//!   `mqtts://` for TLS. Each process makes its own client id.
//! * [`net::Link`]: the connection, on a thread of its own, reconnecting with a capped
//!   back-off; the caller never waits for the network.
//! * [`publish::Publisher`]: beside a live [`crate::app::Session`]. Retained state at connect
//!   and within a second of a change; events kept in a bounded [`outbox::Outbox`] on disk
//!   until the broker has them, so a broker that is down or a network that is cut loses
//!   nothing; acknowledgements from viewers applied and journaled.
//! * [`watch::Watcher`]: every site under a broker, each event once however often it came.
//!
//! The station never depends on the broker: it records and alerts the same with none.

pub mod guard;
pub mod net;
pub mod outbox;
pub mod payload;
pub mod publish;
pub mod sign;
pub mod watch;

use std::path::{Path, PathBuf};

/// The version of the topic layout and payloads (`"v"` in every payload).
pub const VERSION: u32 = 1;

/// The topics' root.
pub const ROOT: &str = "pns";

/// Where a broker is and how to log in to it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct BrokerUrl {
    /// `mqtts://`: TLS.
    pub tls: bool,
    /// Host name or address.
    pub host: String,
    /// Port (1883, or 8883 with TLS, when not given).
    pub port: u16,
    /// User name.
    pub user: Option<String>,
    /// Password: the first line of `?password_file=FILE`, else `PNS_MQTT_PASSWORD` when a
    /// user is given (never in the URL: a command line is seen by every user of the PC).
    pub password: Option<String>,
    /// A CA certificate file (PEM) to trust for TLS, instead of the system's.
    pub ca: Option<PathBuf>,
    /// The sites' keys that sign and check every message (`?key_file=FILE`, [`sign`]).
    pub keys: Option<sign::Keys>,
    /// The user said this broker may be used though [`Self::trust_problem`] finds it open
    /// (`--insecure-broker`, or the window's *Insecure broker*).
    pub insecure: bool,
}

impl BrokerUrl {
    /// Parses `mqtt://[user@]host[:port][?password_file=FILE][&key_file=FILE][&ca=FILE]`
    /// (or `mqtts://`, `tcp://`, `ssl://`), reading the files it names. The error says what
    /// is wrong, never a password.
    pub fn parse(text: &str) -> Result<Self, String> {
        let url = url::Url::parse(text.trim())
            .map_err(|e| format!("{}: not a broker URL ({e})", shown(text)))?;
        let tls = match url.scheme() {
            "mqtt" | "tcp" => false,
            "mqtts" | "ssl" | "tls" => true,
            s => {
                return Err(format!(
                    "{}: the scheme is {s}; a broker URL starts mqtt:// (or mqtts:// for TLS)",
                    shown(text)
                ));
            }
        };
        let host = url
            .host_str()
            .filter(|h| !h.is_empty())
            .ok_or_else(|| format!("{}: no host", shown(text)))?
            .trim_matches(['[', ']'])
            .to_owned();
        let user = Some(percent_decoded(url.username())).filter(|u| !u.is_empty());
        if url.password().is_some() {
            return Err(format!(
                "{}: a password in the URL is seen by every user of this PC (the process \
                 list, the shell's history): put it in a file named by ?password_file=FILE, or \
                 in PNS_MQTT_PASSWORD",
                shown(text)
            ));
        }
        let mut password = None;
        let mut ca = None;
        let mut keys = None;
        for (k, v) in url.query_pairs() {
            match k.as_ref() {
                "ca" => ca = Some(PathBuf::from(v.as_ref())),
                "password_file" => password = Some(read_password(Path::new(v.as_ref()))?),
                "key_file" => keys = Some(sign::Keys::load(Path::new(v.as_ref()))?),
                other => {
                    return Err(format!(
                        "{}: unknown option {other} (the options are: password_file, \
                         key_file, ca)",
                        shown(text)
                    ));
                }
            }
        }
        if password.is_some() && user.is_none() {
            return Err(format!(
                "{}: a password_file with no user (mqtt://USER@host)",
                shown(text)
            ));
        }
        let password = password.or_else(|| {
            user.as_ref()
                .and_then(|_| std::env::var("PNS_MQTT_PASSWORD").ok())
        });
        if ca.is_some() && !tls {
            return Err(format!("{}: ca= is for TLS; use mqtts://", shown(text)));
        }
        Ok(Self {
            tls,
            host,
            port: url.port().unwrap_or(if tls { 8883 } else { 1883 }),
            user,
            password,
            ca,
            keys,
            insecure: false,
        })
    }

    /// Why this broker cannot be trusted with residents' alerts, if it cannot: no login
    /// (anyone who reaches it reads every alert and publishes forged ones), or a login in
    /// plain text over a network (the password and every alert readable on the way). A
    /// plain connection to this PC's own broker is not a network.
    #[must_use]
    pub fn trust_problem(&self) -> Option<String> {
        let loopback = self.host == "localhost"
            || self
                .host
                .parse::<std::net::IpAddr>()
                .is_ok_and(|a| a.is_loopback());
        if self.user.is_none() {
            Some(format!(
                "{}: no login, so anyone who can reach the broker reads every resident's alerts \
                 and can publish forged ones; give a user (mqtt://USER@host, the password in \
                 ?password_file=FILE or PNS_MQTT_PASSWORD) and an ACL (docs/mqtt.md), or say \
                 it may be used so (--insecure-broker)",
                self.shown()
            ))
        } else if !self.tls && !loopback {
            Some(format!(
                "{}: plain text over the network, so the password and every alert can be read \
                 on the way; use mqtts://, or say it may be used so (--insecure-broker)",
                self.shown()
            ))
        } else {
            None
        }
    }

    /// The URL as shown: no password.
    #[must_use]
    pub fn shown(&self) -> String {
        let user = self
            .user
            .as_ref()
            .map(|u| format!("{u}@"))
            .unwrap_or_default();
        let scheme = if self.tls { "mqtts" } else { "mqtt" };
        format!("{scheme}://{user}{}:{}", self.host, self.port)
    }
}

/// The first line of a password file.
fn read_password(path: &Path) -> Result<String, String> {
    let text = crate::files::read_text_capped(path, 1 << 20, "a password file")
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let p = text.lines().next().unwrap_or("").trim_end_matches('\r');
    if p.is_empty() {
        return Err(format!(
            "{}: the first line, the password, is empty",
            path.display()
        ));
    }
    Ok(p.to_owned())
}

/// A URL as typed, without its password.
fn shown(text: &str) -> String {
    match url::Url::parse(text.trim()) {
        Ok(mut u) if u.password().is_some() => {
            let _ = u.set_password(Some("***"));
            u.to_string()
        }
        _ => text.trim().to_owned(),
    }
}

/// `%40` → `@` (the URL's user and password are percent-encoded).
fn percent_decoded(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        let hex = |c: u8| char::from(c).to_digit(16);
        if b[i] == b'%'
            && let (Some(h), Some(l)) = (
                b.get(i + 1).copied().and_then(hex),
                b.get(i + 2).copied().and_then(hex),
            )
        {
            out.push((h * 16 + l) as u8);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// A site's name made topic-safe: lower case, `[a-z0-9-]`, runs of anything else one `-`;
/// `default` for no name (a station without a site file). A name with letters that are not
/// ASCII ("서울 요양원", "Zoë") keeps what it can and gains a short hash of the whole name, so
/// that two such names do not meet on one topic ("site-1f3a9c", "zo-7be210").
#[must_use]
pub fn topic_safe(name: &str) -> String {
    let name = name.trim();
    let mut out = String::new();
    let mut lost = false;
    for c in name.chars().flat_map(char::to_lowercase) {
        if c.is_ascii_lowercase() || c.is_ascii_digit() {
            out.push(c);
        } else {
            lost |= c.is_alphanumeric();
            if !out.is_empty() && !out.ends_with('-') {
                out.push('-');
            }
        }
    }
    let mut out = out.trim_end_matches('-').to_owned();
    if lost {
        // FNV-1a of the name's bytes: stable across runs and machines.
        let h = name.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        });
        if out.is_empty() {
            out.push_str("site");
        }
        out = format!("{out}-{:06x}", h & 0xff_ffff);
    }
    if out.is_empty() {
        "default".into()
    } else {
        out
    }
}

/// A client id no other process uses: role, site, host, process and start time
/// (MQTT 3.1.1 brokers take up to 23 bytes for certain; Mosquitto takes more).
#[must_use]
pub fn client_id(role: &str, site: &str) -> String {
    let host = std::fs::read_to_string("/etc/hostname")
        .ok()
        .map(|h| topic_safe(&h))
        .unwrap_or_default();
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::SystemTime::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    format!("pns-{role}-{site}-{host}-{}-{nanos:x}", std::process::id())
}

/// Unix seconds now.
#[must_use]
pub fn now_unix_s() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::SystemTime::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// A site's topic: `pns/<site>/<rest>`.
#[must_use]
pub fn topic(site: &str, rest: &str) -> String {
    format!("{ROOT}/{site}/{rest}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urls_parse_with_and_without_their_parts() {
        let u = BrokerUrl::parse("mqtt://localhost:1884").expect("plain");
        assert_eq!((u.tls, u.host.as_str(), u.port), (false, "localhost", 1884));
        assert_eq!(u.user, None);
        let dir = std::env::temp_dir().join(format!("pns-url-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        std::fs::write(dir.join("pw"), "p@ss\nnot this\n").expect("pw");
        let u = BrokerUrl::parse(&format!(
            "mqtts://night%20nurse@broker.example?ca=/tmp/ca.pem&password_file={}",
            dir.join("pw").display()
        ))
        .expect("tls");
        assert_eq!((u.tls, u.port), (true, 8883));
        assert_eq!(u.user.as_deref(), Some("night nurse"));
        assert_eq!(u.password.as_deref(), Some("p@ss"));
        assert_eq!(u.trust_problem(), None);
        assert_eq!(u.ca, Some(PathBuf::from("/tmp/ca.pem")));
        assert_eq!(u.shown(), "mqtts://night nurse@broker.example:8883");
        assert_eq!(BrokerUrl::parse("mqtt://[::1]").expect("v6").host, "::1");
        for bad in [
            "localhost:1883",
            "http://x",
            "mqtt://",
            "mqtt://h?client_id=a",
            "mqtt://h?ca=x",
            "mqtt://u:secret@h",
            "mqtt://h?password_file=/nonexistent",
            "mqtt://h?key_file=/nonexistent",
        ] {
            assert!(BrokerUrl::parse(bad).is_err(), "{bad}");
        }
        for bad in ["http://u:secret@x", "mqtt://u:secret@x"] {
            let e = BrokerUrl::parse(bad).expect_err("refused");
            assert!(!e.contains("secret"), "{e}");
        }
        // Open brokers: anonymous anywhere, plain text over a network.
        let anon = BrokerUrl::parse("mqtts://broker.example").expect("anonymous");
        assert!(anon.trust_problem().is_some_and(|p| p.contains("no login")));
        let plain = BrokerUrl::parse("mqtt://u@broker.example").expect("plain");
        assert!(
            plain
                .trust_problem()
                .is_some_and(|p| p.contains("plain text"))
        );
        for local in ["mqtt://u@127.0.0.1", "mqtt://u@localhost", "mqtt://u@[::1]"] {
            assert_eq!(
                BrokerUrl::parse(local).expect(local).trust_problem(),
                None,
                "{local}"
            );
        }
    }

    #[test]
    fn site_names_become_topic_safe() {
        assert_eq!(topic_safe("Care Home — Wing B"), "care-home-wing-b");
        assert_eq!(topic_safe("  "), "default");
        let korean = topic_safe("서울 요양원");
        assert!(
            korean.starts_with("site-") && korean.len() == 11,
            "{korean}"
        );
        assert_ne!(korean, topic_safe("부산 요양원"), "two names, two topics");
        assert_eq!(korean, topic_safe(" 서울 요양원 "), "the same each time");
        assert!(
            topic_safe("Zoë").starts_with("zo-"),
            "{}",
            topic_safe("Zoë")
        );
        assert!(
            topic_safe("a/b#c+d")
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '-')
        );
        assert_eq!(topic_safe("a/b#c+d"), "a-b-c-d");
        assert_ne!(client_id("station", "x"), "");
    }
}
