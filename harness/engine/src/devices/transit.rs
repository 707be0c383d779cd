//! Blocks in transit: the one way in which pins wait on each other, and how a run gets out.
//!
//! A head's block transfer that crosses a memory other than its device's (another node's
//! main memory on the way over the LAN, its node's main memory on the way to a GPU) pins the
//! copy it brought there until its next hop lands, and that hop needs room in the next
//! memory. Every other pin is released by an event (a running job's end, a hop's landing), is
//! a head's block on its own device's memory, whose job starts once its device and rays
//! allow, or keeps the last copy of a block a fault left without a disk copy (moved out of a
//! head's way by `engine/loss.rs`); holds and unpinned blocks give way to a head's load. So
//! when every event has been handled and heads still wait for room, what they wait on is copies in transit alone, each
//! waiting for room in a memory that other copies in transit fill: a cycle of memories (two
//! nodes' main memories, each full of blocks bound for the other).
//!
//! The loop breaks such a cycle there and only there, so nothing a run that finishes
//! without it computes changes: the first device whose head waits in transit takes room in
//! the memory its next hop leads to from the copies in transit pinned there. They are
//! unpinned; the ones the hop evicts are fetched again from where the block is, as any head's
//! transfer whose source is gone is. No device before the first one has a copy in transit
//! (every copy in transit waits), so no head of an earlier device is set back, and the first
//! one's block moves one hop on each time: within its path's length it reaches its device's
//! memory and its job runs.

use schedulers::dcg::Dcg;
use schedulers::{BlockId, Datum, DeviceId, JobId, MemoryId, Residency};

use super::Devices;
use crate::workload::Workload;

/// A head's block transfer waiting in transit: the device, the transfer, and the memory its
/// next hop leads to.
pub(crate) struct InTransit {
    /// The device whose head it is.
    pub(crate) device: usize,
    /// The transfer's index among the head's.
    pub(crate) transfer: usize,
    /// Where its next hop leads.
    next: MemoryId,
}

/// Room a device's head waits for: its block transfer's next hop needs room in `memory`.
pub(crate) struct AwaitedRoom {
    /// The device.
    pub(crate) device: DeviceId,
    /// Its head's job.
    pub(crate) job: JobId,
    /// The memory the hop needs room in.
    pub(crate) memory: MemoryId,
    /// The block the hop brings.
    pub(crate) block: BlockId,
}

impl<W: Workload> Devices<W> {
    /// Returns the first device's head whose block waits in transit: its transfer's copy is
    /// on a memory before the path's end, pinned there, and its next hop has not left.
    pub(crate) fn first_in_transit(&self, dcg: &Dcg) -> Option<InTransit> {
        self.devices.iter().enumerate().find_map(|(d, device)| {
            let head = device.plan.front().filter(|h| h.promoted)?;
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

    /// Returns, for every device's head, the memories its waiting block transfers' next hops
    /// need room in, with the block each brings, in device order.
    pub(crate) fn awaited_rooms(&self, dcg: &Dcg) -> Vec<AwaitedRoom> {
        let mut rooms = Vec::new();
        for (device, id) in self.devices.iter().zip(dcg.devices.iter().map(|d| d.id)) {
            let Some(head) = device.plan.front().filter(|h| h.promoted) else {
                continue;
            };
            for transfer in head.transfers.iter().filter(|t| t.waits()) {
                if let (Datum::Block(block), Some(&at)) =
                    (transfer.plan.datum, transfer.plan.path.get(transfer.hop))
                {
                    rooms.push(AwaitedRoom {
                        device: id,
                        job: head.job.id,
                        memory: dcg.channel(at).to,
                        block,
                    });
                }
            }
        }
        rooms
    }

    /// Unpins the copies in transit on the memory `waiting`'s next hop leads to (a head's
    /// pins there, on a memory not its own device's), so that the hop can take their room.
    pub(crate) fn release_transit(
        &mut self,
        waiting: &InTransit,
        dcg: &Dcg,
        residency: &mut Residency,
    ) {
        for (device, runtime) in dcg.devices.iter().zip(&mut self.devices) {
            let Some(head) = runtime.plan.front_mut().filter(|h| h.promoted) else {
                continue;
            };
            head.pins.retain(|&(memory, block)| {
                let in_transit = memory == waiting.next && memory != device.memory;
                if in_transit {
                    residency.unpin(memory, block);
                }
                !in_transit
            });
        }
    }
}
