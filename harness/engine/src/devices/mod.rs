//! The compute devices at run time. Each one's planned jobs in order, with their transfers,
//! pins and holds (`plans`, `holds`); its prefetches for jobs the policy expects
//! (`prefetch`); its running job, what it spent computing and waiting for data; the timing
//! model of their jobs; and the ledger of what became of prefetches. `running` starts and
//! ends jobs and counts what the devices spent; `hops` starts and lands the planned transfers'
//! hops as far as the plans are concerned (the medium and the backend are the loop's); `lost`
//! gives plans up to a fault; `projection` places the planned work on timelines for the
//! policy's view; `diagnosis` says what a stalled run's devices wait for; `transit` finds and
//! frees a cycle of blocks in transit, the one way pins wait on each other.

mod diagnosis;
mod holds;
mod hops;
mod lost;
mod plans;
mod prefetch;
mod projection;
mod running;
mod transit;

use std::collections::VecDeque;

use schedulers::dcg::{ChannelId, Dcg};
use schedulers::{
    BlockId, DeviceId, DeviceState, Fetch, MemoryId, Residency, SimTime, TimingModel,
};

use crate::jobs::Job;
use crate::media::Media;
use crate::workload::Workload;
use plans::Planned;
use prefetch::{Prefetch, PrefetchLedger};

pub(crate) use hops::{Leaving, Prepared};
pub(crate) use lost::InFlight;
pub use prefetch::PrefetchCounts;
pub(crate) use prefetch::PrefetchStep;
pub(crate) use projection::{Placing, Projection, Snapshot};
pub(crate) use running::Running;

/// Every compute device's plans, prefetches and running job, the timing model of their jobs,
/// and the prefetch ledger.
pub(crate) struct Devices<W: Workload> {
    /// By device id.
    devices: Vec<Device<W>>,
    /// What jobs are expected to take, refined as they end.
    timing: TimingModel,
    /// What became of the prefetches.
    prefetches: PrefetchLedger,
}

/// A compute device at run time.
struct Device<W: Workload> {
    /// Planned jobs in order.
    plan: VecDeque<Planned<W>>,
    /// Block transfers for jobs the policy expects, in order.
    prefetch: Vec<Prefetch>,
    /// When its plan's transfers leave, as its last plan said.
    fetch: Fetch,
    /// The running job.
    running: Option<Running<W>>,
    /// The timing model's estimate of the running job's end.
    estimated_end: SimTime,
    /// Until when a copy occupies it (GPUs that cannot overlap copies with kernels).
    copy_busy_until: SimTime,
    /// Seconds spent running jobs.
    busy_s: f64,
    /// Since when its next job has waited for data, if it does.
    waiting_since: Option<SimTime>,
    /// Seconds its next job waited for data.
    stall_s: f64,
}

impl<W: Workload> Devices<W> {
    /// Returns `devices` idle devices, their jobs timed by `timing`.
    pub(crate) fn new(devices: usize, timing: TimingModel) -> Self {
        Self {
            devices: (0..devices)
                .map(|_| Device {
                    plan: VecDeque::new(),
                    prefetch: Vec::new(),
                    fetch: Fetch::Ahead,
                    running: None,
                    estimated_end: SimTime::ZERO,
                    copy_busy_until: SimTime::ZERO,
                    busy_s: 0.0,
                    waiting_since: None,
                    stall_s: 0.0,
                })
                .collect(),
            timing,
            prefetches: PrefetchLedger::default(),
        }
    }

    /// Returns the number of devices.
    pub(crate) fn len(&self) -> usize {
        self.devices.len()
    }

    /// Returns the timing model.
    pub(crate) fn timing(&self) -> &TimingModel {
        &self.timing
    }

    /// Returns the number of jobs planned on device `d`.
    pub(crate) fn planned(&self, d: usize) -> usize {
        self.devices[d].plan.len()
    }

    /// Returns the most jobs planned on any device.
    pub(crate) fn deepest(&self) -> usize {
        self.devices.iter().map(|d| d.plan.len()).max().unwrap_or(0)
    }

    /// Returns true when plan `p` of device `d` may move its data now: always when the
    /// device fetches ahead; on demand, only its next job, once it runs nothing.
    pub(crate) fn may_fetch(&self, d: usize, p: usize) -> bool {
        let rt = &self.devices[d];
        match rt.fetch {
            Fetch::Ahead => true,
            Fetch::OnDemand => p == 0 && rt.running.is_none(),
        }
    }

    /// Returns true when no device runs a job or has one planned.
    pub(crate) fn drained(&self) -> bool {
        self.devices
            .iter()
            .all(|d| d.running.is_none() && d.plan.is_empty())
    }

