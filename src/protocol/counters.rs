//! One counter type for the decoder's statistics: how many were accepted of each kind and
//! rejected for each reason (frames by [`super::xbee::FrameKind`] and
//! [`super::xbee::Reject`], messages by [`super::pns::MessageKind`] and
//! [`super::pns::MessageError`]).

use std::marker::PhantomData;

/// Slots per side: more than any kind or reason list has.
const SLOTS: usize = 16;

/// A kind or reason that is counted: a closed list, each with its index in it.
pub trait Counted: Copy + 'static {
    /// Every value, in index order.
    const ALL: &'static [Self];
    /// The value's index in [`Self::ALL`].
    fn index(self) -> usize;
}

/// Accepted counts by kind `A`, rejected counts by reason `R`.
pub struct Counters<A, R> {
    accepted: [u64; SLOTS],
    rejected: [u64; SLOTS],
    kinds: PhantomData<(A, R)>,
}

impl<A, R> Clone for Counters<A, R> {
    fn clone(&self) -> Self {
        Self {
            accepted: self.accepted,
            rejected: self.rejected,
            kinds: PhantomData,
        }
    }
}

impl<A, R> Default for Counters<A, R> {
    fn default() -> Self {
        Self {
            accepted: [0; SLOTS],
            rejected: [0; SLOTS],
            kinds: PhantomData,
        }
    }
}

impl<A, R> PartialEq for Counters<A, R> {
    fn eq(&self, other: &Self) -> bool {
        self.accepted == other.accepted && self.rejected == other.rejected
    }
}

impl<A, R> Eq for Counters<A, R> {}

impl<A: Counted + std::fmt::Debug, R: Counted + std::fmt::Debug> std::fmt::Debug
    for Counters<A, R>
{
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let accepted: Vec<_> = A::ALL.iter().map(|k| (k, self.accepted(*k))).collect();
        let rejected: Vec<_> = R::ALL.iter().map(|r| (r, self.rejected(*r))).collect();
        f.debug_struct("Counters")
            .field("accepted", &accepted)
            .field("rejected", &rejected)
            .finish()
    }
}

impl<A: Counted, R: Counted> Counters<A, R> {
    const FITS: () = assert!(A::ALL.len() <= SLOTS && R::ALL.len() <= SLOTS);

    /// Accepted of one kind.
    #[must_use]
    pub fn accepted(&self, kind: A) -> u64 {
        let () = Self::FITS;
        self.accepted[kind.index()]
    }

    /// Rejected for one reason.
    #[must_use]
    pub fn rejected(&self, reason: R) -> u64 {
        self.rejected[reason.index()]
    }

    /// All accepted.
    #[must_use]
    pub fn accepted_total(&self) -> u64 {
        self.accepted.iter().sum()
    }

    /// All rejected.
    #[must_use]
    pub fn rejected_total(&self) -> u64 {
        self.rejected.iter().sum()
    }

    /// Counts one accepted.
    pub fn count_accepted(&mut self, kind: A) {
        let () = Self::FITS;
        self.accepted[kind.index()] += 1;
    }

    /// Counts one rejected.
    pub fn count_rejected(&mut self, reason: R) {
        self.rejected[reason.index()] += 1;
    }

    /// Adds `other` into `self`.
    pub fn add(&mut self, other: &Self) {
        for (a, b) in self.accepted.iter_mut().zip(other.accepted) {
            *a += b;
        }
        for (a, b) in self.rejected.iter_mut().zip(other.rejected) {
            *a += b;
        }
    }
}

macro_rules! counted {
    ($($t:ty),*) => {$(
        impl Counted for $t {
            const ALL: &'static [Self] = &<$t>::ALL;
            fn index(self) -> usize {
                self as usize
            }
        }
    )*};
}

counted!(
    super::xbee::FrameKind,
    super::xbee::Reject,
    super::pns::MessageKind,
    super::pns::MessageError
);
