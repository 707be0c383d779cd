//! The loop's handler of a fault step. Every step switches the engine to the step's platform;
//! one that loses devices or memories also gives up every device's plan and prefetches (their
//! jobs wait again, to be planned on what is left), ends the lost devices' running jobs, hands
//! what the lost memories held (rays, framebuffers, those jobs' outputs) to recovery, and
//! creates on the client the camera rays of the paths recovery traces again. Hops in flight
//! between memories no fault touched still land their blocks; every other hop in flight is
//! void and frees its medium at once.
//!
//! A fault that loses every disk copy of a block keeps its last copy pinned where it is for
//! the rest of the frame (`faults.rs`). On a small memory (a GPU's of one block) that copy can
//! take the room a head planned on that memory's device needs for its own block, and nothing
//! will ever free it. The loop's way out of that wait (tried only when no event is pending,
//! work is left and no head's block waits in transit) keeps the block on another memory that
//! holds a copy of it, if one does (the first holder kept it, not the best); failing that, it
//! moves the last copy one hop on, to a memory next to it that has room for it (a main memory
//! first, then the largest), where it is kept once it lands. Either way the copy it leaves
//! gives way to the head's load as any unpinned block does. When no kept copy can move, that
//! device will never have the room: its plan is given up and the head's job goes to another
//! device whose memory holds its block, the engine's one decision in place of the policy
//! (counted as `jobs_reassigned`).

use schedulers::dcg::{Dcg, MemoryKind};
use schedulers::{BlockId, Datum, DeviceId, JobKind, MemoryId, Residency};

use super::Engine;
use crate::EngineError;
use crate::backend::{Backend, Cargo};
use crate::devices::{InFlight, Leaving, Snapshot};
use crate::events::Event;
use crate::faults::{Faults, unsurvivable};
use crate::schedule::newly_lost;
use crate::workload::Workload;

impl<'a, W: Workload, B: Backend<W>> Engine<'a, W, B> {
    /// Applies step `s` of the fault plan.
    pub(super) fn apply_fault(&mut self, s: usize) -> Result<(), EngineError<W::Error>> {
        let faults = self.faults();
        let step = faults.step(s);
        let before = self.platform;
        self.platform = &step.platform;
        let (devices, memories) = newly_lost(before, &step.platform);
        if devices.is_empty() && memories.is_empty() {
            self.faults().lose_nothing();
            return Ok(());
        }
        let epoch = self.faults().lose(devices.len());
        for d in 0..self.devices.len() {
            self.give_up_plans(d, epoch);
        }
        for &device in &devices {
            self.lose_device(device);
        }
        let (workload, platform) = (self.workload, self.platform);
        let dcg = &platform.dcg;
        let faults = self.faults.as_mut().expect("a run with faults has them");
        self.queues
            .lose_rays(|job| faults.lose_chunks(workload, dcg, job));
        faults.settle_orphans(dcg, &mut self.residency);
        for &m in &memories {
            self.residency.lose(m);
        }
        faults.keep_last_copies(dcg, &mut self.residency);
        faults.moot(self.frame.lose_films(&devices));
        if let Some(why) = unsurvivable(&step.label, self.now, dcg, &self.residency) {
            return Err(EngineError::Lost(why));
        }
        let paths = self.faults().take_replays();
        if !paths.is_empty() {
            let output = self.workload.replay(&paths);
            let client = self.platform.dcg.client;
            self.deliver(output, client, None);
        }
        if self.frame.compose_started() && !self.drained() {
            // The frame goes on: it is composed again once the paths traced again are done.
            self.frame.compose_again();
        }
        self.policy.devices_lost(&devices, self.now);
        Ok(())
    }

