//! Blocks held for later plans: a planned job that is not its device's next holds its block on
//! the device's memory once the block is there or on its way, so that other loads do not evict
//! it; a load for some device's next job that finds no other room takes it, and the plan that
//! held it fetches it again.

use schedulers::dcg::Dcg;
use schedulers::scheduler::block_fetch_path;
use schedulers::{BlockId, Datum, MemoryId, Residency, TransferPlan};

use super::Devices;
use super::plans::Transfer;
use crate::workload::Workload;

impl<W: Workload> Devices<W> {
    /// Makes plan `p` of device `d` hold its block if it is a later plan (not promoted), holds
    /// nothing yet, and the block is on the device's memory or on its way there.
    pub(super) fn settle_hold(&mut self, d: usize, p: usize, dcg: &Dcg, residency: &mut Residency) {
        let memory = dcg.devices[d].memory;
        let planned = &mut self.devices[d].plan[p];
        if planned.promoted || planned.held || !residency.holds_or_awaits(memory, planned.job.block)
        {
            return;
        }
        residency.hold(memory, planned.job.block);
        planned.held = true;
    }

    /// Settles the plans that held blocks a load evicted from `memory`: each gives up its hold
    /// and fetches its block again, over the statically fastest path from where it is now.
    pub(super) fn yield_holds(
        &mut self,
        memory: MemoryId,
        evicted: &[BlockId],
        dcg: &Dcg,
        residency: &mut Residency,
    ) {
        for d in 0..self.devices.len() {
            if dcg.devices[d].memory != memory {
                continue;
            }
            for p in 0..self.devices[d].plan.len() {
                let planned = &self.devices[d].plan[p];
                let block = planned.job.block;
                if !planned.held || !evicted.contains(&block) {
                    continue;
                }
                residency.release(memory, block);
                let path = block_fetch_path(dcg, residency, block, memory);
                let fetch = Transfer::new(TransferPlan {
                    datum: Datum::Block(block),
                    path,
                });
                let planned = &mut self.devices[d].plan[p];
                planned.held = false;
                // Replaced in place: events name transfers by their index in the list. One
                // on a channel (the block came by another transfer) carries on to the memory.
                match planned
                    .transfers
                    .iter()
                    .position(|t| t.plan.datum == Datum::Block(block))
                {
                    Some(i) if planned.transfers[i].in_flight => {}
                    Some(i) => {
                        self.prefetches.abandoned(&planned.transfers[i]);
                        planned.transfers[i] = fetch;
                        planned.wait(i);
                    }
                    None => planned.push_transfer(fetch),
                }
            }
        }
    }
}
