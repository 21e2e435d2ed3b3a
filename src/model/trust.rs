//! Whether a message is who it says it is, and new: the messages the station refuses, and why.
//!
//! Anyone in radio range with an XBee can send a frame that names a wearer's or a beacon's node
//! id, and anyone can record frames and send them again later. So:
//!
//! * **Addresses.** A wearer or a beacon the site gives a 64-bit address (not 0) is believed
//!   only from a frame whose 64-bit source is that address: a wearer's own messages (heard by
//!   the station node directly), a beacon's relays and its status. A relay's inner message is
//!   the wearer's, but the frame is the beacon's: it is checked against the beacon. A frame
//!   that cannot say its source (an 802.15.4 0x81 frame, 16-bit addressing) is not believed
//!   for an address the site gives.
//! * **Relays only from the site's beacons.** A site that lists its beacons believes a relay
//!   only from one of them (an unlisted one is counted among the unknown units too).
//! * **Replays.** A message whose device time is more than [`REPLAY_LATE_S`] off the unit's
//!   clock (as the station has learnt it: behind it, or ahead of it, as another boot's are),
//!   whose sequence number is not ahead of the newest, and which is not a reboot, is an old
//!   message sent again: refused. A reboot restarts the
//!   device time, so the boot it implies (receive time − device time) comes after the unit's
//!   last message; a replayed message implies a boot before it. (A station clock stepped
//!   forward makes every message late but leaves the sequence numbers going ahead, so it is
//!   not taken for a replay.)
//! * **Plausibility.** A STEP whose step total is ahead of the previous one by more than a
//!   person can walk in the time between them ([`MAX_CADENCE_HZ`], plus [`STEP_SLACK`]), or
//!   whose own position moved further than those steps can carry ([`MAX_STRIDE_M`]), is
//!   refused.
//!
//! Every refused message is counted by reason; the first of each kind raises the site's one
//! *untrusted frames* alert, whose words say what was refused ("a unit is using Mrs Kim's id
//! from another address"). A refused message changes no wearer's steps, position, time last
//! seen or alerts.
//!
//! What this cannot stop without ZigBee's own encryption (`require_encrypted`, whose frame
//! counters defeat replays over the air): frames whose uptime is shorter than the time since
//! the unit was last heard (a unit silent for hours, or a recording of a boot's first
//! seconds: their implied boot falls after its last message, as a reboot's does), and frames
//! forged with a listed unit's true 64-bit address by a radio that can spoof it.

/// Late beyond this, s, an old message is one sent again (the radio, a beacon's queue and a
/// reconnect delay a message by seconds; the unit re-sends stored minutes in new messages).
pub const REPLAY_LATE_S: f64 = 120.0;
/// A reboot's implied boot may come this much before the unit's last message, s (the last
/// messages of the old boot may have been a little late).
pub const REBOOT_SLACK_S: f64 = 10.0;
/// The fastest a person steps, steps per second (sprinting is about 4.5).
pub const MAX_CADENCE_HZ: f64 = 5.0;
/// Steps allowed beyond the cadence between two STEP messages (the unit's count leads its
/// messages by a few).
pub const STEP_SLACK: f64 = 10.0;
/// The longest stride the unit's own position may move by per step, m, and by how much more
/// in all (its heading corrections), m.
pub const MAX_STRIDE_M: f64 = 2.5;
/// See [`MAX_STRIDE_M`].
pub const POSITION_SLACK_M: f64 = 5.0;

/// Whether sequence number `seq` is ahead of `last` (within half the space, as wrapping
/// counters are compared).
#[must_use]
pub fn seq_ahead(seq: u16, last: u16) -> bool {
    (1..0x8000).contains(&seq.wrapping_sub(last))
}

/// Whether a unit's message is an old one sent again ([`self`]'s rule): its implied boot
/// `boot_s` (receive time − device time) more than [`REPLAY_LATE_S`] off the unit's clock
/// `clock_s`, its sequence number not ahead of the newest, and it not a reboot (whose boot
/// comes after the unit's last message, `last_seen_s`).
#[must_use]
pub fn replayed(boot_s: f64, clock_s: f64, seq: u16, last_seq: u16, last_seen_s: f64) -> bool {
    (boot_s - clock_s).abs() > REPLAY_LATE_S
        && !seq_ahead(seq, last_seq)
        && boot_s < last_seen_s - REBOOT_SLACK_S
}

/// Why a message was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refusal {
    /// From a 64-bit address other than the one the site gives the unit it names.
    WrongAddress,
    /// Relayed by a beacon the site does not list.
    UnlistedRelay,
    /// An old message sent again.
    Replayed,
    /// More steps, or a longer move, than a person can make in the time.
    Implausible,
}

impl Refusal {
    const ALL: [Self; 4] = [
        Self::WrongAddress,
        Self::UnlistedRelay,
        Self::Replayed,
        Self::Implausible,
    ];

    fn index(self) -> usize {
        self as usize
    }
}

/// Units named per reason in the alert's words (the first of them; a flood of ids costs no
/// memory).
const NAMED: usize = 4;

/// A unit named: its node id and the frame's 64-bit source.
type Named = Option<(u16, Option<u64>)>;

/// The messages refused, by reason, and the first few units each named (the node id and
/// the frame's 64-bit source, the latest for each).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Refused {
    counts: [u64; 4],
    named: [[Named; NAMED]; 4],
}

