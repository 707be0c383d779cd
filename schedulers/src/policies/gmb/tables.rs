//! What Schedule keeps from call to call: the table of when each block is, or will be, on
//! each memory, and the room of the searches and of the bounds.

use super::bounds::Queues;
use crate::dcg::{MemoryId, SearchRoom};
use crate::job::BlockId;
use crate::scheduler::SchedulerView;
use crate::time::SimTime;

/// What Schedule keeps from one call to the next: the arrival table (its rows that still
/// hold), the room of the searches and of the bounds, and which devices' last plans had
/// prefetches.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tables {
    pub(super) arrivals: Arrivals,
    /// The room FindPath's searches work in.
    pub(super) room: SearchRoom<SimTime>,
    /// The room of NextJob's bounds.
    pub(super) queues: Queues,
    /// Per device, whether the last plan Schedule gave it had prefetches: one whose last plan
    /// had none has none left that a plan would drop ([`Planner::into_plans`]).
    ///
    /// [`Planner::into_plans`]: super::Planner::into_plans
    pub(super) prefetching: Vec<bool>,
}

/// When each block is, or will be, on each memory, within one call of Schedule: now where
/// the residency holds it, the arrival of a load in flight or of one kept planned from an
/// earlier call, or the first load Schedule put on the timelines (whichever is earlier).
///
/// A block's row is taken in when the planner takes in a candidate that needs it (every block
/// the search reads is such a one), and follows the loads planned after that. Rows hold times
/// before the call's instant is applied (a block that is there: zero; one on its way: its
/// arrival), so a row built in an earlier call still holds while the block's slots in the
/// residency ([`Residency::version`]) and its kept loads are as they were and no call has
/// planned a load of it since; only the others are built again.
///
/// [`Residency::version`]: crate::Residency::version
#[derive(Clone, Debug, Default)]
pub(crate) struct Arrivals {
    /// Memories in the graph (the length of a row).
    memories: usize,
    /// The call the rows are for.
    call: u64,
    /// The call's instant, applied as rows are read.
    now: SimTime,
    /// Per block, the call that last took its row in.
    filled: Vec<u64>,
    /// Per block, the residency's version of the block its row was built from (`None`: to be
    /// built again).
    built: Vec<Option<u64>>,
    /// Per block, then memory: when the block is there.
    at: Vec<Option<SimTime>>,
    /// Per block: the memories it is on or will be, with when, in the memories' order, then
    /// those of the loads planned since.
    sources: Vec<Vec<(MemoryId, SimTime)>>,
    /// Per block, the loads the engine keeps planned from earlier calls: (memory, arrival),
    /// this call's and the last call's.
    kept: Vec<Vec<(MemoryId, SimTime)>>,
    kept_before: Vec<Vec<(MemoryId, SimTime)>>,
    /// The blocks with kept loads this call and the last.
    kept_blocks: Vec<BlockId>,
    kept_blocks_before: Vec<BlockId>,
    /// The blocks whose rows this call's planned loads changed.
    planned: Vec<BlockId>,
}

impl Arrivals {
    /// Starts a call of Schedule: the view's planned loads are taken in, and the rows they
    /// or the last call's planned loads change are to be built again.
    pub(super) fn start(&mut self, view: &SchedulerView) {
        let memories = view.dcg.memories.len();
        let blocks = view.residency.blocks();
        if self.memories != memories || self.filled.len() != blocks {
            *self = Self {
                memories,
                filled: vec![0; blocks],
                built: vec![None; blocks],
                at: vec![None; memories * blocks],
                sources: vec![Vec::new(); blocks],
                kept: vec![Vec::new(); blocks],
                kept_before: vec![Vec::new(); blocks],
                ..Self::default()
            };
        }
        self.call += 1;
        self.now = view.now;
        for block in self.planned.drain(..) {
            self.built[block.0 as usize] = None;
        }
        std::mem::swap(&mut self.kept, &mut self.kept_before);
        std::mem::swap(&mut self.kept_blocks, &mut self.kept_blocks_before);
        for block in self.kept_blocks.drain(..) {
            self.kept[block.0 as usize].clear();
        }
        for load in view.planned_loads {
            let row = &mut self.kept[load.block.0 as usize];
            if row.is_empty() {
                self.kept_blocks.push(load.block);
            }
            // A later load of the same block to the same memory replaces an earlier one.
            match row.iter_mut().find(|(m, _)| *m == load.memory) {
                Some(slot) => slot.1 = load.arrival,
                None => row.push((load.memory, load.arrival)),
            }
        }
        for block in self.kept_blocks.iter().chain(&self.kept_blocks_before) {
            let b = block.0 as usize;
            if self.kept[b] != self.kept_before[b] {
                self.built[b] = None;
            }
        }
    }

