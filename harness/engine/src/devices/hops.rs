//! Hops of planned jobs' transfers, as the plans see them: which waiting transfer to try, a
//! hop prepared (a block's hop reserving room where it lands, evicting the least recently used
//! unpinned blocks, or found moot because the block is already there), a hop left, and a hop
//! landed moving the datum one memory on. The loop occupies the medium and hands the hop to
//! the backend.

use schedulers::dcg::{ChannelId, Dcg, MediumId};
use schedulers::scheduler::block_fetch_path;
use schedulers::{BlockId, Datum, DeviceId, JobId, MemoryId, Residency, SimTime, TransferPlan};

use super::Devices;
use super::plans::Transfer;
use crate::backend::Cargo;
use crate::events::Event;
use crate::media::Media;
use crate::workload::Workload;

/// What trying a hop of a planned transfer or a prefetch came to.
pub(crate) enum Prepared {
    /// Nothing: it cannot start now.
    Nothing,
    /// The transfer changed without moving (it found its block where it leads, or took
    /// another path).
    Done,
    /// The hop leaves now.
    Leaves(Leaving),
}

/// A hop that leaves now, for the loop to put on its channel.
pub(crate) struct Leaving {
    /// The channel.
    pub(crate) channel: ChannelId,
    /// The bytes it moves.
    pub(crate) bytes: u64,
    /// What it moves.
    pub(crate) cargo: Cargo,
    /// The event its landing raises.
    pub(crate) event: Event,
    /// For a block: the memory where room was reserved, and the blocks evicted for it.
    pub(crate) evicted: Option<(MemoryId, Vec<BlockId>)>,
}

impl<W: Workload> Devices<W> {
    /// Returns true when no waiting transfer of plan `p` on device `d` can start a hop at `now`
    /// as far as the media it noted tell.
    pub(crate) fn blocked(&self, d: usize, p: usize, now: SimTime) -> bool {
        self.devices[d].plan[p].blocked_until > now
    }

    /// Returns the position, from `from` on, of the next entry of the waiting list of plan `p`
    /// on device `d` that is not a ray chunk whose hop's medium is busy, and its transfer.
    pub(crate) fn next_to_try(
        &self,
        d: usize,
        p: usize,
        from: usize,
        media: &Media,
        now: SimTime,
    ) -> Option<(usize, usize)> {
        let waiting = &self.devices[d].plan[p].waiting;
        waiting[from..]
            .iter()
            .position(|w| !w.medium.is_some_and(|m| media.busy(m, now)))
            .map(|i| (from + i, waiting[from + i].transfer))
    }

    /// After a try of entry `i` of the waiting list of plan `p` on device `d`: drops it if its
    /// transfer now waits for no hop, else notes the medium of a chunk's hop that could not
    /// start. Returns the position to look from next.
    pub(crate) fn tried(&mut self, d: usize, p: usize, i: usize, dcg: &Dcg) -> usize {
        let planned = &mut self.devices[d].plan[p];
        let transfer = &planned.transfers[planned.waiting[i].transfer];
        if transfer.waits() {
            planned.waiting[i].medium = chunk_hop_medium(transfer, dcg);
            i + 1
        } else {
            planned.waiting.remove(i);
            i
        }
    }

    /// Notes until when no waiting transfer of plan `p` on device `d` can start a hop as far
    /// as its noted media tell: the earliest end of theirs, `SimTime::ZERO` if a transfer has
    /// none noted, and `SimTime::NEVER` if none waits. On the wall clock a medium's end can
    /// move earlier (a move lands before its modelled end): nothing is known
    /// (`SimTime::ZERO`).
    pub(crate) fn note_blocked(&mut self, d: usize, p: usize, media: &Media, wall_clock: bool) {
        let planned = &mut self.devices[d].plan[p];
        planned.blocked_until = if wall_clock {
            SimTime::ZERO
        } else {
            planned
                .waiting
                .iter()
                .map(|w| w.medium.map_or(SimTime::ZERO, |m| media.busy_until(m)))
                .min()
                .unwrap_or(SimTime::NEVER)
        };
    }

