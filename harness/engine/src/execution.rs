//! E-jobs run: a device's head started when its data are there, its end taken in (its rays
//! delivered, the timing model refined, the policy told), and the completions of what was
//! handed to the backend applied.

use crate::EngineError;
use crate::backend::{Backend, Completion, JobStart, TransferSample};
use crate::engine::Engine;
use crate::events::Event;
use crate::metrics::JobSample;
use crate::plans::Transfer;
use crate::resources::Running;
use crate::workload::{Counters, JobInput, JobOutput, Workload};

impl<W: Workload, B: Backend<W>> Engine<'_, W, B> {
    /// Starts the device's next planned job if it is idle and the job's data are there.
    pub(crate) fn try_start_job(&mut self, d: usize) -> Result<bool, EngineError<W::Error>> {
        let platform = self.platform;
        let device = &platform.dcg.devices[d];
        let rt = &self.devices[d];
        if rt.running.is_some() || rt.copy_busy_until > self.now {
            return Ok(false);
        }
        let Some(head) = rt.plan.front() else {
            return Ok(false);
        };
        // The cheapest test first: an idle device's head is tried in every pass.
        let ready = self.residency.holds(device.memory, head.job.block)
            && head.transfers.iter().all(Transfer::arrived)
            && head.job.chunks.iter().all(|c| c.memory == device.memory);
        if !ready {
            return Ok(false);
        }
        let mut planned = self.devices[d].plan.pop_front().expect("head exists");
        self.queues
            .close(planned.job.kind, planned.job.block, planned.job.id);
        self.promote(d);
        let view = planned.job.view();
        let (rays, shadows) = planned.job.take_rays();
        let predicted = self
            .timing
            .exec(device.id, view.kind, view.block, view.rays);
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
        self.residency.touch(device.memory, view.block);
        self.prefetches.used(device.memory, view.block);
        let rt = &mut self.devices[d];
        if let Some(since) = rt.waiting_since.take() {
            rt.stall_s += (self.now - since).secs();
        }
        rt.estimated_end = self.now.after(predicted);
        self.trace.span(
            self.now,
            d,
            || format!("{} b{}", view.kind.label(), view.block.0),
            view.kind.label(),
            end,
        );
        self.devices[d].running = Some(Running {
            view,
            output,
            start: self.now,
            end,
            predicted,
            pins: std::mem::take(&mut planned.pins),
            handed,
        });
        if !handed {
            self.events.push(end, Event::JobEnd(device.id));
        }
        self.metrics.jobs += 1;
        Ok(true)
    }

    /// Delivers a finished job's rays and deposits, refines the timing model, tells the policy.
    pub(crate) fn finish_job(&mut self, d: usize) {
        let running = self.devices[d].running.take().expect("a job runs");
        if running.handed {
            self.metrics.job_wall_s += (self.now - running.start).secs();
            self.metrics.kernel_wall_s += running.output.kernel_s;
        }
        let platform = self.platform;
        let device = &platform.dcg.devices[d];
        let seconds = (self.now - running.start).secs();
        self.devices[d].busy_s += seconds;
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
        self.timing.observe(
            device.id,
            running.view.kind,
            running.view.block,
            running.view.rays,
            seconds,
        );
        for &(m, b) in &running.pins {
            self.residency.unpin(m, b);
        }
        let outputs = self.deliver(running.output, device.memory, Some(d));
        self.fell_idle |= self.devices[d].plan.is_empty();
        self.scheduler
            .job_finished(&running.view, device.id, &outputs);
    }

    /// Waits for the backend's next completions, applies what each brought and queues its
    /// event at the clock's time then.
    pub(crate) fn await_completions(&mut self) -> Result<(), EngineError<W::Error>> {
        let (clock, completions) = self.backend.await_completions()?;
        self.handed -= completions.len();
        self.now = self.now.max(clock);
        for completion in completions {
            self.complete(completion);
        }
        self.hold_overdue_moves();
        Ok(())
    }

    /// Applies one completion: a job's output, or a block's hop landed.
    fn complete(&mut self, completion: Completion<W>) {
        match completion {
            Completion::Job { device, output } => {
                let running = self.devices[device.0 as usize]
                    .running
                    .as_mut()
                    .expect("a handed job completes on a device that runs it");
                running.output = output;
                self.events.push(self.now, Event::JobEnd(device));
            }
            Completion::Moved { medium, seconds } => {
                let m = medium.0 as usize;
                let moving = self.media.moving[m]
                    .take()
                    .expect("a handed move lands on its medium");
                let dcg = &self.platform.dcg;
                let c = dcg.channel(moving.channel);
                self.media.busy_until[m] = self.now;
                if moving.pinned {
                    self.residency.unpin(c.from, moving.block);
                }
                if let Some(gpu) = dcg.blocking_device(moving.channel) {
                    self.devices[gpu.0 as usize].copy_busy_until = self.now;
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
                        (self.busy_so_far(d) - before).clamp(0.0, seconds);
                }
                self.events.push(self.now, moving.event);
            }
        }
    }

    /// Moves still out past their modelled end are shown ending now, not in the past, as a
    /// simulated run would never show them: the medium busy, the block on its way.
    fn hold_overdue_moves(&mut self) {
        for (m, moving) in self.media.moving.iter().enumerate() {
            if let Some(moving) = moving {
                let to = self.platform.dcg.channel(moving.channel).to;
                self.media.busy_until[m] = self.media.busy_until[m].max(self.now);
                self.residency.postpone(to, moving.block, self.now);
            }
        }
    }
}
