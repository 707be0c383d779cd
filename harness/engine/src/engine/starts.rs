//! The loop's handlers for what the heartbeat starts and what ends: E-jobs started when their
//! data are there and finished (their rays delivered, the timing model refined, the policy
//! told); hops the devices and the frame prepare put on their channel (a medium occupied,
//! the move handed to the backend, evictions noted); the completions of what was handed to
//! the backend; and the loop's way out of a wait that no event ends, tried only when no event
//! is pending and work is left (so nothing a run that finishes without it computes changes):
//! a head's block waiting in transit (`devices/transit.rs` says why that is the only wait of
//! pins on each other), then a head waiting for room that last copies fill (`loss.rs`).

use schedulers::dcg::{ChannelId, ChannelKind};
use schedulers::{BlockId, MemoryId, SimTime};

use super::Engine;
use crate::EngineError;
use crate::backend::{Backend, Cargo, Completion, JobStart, MoveStart, TransferSample};
use crate::devices::{Leaving, PrefetchStep, Prepared, Running};
use crate::events::Event;
use crate::media::Moving;
use crate::metrics::JobSample;
use crate::workload::{Counters, JobInput, JobOutput, Workload};

impl<W: Workload, B: Backend<W>> Engine<'_, W, B> {
    /// Starts the device's next planned job if it is idle and the job's data are there.
    pub(super) fn try_start_job(&mut self, d: usize) -> Result<bool, EngineError<W::Error>> {
        let platform = self.platform;
        let device = &platform.dcg.devices[d];
        let Some(ready) = self
            .devices
            .take_ready(d, self.now, &platform.dcg, &mut self.residency)
        else {
            return Ok(false);
        };
        let mut job = ready.job;
        self.queues.close(job.kind, job.block, job.id);
        let view = job.view();
        let (rays, shadows) = job.take_rays();
        let predicted = self.devices.predict(device.id, &view);
        let input = JobInput {
            id: view.id,
            kind: view.kind,
            block: view.block,
            rays,
            shadows,
        };
        let (output, end, handed) = match self.backend.start_job(device.id, input)? {
            JobStart::Ran {
                output,
                seconds,
                wall_s,
            } => {
                self.metrics.job_wall_s += wall_s;
                self.metrics.kernel_wall_s += output.kernel_s;
                (output, self.now.after(seconds), false)
            }
            JobStart::Handed => {
                self.handed += 1;
                (JobOutput::default(), self.now.after(predicted), true)
            }
        };
        self.trace.span(
            self.now,
            d,
            || format!("{} b{}", view.kind.label(), view.block.0),
            view.kind.label(),
            end,
        );
        let running = Running {
            view,
            output,
            start: self.now,
            end,
            predicted,
            pins: ready.pins,
            handed,
        };
        self.devices
            .start(d, running, device.memory, self.now, &mut self.residency);
        if !handed {
            self.events.push(end, Event::JobEnd(device.id));
        }
        self.metrics.jobs += 1;
        Ok(true)
    }

    /// Delivers a finished job's rays and deposits, refines the timing model, tells the policy.
    pub(super) fn finish_job(&mut self, d: usize) {
        let running = self.devices.finish(d, self.now, &mut self.residency);
        if running.handed {
            self.metrics.job_wall_s += (self.now - running.start).secs();
            self.metrics.kernel_wall_s += running.output.kernel_s;
        }
        let platform = self.platform;
        let device = &platform.dcg.devices[d];
        let seconds = (self.now - running.start).secs();
        let (nodes, triangles) = running.output.stats.work();
        let weight = self.queues.weight();
        self.metrics.job_samples.push(JobSample {
            device: d,
            kind: running.view.kind,
            block: running.view.block,
            rays: running.view.rays,
            start_s: running.start.secs(),
            seconds,
            predicted_seconds: running.predicted,
            nodes: nodes * weight,
            triangles: triangles * weight,
        });
        let outputs = self.deliver(running.output, device.memory, Some(d));
        if self.devices.plan_empty(d) {
            self.policy.device_fell_idle();
        }
        self.policy.job_finished(&running.view, device.id, &outputs);
    }

    /// Tries, in order, the hops of planned job `p` on device `d` that may start, except where
    /// they would do nothing: transfers not in the plan's waiting list (on a channel or
    /// arrived), ray chunks whose hop's medium is busy, and every transfer while the plan is
    /// blocked (each is such a chunk).
    pub(super) fn try_waiting_hops(
        &mut self,
        d: usize,
        p: usize,
    ) -> Result<bool, EngineError<W::Error>> {
        if self.devices.blocked(d, p, self.now) {
            return Ok(false);
        }
        let mut progressed = false;
        let mut i = 0;
        while let Some((next, t)) = self.devices.next_to_try(d, p, i, &self.media, self.now) {
            progressed |= self.try_hop(d, p, t)?;
            i = self.devices.tried(d, p, next, &self.platform.dcg);
        }
        self.devices
            .note_blocked(d, p, &self.media, self.backend.wall_clock());
        Ok(progressed)
    }

    /// Starts the next hop of transfer `t` of planned job `p` on device `d` if it can.
    pub(super) fn try_hop(
        &mut self,
        d: usize,
        p: usize,
        t: usize,
    ) -> Result<bool, EngineError<W::Error>> {
        let epoch = self.faults.as_ref().map_or(0, |f| f.epoch());
        let leaving = match self.devices.prepare_hop(
            (d, p, t),
            epoch,
            self.now,
            &self.platform.dcg,
            &mut self.residency,
            &self.media,
        ) {
            Prepared::Nothing => return Ok(false),
            Prepared::Done => return Ok(true),
            Prepared::Leaves(leaving) => leaving,
        };
        let (channel, bytes) = (leaving.channel, leaving.bytes);
        // A hop handed to the backend is measured when it lands.
        if self.leave(leaving)? == MoveStart::Modelled {
            let seconds = self.platform.dcg.channel(channel).transfer_time(bytes);
            self.metrics.job_transfer_s += seconds;
            // The part of the hop during which the device that needs it computes.
            if let Some(end) = self.devices.running_end(d) {
                self.metrics.hidden_transfer_s += seconds.min((end - self.now).secs());
            }
        }
        self.devices.hop_left(d, p, t, bytes);
        Ok(true)
    }

    /// Starts every hop of the device's prefetches that can start now; returns true if one
    /// did (or one was dropped or found done).
    pub(super) fn try_prefetch_hops(&mut self, d: usize) -> Result<bool, EngineError<W::Error>> {
        let mut progressed = false;
        let mut i = 0;
        while let Some(step) = self.devices.prefetch_step(
            d,
            i,
            self.now,
            &self.platform.dcg,
            &mut self.residency,
            &self.media,
        ) {
            match step {
                PrefetchStep::Next(next) => i = next,
                PrefetchStep::Changed(next) => {
                    progressed = true;
                    i = next;
                }
                PrefetchStep::Leaves(leaving) => {
                    let bytes = leaving.bytes;
                    self.leave(leaving)?;
                    self.devices.prefetch_left(d, i, bytes);
                    progressed = true;
                    i += 1;
                }
            }
        }
        Ok(progressed)
    }

    /// Starts the next hop of framebuffer transfer `f` if its channel is ready.
    pub(super) fn try_film_hop(&mut self, f: usize) -> Result<bool, EngineError<W::Error>> {
        let platform = self.platform;
        let dcg = &platform.dcg;
        let Some((device, channel)) = self.frame.film_hop(f) else {
            return Ok(false);
        };
        if !self
            .devices
            .channel_ready(channel, dcg, &self.media, self.now)
        {
            return Ok(false);
        }
        let bytes = self.frame.film_bytes();
        self.occupy(
            channel,
            bytes,
            Cargo::Rays,
            Event::FilmHop(device),
            || format!("framebuffer of {}", dcg.device(device).name),
            "framebuffer",
        )?;
        self.frame.film_left(f);
        Ok(true)
    }

    /// Puts a hop a device prepared on its channel: the blocks evicted for it are noted, then
    /// the medium is occupied. Returns how the backend started it.
    pub(super) fn leave(&mut self, leaving: Leaving) -> Result<MoveStart, EngineError<W::Error>> {
        if let Some((to, evicted)) = &leaving.evicted {
            self.note_evicted(*to, evicted);
        }
        let (event, cargo) = (leaving.event, leaving.cargo);
        let category = match (event, cargo) {
            (Event::PrefetchHop { .. }, _) => "prefetch",
            (_, Cargo::Block(_)) => "block",
            (_, Cargo::Rays) => "rays",
        };
        let name = move || match (event, cargo) {
            (Event::PrefetchHop { .. }, Cargo::Block(b)) => format!("prefetch b{}", b.0),
            (_, Cargo::Block(b)) => format!("block b{}", b.0),
            (Event::TransferHop { job, .. }, Cargo::Rays) => format!("rays of job {}", job.0),
            _ => unreachable!("a device's hop moves a block, or its job's rays"),
        };
        self.occupy(leaving.channel, leaving.bytes, cargo, event, name, category)
    }

    /// Counts blocks evicted from a memory, and tells the backend and the devices.
    fn note_evicted(&mut self, memory: MemoryId, evicted: &[BlockId]) {
        let dcg = &self.platform.dcg;
        self.metrics.evictions += evicted.len() as u64;
        self.backend.evicted(evicted, dcg.memory(memory).kind);
        self.devices
            .evicted(memory, evicted, dcg, &mut self.residency);
    }

    /// Occupies a channel with a hop of `bytes` from now; `event` is handled when it lands:
    /// at the channel's modelled end, at once, or when the backend says. Returns how the
    /// backend started it.
    fn occupy(
        &mut self,
        channel: ChannelId,
        bytes: u64,
        cargo: Cargo,
        event: Event,
        name: impl FnOnce() -> String,
        category: &str,
    ) -> Result<MoveStart, EngineError<W::Error>> {
        let dcg = &self.platform.dcg;
        let c = dcg.channel(channel);
        let (medium, kind) = (c.medium, c.kind);
        let modelled = self.now.after(c.transfer_time(bytes));
        let start = self.backend.start_move(c, dcg.memory(c.to).kind, cargo)?;
        // The medium's end as the policies see it, and when this engine may use it again.
        let (end, free) = match start {
            MoveStart::Modelled => (modelled, modelled),
            MoveStart::AtOnce => (self.now, self.now),
            MoveStart::Handed { pin_source } => {
                let Cargo::Block(block) = cargo else {
                    unreachable!("only blocks are handed to a medium")
                };
                if pin_source {
                    self.residency.pin(c.from, block);
                }
                let busy_before = match event {
                    Event::TransferHop { device, .. } => {
                        let d = device.0 as usize;
                        Some((d, self.devices.busy_so_far(d, self.now)))
                    }
                    _ => None,
                };
                let moving = Moving {
                    channel,
                    block,
                    pinned: pin_source,
                    event,
                    busy_before,
                };
                self.media.hand(medium, moving);
                self.handed += 1;
                (modelled, SimTime::NEVER)
            }
        };
        if free != SimTime::NEVER {
            self.events.push(end, event);
        }
        self.media.occupy(medium, end);
        *self.metrics.bytes_moved.entry(kind).or_default() += bytes;
        if let Cargo::Block(_) = cargo {
            self.metrics.block_bytes_moved += bytes;
            self.metrics.block_reads += u64::from(kind == ChannelKind::Disk);
        }
        let busy = &mut self.metrics.medium_busy_s;
        let m = medium.0 as usize;
        if busy.len() <= m {
            busy.resize(m + 1, 0.0);
        }
        busy[m] += (end - self.now).secs();
        if let Some(gpu) = dcg.blocking_device(channel) {
            self.devices.copy_until(gpu, free);
            self.trace
                .span(self.now, gpu.0 as usize, || "dummy".into(), "dummy", end);
        }
        let track = dcg.devices.len() + medium.0 as usize;
        self.trace.span(self.now, track, name, category, end);
        Ok(start)
    }

    /// Waits for the backend's next completions, applies what each brought and queues its
    /// event at the clock's time then.
    pub(super) fn await_completions(&mut self) -> Result<(), EngineError<W::Error>> {
        let (clock, completions) = self.backend.await_completions()?;
        self.handed -= completions.len();
        self.now = self.now.max(clock);
        for completion in completions {
            self.complete(completion);
        }
        self.media
            .hold_overdue(self.now, &self.platform.dcg, &mut self.residency);
        Ok(())
    }

    /// Applies one completion: a job's output, or a block's hop landed.
    fn complete(&mut self, completion: Completion<W>) {
        match completion {
            Completion::Job { device, output } => {
                self.devices.complete(device, output);
                self.events.push(self.now, Event::JobEnd(device));
            }
            Completion::Moved { medium, seconds } => {
                let moving = self.media.land(medium, self.now);
                let dcg = &self.platform.dcg;
                let c = dcg.channel(moving.channel);
                if moving.pinned {
                    self.residency.unpin(c.from, moving.block);
                }
                if let Some(gpu) = dcg.blocking_device(moving.channel) {
                    self.devices.copy_until(gpu, self.now);
                }
                self.metrics.transfer_samples.push(TransferSample {
                    kind: c.kind,
                    bytes: self.residency.block_bytes(moving.block),
                    seconds,
                });
                if let Some((d, before)) = moving.busy_before {
                    // The part of the hop during which the device that needs it computed.
                    self.metrics.job_transfer_s += seconds;
                    self.metrics.hidden_transfer_s +=
                        (self.devices.busy_so_far(d, self.now) - before).clamp(0.0, seconds);
                }
                self.events.push(self.now, moving.event);
            }
        }
    }

    /// Called when no event is pending and work is left: starts the next hop of the first
    /// head whose block waits in transit, taking the room from the copies in transit where it
    /// leads; failing that, moves a last copy out of the room a head waits for. Returns true
    /// if something started (the run goes on), false if nothing could (the run has stalled).
    pub(super) fn break_wait(&mut self) -> Result<bool, EngineError<W::Error>> {
        let dcg = &self.platform.dcg;
        if let Some(waiting) = self.devices.first_in_transit(dcg) {
            self.devices
                .release_transit(&waiting, dcg, &mut self.residency);
            if self.try_hop(waiting.device, 0, waiting.transfer)? {
                return Ok(true);
            }
        }
        if self.move_last_copy_out()? {
            return Ok(true);
        }
        self.rescue_stuck_head()
    }
}
