//! Jobs started and ended on the devices: a device's head taken when its data are there, the
//! job run (its block used, the device's wait for data ended), its end (its time counted, the
//! timing model refined, its pins released), and what the devices spent.

use schedulers::dcg::Dcg;
use schedulers::{BlockId, DeviceId, MemoryId, PendingJob, Residency, SimTime};

use super::Devices;
use crate::jobs::Job;
use crate::workload::{JobOutput, Workload};

/// A job running on a device, with what it produced (delivered when it ends).
pub(crate) struct Running<W: Workload> {
    /// The job's id, kind, block and ray count.
    pub(crate) view: PendingJob,
    /// What it produced (a job handed to the backend: empty until its completion).
    pub(crate) output: JobOutput<W>,
    /// When it started.
    pub(crate) start: SimTime,
    /// When it ends (a job handed to the backend: the timing model's estimate).
    pub(crate) end: SimTime,
    /// The duration the timing model predicted at its start, seconds.
    pub(crate) predicted: f64,
    /// The pins it holds.
    pub(crate) pins: Vec<(MemoryId, BlockId)>,
    /// Whether it was handed to the backend (its wall time is then its duration).
    pub(crate) handed: bool,
}

/// A device's next job, taken off its plan to start: the job and the pins its plan held.
pub(crate) struct Ready<W: Workload> {
    /// The job.
    pub(crate) job: Job<W>,
    /// The pins it holds while it runs.
    pub(crate) pins: Vec<(MemoryId, BlockId)>,
}

impl<W: Workload> Devices<W> {
    /// Takes device `d`'s next job off its plan if the device is idle and the job's data are
    /// there; the job after it becomes the head.
    pub(crate) fn take_ready(
        &mut self,
        d: usize,
        now: SimTime,
        dcg: &Dcg,
        residency: &mut Residency,
    ) -> Option<Ready<W>> {
        let memory = dcg.devices[d].memory;
        let rt = &self.devices[d];
        if rt.running.is_some() || rt.copy_busy_until > now {
            return None;
        }
        let head = rt.plan.front()?;
        // The cheapest test first: an idle device's head is tried in every pass.
        let ready = residency.holds(memory, head.job.block)
            && head.transfers.iter().all(|t| t.arrived())
            && head.job.chunks.iter().all(|c| c.memory == memory);
        if !ready {
            return None;
        }
        let mut planned = self.devices[d].plan.pop_front().expect("head exists");
        self.promote(d, dcg, residency);
        Some(Ready {
            pins: std::mem::take(&mut planned.pins),
            job: planned.job,
        })
    }

    /// Returns the duration the timing model expects of job `job` on `device`.
    pub(crate) fn predict(&self, device: DeviceId, job: &PendingJob) -> f64 {
        self.timing.exec(device, job.kind, job.block, job.rays)
    }

    /// Device `d` runs `running` from `now`, its block on `memory`: the block is used there,
    /// and the device no longer waits for data.
    pub(crate) fn start(
        &mut self,
        d: usize,
        running: Running<W>,
        memory: MemoryId,
        now: SimTime,
        residency: &mut Residency,
    ) {
        residency.touch(memory, running.view.block);
        self.prefetches.used(memory, running.view.block);
        let rt = &mut self.devices[d];
        if let Some(since) = rt.waiting_since.take() {
            rt.stall_s += (now - since).secs();
        }
        rt.estimated_end = now.after(running.predicted);
        rt.running = Some(running);
    }

    /// The backend says what the job it was handed on `device` produced.
    pub(crate) fn complete(&mut self, device: DeviceId, output: JobOutput<W>) {
        let running = self.devices[device.0 as usize]
            .running
            .as_mut()
            .expect("a handed job completes on a device that runs it");
        running.output = output;
    }

    /// Device `d`'s job ends at `now`: its time counts, refines the timing model, and its pins
    /// are released. Returns the job.
    pub(crate) fn finish(
        &mut self,
        d: usize,
        now: SimTime,
        residency: &mut Residency,
    ) -> Running<W> {
        let rt = &mut self.devices[d];
        let running = rt.running.take().expect("a job runs");
        let seconds = (now - running.start).secs();
        rt.busy_s += seconds;
        let job = &running.view;
        let device = DeviceId(d as u32);
        self.timing
            .observe(device, job.kind, job.block, job.rays, seconds);
        for &(m, b) in &running.pins {
            residency.unpin(m, b);
        }
        running
    }

    /// Device `d` is lost at `now`: its running job, if any, ends with it (its pins
    /// released, its time counted) and is returned.
    pub(crate) fn lose(
        &mut self,
        d: usize,
        now: SimTime,
        residency: &mut Residency,
    ) -> Option<Running<W>> {
        let rt = &mut self.devices[d];
        let running = rt.running.take()?;
        for &(m, b) in &running.pins {
            residency.unpin(m, b);
        }
        rt.busy_s += (now - running.start).secs();
        Some(running)
    }

    /// Returns what the devices spent at the frame's end: seconds waiting for data, summed,
    /// and each one's seconds running jobs.
    pub(crate) fn spent(&self) -> (f64, Vec<f64>) {
        (
            self.devices.iter().map(|d| d.stall_s).sum(),
            self.devices.iter().map(|d| d.busy_s).collect(),
        )
    }
}
