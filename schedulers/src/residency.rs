//! Which blocks each memory holds, and which are on their way: capacity, least-recently-used
//! eviction, pins and holds. The engine changes it; schedulers read it.
//!
//! A pin (a running job's block, the block of a device's next job) is never evicted. A hold
//! (the block of a planned job further down its device's list) is evicted only by a load
//! that yields it ([`Residency::reserve_yielding`]): the next job of some device needs the
//! room, and a plan that cannot get room gives up what it holds rather than deadlock.

use std::sync::atomic::{AtomicU64, Ordering};

use crate::dcg::{Dcg, MemoryId};
use crate::job::BlockId;
use crate::time::SimTime;

/// One block's state in one memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Slot {
    /// Not there.
    Absent,
    /// On its way, expected at the given time; its bytes are already reserved.
    Arriving(SimTime),
    /// There.
    Resident,
}

/// Residency of every block in every memory.
#[derive(Clone, Debug)]
pub struct Residency {
    block_bytes: Vec<u64>,
    capacity: Vec<u64>,
    used: Vec<u64>,
    peak: Vec<u64>,
    slots: Vec<Vec<Slot>>,
    /// Per block, a bit per memory whose slot is not [`Slot::Absent`] (`words` words a
    /// block): the memories a block is on or bound for, without a look at every memory.
    places: Vec<u64>,
    /// Words of `places` per block.
    words: usize,
    /// Per block, [`Residency::version`].
    versions: Vec<u64>,
    pins: Vec<Vec<u32>>,
    holds: Vec<Vec<u32>>,
    last_use: Vec<Vec<u64>>,
    clock: u64,
}