    /// Prepares the next hop of transfer `t` of planned job `p` on device `d` at `now`, if it
    /// can start; its event names plan epoch `epoch`.
    pub(crate) fn prepare_hop(
        &mut self,
        (d, p, t): (usize, usize, usize),
        epoch: u32,
        now: SimTime,
        dcg: &Dcg,
        residency: &mut Residency,
        media: &Media,
    ) -> Prepared {
        let transfer = &self.devices[d].plan[p].transfers[t];
        if !transfer.waits() {
            return Prepared::Nothing;
        }
        let channel = transfer.plan.path[transfer.hop];
        // Nothing moved yet: a block transfer that leaves now may leave ahead of its job.
        let unmoved = transfer.moved == 0;
        let (from, to) = {
            let c = dcg.channel(channel);
            (c.from, c.to)
        };
        let job = self.devices[d].plan[p].job.id;
        let event = Event::TransferHop {
            device: DeviceId(d as u32),
            job,
            transfer: t,
            epoch,
        };
        match transfer.plan.datum {
            Datum::Block(b) => {
                let end = dcg
                    .channel(*transfer.plan.path.last().expect("a hop is left"))
                    .to;
                if end != to && residency.holds_or_awaits(end, b) {
                    // The block reached (or is on its way to) the device's memory by another
                    // transfer: the rest of this one is moot once it is there.
                    if residency.holds(end, b) {
                        self.skip_to_arrival((d, p, t), end, b, dcg, residency);
                        self.settle_ahead(d, p, t, false, dcg);
                        return Prepared::Done;
                    }
                    return Prepared::Nothing;
                }
                if residency.holds(to, b) {
                    // Another transfer brought it meanwhile: this hop is done without moving.
                    self.finish_block_hop((d, p, t), from, to, b, dcg, residency);
                    self.settle_ahead(d, p, t, false, dcg);
                    return Prepared::Done;
                }
                if !residency.holds(from, b) {
                    // The copy a head's transfer would start from is not there nor on its way
                    // (evicted, or the plan that was to bring it did not): fetch it from where
                    // the block is now.
                    if self.devices[d].plan[p].promoted && residency.arriving(from, b).is_none() {
                        self.reroute((d, p, t), b, dcg, residency);
                        return Prepared::Done;
                    }
                    return Prepared::Nothing;
                }
                if residency.arriving(to, b).is_some()
                    || !self.channel_ready(channel, dcg, media, now)
                {
                    return Prepared::Nothing;
                }
                let bytes = residency.block_bytes(b);
                let arrival = now.after(dcg.channel(channel).transfer_time(bytes));
                // A device's next job may take the room later plans hold; a later plan
                // evicts only what no plan holds, and waits when there is no such room.
                let reserved = if self.devices[d].plan[p].promoted {
                    residency.reserve_yielding(to, b, arrival)
                } else {
                    residency.reserve(to, b, arrival)
                };
                let Ok(evicted) = reserved else {
                    return Prepared::Nothing;
                };
                if unmoved && (p > 0 || self.devices[d].running.is_some()) {
                    self.devices[d].plan[p].transfers[t].ahead = true;
                    self.prefetches.issue_ahead();
                }
                Prepared::Leaves(Leaving {
                    channel,
                    bytes,
                    cargo: Cargo::Block(b),
                    event,
                    evicted: Some((to, evicted)),
                })
            }
            Datum::RayChunk(id) => {
                if !self.channel_ready(channel, dcg, media, now) {
                    return Prepared::Nothing;
                }
                let chunk = self.devices[d].plan[p]
                    .job
                    .chunks
                    .iter()
                    .find(|c| c.id == id)
                    .expect("validated");
                if chunk.memory != from {
                    return Prepared::Nothing;
                }
                Prepared::Leaves(Leaving {
                    channel,
                    bytes: chunk.bytes(),
                    cargo: Cargo::Rays,
                    event,
                    evicted: None,
                })
            }
        }
    }

    /// The next hop of transfer `t` of planned job `p` on device `d`, of `bytes`, left.
    pub(crate) fn hop_left(&mut self, d: usize, p: usize, t: usize, bytes: u64) {
        let transfer = &mut self.devices[d].plan[p].transfers[t];
        transfer.in_flight = true;
        transfer.moved += bytes;
    }

    /// Settles a planned job's block transfer that left ahead of its job and is now done
    /// (`landed`: its own last hop brought the block; otherwise another transfer did).
    fn settle_ahead(&mut self, d: usize, p: usize, t: usize, landed: bool, dcg: &Dcg) {
        let transfer = &self.devices[d].plan[p].transfers[t];
        if !transfer.ahead || !transfer.arrived() {
            return;
        }
        let Datum::Block(block) = transfer.plan.datum else {
            return;
        };
        let moved = transfer.moved;
        if landed {
            let memory = dcg.devices[d].memory;
            self.prefetches.arrived(memory, block, moved);
        } else {
            self.prefetches.dropped(moved);
        }
    }

