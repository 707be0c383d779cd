//! A fault applied. Every step switches the engine to the step's platform; one that loses
//! devices or memories also gives up every device's plan and prefetches (their jobs wait
//! again, to be planned on what is left), ends the lost devices' running jobs, hands what the
//! lost memories held (rays, framebuffers, those jobs' outputs) to recovery, and creates on
//! the client the camera rays of the paths recovery traces again. Hops in flight between
//! memories no fault touched still land their blocks; every other hop in flight is void and
//! frees its medium at once.

use schedulers::dcg::MemoryKind;
use schedulers::{BlockId, Datum, DeviceId, MemoryId, SimTime};

use crate::EngineError;
use crate::backend::Backend;
use crate::engine::Engine;
use crate::events::Event;
use crate::faults::newly_lost;
use crate::jobs::Job;
use crate::plans::{Planned, Transfer};
use crate::workload::Workload;

impl<W: Workload, B: Backend<W>> Engine<'_, W, B> {
    /// Applies step `s` of the fault plan.
    pub(crate) fn apply_fault(&mut self, s: usize) -> Result<(), EngineError<W::Error>> {
        let plan = self.faults.expect("fault events come from the plan");
        let step = &plan.steps[s];
        let before = self.platform;
        self.platform = &step.platform;
        let (devices, memories) = newly_lost(before, &step.platform);
        self.faults_waiting -= 1;
        let recovery = self.recovery.as_mut().expect("a run with faults recovers");
        recovery.counts.faults += 1;
        if devices.is_empty() && memories.is_empty() {
            return Ok(());
        }
        recovery.counts.devices_lost += devices.len() as u64;
        self.epoch += 1;
        for d in 0..self.devices.len() {
            self.give_up_plans(d);
        }
        for &device in &devices {
            self.lose_device(device);
        }
        self.lose_pending_rays();
        self.settle_orphans();
        for &m in &memories {
            self.residency.lose(m);
        }
        self.keep_last_copies();
        self.compose_after_loss(&devices);
        self.check_survivable(&step.label)?;
        let recovery = self.recovery.as_mut().expect("a run with faults recovers");
        let paths = recovery.take_replays();
        if !paths.is_empty() {
            let output = self.workload.replay(&paths);
            let client = self.platform.dcg.client;
            self.deliver(output, client, None);
        }
        if self.compose.started() && !self.drained() {
            // The frame goes on: it is composed again once the paths traced again are done.
            self.compose.started_at = None;
        }
        self.scheduler.devices_lost(&devices);
        self.new_jobs = true;
        self.fell_idle = true;
        self.recall = Some(self.now);
        Ok(())
    }

    /// Gives up device `d`'s plans and prefetches: their jobs wait again (the rays on lost
    /// memories are recovery's), their pins and holds are released, their hops in flight end.
    fn give_up_plans(&mut self, d: usize) {
        let memory = self.platform.dcg.devices[d].memory;
        for planned in std::mem::take(&mut self.devices[d].plan) {
            let Planned {
                mut job,
                transfers,
                pins,
                held,
                ..
            } = planned;
            for (m, b) in pins {
                self.residency.unpin(m, b);
            }
            if held {
                self.residency.release(memory, job.block);
            }
            for (t, transfer) in transfers.iter().enumerate() {
                self.prefetches.abandoned(transfer);
                if transfer.in_flight {
                    let event = Event::TransferHop {
                        device: DeviceId(d as u32),
                        job: job.id,
                        transfer: t,
                        epoch: self.epoch - 1,
                    };
                    self.end_hop(transfer, event);
                }
            }
            self.lose_chunks_on_lost_memories(&mut job);
            if job.chunks.is_empty() {
                self.queues.close(job.kind, job.block, job.id);
            } else {
                self.queues.pending.insert(job.id, job);
            }
        }
        for prefetch in std::mem::take(&mut self.devices[d].prefetch) {
            self.prefetches.dropped(prefetch.transfer.moved);
            if prefetch.transfer.in_flight {
                let event = Event::PrefetchHop {
                    device: DeviceId(d as u32),
                    id: prefetch.id,
                };
                self.end_hop(&prefetch.transfer, event);
            }
        }
        let rt = &mut self.devices[d];
        if let Some(since) = rt.waiting_since.take() {
            rt.stall_s += (self.now - since).secs();
        }
    }

    /// Ends a hop in flight whose plan was given up: a block moving between memories that are
    /// still there lands for no plan (an orphan); any other hop is void, its block's room given
    /// back and its medium (and a GPU that cannot overlap copies) free now.
    fn end_hop(&mut self, transfer: &Transfer, event: Event) {
        let dcg = &self.platform.dcg;
        let channel = transfer.plan.path[transfer.hop];
        let c = dcg.channel(channel);
        if let Datum::Block(block) = transfer.plan.datum
            && !dcg.channel_lost(channel)
        {
            self.orphans.insert(event, (c.from, c.to, block));
            return;
        }
        if let Datum::Block(block) = transfer.plan.datum
            && self.residency.arriving(c.to, block).is_some()
        {
            self.residency.cancel(c.to, block);
        }
        // Its landing is still among the events, and comes to nothing.
        self.stale += 1;
        let m = c.medium.0 as usize;
        self.media.busy_until[m] = self.media.busy_until[m].min(self.now);
        if let Some(gpu) = dcg.blocking_device(channel) {
            let g = &mut self.devices[gpu.0 as usize];
            g.copy_busy_until = g.copy_busy_until.min(self.now);
        }
    }

    /// A lost device's running job ends with its output, and its framebuffer is lost.
    fn lose_device(&mut self, device: DeviceId) {
        let d = device.0 as usize;
        let weight = self.queues.weight();
        if let Some(running) = self.devices[d].running.take() {
            // Its end is still among the events, and comes to nothing.
            self.stale += usize::from(!running.handed);
            for &(m, b) in &running.pins {
                self.residency.unpin(m, b);
            }
            self.devices[d].busy_s += (self.now - running.start).secs();
            let radiance = running.view.kind == schedulers::JobKind::RayIntersect;
            let recovery = self.recovery.as_mut().expect("a run with faults recovers");
            recovery.lose_output(
                self.workload,
                &running.output,
                radiance,
                running.view.rays / weight,
            );
        }
        let recovery = self.recovery.as_mut().expect("a run with faults recovers");
        recovery.lose_film(d);
        self.devices[d].film = self.workload.film();
        self.plan_ends[d] = SimTime::NEVER;
    }

    /// Hands a job's chunks on lost memories to recovery: their rays are lost.
    fn lose_chunks_on_lost_memories(&mut self, job: &mut Job<W>) {
        let dcg = &self.platform.dcg;
        let recovery = self.recovery.as_mut().expect("a run with faults recovers");
        job.chunks.retain(|chunk| {
            let lost = dcg.memory_lost(chunk.memory);
            if lost {
                recovery.lose_rays(self.workload, &chunk.rays);
            }
            !lost
        });
    }

    /// Rays of waiting jobs that lie on lost memories are lost; a job left with none is gone.
    fn lose_pending_rays(&mut self) {
        let mut pending = std::mem::take(&mut self.queues.pending);
        for job in pending.values_mut() {
            self.lose_chunks_on_lost_memories(job);
        }
        for job in pending.values().filter(|j| j.chunks.is_empty()) {
            self.queues.close(job.kind, job.block, job.id);
        }
        pending.retain(|_, j| !j.chunks.is_empty());
        self.queues.pending = pending;
    }

    /// Orphan hops from or to a memory now lost are void: the room one reserved on a memory
    /// still there is given back.
    fn settle_orphans(&mut self) {
        let dcg = &self.platform.dcg;
        let residency = &mut self.residency;
        self.orphans.retain(|_, &mut (from, to, block)| {
            if !dcg.memory_lost(from) && !dcg.memory_lost(to) {
                return true;
            }
            if !dcg.memory_lost(to) {
                residency.cancel(to, block);
            }
            false
        });
    }

    /// A block whose every disk copy is lost (its only home was on a lost node) keeps a copy
    /// where one is left: the first memory that holds it pins it for the rest of the frame, so
    /// that no eviction takes the last one.
    fn keep_last_copies(&mut self) {
        let dcg = &self.platform.dcg;
        for b in 0..self.residency.blocks() {
            let block = BlockId(b as u32);
            let holders = self.residency.holders(block);
            let kept = |m: &MemoryId| {
                dcg.memory(*m).kind == MemoryKind::Disk || self.last_copies.contains(&(*m, block))
            };
            if holders.iter().any(kept) {
                continue;
            }
            if let Some(&memory) = holders.first() {
                self.residency.pin(memory, block);
                self.last_copies.insert((memory, block));
            }
        }
    }

    /// Returns an error when the frame cannot finish: no device is left, or some block has no
    /// copy left (or none that every device left can reach).
    fn check_survivable(&self, label: &str) -> Result<(), EngineError<W::Error>> {
        let dcg = &self.platform.dcg;
        let at = self.now.secs();
        if dcg.live_devices().next().is_none() {
            return Err(EngineError::Lost(format!(
                "{label} at {at:.6} s: no device is left to finish the frame"
            )));
        }
        for b in 0..self.residency.blocks() {
            let block = BlockId(b as u32);
            let holders = self.residency.holders(block);
            if holders.is_empty() {
                return Err(EngineError::Lost(format!(
                    "{label} at {at:.6} s: no copy of block {b} is left (its only home was lost)"
                )));
            }
            let bytes = self.residency.block_bytes(block);
            if let Some(device) = dcg
                .live_devices()
                .find(|d| dcg.fastest_path(&holders, d.memory, bytes).is_none())
            {
                return Err(EngineError::Lost(format!(
                    "{label} at {at:.6} s: {} can no longer reach a copy of block {b}",
                    device.name
                )));
            }
        }
        Ok(())
    }
}
