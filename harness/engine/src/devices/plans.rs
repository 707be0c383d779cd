//! A device's planned jobs: a policy's answer applied (the unstarted plans past the kept ones
//! replaced), the head of each device's list promoted (its block pinned), rays that arrive for
//! a planned job joining it, and every plan given up to a fault.

use schedulers::dcg::{Dcg, MediumId};
use schedulers::scheduler::block_fetch_path;
use schedulers::{
    BlockId, Datum, DevicePlan, Fetch, JobId, MemoryId, Residency, SimTime, TransferPlan,
};

use super::Devices;
use crate::jobs::{BlockQueues, Chunk, Job, Rays};
use crate::workload::Workload;

/// A transfer of a planned job: the plan and how far along its path it is.
#[derive(Debug)]
pub(super) struct Transfer {
    /// The datum and its path.
    pub(super) plan: TransferPlan,
    /// Index of the next hop to start (the path's length once it has arrived).
    pub(super) hop: usize,
    /// True while a hop is on its channel.
    pub(super) in_flight: bool,
    /// For a planned job's block: it left ahead of its job (the job was not its device's
    /// next, or the device was busy), so it is counted with the prefetches.
    pub(super) ahead: bool,
    /// Bytes its hops have moved so far.
    pub(super) moved: u64,
}

impl Transfer {
    /// Returns a transfer along `plan` that has not started.
    pub(super) fn new(plan: TransferPlan) -> Self {
        Self {
            plan,
            hop: 0,
            in_flight: false,
            ahead: false,
            moved: 0,
        }
    }

    /// Returns true once the datum is on the device's memory.
    pub(super) fn arrived(&self) -> bool {
        !self.in_flight && self.hop == self.plan.path.len()
    }

    /// Returns true once any hop has left.
    pub(super) fn started(&self) -> bool {
        self.in_flight || self.hop > 0
    }

    /// Returns true while a hop is left to start: it is neither on a channel nor arrived.
    pub(super) fn waits(&self) -> bool {
        !self.in_flight && self.hop < self.plan.path.len()
    }
}

/// A job assigned to a device and not yet running.
pub(super) struct Planned<W: Workload> {
    /// The job.
    pub(super) job: Job<W>,
    /// Its transfers, added with [`Planned::push_transfer`] (events name them by index).
    pub(super) transfers: Vec<Transfer>,
    /// Its transfers that may have a hop to start, by ascending index: every transfer that
    /// [`Transfer::waits`] is among them (others are dropped when next tried), so that the
    /// engine tries these only.
    pub(super) waiting: Vec<Waiting>,
    /// Simulated runs: until when none of the waiting transfers can start a hop, every one a
    /// ray chunk whose hop's medium is busy until then at least (a simulated medium's end
    /// never moves earlier); `SimTime::ZERO` when not known. Reset when the list changes.
    pub(super) blocked_until: SimTime,
    /// Pins this plan holds, released when it ends or is replaced: (memory, block). Only the
    /// head of a device's plan holds pins.
    pub(super) pins: Vec<(MemoryId, BlockId)>,
    /// True once it has been its device's head and taken its pins.
    pub(super) promoted: bool,
    /// A later plan (not the head): true while it holds its block on its device's memory
    /// (there or on its way), which only a head's load that finds no other room evicts (the
    /// plan then fetches it again).
    pub(super) held: bool,
}

impl<W: Workload> Planned<W> {
    /// Returns a job's plan with its transfers, none started, and no pins.
    pub(super) fn new(job: Job<W>, transfers: Vec<Transfer>) -> Self {
        Self {
            job,
            waiting: (0..transfers.len()).map(Waiting::new).collect(),
            transfers,
            blocked_until: SimTime::ZERO,
            pins: Vec::new(),
            promoted: false,
            held: false,
        }
    }

    /// Adds a transfer that has not started.
    pub(super) fn push_transfer(&mut self, transfer: Transfer) {
        self.blocked_until = SimTime::ZERO;
        self.waiting.push(Waiting::new(self.transfers.len()));
        self.transfers.push(transfer);
    }