    /// Completes block transfer `t` of plan `p` on device `d` without moving: the block is
    /// already on `end`, the device's memory. The pins it held on the way are released, and a
    /// head pins the block where it is.
    fn skip_to_arrival(
        &mut self,
        (d, p, t): (usize, usize, usize),
        end: MemoryId,
        block: BlockId,
        dcg: &Dcg,
        residency: &mut Residency,
    ) {
        let planned = &mut self.devices[d].plan[p];
        let mut kept = Vec::new();
        for pin in std::mem::take(&mut planned.pins) {
            if pin.1 == block && pin.0 != end {
                residency.unpin(pin.0, pin.1);
            } else {
                kept.push(pin);
            }
        }
        planned.pins = kept;
        if planned.promoted && !planned.pins.contains(&(end, block)) {
            residency.pin(end, block);
            planned.pins.push((end, block));
        }
        let transfer = &mut planned.transfers[t];
        transfer.hop = transfer.plan.path.len();
        self.settle_hold(d, p, dcg, residency);
    }

    /// Replaces transfer `t` of plan `p` on device `d` by the statically fastest path from the
    /// block's holders now.
    fn reroute(
        &mut self,
        (d, p, t): (usize, usize, usize),
        block: BlockId,
        dcg: &Dcg,
        residency: &Residency,
    ) {
        let target = dcg.devices[d].memory;
        let path = block_fetch_path(dcg, residency, block, target);
        let transfer = &mut self.devices[d].plan[p].transfers[t];
        self.prefetches.abandoned(transfer);
        *transfer = Transfer::new(TransferPlan {
            datum: transfer.plan.datum,
            path,
        });
    }

    /// Completes a block hop: the block is on `to`, pinned for the next hop or for the job if
    /// the plan is its device's head; the pin on `from` this plan held is released.
    fn finish_block_hop(
        &mut self,
        (d, p, t): (usize, usize, usize),
        from: MemoryId,
        to: MemoryId,
        block: BlockId,
        dcg: &Dcg,
        residency: &mut Residency,
    ) {
        let planned = &mut self.devices[d].plan[p];
        if planned.promoted {
            residency.pin(to, block);
            planned.pins.push((to, block));
        }
        if let Some(i) = planned.pins.iter().position(|&pin| pin == (from, block)) {
            planned.pins.remove(i);
            residency.unpin(from, block);
        }
        let transfer = &mut planned.transfers[t];
        transfer.hop += 1;
        self.settle_hold(d, p, dcg, residency);
    }

    /// Lands a hop of transfer `transfer` of planned job `job` on device `d`.
    pub(crate) fn land_transfer_hop(
        &mut self,
        d: usize,
        job: JobId,
        transfer: usize,
        dcg: &Dcg,
        residency: &mut Residency,
    ) {
        let p = self.devices[d]
            .plan
            .iter()
            .position(|pl| pl.job.id == job)
            .expect("started plans stay");
        let tr = &mut self.devices[d].plan[p].transfers[transfer];
        tr.in_flight = false;
        let channel = tr.plan.path[tr.hop];
        let (from, to) = {
            let c = dcg.channel(channel);
            (c.from, c.to)
        };
        match tr.plan.datum {
            Datum::Block(b) => {
                residency.land(to, b);
                self.finish_block_hop((d, p, transfer), from, to, b, dcg, residency);
                self.settle_ahead(d, p, transfer, true, dcg);
            }
            Datum::RayChunk(id) => {
                tr.hop += 1;
                let chunk = self.devices[d].plan[p]
                    .job
                    .chunks
                    .iter_mut()
                    .find(|c| c.id == id)
                    .expect("validated");
                chunk.memory = to;
            }
        }
        let planned = &mut self.devices[d].plan[p];
        if planned.transfers[transfer].waits() {
            planned.wait(transfer);
        }
    }
}

/// Returns the medium of a ray chunk's next hop; `None` for a block, whose hop can complete
/// without its medium (the block is found where the hop leads).
fn chunk_hop_medium(transfer: &Transfer, dcg: &Dcg) -> Option<MediumId> {
    match transfer.plan.datum {
        Datum::RayChunk(_) => Some(dcg.channel(transfer.plan.path[transfer.hop]).medium),
        Datum::Block(_) => None,
    }
}