    /// Takes in the block's row, if this call has not yet: the one built in an earlier call
    /// where it still holds, else built from the residency and the loads the engine keeps
    /// planned.
    pub(super) fn fill(&mut self, view: &SchedulerView, block: BlockId) {
        let b = block.0 as usize;
        if self.filled[b] == self.call {
            return;
        }
        self.filled[b] = self.call;
        let version = view.residency.version(block);
        if self.built[b] == Some(version) {
            return;
        }
        self.built[b] = Some(version);
        let row = &mut self.at[b * self.memories..][..self.memories];
        row.fill(None);
        let sources = &mut self.sources[b];
        sources.clear();
        // Times before the instant: a block that is there at zero.
        for (memory, t) in view.residency.places(block, SimTime::ZERO) {
            row[memory.0 as usize] = Some(t);
            sources.push((memory, t));
        }
        // Kept loads onto memories the residency does not name join in the memories' order.
        let kept = &self.kept[b];
        if kept.iter().any(|&(m, _)| row[m.0 as usize].is_none()) {
            for &(memory, t) in kept {
                row[memory.0 as usize].get_or_insert(t);
            }
            sources.clear();
            sources.extend(
                (row.iter().enumerate()).filter_map(|(m, at)| at.map(|t| (MemoryId(m as u32), t))),
            );
        }
    }

    /// Returns the block's index, after checking that this call took its row in.
    fn filled_row(&self, block: BlockId) -> usize {
        let b = block.0 as usize;
        assert_eq!(self.filled[b], self.call, "row not filled");
        b
    }

    /// Returns when the block is on the memory, if it is or will be.
    pub(super) fn at(&self, memory: MemoryId, block: BlockId) -> Option<SimTime> {
        let at = self.at[self.filled_row(block) * self.memories + memory.0 as usize];
        at.map(|t| t.max(self.now))
    }

    /// Returns the memories the block is on or will be, with when.
    pub(super) fn sources(
        &self,
        block: BlockId,
    ) -> impl ExactSizeIterator<Item = (MemoryId, SimTime)> + '_ {
        let now = self.now;
        (self.sources[self.filled_row(block)].iter()).map(move |&(m, t)| (m, t.max(now)))
    }

    /// Records the first planned load of the block onto the memory, landing at `t` (no
    /// earlier than the call's instant, so that the earlier of it and a time before the
    /// instant applied is the earlier of the two times).
    pub(super) fn plan(
        &mut self,
        view: &SchedulerView,
        memory: MemoryId,
        block: BlockId,
        t: SimTime,
    ) {
        assert!(t >= self.now, "a load planned before the call's instant");
        self.fill(view, block);
        self.planned.push(block);
        let b = block.0 as usize;
        let slot = &mut self.at[b * self.memories + memory.0 as usize];
        let at = slot.map_or(t, |there| there.min(t));
        *slot = Some(at);
        let sources = &mut self.sources[b];
        match sources.iter_mut().find(|(m, _)| *m == memory) {
            Some(entry) => entry.1 = at,
            None => sources.push((memory, at)),
        }
    }
}
