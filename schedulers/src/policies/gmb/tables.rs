//! What Schedule keeps from call to call: the table of when each block is, or will be, on
//! each memory, and the room of the searches and of the bounds.

use super::bounds::Queues;
use crate::dcg::{MemoryId, SearchRoom};
use crate::job::BlockId;
use crate::scheduler::SchedulerView;
use crate::time::SimTime;

/// What Schedule keeps from one call to the next: the room of the arrival table, of the
/// searches and of the bounds.
#[derive(Clone, Debug, Default)]
pub(crate) struct Tables {
    pub(super) arrivals: Arrivals,
    /// The room FindPath's searches work in.
    pub(super) room: SearchRoom<SimTime>,
    /// The room of NextJob's bounds.
    pub(super) queues: Queues,
}

/// When each block is, or will be, on each memory, within one call of Schedule: now where
/// the residency holds it, the arrival of a load in flight or of one kept planned from an
/// earlier call, or the first load Schedule put on the timelines (whichever is earlier). A block's row is filled from the residency when the
/// planner takes in a candidate that needs it (every block the search reads is such a one),
/// and follows the loads planned after that.
#[derive(Clone, Debug, Default)]
pub(crate) struct Arrivals {
    /// Memories in the graph (the length of a row).
    memories: usize,
    /// The call the rows are for; a row filled in an earlier call is stale.
    call: u64,
    /// Per block, the call its row was last filled in.
    filled: Vec<u64>,
    /// Per block, then memory: when the block is there.
    at: Vec<Option<SimTime>>,
    /// Per block: the memories it is on or will be, with when, in the order they were found.
    sources: Vec<Vec<(MemoryId, SimTime)>>,
    /// Per block, the loads the engine keeps planned from earlier calls: (memory, arrival).
    kept: Vec<Vec<(MemoryId, SimTime)>>,
    /// The blocks with kept loads this call (the rows of `kept` to clear at the next).
    kept_blocks: Vec<BlockId>,
}

impl Arrivals {
    /// Starts a call of Schedule: every row is stale; the view's planned loads are taken in.
    pub(super) fn start(&mut self, view: &SchedulerView) {
        let memories = view.dcg.memories.len();
        let blocks = view.residency.blocks();
        if self.memories != memories || self.filled.len() != blocks {
            *self = Self {
                memories,
                filled: vec![0; blocks],
                at: vec![None; memories * blocks],
                sources: vec![Vec::new(); blocks],
                kept: vec![Vec::new(); blocks],
                kept_blocks: Vec::new(),
                call: 0,
            };
        }
        self.call += 1;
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
    }

    /// Fills the block's row from the residency, if this call has not yet: when the residency,
    /// or a load the engine keeps planned, has the block on each memory.
    pub(super) fn fill(&mut self, view: &SchedulerView, block: BlockId) {
        let b = block.0 as usize;
        if self.filled[b] == self.call {
            return;
        }
        self.filled[b] = self.call;
        let now = view.now;
        let row = &mut self.at[b * self.memories..][..self.memories];
        row.fill(None);
        let sources = &mut self.sources[b];
        sources.clear();
        for (memory, t) in view.residency.places(block, now) {
            row[memory.0 as usize] = Some(t);
            sources.push((memory, t));
        }
        // Kept loads onto memories the residency does not name join in the memories' order.
        let kept = &self.kept[b];
        if kept.iter().any(|&(m, _)| row[m.0 as usize].is_none()) {
            for &(memory, t) in kept {
                row[memory.0 as usize].get_or_insert(t.max(now));
            }
            sources.clear();
            sources.extend(
                (row.iter().enumerate()).filter_map(|(m, at)| at.map(|t| (MemoryId(m as u32), t))),
            );
        }
    }

    /// Returns the block's index, after checking that this call filled its row.
    fn filled_row(&self, block: BlockId) -> usize {
        let b = block.0 as usize;
        assert_eq!(self.filled[b], self.call, "row not filled");
        b
    }

    /// Returns when the block is on the memory, if it is or will be.
    pub(super) fn at(&self, memory: MemoryId, block: BlockId) -> Option<SimTime> {
        self.at[self.filled_row(block) * self.memories + memory.0 as usize]
    }

    /// Returns the memories the block is on or will be, with when.
    pub(super) fn sources(&self, block: BlockId) -> &[(MemoryId, SimTime)] {
        &self.sources[self.filled_row(block)]
    }

    /// Records the first planned load of the block onto the memory, landing at `t`.
    pub(super) fn plan(
        &mut self,
        view: &SchedulerView,
        memory: MemoryId,
        block: BlockId,
        t: SimTime,
    ) {
        self.fill(view, block);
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