/// Returns a version no residency has used: versions are drawn from one counter for the
/// process.
fn fresh_version() -> u64 {
    static NEXT: AtomicU64 = AtomicU64::new(0);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// A load that cannot start: every block in the memory is pinned and it has no room.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NoRoom;

impl Residency {
    /// Returns the residency at the start of a frame: every block on its homes (the disks
    /// [`Dcg::homes`] names), nothing else.
    pub fn new(dcg: &Dcg, block_bytes: Vec<u64>) -> Self {
        let blocks = block_bytes.len();
        let memories = dcg.memories.len();
        let words = memories.div_ceil(64);
        let mut residency = Self {
            capacity: dcg.memories.iter().map(|m| m.capacity).collect(),
            used: vec![0; memories],
            peak: vec![0; memories],
            slots: vec![vec![Slot::Absent; blocks]; memories],
            places: vec![0; blocks * words],
            words,
            versions: vec![fresh_version(); blocks],
            pins: vec![vec![0; blocks]; memories],
            holds: vec![vec![0; blocks]; memories],
            last_use: vec![vec![0; blocks]; memories],
            clock: 0,
            block_bytes,
        };
        for b in 0..blocks as u32 {
            for home in dcg.homes(b) {
                residency.set(home.0 as usize, b as usize, Slot::Resident);
            }
        }
        residency
    }

    /// Writes one slot, its bit in `places` and the block's version.
    fn set(&mut self, m: usize, b: usize, slot: Slot) {
        self.slots[m][b] = slot;
        self.versions[b] = fresh_version();
        let (word, bit) = (b * self.words + m / 64, 1_u64 << (m % 64));
        match slot {
            Slot::Absent => self.places[word] &= !bit,
            _ => self.places[word] |= bit,
        }
    }

    /// Returns the memories that hold the block or await it, in the order of their ids, with
    /// [`Residency::there_by`]'s time at `now`.
    pub fn places(
        &self,
        block: BlockId,
        now: SimTime,
    ) -> impl Iterator<Item = (MemoryId, SimTime)> {
        let row = &self.places[block.0 as usize * self.words..][..self.words];
        row.iter().enumerate().flat_map(move |(w, &word)| {
            let mut bits = word;
            std::iter::from_fn(move || {
                (bits != 0).then(|| {
                    let m = w * 64 + bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let memory = MemoryId(m as u32);
                    let at = self
                        .there_by(memory, block, now)
                        .expect("a place is not absent");
                    (memory, at)
                })
            })
        })
    }

    /// Returns a number that changes whenever one of the block's slots (in any memory)
    /// changes: two residencies, or two states of one, that differ in a block's slots never
    /// share its version, so what is worked out from a block's slots holds while its version
    /// does.
    pub fn version(&self, block: BlockId) -> u64 {
        self.versions[block.0 as usize]
    }

    /// Returns a block's bytes.
    pub fn block_bytes(&self, block: BlockId) -> u64 {
        self.block_bytes[block.0 as usize]
    }

    /// Returns the number of blocks.
    pub fn blocks(&self) -> usize {
        self.block_bytes.len()
    }

    /// Returns true when the memory holds the block now.
    pub fn holds(&self, memory: MemoryId, block: BlockId) -> bool {
        self.slots[memory.0 as usize][block.0 as usize] == Slot::Resident
    }

    /// Returns when the block is expected in the memory if a load is on its way.
    pub fn arriving(&self, memory: MemoryId, block: BlockId) -> Option<SimTime> {
        match self.slots[memory.0 as usize][block.0 as usize] {
            Slot::Arriving(t) => Some(t),
            _ => None,
        }
    }

    /// Returns when the block is in the memory, as seen at `now`: now if it is there, when
    /// its load lands (no earlier than now) if one is on its way, `None` otherwise.
    pub fn there_by(&self, memory: MemoryId, block: BlockId, now: SimTime) -> Option<SimTime> {
        match self.slots[memory.0 as usize][block.0 as usize] {
            Slot::Resident => Some(now),
            Slot::Arriving(t) => Some(t.max(now)),
            Slot::Absent => None,
        }
    }

    /// Returns true when the memory holds the block or a copy of it is on its way there.
    pub fn holds_or_awaits(&self, memory: MemoryId, block: BlockId) -> bool {
        self.holds(memory, block) || self.arriving(memory, block).is_some()
    }

    /// Returns the memories that hold the block now.
    pub fn holders(&self, block: BlockId) -> Vec<MemoryId> {
        (self.places(block, SimTime::ZERO))
            .map(|(m, _)| m)
            .filter(|&m| self.holds(m, block))
            .collect()
    }

    /// Returns the bytes of blocks held or on their way in a memory.
    pub fn used(&self, memory: MemoryId) -> u64 {
        self.used[memory.0 as usize]
    }

    /// Returns the bytes a memory can still take without evicting anything.
    pub fn free(&self, memory: MemoryId) -> u64 {
        self.capacity[memory.0 as usize].saturating_sub(self.used[memory.0 as usize])
    }

    /// Returns the most bytes a memory ever held or reserved.
    pub fn peak(&self, memory: MemoryId) -> u64 {
        self.peak[memory.0 as usize]
    }

    /// Returns true when the block is pinned in the memory.
    pub fn is_pinned(&self, memory: MemoryId, block: BlockId) -> bool {
        self.pins[memory.0 as usize][block.0 as usize] > 0
    }

    /// Pins a block in a memory (held or arriving): it will not be evicted until unpinned.
    pub fn pin(&mut self, memory: MemoryId, block: BlockId) {
        self.pins[memory.0 as usize][block.0 as usize] += 1;
    }

    /// Releases one pin.
    pub fn unpin(&mut self, memory: MemoryId, block: BlockId) {
        let pins = &mut self.pins[memory.0 as usize][block.0 as usize];
        assert!(*pins > 0, "unpin of an unpinned block");
        *pins -= 1;
    }

    /// Returns true when a planned job holds the block in the memory.
    pub fn is_held(&self, memory: MemoryId, block: BlockId) -> bool {
        self.holds[memory.0 as usize][block.0 as usize] > 0
    }

    /// Holds a block in a memory (held or arriving) for a planned job: only a load that
    /// yields holds evicts it.
    pub fn hold(&mut self, memory: MemoryId, block: BlockId) {
        self.holds[memory.0 as usize][block.0 as usize] += 1;
    }

    /// Releases one hold.
    pub fn release(&mut self, memory: MemoryId, block: BlockId) {
        let holds = &mut self.holds[memory.0 as usize][block.0 as usize];
        assert!(*holds > 0, "release of a block not held");
        *holds -= 1;
    }

    /// Marks a use of the block in the memory, for LRU.
    pub fn touch(&mut self, memory: MemoryId, block: BlockId) {
        self.clock += 1;
        self.last_use[memory.0 as usize][block.0 as usize] = self.clock;
    }

    /// Reserves room for a block about to arrive at `arrival`, evicting least recently used
    /// blocks neither pinned nor held as needed; returns the evicted blocks, or [`NoRoom`]
    /// (and changes nothing).
    pub fn reserve(
        &mut self,
        memory: MemoryId,
        block: BlockId,
        arrival: SimTime,
    ) -> Result<Vec<BlockId>, NoRoom> {
        self.reserve_evicting(memory, block, arrival, false)
    }

    /// [`Residency::reserve`], evicting held blocks too once no other is left (least
    /// recently used first among each): the evicted blocks' holds are the caller's to settle.
    pub fn reserve_yielding(
        &mut self,
        memory: MemoryId,
        block: BlockId,
        arrival: SimTime,
    ) -> Result<Vec<BlockId>, NoRoom> {
        self.reserve_evicting(memory, block, arrival, true)
    }

    fn reserve_evicting(
        &mut self,
        memory: MemoryId,
        block: BlockId,
        arrival: SimTime,
        yielding: bool,
    ) -> Result<Vec<BlockId>, NoRoom> {
        let m = memory.0 as usize;
        let bytes = self.block_bytes(block);
        debug_assert_eq!(
            self.slots[m][block.0 as usize],
            Slot::Absent,
            "reserve of a block already there"
        );
        // Unheld blocks first, then (yielding) held ones, each least recently used first.
        let mut evictable: Vec<(bool, u64, u32)> = (0..self.block_bytes.len())
            .filter(|&b| self.slots[m][b] == Slot::Resident && self.pins[m][b] == 0)
            .map(|b| (self.holds[m][b] > 0, self.last_use[m][b], b as u32))
            .filter(|&(held, _, _)| yielding || !held)
            .collect();
        evictable.sort_unstable();
        let mut free = self.capacity[m].saturating_sub(self.used[m]);
        let mut evicted = Vec::new();
        for &(_, _, b) in &evictable {
            if free >= bytes {
                break;
            }
            free += self.block_bytes[b as usize];
            evicted.push(BlockId(b));
        }
        if free < bytes {
            return Err(NoRoom);
        }
        for &b in &evicted {
            self.set(m, b.0 as usize, Slot::Absent);
            self.used[m] -= self.block_bytes(b);
        }
        self.set(m, block.0 as usize, Slot::Arriving(arrival));
        self.used[m] += bytes;
        self.peak[m] = self.peak[m].max(self.used[m]);
        Ok(evicted)
    }

    /// Moves an arriving block's expected arrival to `at` if it was expected earlier: a load
    /// running late on real devices is still on its way.
    pub fn postpone(&mut self, memory: MemoryId, block: BlockId, at: SimTime) {
        let (m, b) = (memory.0 as usize, block.0 as usize);
        if let Slot::Arriving(t) = self.slots[m][b]
            && at > t
        {
            self.set(m, b, Slot::Arriving(at));
        }
    }

    /// Gives up a block on its way: its room is free again.
    pub fn cancel(&mut self, memory: MemoryId, block: BlockId) {
        let m = memory.0 as usize;
        assert!(
            matches!(self.slots[m][block.0 as usize], Slot::Arriving(_)),
            "cancel of a block not on its way"
        );
        self.set(m, block.0 as usize, Slot::Absent);
        self.used[m] -= self.block_bytes[block.0 as usize];
    }

    /// A memory lost to a fault: it holds nothing, awaits nothing and takes nothing from now
    /// on. Pins and holds stay counted, for their owners to release.
    pub fn lose(&mut self, memory: MemoryId) {
        let m = memory.0 as usize;
        for b in 0..self.block_bytes.len() {
            if self.slots[m][b] != Slot::Absent {
                self.set(m, b, Slot::Absent);
            }
        }
        self.used[m] = 0;
        self.capacity[m] = 0;
    }

    /// Turns an arriving block into a resident one.
    pub fn land(&mut self, memory: MemoryId, block: BlockId) {
        let (m, b) = (memory.0 as usize, block.0 as usize);
        assert!(
            matches!(self.slots[m][b], Slot::Arriving(_)),
            "land of a block not on its way"
        );
        self.set(m, b, Slot::Resident);
        self.touch(memory, block);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::{BLOCKS, Fixture, mix, preload};

    /// Every block's places, worked out afresh from each memory's slot.
    fn plain_places(
        residency: &Residency,
        memories: usize,
        now: SimTime,
    ) -> Vec<Vec<(MemoryId, SimTime)>> {
        (0..BLOCKS)
            .map(|b| {
                (0..memories as u32)
                    .filter_map(|m| {
                        let memory = MemoryId(m);
                        residency
                            .there_by(memory, BlockId(b), now)
                            .map(|t| (memory, t))
                    })
                    .collect()
            })
            .collect()
    }

    /// Runs `steps` random loads, landings, cancels, postponements and losses on the
    /// preloaded residency of `devices` devices, and holds every block's places to its
    /// slots, and its version to them: a block whose slots changed has a new version.
    fn places_and_versions_follow_the_slots(devices: usize, steps: u64) {
        let dcg = Fixture::new(devices, 0).dcg;
        let memories = dcg.memories.len();
        let mut residency = preload(&dcg);
        let mut before = plain_places(&residency, memories, SimTime::ZERO);
        let mut versions: Vec<u64> = (0..BLOCKS).map(|b| residency.version(BlockId(b))).collect();
        let mut changed = 0;
        for step in 0..steps {
            let now = SimTime(step * 10);
            let r = mix(step);
            let memory = MemoryId((r % memories as u64) as u32);
            let block = BlockId(((r >> 8) % u64::from(BLOCKS)) as u32);
            let there = residency.there_by(memory, block, now);
            match (there.is_some(), residency.holds(memory, block), r >> 20 & 3) {
                (false, _, _) => {
                    if residency.reserve(memory, block, now.after(1e-6)).is_ok() {
                        changed += 1;
                    }
                }
                (true, false, 0) => residency.cancel(memory, block),
                (true, false, 1) => residency.postpone(memory, block, now.after(2e-6)),
                (true, false, _) => residency.land(memory, block),
                (true, true, _) => {}
            }
            if step % 997 == 996 {
                residency.lose(memory);
            }
            let places: Vec<Vec<_>> = (0..BLOCKS)
                .map(|b| residency.places(BlockId(b), now).collect())
                .collect();
            assert_eq!(
                places,
                plain_places(&residency, memories, now),
                "step {step}"
            );
            let after = plain_places(&residency, memories, SimTime::ZERO);
            for b in 0..BLOCKS {
                let version = residency.version(BlockId(b));
                let b = b as usize;
                if after[b] != before[b] {
                    assert_ne!(version, versions[b], "step {step}: block {b} changed");
                }
                versions[b] = version;
            }
            before = after;
        }
        assert!(changed > 100, "the steps load blocks ({changed})");
    }

    #[test]
    fn places_name_the_memories_each_block_is_on_or_bound_for() {
        places_and_versions_follow_the_slots(6, 4000);
    }

    #[test]
    fn places_hold_past_64_memories() {
        let memories = Fixture::new(100, 0).dcg.memories.len();
        assert!(memories > 64, "{memories} memories");
        places_and_versions_follow_the_slots(100, 1500);
    }

    #[test]
    fn residencies_never_share_a_version() {
        let dcg = Fixture::new(6, 0).dcg;
        let (a, b) = (preload(&dcg), preload(&dcg));
        for block in 0..BLOCKS {
            assert_ne!(a.version(BlockId(block)), b.version(BlockId(block)));
        }
    }
}
