//! `budge2009`: the scheduler of Budge et al., "Out-of-core Data Management for Path Tracing on
//! Hybrid Resources" (Eurographics 2009), as we reconstruct it.
//!
//! Where each rule comes from. Their abstract says only that a scheduling and
//! data-management layer lets CPUs and GPUs work simultaneously on queued, cached rays; the
//! principles below are how the literature this harness follows describes their scheduler,
//! not checked here against the body of their paper (which we could not read), and every
//! number and exact form is ours, hence a parameter:
//!
//! - **Priority** (principle: queue length and residency; form ours): a job's priority is
//!   its rays, times `resident_weight` when its block is in (or on its way to) the device's
//!   memory.
//! - **GPU batch threshold** (principle: GPUs wait for batches large enough to pay their
//!   launch cost; threshold ours): a GPU takes a job only when the timing model puts its
//!   launch cost (TSetup) at no more than `launch_share` of the job's time; at the default,
//!   half, that is when `rays >= TSetup / per-ray cost` on that GPU and block, so a GPU that
//!   waits for a batch loses at most what the launch would have cost. On platforms without a
//!   CPU the rule is waived (ours: someone must run the small jobs).
//! - **CPUs take what is small** (principle; order ours): a CPU takes first the jobs that no
//!   GPU would take, by priority, and only then the best of the rest. GPUs choose before
//!   CPUs.
//! - **Prefetch of the next task** (principle; the count ours): each device holds `depth`
//!   jobs, the running one included, so the next job's data are fetched while the current one
//!   runs.
//! - **LRU caching** (principle): blocks are cached least recently used first (the engine's
//!   residency, the same for every policy).
//! - **Fetch paths** (ours): data come over the statically fastest path; choosing paths over
//!   the channels' timelines is what Son and Yoon add.

use std::cmp::Reverse;

use crate::dcg::{ComputeDevice, DeviceId, DeviceKind};
use crate::params::{Accepts, Param, Values};
use crate::scheduler::{
    Assignment, DevicePlan, PendingJob, Reads, Scheduler, SchedulerView, on_demand,
};

/// budge2009's parameters: the numbers its rules need that Budge et al. do not give (ours).
pub const PARAMS: &[Param] = &[
    Param {
        name: "launch_share",
        accepts: Accepts::Number {
            min: 1e-6,
            max: 1.0,
        },
        default: "0.5",
        doc: "the GPU batch threshold: a GPU takes a job whose launch (TSetup) is at most this share of the job's time (1: any job)",
    },
    Param {
        name: "resident_weight",
        accepts: Accepts::Count {
            min: 1,
            max: 1_000_000,
        },
        default: "4",
        doc: "a job whose block is in (or on its way to) the device's memory counts this many times its rays",
    },
    Param {
        name: "depth",
        accepts: Accepts::Count { min: 1, max: 64 },
        default: "2",
        doc: "jobs a device holds at once, the running one included",
    },
];

/// The budge2009 policy, set by its [`PARAMS`]. It keeps no state.
#[derive(Clone, Copy, Debug)]
pub struct Budge2009 {
    /// Work per ray over launch a GPU job needs: (1 - launch_share) / launch_share.
    batch_ratio: f64,
    /// A job whose block is in (or on its way to) the device's memory counts this many times
    /// its rays: it saves a fetch, which on the paper's platforms costs about as much as
    /// running a few queues' worth of rays.
    resident_weight: u64,
    /// Jobs a device holds at once, the running one included.
    depth: usize,
}

impl Budge2009 {
    /// Returns budge2009 set by `values` (of [`PARAMS`]).
    pub fn new(values: &Values) -> Self {
        let share = values.number("launch_share");
        Self {
            batch_ratio: (1.0 - share) / share,
            resident_weight: values.count("resident_weight"),
            depth: values.count("depth") as usize,
        }
    }
}

/// What the GPU batch threshold says of the pending jobs in one call: the jobs each GPU would
/// take, and the jobs no GPU would.
struct Batches {
    /// By GPU (its place among the live GPUs): the pending jobs it would take, by index.
    takes: Vec<Vec<usize>>,
    /// By pending job: no GPU would take it.
    small: Vec<bool>,
}

impl Budge2009 {
    /// Returns what the batch threshold says of the view's pending jobs for `gpus` (waived
    /// when the platform has no CPU).
    fn batches(&self, view: &SchedulerView, gpus: &[&ComputeDevice], has_cpu: bool) -> Batches {
        let mut batches = Batches {
            takes: vec![Vec::new(); gpus.len()],
            small: vec![true; view.pending.len()],
        };
        for (i, job) in view.pending.iter().enumerate() {
            for (g, gpu) in gpus.iter().enumerate() {
                if !has_cpu
                    || job.rays as f64 * view.timing.per_ray(gpu.id, job.kind, job.block)
                        >= view.timing.setup(gpu.id) * self.batch_ratio
                {
                    batches.takes[g].push(i);
                    batches.small[i] = false;
                }
            }
        }
        batches
    }

    /// Returns the pending job (by index) `device` takes among `candidates` (ascending) not
    /// yet taken: a CPU (`gpu` none) first what no GPU would take, then by priority, then the
    /// older id.
    fn pick(
        &self,
        view: &SchedulerView,
        device: &ComputeDevice,
        candidates: impl Iterator<Item = usize>,
        cpu_small: Option<&[bool]>,
        taken: &[bool],
    ) -> Option<usize> {
        let priority = |job: &PendingJob| {
            let resident = view.holds_or_awaits(device.memory, job.block);
            job.rays * if resident { self.resident_weight } else { 1 }
        };
        candidates.filter(|&i| !taken[i]).max_by_key(|&i| {
            let job = &view.pending[i];
            (
                cpu_small.is_some_and(|small| small[i]),
                priority(job),
                Reverse(job.id),
            )
        })
    }
}

