//! Blocks in transit: the one way in which pins wait on each other, and how a run gets out.
//!
//! A head's block transfer that crosses a memory other than its device's (another node's
//! main memory on the way over the LAN, its node's main memory on the way to a GPU) pins the
//! copy it brought there until its next hop lands, and that hop needs room in the next
//! memory. Every other pin is released by an event (a running job's end, a hop's landing) or
//! is a head's block on its own device's memory, whose job starts once its device and rays
//! allow; holds and unpinned blocks give way to a head's load. So when every event has been
//! handled and heads still wait for room, what they wait on is copies in transit alone, each
//! waiting for room in a memory that other copies in transit fill: a cycle of memories (two
//! nodes' main memories, each full of blocks bound for the other).
//!
//! The engine breaks such a cycle there and only there, so nothing a run that finishes
//! without it computes changes: the first device whose head waits in transit takes room in
//! the memory its next hop leads to from the copies in transit pinned there. They are
//! unpinned; the ones the hop evicts are fetched again from where the block is, as any head's
//! transfer whose source is gone is. No device before the first one has a copy in transit
//! (every copy in transit waits), so no head of an earlier device is set back, and the first
//! one's block moves one hop on each time: within its path's length it reaches its device's
//! memory and its job runs.

use crate::EngineError;
use crate::backend::Backend;
use crate::engine::Engine;
use crate::workload::Workload;
use schedulers::{BlockId, Datum, MemoryId};

/// A head's block transfer waiting in transit: the device, the transfer, and the memory its
/// next hop leads to.
struct InTransit {
    device: usize,
    transfer: usize,
    next: MemoryId,
}

impl<W: Workload, B: Backend<W>> Engine<'_, W, B> {
    /// Called when no event is pending and work is left: starts the next hop of the first
    /// head that waits in transit, taking the room from the copies in transit where it
    /// leads. Returns true if it started (the run goes on), false if no head waits in
    /// transit or its hop still cannot start (the run has stalled).
    pub(crate) fn break_transit_wait(&mut self) -> Result<bool, EngineError<W::Error>> {
        let Some(waiting) = self.first_in_transit() else {
            return Ok(false);
        };
        let dcg = &self.platform.dcg;
        for (device, rt) in dcg.devices.iter().zip(&mut self.devices) {
            let Some(head) = rt.plan.front_mut().filter(|h| h.promoted) else {
                continue;
            };
            let residency = &mut self.residency;
            head.pins.retain(|&(memory, block): &(MemoryId, BlockId)| {
                let in_transit = memory == waiting.next && memory != device.memory;
                if in_transit {
                    residency.unpin(memory, block);
                }
                !in_transit
            });
        }
        self.try_hop(waiting.device, 0, waiting.transfer)
    }

    /// Returns the first device's head whose block waits in transit: its transfer's copy is
    /// on a memory before the path's end, pinned there, and its next hop has not left.
    fn first_in_transit(&self) -> Option<InTransit> {
        let dcg = &self.platform.dcg;
        self.devices.iter().enumerate().find_map(|(d, rt)| {
            let head = rt.plan.front().filter(|h| h.promoted)?;
            let block = head.job.block;
            head.transfers.iter().enumerate().find_map(|(t, transfer)| {
                let at = *transfer.plan.path.get(transfer.hop)?;
                let channel = dcg.channel(at);
                (transfer.plan.datum == Datum::Block(block)
                    && transfer.waits()
                    && transfer.hop > 0
                    && head.pins.contains(&(channel.from, block)))
                .then_some(InTransit {
                    device: d,
                    transfer: t,
                    next: channel.to,
                })
            })
        })
    }
}
