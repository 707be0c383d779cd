//! The lower bounds that order NextJob's candidates and prune its searches: when a datum can
//! be on the device's memory at the earliest, from what the channels' timelines already hold.
//! A bound is never past the arrival FindPath would find (the tests hold every bound to the
//! plain search's), so the choice does not depend on it, only the cost.

use super::{Candidate, Planner};
use crate::dcg::MemoryId;
use crate::job::BlockId;
use crate::time::SimTime;

/// One thing a datum waits for and pays on its way to the target, in nanoseconds after the
/// decision's instant: it cannot be there before max(its time, `from`) + `nanos` + bytes *
/// `nanos_per_byte`.
#[derive(Clone, Copy, Debug)]
struct Term {
    /// When the channel or medium the term is about is free at the earliest, in nanoseconds
    /// after the decision.
    from: f64,
    /// Nanoseconds at least (rounding room taken off).
    nanos: f64,
    /// Nanoseconds per byte at least.
    nanos_per_byte: f64,
}

impl Term {
    /// Returns the term of a channel or medium free at `from`, for a decision at `now`, that
    /// takes at least `seconds`, and `per_byte` seconds a byte.
    fn new(from: SimTime, now: SimTime, seconds: f64, per_byte: f64) -> Self {
        Self {
            from: after(from, now),
            nanos: seconds * 1e9,
            nanos_per_byte: per_byte * 1e9,
        }
    }

    /// Returns true when this term is no earlier than `other` for any time and bytes.
    fn covers(&self, other: &Term) -> bool {
        self.from >= other.from
            && self.nanos >= other.nanos
            && self.nanos_per_byte >= other.nanos_per_byte
    }
}

/// What of a candidate's data its bound in NextJob counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Counted {
    /// When it is ready, and the hop into the device's memory its block pays (nothing where
    /// the block is there or on its way).
    Entry,
    /// Its block, from every memory it is on or will be.
    Block,
    /// Its block and its rays.
    All,
}

/// Returns the nanoseconds from `now` to `t` (none when `t` is earlier), as a float (exact up
/// to 2^53 ns, about 104 days).
fn after(t: SimTime, now: SimTime) -> f64 {
    t.0.saturating_sub(now.0) as f64
}

/// Returns a lower bound on when `bytes` that are on a memory at `t` can be past every one
/// of `terms`, for a decision at `now`: in nanoseconds after now, each term's floor (rounding
/// room taken off each term, so the float sum stays below the rounded hops; truncation
/// rounds down).
fn latest(now: SimTime, t: SimTime, bytes: u64, terms: &[Term]) -> SimTime {
    let (t, bytes) = (after(t, now), bytes as f64);
    let latest = terms.iter().fold(0.0_f64, |latest, term| {
        latest.max(t.max(term.from) + term.nanos + bytes * term.nanos_per_byte)
    });
    SimTime(now.0.saturating_add(latest as u64))
}

/// What the bounds of one NextJob read, found as they are asked for: per memory, the terms
/// of its way to the target; per block, its bound. Its room is kept from one NextJob to the
/// next ([`Planner::queues`], [`Planner::keep_queues`]).
#[derive(Clone, Debug)]
pub(super) struct Queues {
    /// The target memory.
    target: MemoryId,
    /// The last hop of every way into the target, once a channel into it is free: the term
    /// every datum not there pays ([`Planner::entry_bound`]).
    entry: Term,
    /// By memory: where its terms lie in `terms`, once found.
    found: Vec<Option<(u32, u32)>>,
    /// The terms found.
    terms: Vec<Term>,
    /// By block not on nor bound for the target: [`Planner::block_bound`], once found.
    blocks: Vec<Option<SimTime>>,
    /// The room of [`Planner::block_bound`]: the sources whose terms are not found yet, with
    /// their floors.
    floors: Vec<(SimTime, MemoryId, SimTime)>,
}