impl Scheduler for Budge2009 {
    fn reads(&self) -> Reads {
        Reads::NONE
    }

    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let devices: Vec<&ComputeDevice> = view.dcg.live_devices().collect();
        let has_cpu = devices.iter().any(|d| d.kind == DeviceKind::Cpu);
        let gpus: Vec<&ComputeDevice> = devices
            .iter()
            .copied()
            .filter(|d| d.kind == DeviceKind::Gpu)
            .collect();
        let batches = self.batches(view, &gpus, has_cpu);
        // GPUs choose before CPUs.
        let order = gpus
            .iter()
            .copied()
            .enumerate()
            .map(|(g, gpu)| (gpu, Some(g)));
        let cpus = devices.iter().filter(|d| d.kind == DeviceKind::Cpu);
        let order: Vec<(&ComputeDevice, Option<usize>)> =
            order.chain(cpus.map(|&cpu| (cpu, None))).collect();
        let held: Vec<usize> = view
            .devices
            .iter()
            .map(|s| usize::from(s.running.is_some()) + s.planned.len())
            .collect();
        let mut taken = vec![false; view.pending.len()];
        // Round by round, each device takes one more job until it holds `depth`, so that idle
        // devices get work before any device gets its second job.
        let mut added: Vec<Vec<Assignment>> = vec![Vec::new(); view.dcg.devices.len()];
        for round in 0..self.depth {
            for &(device, gpu) in &order {
                let d = device.id.0 as usize;
                if held[d] + added[d].len() > round {
                    continue;
                }
                let best = match gpu {
                    Some(g) => {
                        let candidates = batches.takes[g].iter().copied();
                        self.pick(view, device, candidates, None, &taken)
                    }
                    None => {
                        let small = Some(&batches.small[..]);
                        self.pick(view, device, 0..view.pending.len(), small, &taken)
                    }
                };
                if let Some(i) = best {
                    taken[i] = true;
                    added[d].push(on_demand(view, device.id, &view.pending[i]));
                }
            }
        }
        let mut plans = Vec::new();
        for (d, new) in added.into_iter().enumerate() {
            if new.is_empty() {
                continue;
            }
            let device = DeviceId(d as u32);
            let mut jobs: Vec<Assignment> = view
                .replaceable(device)
                .map(|job| on_demand(view, device, job))
                .collect();
            jobs.extend(new);
            plans.push(DevicePlan::new(device, jobs));
        }
        plans
    }
}

#[cfg(test)]
mod tests {
    use crate::dcg::DeviceKind;
    use crate::registry;
    use crate::synthetic::Fixture;
    use crate::{DeviceId, JobId};

    /// Returns the fixture of one waiting job of `rays` rays with only its first GPU idle, and
    /// that GPU.
    fn gpu_alone(rays: u64) -> (Fixture, DeviceId) {
        let mut fixture = Fixture::new(6, 1);
        fixture.pending[0].rays = rays;
        fixture.pending[0].chunks[0].rays = rays;
        let gpu = fixture
            .dcg
            .devices
            .iter()
            .find(|d| d.kind == DeviceKind::Gpu)
            .unwrap()
            .id;
        for (d, state) in fixture.devices.iter_mut().enumerate() {
            if d != gpu.0 as usize {
                state.planned = vec![JobId(99)];
            }
        }
        (fixture, gpu)
    }

    /// Returns the jobs the policy `text` gives `device`.
    fn given(text: &str, fixture: &Fixture, device: DeviceId) -> usize {
        let plans = registry::build(text).unwrap().schedule(&fixture.view());
        plans
            .iter()
            .filter(|p| p.device == device)
            .map(|p| p.jobs.len())
            .sum()
    }

    #[test]
    fn a_gpu_waits_for_a_batch_that_pays_its_launch() {
        let (small, gpu) = gpu_alone(1);
        let view = small.view();
        let job = &view.pending[0];
        // The threshold: the rays whose work equals the launch cost (launch_share = 0.5).
        let threshold = view.timing.setup(gpu) / view.timing.per_ray(gpu, job.kind, job.block);
        assert!(
            threshold > 2.0,
            "the fixture's GPU has a launch cost worth a batch"
        );
        assert_eq!(
            given("budge2009", &small, gpu),
            0,
            "one ray does not pay a launch"
        );
        assert_eq!(
            given("budge2009(launch_share=1)", &small, gpu),
            1,
            "a share of 1 takes any job"
        );
        let (large, gpu) = gpu_alone(threshold.ceil() as u64 + 1);
        assert_eq!(
            given("budge2009", &large, gpu),
            1,
            "a batch past the threshold"
        );
    }

    #[test]
    fn a_device_holds_depth_jobs() {
        let mut fixture = Fixture::new(3, 20);
        for job in &mut fixture.pending {
            job.rays = 1_000_000;
        }
        for (text, depth) in [("budge2009", 2), ("budge2009(depth=4)", 4)] {
            let plans = registry::build(text).unwrap().schedule(&fixture.view());
            assert!(plans.iter().all(|p| p.jobs.len() == depth), "{text}");
        }
    }
}
