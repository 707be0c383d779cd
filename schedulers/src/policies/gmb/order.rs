//! NextJob's order of its candidates: [`better`] (earlier data, then more work, then the
//! older candidate), and the front the search takes its candidates from, best first
//! ([`Front`]), which ranks (arrival, TExec) as one integer in that order.

use crate::time::SimTime;

/// Returns true when (arrival, TExec, index) `a` beats `b`: earlier data, then more work,
/// then the older candidate.
pub(super) fn better(a: (SimTime, f64, usize), b: (SimTime, f64, usize)) -> bool {
    (rank(a.0, a.1), a.2) < (rank(b.0, b.1), b.2)
}

/// Returns an (arrival, TExec) as one integer whose order is [`better`]'s but for the index:
/// the arrival, then the TExec in the reverse of `f64::total_cmp`'s order.
fn rank(arrival: SimTime, exec: f64) -> u128 {
    arrival_part(arrival) | u128::from(!total_order(exec))
}

/// Returns the arrival's part of a [`rank`]: its high half.
fn arrival_part(arrival: SimTime) -> u128 {
    u128::from(arrival.0) << 64
}

/// Returns `x`'s place in `f64::total_cmp`'s order, as an unsigned integer: a negative
/// value's bits all flipped, a positive one's sign bit set.
fn total_order(x: f64) -> u64 {
    let bits = x.to_bits();
    if bits >> 63 == 1 {
        !bits
    } else {
        bits | 1 << 63
    }
}

/// Returns the float whose [`total_order`] is `u`.
fn from_total_order(u: u64) -> f64 {
    f64::from_bits(if u >> 63 == 1 { u & !(1 << 63) } else { !u })
}

/// What stands for a candidate that has left the front: the last (arrival, TExec) there is.
const LEFT: u128 = u128::MAX;

/// The candidates still to be taken by one NextJob, each by its index with its bound's
/// arrival and its TExec as one integer ([`rank`]): the best is the least, the lower index
/// first among equals, which is [`better`]'s order. A raised bound overwrites its
/// candidate's; a candidate taken for good leaves. A NextJob mostly takes one or two, so the
/// best is found by a scan of every candidate and nothing is kept in order.
#[derive(Debug)]
pub(super) struct Front(Vec<u128>);

impl Front {
    /// Returns an empty front with room for `n` candidates.
    pub(super) fn with_capacity(n: usize) -> Self {
        Self(Vec::with_capacity(n))
    }

    /// Adds the next candidate (its index is the number added before it).
    pub(super) fn push(&mut self, arrival: SimTime, exec: f64) {
        self.0.push(rank(arrival, exec));
    }

    /// Sets the arrival of candidate `i`, which is on the front (its TExec stays).
    pub(super) fn set(&mut self, i: usize, arrival: SimTime) {
        self.0[i] = arrival_part(arrival) | (self.0[i] & u128::from(u64::MAX));
    }

    /// Takes candidate `i` off the front.
    pub(super) fn leave(&mut self, i: usize) {
        self.0[i] = LEFT;
    }

    /// Returns the best candidate on the front (its index, arrival and TExec), if any is left;
    /// `on(i)` says whether candidate `i` is still there, which its rank says but when it is
    /// [`LEFT`]'s (an arrival that never comes and a TExec last in the total order).
    pub(super) fn best(&self, on: impl Fn(usize) -> bool) -> Option<(usize, SimTime, f64)> {
        let (mut i, mut rank) = (0, *self.0.first()?);
        for (j, &r) in self.0.iter().enumerate().skip(1) {
            if r < rank {
                (i, rank) = (j, r);
            }
        }
        if rank == LEFT {
            i = (i..self.0.len()).find(|&i| on(i))?;
        }
        let exec = from_total_order(!(rank as u64));
        Some((i, SimTime((rank >> 64) as u64), exec))
    }
}
