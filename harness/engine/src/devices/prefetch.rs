//! Prefetches: block transfers a policy asks for ahead of jobs that do not exist yet (job
//! prediction), and planned jobs' block transfers that leave ahead of their job. A policy's
//! prefetches run after every planned job's transfers, each evicting the least recently used
//! block no plan holds; the ledger counts what became of every prefetch and the bytes of those
//! that no job used.

use std::collections::BTreeMap;

use serde::Serialize;

use schedulers::dcg::{ComputeDevice, Dcg};
use schedulers::{BlockId, Datum, DeviceId, MemoryId, Residency, SimTime, TransferPlan};

use super::Devices;
use super::hops::Leaving;
use super::plans::Transfer;
use crate::backend::Cargo;
use crate::events::Event;
use crate::media::Media;
use crate::workload::Workload;

/// A block transfer to a device's memory for a job the policy expects.
#[derive(Debug)]
pub(super) struct Prefetch {
    /// Its id, unique in the run.
    pub(super) id: u64,
    /// The block and its path (with the bytes its hops have moved so far).
    pub(super) transfer: Transfer,
}

/// What became of a run's prefetches. Every prefetch issued either arrived or was dropped
/// (`issued = arrived + never_started + dropped`), and every one that arrived was used, evicted
/// unused or left unused (`arrived = used + evicted_unused + unused_at_end`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct PrefetchCounts {
    /// Prefetches the engine took on: a policy's (a block already on, or bound for, the
    /// device's memory is not prefetched), and planned jobs' block transfers that left while
    /// their job was not its device's next or the device ran another.
    pub issued: u64,
    /// Prefetches that brought their block to the device's memory.
    pub arrived: u64,
    /// Of those, the ones whose block a job then used there.
    pub used: u64,
    /// Of those, the ones whose block was evicted before any job used it.
    pub evicted_unused: u64,
    /// Of those, the ones whose block no job had used when the frame ended.
    pub unused_at_end: u64,
    /// Prefetches dropped before they moved a byte: replaced by a later plan, their source
    /// evicted, their block brought by another transfer, or the frame ended.
    pub never_started: u64,
    /// Prefetches dropped after moving some bytes: their source evicted part way, or their
    /// block brought the rest of the way by another transfer.
    pub dropped: u64,
}

/// What became of prefetched blocks.
#[derive(Debug, Default)]
pub(super) struct PrefetchLedger {
    next_id: u64,
    /// Blocks a prefetch landed where no job has used them yet: bytes its hops moved.
    unused: BTreeMap<(MemoryId, BlockId), u64>,
    wasted: u64,
    counts: PrefetchCounts,
}

impl PrefetchLedger {
    /// Returns the id of a new prefetch of a policy's, and counts it.
    fn next_id(&mut self) -> u64 {
        self.next_id += 1;
        self.counts.issued += 1;
        self.next_id
    }

    /// A planned job's block transfer left ahead of its job.
    pub(super) fn issue_ahead(&mut self) {
        self.counts.issued += 1;
    }

    /// A prefetch brought its block to the memory, its hops having moved `moved` bytes.
    pub(super) fn arrived(&mut self, memory: MemoryId, block: BlockId, moved: u64) {
        self.unused.insert((memory, block), moved);
        self.counts.arrived += 1;
    }

    /// A planned job's block transfer is replaced or sent another way: if it had left ahead
    /// of its job and not arrived, it is dropped.
    pub(super) fn abandoned(&mut self, transfer: &Transfer) {
        if transfer.ahead && !transfer.arrived() {
            self.dropped(transfer.moved);
        }
    }

    /// A prefetch was dropped before it arrived, its hops having moved `moved` bytes.
    pub(super) fn dropped(&mut self, moved: u64) {
        if moved == 0 {
            self.counts.never_started += 1;
        } else {
            self.counts.dropped += 1;
        }
    }

    /// A job used the block on the memory: a prefetch that brought it paid off.
    pub(super) fn used(&mut self, memory: MemoryId, block: BlockId) {
        if self.unused.remove(&(memory, block)).is_some() {
            self.counts.used += 1;
        }
    }

    /// The block left the memory: if a prefetch brought it and no job used it, it was wasted.
    pub(super) fn evicted(&mut self, memory: MemoryId, block: BlockId) {
        if let Some(bytes) = self.unused.remove(&(memory, block)) {
            self.wasted += bytes;
            self.counts.evicted_unused += 1;
        }
    }

    /// Returns the wasted bytes, counting the prefetched blocks still unused at the frame's
    /// end, and the counts, with `left` (the bytes each prefetch still queued had moved).
    pub(super) fn finish(&mut self, left: impl Iterator<Item = u64>) -> (u64, PrefetchCounts) {
        left.for_each(|moved| self.dropped(moved));
        self.counts.unused_at_end = self.unused.len() as u64;
        let wasted = self.wasted + std::mem::take(&mut self.unused).values().sum::<u64>();
        (wasted, self.counts)
    }
}

/// What trying a device's prefetch came to.
pub(crate) enum PrefetchStep {
    /// Nothing changed; the next prefetch to try is at this position.
    Next(usize),
    /// The prefetch moved on without a hop (its hop was moot, or it was dropped); the next to
    /// try is at this position.
    Changed(usize),
    /// Its hop leaves now; once the loop has put it on its channel,
    /// [`Devices::prefetch_left`] notes it.
    Leaves(Leaving),
}