    /// Counts transfer `t` among those that may have a hop to start (it has one again, or a
    /// new one), with nothing known of that hop.
    pub(super) fn wait(&mut self, t: usize) {
        self.blocked_until = SimTime::ZERO;
        match self.waiting.binary_search_by_key(&t, |w| w.transfer) {
            Ok(i) => self.waiting[i] = Waiting::new(t),
            Err(i) => self.waiting.insert(i, Waiting::new(t)),
        }
    }

    /// Returns true once any of its transfers has left: it can no longer be replaced.
    pub(super) fn started(&self) -> bool {
        self.transfers.iter().any(Transfer::started)
    }
}

/// A transfer of a planned job that may have a hop to start.
#[derive(Clone, Copy, Debug)]
pub(super) struct Waiting {
    /// Its index in the plan's transfers.
    pub(super) transfer: usize,
    /// For a ray chunk whose hop could not start, the medium of that hop: the hop cannot start
    /// while the medium is busy. A chunk's next hop changes only once it has left.
    pub(super) medium: Option<MediumId>,
}

impl Waiting {
    /// Returns transfer `t`, nothing known of its next hop.
    pub(super) fn new(t: usize) -> Self {
        Self {
            transfer: t,
            medium: None,
        }
    }
}

impl<W: Workload> Devices<W> {
    /// Replaces the unstarted plans of the devices named by an answer that keeps the
    /// contract (checked against the view it answered); the jobs they name leave `queues`,
    /// those of the plans replaced wait there again.
    pub(crate) fn apply(
        &mut self,
        plans: Vec<DevicePlan>,
        now: SimTime,
        dcg: &Dcg,
        residency: &mut Residency,
        queues: &mut BlockQueues<W>,
    ) {
        for plan in &plans {
            let d = plan.device.0 as usize;
            let memory = dcg.devices[d].memory;
            let old = std::mem::take(&mut self.devices[d].plan);
            let mut kept = plan.kept;
            // Started plans and the kept ones stay, in their order.
            for planned in old {
                if planned.started() || kept > 0 {
                    kept -= usize::from(!planned.started());
                    self.devices[d].plan.push_back(planned);
                    continue;
                }
                for &(m, b) in &planned.pins {
                    residency.unpin(m, b);
                }
                if planned.held {
                    residency.release(memory, planned.job.block);
                }
                queues.give_back(planned.job);
            }
            self.devices[d].fetch = plan.fetch;
        }
        for plan in plans {
            let device = dcg.device(plan.device);
            let prefetch = match plan.fetch {
                Fetch::Ahead => plan.prefetch,
                Fetch::OnDemand => Vec::new(),
            };
            self.replace_prefetches(device, prefetch, residency);
            for assignment in plan.jobs {
                let mut job = queues
                    .take(assignment.job)
                    .expect("the contract was checked: every job assigned waits");
                job.chunks.sort_by_key(|c| c.id);
                let transfers = assignment
                    .transfers
                    .into_iter()
                    .map(Transfer::new)
                    .collect();
                let d = device.id.0 as usize;
                self.devices[d].plan.push_back(Planned::new(job, transfers));
                let p = self.devices[d].plan.len() - 1;
                self.settle_hold(d, p, dcg, residency);
            }
            self.promote(plan.device.0 as usize, dcg, residency);
        }
        // A device left with nothing to do no longer waits for data: it is idle.
        for rt in &mut self.devices {
            if rt.running.is_none()
                && rt.plan.is_empty()
                && let Some(since) = rt.waiting_since.take()
            {
                rt.stall_s += (now - since).secs();
            }
        }
    }