impl Default for Queues {
    fn default() -> Self {
        Self {
            target: MemoryId(0),
            entry: Term {
                from: f64::INFINITY,
                nanos: 0.0,
                nanos_per_byte: 0.0,
            },
            found: Vec::new(),
            terms: Vec::new(),
            blocks: Vec::new(),
            floors: Vec::new(),
        }
    }
}

impl<'v> Planner<'v> {
    /// Returns when the channels into `target` are free at the earliest, for the bounds of
    /// one NextJob (those out of each memory are read as its terms are found).
    pub(super) fn queues(&self, target: MemoryId) -> Queues {
        let dcg = self.view.dcg;
        let memories = dcg.memories.len();
        let mut queues = self.queues_room.take();
        queues.target = target;
        queues.found.clear();
        queues.found.resize(memories, None);
        queues.terms.clear();
        queues.blocks.clear();
        queues.blocks.resize(self.view.residency.blocks(), None);
        let into = (dcg.waits_into(target).iter())
            .map(|&wait| self.free(wait))
            .min()
            .unwrap_or(SimTime::NEVER);
        queues.entry = self.entry_term(into, target);
        queues
    }

    /// Returns when a channel out of `from` is free at the earliest.
    fn out_free(&self, from: MemoryId) -> SimTime {
        let dcg = self.view.dcg;
        (dcg.waits_out(from).iter())
            .map(|&wait| self.free(wait))
            .min()
            .unwrap_or(SimTime::NEVER)
    }

    /// Returns the term of the hop into `target` that ends every way there, with the
    /// channels into it free at `into` at the earliest.
    fn entry_term(&self, into: SimTime, target: MemoryId) -> Term {
        let (in_latency, in_bandwidth) = self.view.dcg.inbound(target);
        let room = self.rounding_room_s();
        Term::new(into, self.view.now, in_latency - room, 1.0 / in_bandwidth)
    }

    /// Keeps the room of a NextJob's `queues` for the next.
    pub(super) fn keep_queues(&self, queues: Queues) {
        self.queues_room.replace(queues);
    }

    /// Returns a lower bound on when `bytes` that are on `from` at `t` can be on `target`:
    /// the least latency and the least seconds per byte of any path, ignoring queues.
    pub(super) fn static_bound(
        &self,
        from: MemoryId,
        t: SimTime,
        target: MemoryId,
        bytes: u64,
    ) -> SimTime {
        let (latency, per_byte) = self.view.dcg.reach(from, target);
        if latency.is_infinite() {
            return SimTime::NEVER;
        }
        let seconds = latency + bytes as f64 * per_byte - self.rounding_room_s();
        t.after(seconds.max(0.0))
    }

    /// Returns the seconds a bound gives up for the rounding of each hop to the nanosecond:
    /// half a nanosecond per hop of a way that visits every memory once, and one for the sum.
    fn rounding_room_s(&self) -> f64 {
        (self.view.dcg.memories.len() as f64 * 0.5 + 1.0) * 1e-9
    }

