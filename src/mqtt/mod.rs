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

pub mod net;
pub mod outbox;
pub mod payload;
pub mod publish;
pub mod watch;

use std::path::PathBuf;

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
    /// Password (from the URL, else `PNS_MQTT_PASSWORD` when a user is given).
    pub password: Option<String>,
    /// A CA certificate file (PEM) to trust for TLS, instead of the system's.
    pub ca: Option<PathBuf>,
}

impl BrokerUrl {
    /// Parses `mqtt://[user[:password]@]host[:port][?ca=FILE]` (or `mqtts://`, `tcp://`,
    /// `ssl://`). The error says what is wrong.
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
        let password = url.password().map(percent_decoded).or_else(|| {
            user.as_ref()
                .and_then(|_| std::env::var("PNS_MQTT_PASSWORD").ok())
        });
        let mut ca = None;
        for (k, v) in url.query_pairs() {
            match k.as_ref() {
                "ca" => ca = Some(PathBuf::from(v.as_ref())),
                other => {
                    return Err(format!(
                        "{}: unknown option {other} (the options are: ca)",
                        shown(text)
                    ));
                }
            }
        }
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
        })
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
        let u =
            BrokerUrl::parse("mqtts://nurse:p%40ss@broker.example?ca=/tmp/ca.pem").expect("tls");
        assert_eq!((u.tls, u.port), (true, 8883));
        assert_eq!(u.user.as_deref(), Some("nurse"));
        assert_eq!(u.password.as_deref(), Some("p@ss"));
        assert_eq!(u.ca, Some(PathBuf::from("/tmp/ca.pem")));
        assert_eq!(u.shown(), "mqtts://nurse@broker.example:8883");
        assert_eq!(BrokerUrl::parse("mqtt://[::1]").expect("v6").host, "::1");
        for bad in [
            "localhost:1883",
            "http://x",
            "mqtt://",
            "mqtt://h?client_id=a",
            "mqtt://h?ca=x",
        ] {
            assert!(BrokerUrl::parse(bad).is_err(), "{bad}");
        }
        let e = BrokerUrl::parse("http://u:secret@x").expect_err("scheme");
        assert!(!e.contains("secret"), "{e}");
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