    /// Returns true when a device that is not lost runs nothing and has nothing planned.
    pub(crate) fn any_idle(&self, dcg: &Dcg) -> bool {
        self.devices
            .iter()
            .zip(&dcg.devices)
            .any(|(d, c)| d.running.is_none() && d.plan.is_empty() && !dcg.device_lost(c.id))
    }

    /// Returns true when device `d` has no job planned.
    pub(crate) fn plan_empty(&self, d: usize) -> bool {
        self.devices[d].plan.is_empty()
    }

    /// Returns when device `d`'s running job ends, if it runs one.
    pub(crate) fn running_end(&self, d: usize) -> Option<SimTime> {
        self.devices[d].running.as_ref().map(|r| r.end)
    }

    /// Returns the seconds device `d` has spent running jobs until `now`, the running one's
    /// share included.
    pub(crate) fn busy_so_far(&self, d: usize, now: SimTime) -> f64 {
        let rt = &self.devices[d];
        rt.busy_s + rt.running.as_ref().map_or(0.0, |r| (now - r.start).secs())
    }

    /// Returns true when the channel's medium is free and, for a GPU that cannot overlap
    /// copies, the GPU runs no job.
    pub(crate) fn channel_ready(
        &self,
        channel: ChannelId,
        dcg: &Dcg,
        media: &Media,
        now: SimTime,
    ) -> bool {
        if media.busy(dcg.channel(channel).medium, now) {
            return false;
        }
        match dcg.blocking_device(channel) {
            Some(gpu) => {
                let g = &self.devices[gpu.0 as usize];
                g.running.is_none() && g.copy_busy_until <= now
            }
            None => true,
        }
    }

    /// A copy occupies the GPU (one that cannot overlap copies) until `until`.
    pub(crate) fn copy_until(&mut self, gpu: DeviceId, until: SimTime) {
        self.devices[gpu.0 as usize].copy_busy_until = until;
    }

    /// A copy on the GPU is void: it is free of it from `now`.
    pub(crate) fn end_copy(&mut self, gpu: DeviceId, now: SimTime) {
        let g = &mut self.devices[gpu.0 as usize];
        g.copy_busy_until = g.copy_busy_until.min(now);
    }

    /// Every device that runs nothing and has a plan waits for its next job's data from
    /// `now`, unless it already did.
    pub(crate) fn note_waiting(&mut self, now: SimTime) {
        for d in &mut self.devices {
            if d.running.is_none() && !d.plan.is_empty() && d.waiting_since.is_none() {
                d.waiting_since = Some(now);
            }
        }
    }

    /// Blocks left `memory`: a prefetched one no job used was wasted, and the plans that held
    /// one fetch it again.
    pub(crate) fn evicted(
        &mut self,
        memory: MemoryId,
        evicted: &[BlockId],
        dcg: &Dcg,
        residency: &mut Residency,
    ) {
        for &block in evicted {
            self.prefetches.evicted(memory, block);
        }
        self.yield_holds(memory, evicted, dcg, residency);
    }

    /// Returns the planned jobs a plan may still replace (none of their transfers has left),
    /// device by device.
    pub(crate) fn unstarted_jobs(&self) -> impl Iterator<Item = &Job<W>> {
        self.devices
            .iter()
            .flat_map(|d| d.plan.iter().filter(|p| !p.started()).map(|p| &p.job))
    }

    /// Writes each device's state at `now` over `states`, with when it is free for new work
    /// (`busy`) and after all its planned work (`planned`), [`SimTime::NEVER`] where not
    /// placed.
    pub(crate) fn fill_states(
        &self,
        states: &mut Vec<DeviceState>,
        now: SimTime,
        busy: Option<&[SimTime]>,
        planned: Option<&[SimTime]>,
    ) {
        states.resize_with(self.devices.len(), DeviceState::default);
        for (i, (d, state)) in self.devices.iter().zip(states).enumerate() {
            state.running = d.running.as_ref().map(|r| r.view.clone());
            state.running_until = if d.running.is_some() {
                d.estimated_end.max(now)
            } else {
                now
            };
            state.busy_until = busy.map_or(SimTime::NEVER, |b| b[i]);
            state.planned_until = planned.map_or(SimTime::NEVER, |p| p[i]);
            state.planned.clear();
            state.planned.extend(d.plan.iter().map(|p| p.job.id));
        }
    }

    /// Returns the bytes of prefetches no job used and what became of every prefetch, the
    /// ones still queued at the frame's end counted as dropped.
    pub(crate) fn prefetch_outcome(&mut self) -> (u64, PrefetchCounts) {
        let left = self
            .devices
            .iter()
            .flat_map(|d| d.prefetch.iter().map(|p| p.transfer.moved));
        self.prefetches.finish(left)
    }
}
