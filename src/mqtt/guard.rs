//! What a station or viewer does with each message from the broker before it believes it:
//! one over the size cap is dropped and counted by its topic; with keys, one whose mark is
//! not its site's key's is refused and counted by why. The counts are bounded: at most
//! [`TOPICS_NAMED`] topics are named, the rest counted together.

use std::collections::BTreeMap;

use super::sign::{Bad, Keys};

/// Topics named in the oversized counts, at most (the rest are counted as "other topics").
pub const TOPICS_NAMED: usize = 16;

/// The checks, and what they refused.
#[derive(Debug, Default)]
pub struct Guard {
    /// The sites' keys (`None`: messages are taken unchecked, and the status says so).
    pub keys: Option<Keys>,
    /// Oversized messages by topic: how many, and the largest's size.
    pub oversized: BTreeMap<String, (u64, usize)>,
    /// Oversized messages on topics past [`TOPICS_NAMED`].
    pub oversized_other: u64,
    /// Messages refused, by why ("not signed", "unknown caregiver", …).
    pub refused: BTreeMap<&'static str, u64>,
}

impl Guard {
    /// Checks with these keys.
    #[must_use]
    pub fn new(keys: Option<Keys>) -> Self {
        Self {
            keys,
            ..Self::default()
        }
    }

    /// A message over the size cap was dropped.
    pub fn oversized(&mut self, topic: &str, bytes: usize) {
        if let Some(e) = self.oversized.get_mut(topic) {
            e.0 += 1;
            e.1 = e.1.max(bytes);
        } else if self.oversized.len() < TOPICS_NAMED {
            self.oversized.insert(topic.to_owned(), (1, bytes));
        } else {
            self.oversized_other += 1;
        }
    }

    /// Counts a message refused for `why`.
    pub fn refuse(&mut self, why: &'static str) {
        *self.refused.entry(why).or_default() += 1;
    }

    /// Messages refused, in all.
    #[must_use]
    pub fn refused_total(&self) -> u64 {
        self.refused.values().sum()
    }

    /// Messages dropped for their size, in all.
    #[must_use]
    pub fn oversized_total(&self) -> u64 {
        self.oversized.values().map(|e| e.0).sum::<u64>() + self.oversized_other
    }

    /// The body of a message of `site` on `topic` to believe: checked when there are keys
    /// (a refusal is counted and `None`), as it came when there are none.
    pub fn open(&mut self, site: &str, topic: &str, payload: &[u8]) -> Option<Vec<u8>> {
        let Some(keys) = &self.keys else {
            return Some(payload.to_vec());
        };
        match keys.verify(site, topic, payload) {
            Ok(body) => Some(body),
            Err(bad) => {
                self.refuse(bad.words());
                None
            }
        }
    }

    /// `body` marked with `site`'s key for `topic`, when there is one.
    #[must_use]
    pub fn seal(&self, site: &str, topic: &str, body: Vec<u8>) -> Vec<u8> {
        match &self.keys {
            Some(k) => k.sign(site, topic, body),
            None => body,
        }
    }

    /// Whether a refusal for `bad` has been counted (for tests and the summary).
    #[must_use]
    pub fn refused_for(&self, bad: Bad) -> u64 {
        self.refused.get(bad.words()).copied().unwrap_or(0)
    }

    /// What was refused and dropped, in words ("" when nothing was): "refused 3 messages
    /// (2 not signed, 1 unknown caregiver); dropped 1 over 1 MB (pns/x/ack: 1, 10.0 MB)".
    #[must_use]
    pub fn words(&self) -> String {
        use std::fmt::Write as _;
        let mut s = String::new();
        if !self.refused.is_empty() {
            let parts: Vec<String> = self
                .refused
                .iter()
                .map(|(why, n)| format!("{n} {why}"))
                .collect();
            let n = self.refused_total();
            let _ = write!(
                s,
                "refused {n} message{} ({})",
                if n == 1 { "" } else { "s" },
                parts.join(", ")
            );
        }
        if self.oversized_total() > 0 {
            if !s.is_empty() {
                s.push_str("; ");
            }
            let mut parts: Vec<String> = self
                .oversized
                .iter()
                .map(|(t, (n, b))| format!("{t}: {n}, {:.1} MB", *b as f64 / 1e6))
                .collect();
            if self.oversized_other > 0 {
                parts.push(format!("other topics: {}", self.oversized_other));
            }
            let _ = write!(
                s,
                "dropped {} over {} MB ({})",
                self.oversized_total(),
                super::net::MAX_PAYLOAD >> 20,
                parts.join("; ")
            );
        }
        s
    }

    /// The counts as JSON, for `watch --summary` and `serve`'s status.
    #[must_use]
    pub fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "signed": self.keys.is_some(),
            "refused": self.refused,
            "oversized": self.oversized.iter().map(|(t, (n, b))| {
                serde_json::json!({"topic": t, "messages": n, "largest_bytes": b})
            }).collect::<Vec<_>>(),
            "oversized_other_topics": self.oversized_other,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oversized_topics_are_named_up_to_the_cap_then_counted_together() {
        let mut g = Guard::new(None);
        for i in 0..TOPICS_NAMED + 5 {
            g.oversized(&format!("pns/s{i}/ack"), 2 << 20);
        }
        g.oversized("pns/s0/ack", 3 << 20);
        assert_eq!(g.oversized.len(), TOPICS_NAMED);
        assert_eq!(g.oversized_other, 5);
        assert_eq!(g.oversized_total(), TOPICS_NAMED as u64 + 6);
        assert_eq!(g.oversized["pns/s0/ack"], (2, 3 << 20));
        assert!(g.words().contains("pns/s0/ack: 2, 3.1 MB"), "{}", g.words());
        // Without keys everything is taken as it came.
        assert_eq!(g.open("s", "t", b"{}"), Some(b"{}".to_vec()));
        assert_eq!(g.refused_total(), 0);
    }
}