    /// Makes the device's first planned job its head: it pins its block on the device's memory
    /// if it is there or on its way, or the copy its block transfer brought part way. A
    /// transfer that cannot go on (what it brought was evicted while the job was not the
    /// head) is replaced by a fetch over the statically fastest path.
    pub(super) fn promote(&mut self, d: usize, dcg: &Dcg, residency: &mut Residency) {
        let target = dcg.devices[d].memory;
        let Some(head) = self.devices[d].plan.front() else {
            return;
        };
        if head.promoted {
            return;
        }
        let block = head.job.block;
        if head.held {
            // Its hold becomes a pin (taken below: the block is there or on its way).
            residency.release(target, block);
            self.devices[d].plan[0].held = false;
        }
        let mut pins = Vec::new();
        let mut transfers: Vec<Transfer> = Vec::new();
        let mut refetch = false;
        let there = residency.holds_or_awaits(target, block);
        for transfer in &self.devices[d].plan[0].transfers {
            if transfer.plan.datum != Datum::Block(block) {
                continue;
            }
            if there || transfer.in_flight {
                continue;
            }
            let next = transfer
                .plan
                .path
                .get(transfer.hop)
                .map(|&c| dcg.channel(c).from);
            match next {
                // A copy this transfer brought part way is pinned for the next hop; the copy
                // it starts from is not (a hop from it re-routes if it is evicted), so that no
                // device's plan holds room in another device's memory.
                Some(from) if residency.holds(from, block) => {
                    if transfer.hop > 0 {
                        pins.push((from, block));
                    }
                }
                // On its way there: the hop waits for it.
                Some(from) if residency.arriving(from, block).is_some() => {}
                _ => refetch = true,
            }
        }
        let has_block_transfer = self.devices[d].plan[0]
            .transfers
            .iter()
            .any(|t| t.plan.datum == Datum::Block(block));
        if there {
            pins.push((target, block));
        } else if refetch || !has_block_transfer {
            let path = block_fetch_path(dcg, residency, block, target);
            transfers.push(Transfer::new(TransferPlan {
                datum: Datum::Block(block),
                path,
            }));
        }
        for &(m, b) in &pins {
            residency.pin(m, b);
        }
        let head = &mut self.devices[d].plan[0];
        for transfer in transfers {
            // Replaced in place: events name transfers by their index in the list.
            match head
                .transfers
                .iter()
                .position(|t| t.plan.datum == Datum::Block(block) && !t.in_flight)
            {
                Some(i) => {
                    self.prefetches.abandoned(&head.transfers[i]);
                    head.transfers[i] = transfer;
                    head.wait(i);
                }
                None => head.push_transfer(transfer),
            }
        }
        head.pins.extend(pins);
        head.promoted = true;
    }

    /// Adds rays on `memory` to the planned job `id`: to its chunk there if that one is not
    /// moving, or as a chunk (made by `queues`) with a transfer to the device's memory unless
    /// the job is its device's head (the rays are handed back).
    pub(crate) fn join_planned(
        &mut self,
        id: JobId,
        memory: MemoryId,
        rays: Rays<W>,
        dcg: &Dcg,
        queues: &mut BlockQueues<W>,
    ) -> Option<Rays<W>> {
        let (d, p) = self
            .devices
            .iter()
            .enumerate()
            .find_map(|(d, rt)| rt.plan.iter().position(|p| p.job.id == id).map(|p| (d, p)))
            .expect("an open job that is not pending is planned");
        let planned = &mut self.devices[d].plan[p];
        let still = |chunk: &Chunk<W>| {
            !planned
                .transfers
                .iter()
                .any(|t| t.plan.datum == Datum::RayChunk(chunk.id) && t.started())
        };
        if let Some(i) = planned
            .job
            .chunks
            .iter()
            .position(|c| c.memory == memory && still(c))
        {
            planned.job.chunks[i].rays.append(rays);
            return None;
        }
        let target = dcg.devices[d].memory;
        if planned.promoted && memory != target {
            return Some(rays);
        }
        let chunk = queues.chunk(memory, rays);
        let planned = &mut self.devices[d].plan[p];
        if chunk.memory != target {
            let (path, _) = dcg
                .fastest_path(&[chunk.memory], target, chunk.bytes())
                .expect("memories are connected");
            planned.push_transfer(Transfer::new(TransferPlan {
                datum: Datum::RayChunk(chunk.id),
                path,
            }));
        }
        planned.job.chunks.push(chunk);
        None
    }
}