impl<W: Workload> Devices<W> {
    /// Replaces the device's prefetches that have not left with `plans` (checked against the
    /// contract). A prefetch of a block already there, or on its way there, is dropped.
    pub(super) fn replace_prefetches(
        &mut self,
        device: &ComputeDevice,
        plans: Vec<TransferPlan>,
        residency: &Residency,
    ) {
        let d = device.id.0 as usize;
        let replaced = self.devices[d]
            .prefetch
            .iter()
            .filter(|p| !p.transfer.started())
            .count();
        self.prefetches.counts.never_started += replaced as u64;
        self.devices[d].prefetch.retain(|p| p.transfer.started());
        for plan in plans {
            let Datum::Block(block) = plan.datum else {
                unreachable!("the contract was checked: only blocks are prefetched")
            };
            if residency.holds_or_awaits(device.memory, block) {
                continue;
            }
            let id = self.prefetches.next_id();
            self.devices[d].prefetch.push(Prefetch {
                id,
                transfer: Transfer::new(plan),
            });
        }
    }

    /// Tries prefetch `i` of device `d` at `now`: its hop leaves if it can (room reserved
    /// where it lands), is done at once if the block is there already, or the prefetch is
    /// dropped if its source copy is gone. Returns `None` past the device's last prefetch.
    pub(crate) fn prefetch_step(
        &mut self,
        d: usize,
        i: usize,
        now: SimTime,
        dcg: &Dcg,
        residency: &mut Residency,
        media: &Media,
    ) -> Option<PrefetchStep> {
        let prefetch = self.devices[d].prefetch.get(i)?;
        let transfer = &prefetch.transfer;
        if transfer.in_flight {
            return Some(PrefetchStep::Next(i + 1));
        }
        let Datum::Block(block) = transfer.plan.datum else {
            unreachable!("only blocks are prefetched")
        };
        let channel = transfer.plan.path[transfer.hop];
        let (from, to) = {
            let c = dcg.channel(channel);
            (c.from, c.to)
        };
        if residency.holds(to, block) {
            // Already there (another transfer brought it): this hop is done.
            let prefetch = &mut self.devices[d].prefetch[i];
            prefetch.transfer.hop += 1;
            if prefetch.transfer.arrived() {
                let done = self.devices[d].prefetch.remove(i);
                self.prefetches.dropped(done.transfer.moved);
                return Some(PrefetchStep::Changed(i));
            }
            return Some(PrefetchStep::Changed(i + 1));
        }
        if !residency.holds(from, block) {
            if residency.arriving(from, block).is_some() {
                return Some(PrefetchStep::Next(i + 1));
            }
            // Its source copy was evicted: the prefetch is given up.
            let dropped = self.devices[d].prefetch.remove(i);
            self.prefetches.wasted += dropped.transfer.moved;
            self.prefetches.dropped(dropped.transfer.moved);
            return Some(PrefetchStep::Changed(i));
        }
        let bytes = residency.block_bytes(block);
        if residency.arriving(to, block).is_some() || !self.channel_ready(channel, dcg, media, now)
        {
            return Some(PrefetchStep::Next(i + 1));
        }
        let arrival = now.after(dcg.channel(channel).transfer_time(bytes));
        let Ok(evicted) = residency.reserve(to, block, arrival) else {
            // Every block there is pinned or held: it waits for room.
            return Some(PrefetchStep::Next(i + 1));
        };
        Some(PrefetchStep::Leaves(Leaving {
            channel,
            bytes,
            cargo: Cargo::Block(block),
            event: Event::PrefetchHop {
                device: DeviceId(d as u32),
                id: self.devices[d].prefetch[i].id,
            },
            evicted: Some((to, evicted)),
        }))
    }

    /// The hop of prefetch `i` of device `d`, of `bytes`, left.
    pub(crate) fn prefetch_left(&mut self, d: usize, i: usize, bytes: u64) {
        let transfer = &mut self.devices[d].prefetch[i].transfer;
        transfer.in_flight = true;
        transfer.moved += bytes;
    }

    /// Lands a hop of a prefetch; one that has reached the device's memory is done. Returns
    /// false for a prefetch given up to a fault while in flight.
    pub(crate) fn land_prefetch_hop(
        &mut self,
        d: usize,
        id: u64,
        dcg: &Dcg,
        residency: &mut Residency,
    ) -> bool {
        let Some(i) = self.devices[d].prefetch.iter().position(|p| p.id == id) else {
            return false;
        };
        let prefetch = &mut self.devices[d].prefetch[i];
        let transfer = &mut prefetch.transfer;
        transfer.in_flight = false;
        let Datum::Block(block) = transfer.plan.datum else {
            unreachable!("only blocks are prefetched")
        };
        let to = dcg.channel(transfer.plan.path[transfer.hop]).to;
        transfer.hop += 1;
        residency.land(to, block);
        if transfer.arrived() {
            let moved = transfer.moved;
            self.devices[d].prefetch.remove(i);
            self.prefetches.arrived(to, block, moved);
        }
        true
    }
}