impl Refused {
    /// Counts one; whether the alert's words should be renewed (the first ten of each
    /// reason, then every hundredth: a flood costs no formatting).
    pub fn count(&mut self, why: Refusal, node: u16, src64: Option<u64>) -> bool {
        let i = why.index();
        self.counts[i] += 1;
        let named = &mut self.named[i];
        if let Some(slot) = named.iter_mut().find(|s| s.is_none_or(|(n, _)| n == node)) {
            *slot = Some((node, src64));
        }
        self.counts[i] <= 10 || self.counts[i].is_multiple_of(100)
    }

    /// Refused for this reason so far.
    #[must_use]
    pub fn of(&self, why: Refusal) -> u64 {
        self.counts[why.index()]
    }

    /// Refused in all.
    #[must_use]
    pub fn total(&self) -> u64 {
        self.counts.iter().sum()
    }

    /// In words, each reason refused at least once, with `name` for a node id ("Mrs Kim",
    /// "beacon Lounge").
    #[must_use]
    pub fn summary(&self, name: impl Fn(u16) -> String) -> String {
        let mut parts = Vec::new();
        for why in Refusal::ALL {
            let n = self.of(why);
            let named: Vec<(u16, Option<u64>)> =
                self.named[why.index()].iter().flatten().copied().collect();
            for (k, &(node, src)) in named.iter().enumerate() {
                let from = src.map_or_else(|| "no address".to_owned(), |a| format!("{a:016X}"));
                // The count once, after the reason's last unit.
                let times = if k + 1 < named.len() || n == 1 {
                    String::new()
                } else {
                    format!(" ({n} messages)")
                };
                parts.push(Self::words(why, &name(node), node, &from, &times));
            }
        }
        parts.join("; ")
    }

    fn words(why: Refusal, name: &str, node: u16, from: &str, times: &str) -> String {
        match why {
            Refusal::WrongAddress => {
                format!("a unit is using {name}'s id from another address ({from}){times}")
            }
            Refusal::UnlistedRelay => format!(
                "relays from a beacon the site does not list (node {node}, {from}) were not \
                 believed{times}"
            ),
            Refusal::Replayed => {
                format!("old messages of {name} were sent again and not believed{times}")
            }
            Refusal::Implausible => format!(
                "{name}'s steps or position jumped further than anyone can walk, not \
                 believed{times}"
            ),
        }
    }
}

/// A beacon's clock and newest sequence number, for telling its own messages (its status)
/// from old ones sent again. (A wearer's clock is kept with its state, which files its
/// minutes by it.)
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UnitClock {
    /// Receive time − device time, s, and when it was last updated (receive time, s).
    offset: Option<(f64, f64)>,
    last_seq: Option<u16>,
    last_seen_s: Option<f64>,
}

impl UnitClock {
    /// Whether a message received at `t_s` with sequence number `seq` and device time
    /// `time_ms` is to be believed; if so, it is taken in.
    pub fn admit(&mut self, t_s: f64, seq: u16, time_ms: u32) -> bool {
        use super::wearer::{OFFSET_CREEP, OFFSET_JUMP_S};
        let boot = t_s - f64::from(time_ms) / 1000.0;
        let crept = self
            .offset
            .map(|(o, at)| o + OFFSET_CREEP * (t_s - at).max(0.0));
        let reboot = self
            .last_seen_s
            .is_none_or(|last| boot >= last - REBOOT_SLACK_S);
        if let (Some(crept), Some(last_seq), Some(last_seen)) =
            (crept, self.last_seq, self.last_seen_s)
            && replayed(boot, crept, seq, last_seq, last_seen)
        {
            return false;
        }
        // The offset follows an earlier one at once, a later one on a reboot or a jump.
        let offset = match crept {
            Some(c)
                if boot < c || (boot - c > REPLAY_LATE_S && reboot) || boot - c > OFFSET_JUMP_S =>
            {
                boot
            }
            Some(c) => c,
            None => boot,
        };
        self.offset = Some((offset, t_s));
        self.last_seq = Some(seq);
        self.last_seen_s = Some(self.last_seen_s.map_or(t_s, |l| l.max(t_s)));
        true
    }
}

impl super::Station {
    /// Counts a message refused ([`trust`]) and says so in the site's alert.
    pub(super) fn refuse(&mut self, t_s: f64, why: Refusal, node: u16, src64: Option<u64>) {
        if self.refused.count(why, node, src64) {
            self.alerts.untrusted(t_s, self.trust_words());
        }
    }

    /// What was not believed, in words: for want of encryption, and for [`trust`]'s reasons.
    #[must_use]
    pub fn trust_words(&self) -> String {
        let mut parts = Vec::new();
        if self.untrusted.messages > 0 {
            parts.push(self.untrusted.summary());
        }
        if self.refused.total() > 0 {
            parts.push(self.refused.summary(|node| {
                let beacon = self.beacons.get(&node).is_some_and(|b| b.config.is_some())
                    && !self.wearers.contains_key(&node);
                if beacon {
                    self.name_of(super::alerts::Subject::Beacon(node))
                } else {
                    self.name_of(super::alerts::Subject::Wearer(node))
                }
            }));
        }
        parts.join("; ")
    }
}