    /// Returns the terms of `from`'s way to the target ([`Planner::queued_bound`]), `None`
    /// when no way leads there.
    fn terms<'q>(&self, from: MemoryId, queues: &'q mut Queues) -> Option<&'q [Term]> {
        let m = from.0 as usize;
        let (start, end) = match queues.found[m] {
            Some(range) => range,
            None => {
                let range = self.find_terms(from, queues);
                queues.found[m] = Some(range);
                range
            }
        };
        (start != u32::MAX).then(|| &queues.terms[start as usize..end as usize])
    }

    /// Appends the terms of `from`'s way to the target to `queues` and returns where they lie
    /// (`u32::MAX` at both ends when no way leads there).
    fn find_terms(&self, from: MemoryId, queues: &mut Queues) -> (u32, u32) {
        let dcg = self.view.dcg;
        let (target, now) = (queues.target, self.view.now);
        let (latency, per_byte) = dcg.reach(from, target);
        if latency.is_infinite() {
            return (u32::MAX, u32::MAX);
        }
        let room = self.rounding_room_s();
        let start = queues.terms.len() as u32;
        queues.terms.extend([
            // Every way leaves `from` once a channel out of it is free...
            Term::new(self.out_free(from), now, latency - room, per_byte),
            // ...ends with a hop into the target once a channel into it is free...
            queues.entry,
        ]);
        // ...and moves the bytes on each medium it must cross once that medium is free.
        for c in dcg.crossings(from, target) {
            let free = self.medium_end[c.medium.0 as usize];
            let term = Term::new(free, now, c.latency - room, c.per_byte);
            // A term no later than another in every part never decides: left out (the
            // first hop's medium under the way's own term, the last hop's under the hop in).
            let mine = &queues.terms[start as usize..];
            if !mine.iter().any(|k| k.covers(&term)) {
                queues.terms.push(term);
            }
        }
        (start, queues.terms.len() as u32)
    }

    /// Returns a lower bound on when `bytes` that are on `from` at `t` can be on the
    /// target of `queues`: every way to it leaves `from` once a channel out of it is free,
    /// then takes at least the static bound's time, ends with a hop into the target once a
    /// channel into it is free, and moves the bytes on every medium it must cross once that
    /// medium's timeline ends ([`Dcg::crossings`]).
    ///
    /// [`Dcg::crossings`]: crate::dcg::Dcg::crossings
    pub(super) fn queued_bound(
        &self,
        from: MemoryId,
        t: SimTime,
        bytes: u64,
        queues: &mut Queues,
    ) -> SimTime {
        let now = self.view.now;
        let Some(terms) = self.terms(from, queues) else {
            return SimTime::NEVER;
        };
        latest(now, t, bytes, terms)
    }

    /// Returns a lower bound on a candidate's start on the device of `queues`' target from
    /// when it is ready and the hop into the target alone, for a block not there nor bound
    /// there: every way pays it ([`Planner::block_lower_bound`] is no earlier), and it costs
    /// no search of the block's sources.
    pub(super) fn entry_bound(&self, c: &Candidate, queues: &Queues) -> SimTime {
        let bytes = self.view.residency.block_bytes(c.block);
        c.ready
            .max(latest(self.view.now, self.view.now, bytes, &[queues.entry]))
    }

    /// Returns a lower bound on a candidate's start on the device of `queues`' target from its
    /// block alone (and when it is ready) ([`Planner::queues`]).
    pub(super) fn block_lower_bound(&self, c: &Candidate, queues: &mut Queues) -> SimTime {
        c.ready.max(self.block_bound(c.block, queues))
    }

    /// Returns a candidate's bound raised past what `counted` counts (`bound` is what it was),
    /// and what it counts then: from the entry ([`Planner::entry_bound`]) to its block's
    /// bound, and where that is no later than `free` (the device's end, where the block's
    /// bound says nothing of the key) its rays' at once; from its block to its rays.
    pub(super) fn raise(
        &self,
        c: &Candidate,
        bound: SimTime,
        counted: Counted,
        free: SimTime,
        queues: &mut Queues,
    ) -> (SimTime, Counted) {
        match counted {
            Counted::Entry => match self.block_lower_bound(c, queues) {
                block if block <= free => (self.rays_bound(c, block, queues), Counted::All),
                block => (block, Counted::Block),
            },
            Counted::Block => (self.rays_bound(c, bound, queues), Counted::All),
            Counted::All => (bound, Counted::All),
        }
    }

    /// Returns a lower bound on a candidate's start on `queues`' target from all its data:
    /// its block's and its rays' bounds.
    pub(super) fn full_bound(&self, c: &Candidate, queues: &mut Queues) -> SimTime {
        let block = self.block_lower_bound(c, queues);
        self.rays_bound(c, block, queues)
    }

    /// Returns `bound` raised to a lower bound on when the candidate's rays can all be on
    /// `queues`' target: with [`Planner::block_lower_bound`], a lower bound on its start.
    pub(super) fn rays_bound(&self, c: &Candidate, bound: SimTime, queues: &mut Queues) -> SimTime {
        let target = queues.target;
        (c.rays_from.iter())
            .filter(|&(memory, _)| memory != target)
            .fold(bound, |bound, (memory, bytes)| {
                bound.max(self.ray_bound(memory, c.ready, bytes, queues))
            })
    }

    /// Returns a lower bound on when `bytes` of rays that are on `from` at `t` can be on the
    /// target of `queues`: their arrival over the timelines along the only way there, where
    /// there is one (what a search finds), else [`Planner::queued_bound`].
    fn ray_bound(&self, from: MemoryId, t: SimTime, bytes: u64, queues: &mut Queues) -> SimTime {
        match self.view.dcg.only_path(from, queues.target) {
            Some(path) => self.along(path, t, bytes),
            None => self.queued_bound(from, t, bytes, queues),
        }
    }

    /// Returns a lower bound on when the block can be on `queues`' target: when it is there or
    /// on its way, or the least [`Planner::queued_bound`] from the memories it is on or will
    /// be (found once per NextJob: candidates on one block share it). A source whose terms
    /// are not found yet waits while those found are bounded: one whose floor
    /// ([`Planner::floor_bound`], no later than its queued bound) is no earlier than the least
    /// bound so far cannot lower it, and its terms are not found (on a cluster a block is on
    /// a dozen memories, most of them other nodes'); of the others, the least floor's first.
    pub(super) fn block_bound(&self, block: BlockId, queues: &mut Queues) -> SimTime {
        if let Some(there) = self.block_there(queues.target, block) {
            return there;
        }
        if let Some(bound) = queues.blocks[block.0 as usize] {
            return bound;
        }
        let bytes = self.view.residency.block_bytes(block);
        let mut sources = self.arrivals.sources(block);
        let bound = match sources.len() {
            // One source: nothing to leave out.
            1 => {
                let (m, t) = sources.next().expect("one source");
                self.queued_bound(m, t, bytes, queues)
            }
            _ => self.least_source_bound(block, bytes, queues),
        };
        queues.blocks[block.0 as usize] = Some(bound);
        bound
    }

    /// Returns [`Planner::block_bound`] of a block on several memories (or none), which has
    /// not been found for this NextJob. Out of line, so that the rest of the block's bound
    /// stays inlined in NextJob's loop over its candidates (inlined, this made a workstation
    /// frame's policy 1% more instructions).
    #[inline(never)]
    fn least_source_bound(&self, block: BlockId, bytes: u64, queues: &mut Queues) -> SimTime {
        let mut waiting = std::mem::take(&mut queues.floors);
        waiting.clear();
        let mut least = SimTime::NEVER;
        for (m, t) in self.arrivals.sources(block) {
            match queues.found[m.0 as usize] {
                Some(_) => least = least.min(self.queued_bound(m, t, bytes, queues)),
                None => waiting.push((self.floor_bound(m, t, bytes, queues), m, t)),
            }
        }
        if let Some(first) = (0..waiting.len()).min_by_key(|&i| waiting[i].0) {
            waiting.swap(0, first);
            for &(floor, m, t) in &waiting {
                if floor < least {
                    least = least.min(self.queued_bound(m, t, bytes, queues));
                }
            }
        }
        queues.floors = waiting;
        least
    }

    /// Returns a lower bound on [`Planner::queued_bound`] that finds no terms: the least time
    /// of any way from `from` to the target and the hop into it, with no wait to leave
    /// `from` nor on the media on the way (its terms are queued_bound's first two, the first
    /// one's wait taken off).
    pub(super) fn floor_bound(
        &self,
        from: MemoryId,
        t: SimTime,
        bytes: u64,
        queues: &Queues,
    ) -> SimTime {
        let now = self.view.now;
        let (latency, per_byte) = self.view.dcg.reach(from, queues.target);
        if latency.is_infinite() {
            return SimTime::NEVER;
        }
        let way = Term::new(now, now, latency - self.rounding_room_s(), per_byte);
        latest(now, t, bytes, &[way, queues.entry])
    }
}