    /// Returns the faults' state: only a run with a fault schedule handles fault steps.
    fn faults(&mut self) -> &mut Faults<'a> {
        self.faults.as_mut().expect("a run with faults has them")
    }

    /// Gives up device `d`'s plans and prefetches (of plan epoch `epoch`): their jobs wait
    /// again (the rays on lost memories are recovery's), their hops in flight end.
    fn give_up_plans(&mut self, d: usize, epoch: u32) {
        let platform = self.platform;
        let dcg = &platform.dcg;
        let (jobs, hops) = self
            .devices
            .give_up(d, epoch, self.now, dcg, &mut self.residency);
        for hop in hops {
            self.end_hop(hop);
        }
        let faults = self.faults.as_mut().expect("a run with faults has them");
        for mut job in jobs {
            faults.lose_chunks(self.workload, dcg, &mut job);
            self.queues.give_back(job);
        }
    }

    /// Ends a hop in flight whose plan was given up: a block moving between memories that are
    /// still there lands for no plan (an orphan); any other hop is void, its block's room given
    /// back and its medium (and a GPU that cannot overlap copies) free now.
    fn end_hop(&mut self, hop: InFlight) {
        let dcg = &self.platform.dcg;
        let c = dcg.channel(hop.channel);
        let faults = self.faults.as_mut().expect("a run with faults has them");
        if let Datum::Block(block) = hop.datum
            && !dcg.channel_lost(hop.channel)
        {
            faults.orphan(hop.event, c.from, c.to, block);
            return;
        }
        if let Datum::Block(block) = hop.datum
            && self.residency.arriving(c.to, block).is_some()
        {
            self.residency.cancel(c.to, block);
        }
        // Its landing is still among the events, and comes to nothing.
        faults.moot(1);
        self.media.free(c.medium, self.now);
        if let Some(gpu) = dcg.blocking_device(hop.channel) {
            self.devices.end_copy(gpu, self.now);
        }
    }

    /// A lost device's running job ends with its output, and its framebuffer is lost.
    fn lose_device(&mut self, device: DeviceId) {
        let d = device.0 as usize;
        let weight = self.queues.weight();
        let faults = self.faults.as_mut().expect("a run with faults has them");
        if let Some(running) = self.devices.lose(d, self.now, &mut self.residency) {
            // Its end is still among the events, and comes to nothing.
            faults.moot(usize::from(!running.handed));
            let radiance = running.view.kind == JobKind::RayIntersect;
            faults.lose_output(
                self.workload,
                &running.output,
                radiance,
                running.view.rays / weight,
            );
        }
        faults.lose_film(d);
        self.frame.clear_film(d, self.workload);
        self.policy.device_lost(d);
    }

    /// Frees the room a head waits for from the first last copy that fills it (in device
    /// order): keeps that block on another memory that holds a copy of it and no head waits
    /// for room in, or else starts the copy's hop to a memory next to it that can take it;
    /// returns false if neither can be done for any such copy.
    pub(super) fn move_last_copy_out(&mut self) -> Result<bool, EngineError<W::Error>> {
        let Some(faults) = &self.faults else {
            return Ok(false);
        };
        let dcg = &self.platform.dcg;
        let rooms = self.devices.awaited_rooms(dcg);
        let kept: Vec<(MemoryId, BlockId)> = rooms
            .iter()
            .flat_map(|room| {
                let (memory, needed) = (room.memory, room.block);
                let others = faults.last_copies_on(memory).into_iter();
                others
                    .filter(move |&b| b != needed)
                    .map(move |b| (memory, b))
            })
            .collect();
        let awaited: Vec<MemoryId> = rooms.iter().map(|room| room.memory).collect();
        for (from, block) in kept {
            if let Some(to) = self.other_holder(from, block, &awaited) {
                self.faults
                    .as_mut()
                    .expect("a run with last copies has faults")
                    .keep_on(from, to, block, &mut self.residency);
                return Ok(true);
            }
            if let Some(leaving) = self.leaving_for(from, block) {
                let to = leaving.evicted.as_ref().expect("a block's hop reserves").0;
                self.faults
                    .as_mut()
                    .expect("a run with last copies has faults")
                    .move_last_copy(from, to, block);
                self.leave(leaving)?;
                return Ok(true);
            }
        }
        Ok(false)
    }

    /// The last way out of a wait for room that kept last copies fill and none can leave:
    /// the first device whose next job waits so, if another device's memory holds that job's
    /// block or has room for it (bytes no pinned copy fills), gives up its plan (its jobs wait
    /// again, for the policy's next call), and the job goes to the first such device, a holder
    /// first ([`Policy::assign`](crate::policy::Policy::assign)); each job fewer times than
    /// there are devices. Returns false if no device is found (or the run has no faults). Fails
    /// the run as lost when the device is the only one left and kept copies fill the room: the
    /// memories left cannot keep the last copies and bring it the block (a block is never
    /// written back to a disk).
    pub(super) fn rescue_stuck_head(&mut self) -> Result<bool, EngineError<W::Error>> {
        let Some(faults) = &self.faults else {
            return Ok(false);
        };
        let platform = self.platform;
        let dcg = &platform.dcg;
        let rooms = self.devices.awaited_rooms(dcg);
        if let [room] = &rooms[..]
            && dcg.live_devices().count() == 1
        {
            let kept = faults.last_copies_on(room.memory);
            if !kept.is_empty() {
                let kept: Vec<String> = kept.iter().map(|b| b.0.to_string()).collect();
                let kept = kept.join(", ");
                return Err(EngineError::Lost(format!(
                    "at {:.6} s: {}, the only device left, needs room on {} for block {}, and \
                     the last copies of blocks {kept} kept there fill it with nowhere to go: \
                     the memories left cannot finish the frame",
                    self.now.secs(),
                    dcg.device(room.device).name,
                    dcg.memory(room.memory).name,
                    room.block.0,
                )));
            }
        }
        let residency = &self.residency;
        let rescue = rooms
            .into_iter()
            .filter(|room| faults.times_reassigned(room.job) < dcg.devices.len())
            .find_map(|room| {
                let others = || dcg.live_devices().filter(|c| c.id != room.device);
                let bytes = residency.block_bytes(room.block);
                let taker = others()
                    .find(|c| residency.holds(c.memory, room.block))
                    .or_else(|| others().find(|c| room_for(dcg, residency, c.memory) >= bytes))?;
                Some((room, taker.id))
            });
        let Some((room, taker)) = rescue else {
            return Ok(false);
        };
        let epoch = self.faults().epoch();
        self.give_up_plans(room.device.0 as usize, epoch);
        let at = Snapshot {
            now: self.now,
            dcg,
            residency: &self.residency,
            media: &self.media,
        };
        let Some(plans) = self
            .policy
            .assign(at, &self.queues, &self.devices, room.job, taker)
        else {
            return Ok(false);
        };
        self.devices
            .apply(plans, self.now, dcg, &mut self.residency, &mut self.queues);
        self.policy.jobs_arrived();
        self.faults().reassign(room.job);
        Ok(true)
    }

    /// The memory, other than `from` and those in `awaited`, that holds a copy of `block` and
    /// keeps it best (see [`keeps_best`]; never a disk or a lost memory).
    fn other_holder(
        &self,
        from: MemoryId,
        block: BlockId,
        awaited: &[MemoryId],
    ) -> Option<MemoryId> {
        let dcg = &self.platform.dcg;
        self.residency
            .holders(block)
            .into_iter()
            .filter(|&m| {
                m != from
                    && !awaited.contains(&m)
                    && dcg.memory(m).kind != MemoryKind::Disk
                    && !dcg.memory_lost(m)
            })
            .min_by_key(|&m| keeps_best(dcg, m))
    }

    /// Reserves room for `block`, kept on `from`, on the memory next to it that takes it
    /// first (see [`keeps_best`]; a disk or a lost memory never), and returns its hop there;
    /// `None` if no neighbour has room.
    fn leaving_for(&mut self, from: MemoryId, block: BlockId) -> Option<Leaving> {
        let dcg = &self.platform.dcg;
        let mut channels: Vec<_> = dcg
            .outgoing(from)
            .iter()
            .map(|&c| dcg.channel(c))
            .filter(|c| {
                let to = dcg.memory(c.to);
                to.kind != MemoryKind::Disk
                    && !dcg.channel_lost(c.id)
                    && !dcg.memory_lost(c.to)
                    && !self.residency.holds_or_awaits(c.to, block)
            })
            .collect();
        channels.sort_by_key(|c| keeps_best(dcg, c.to));
        let bytes = self.residency.block_bytes(block);
        channels.into_iter().find_map(|c| {
            let arrival = self.now.after(c.transfer_time(bytes));
            let evicted = self.residency.reserve(c.to, block, arrival).ok()?;
            Some(Leaving {
                channel: c.id,
                bytes,
                cargo: Cargo::Block(block),
                event: Event::LastCopyHop(block),
                evicted: Some((c.to, evicted)),
            })
        })
    }
}

/// The order in which memories are asked to keep a last copy: a main memory before others,
/// then the largest.
fn keeps_best(dcg: &Dcg, memory: MemoryId) -> (bool, std::cmp::Reverse<u64>) {
    let memory = dcg.memory(memory);
    (
        memory.kind != MemoryKind::Main,
        std::cmp::Reverse(memory.capacity),
    )
}

/// The bytes of `memory` that no pinned copy fills (a load may evict the rest).
fn room_for(dcg: &Dcg, residency: &Residency, memory: MemoryId) -> u64 {
    let pinned: u64 = (0..residency.blocks())
        .map(|b| BlockId(b as u32))
        .filter(|&b| residency.holds(memory, b) && residency.is_pinned(memory, b))
        .map(|b| residency.block_bytes(b))
        .sum();
    dcg.memory(memory).capacity.saturating_sub(pinned)
}
