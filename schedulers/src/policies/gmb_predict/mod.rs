//! `gmb-predict`: `gmb` plus job prediction (Son and Yoon 2017).
//!
//! From each RayIntersect job on the timelines (running, or placed by this call) it predicts
//! the ray queues the job will generate: for the job's block, the average outflow per ray
//! observed so far (rays out to each kind and block, over rays in), times the job's rays. The
//! largest predicted queues of at least one ray (`PREDICTED_PER_JOB` of them) become candidates
//! that are ready when their source job is expected to end, with their rays on that job's memory.
//! Schedule treats them like waiting jobs; one that is placed reserves its device's time, and
//! its block's T-jobs go to the engine as prefetches to that device's memory.
//!
//! Beside the policy, `misses` measures the paper's Table 2 (mis-ordering, mis-fetching) on
//! what the policy sees, and reports it as the policy's figures; it decides nothing.

use std::cmp::Reverse;
use std::collections::BTreeMap;

use super::gmb::{self, Candidate, Choice, Origin, Placed, Planner, Prediction, RaysFrom};
use crate::dcg::DeviceId;
use crate::job::{BlockId, JobId, JobKind};
use crate::params::Values;
use crate::scheduler::{DevicePlan, PendingJob, Scheduler, SchedulerView};
use crate::time::SimTime;

mod misses;

pub use misses::FIGURES;
use misses::Misses;

/// Predicted queues per RayIntersect job: the largest ones.
const PREDICTED_PER_JOB: usize = 8;

/// A predicted job: the job expected to produce its rays, its kind and its block.
type Key = (JobId, JobKind, BlockId);

/// A set of job kinds, a bit each.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Kinds(u8);

impl Kinds {
    /// Returns the set of `kind` alone.
    fn of(kind: JobKind) -> Self {
        Self(1 << kind.index())
    }

    /// Adds the kinds of `other`.
    fn add(&mut self, other: Kinds) {
        self.0 |= other.0;
    }

    /// Returns true when no kind is in both.
    fn is_disjoint(self, other: Kinds) -> bool {
        self.0 & other.0 == 0
    }
}

/// The queues (block, kind) that have a job in a view (pending, planned or running): by
/// block, their kinds.
#[derive(Clone, Debug, Default)]
struct Queues(Vec<Kinds>);

impl Queues {
    /// Returns the kinds of the queues on `block`.
    fn on(&self, block: BlockId) -> Kinds {
        self.0.get(block.0 as usize).copied().unwrap_or_default()
    }
}

impl FromIterator<(BlockId, JobKind)> for Queues {
    fn from_iter<I: IntoIterator<Item = (BlockId, JobKind)>>(queues: I) -> Self {
        let mut by_block: Vec<Kinds> = Vec::new();
        for (block, kind) in queues {
            grown(&mut by_block, block.0 as usize, Kinds::default()).add(Kinds::of(kind));
        }
        Self(by_block)
    }
}

/// Returns entry `i` of a table by index, grown with `fill` to hold it.
#[inline]
fn grown<T: Clone>(table: &mut Vec<T>, i: usize, fill: T) -> &mut T {
    if table.len() <= i {
        table.resize(i + 1, fill);
    }
    &mut table[i]
}

/// Rays that went from one block's RayIntersect jobs to each (kind, block).
#[derive(Clone, Debug, Default)]
struct Outflow {
    rays_in: u64,
    /// Each queue that has had an outflow and its rays, most first, then by queue: the order
    /// of what a job is expected to produce.
    ranked: Vec<((JobKind, BlockId), u64)>,
    /// By queue ([`queue_slot`]): its place in `ranked` (`u32::MAX` for none).
    place: Vec<u32>,
}

/// Returns a queue's slot in [`Outflow::place`].
fn queue_slot((kind, block): (JobKind, BlockId)) -> usize {
    block.0 as usize * 2 + kind.index()
}

impl Outflow {
    /// Adds a finished job's rays in and out. The ranking is kept in place: a job raises a
    /// few queues' rays, so it is nearly in order, which the (stable, run-finding) sort reads
    /// in about one pass; each queue ranks once (by its rays, then by itself), so it is the
    /// order that sorting every queue afresh gives.
    fn add(&mut self, rays_in: u64, outputs: &[(JobKind, BlockId, u64)]) {
        self.rays_in += rays_in;
        for &(kind, block, rays) in outputs {
            let place = grown(&mut self.place, queue_slot((kind, block)), u32::MAX);
            match *place {
                u32::MAX => {
                    *place = self.ranked.len() as u32;
                    self.ranked.push(((kind, block), rays));
                }
                at => self.ranked[at as usize].1 += rays,
            }
        }
        (self.ranked).sort_by_key(|&(queue, out)| (Reverse(out), queue));
        for (at, &(queue, _)) in self.ranked.iter().enumerate() {
            self.place[queue_slot(queue)] = at as u32;
        }
    }
}

/// The gmb-predict policy: what it has learned of outflows, and the instrument of its misses.
#[derive(Debug, Default)]
pub struct GmbPredict {
    outflow: BTreeMap<BlockId, Outflow>,
    /// The paper's Table 2, measured beside the policy.
    misses: Misses,
    /// gmb's tables.
    tables: gmb::Tables,
    /// gmb's settings.
    settings: gmb::Settings,
    /// When it asked to be called again.
    recall: Option<SimTime>,
}

impl GmbPredict {
    /// Returns gmb-predict set by `values` (of gmb's [`gmb::PARAMS`]).
    pub fn new(values: &Values) -> Self {
        Self {
            settings: gmb::Settings::new(values),
            ..Self::default()
        }
    }
}

/// Prediction during one call of Schedule: the policy, the view its candidates borrow, and
/// the queues in that view.
struct Calls<'p, 'v> {
    policy: &'p mut GmbPredict,
    view: &'v SchedulerView<'v>,
    queues: Queues,
}

/// Returns the queues that have a job in the view.
fn queues(view: &SchedulerView) -> Queues {
    let running = view.devices.iter().filter_map(|d| d.running.as_ref());
    view.pending
        .iter()
        .chain(view.planned_jobs)
        .chain(running)
        .map(|j| (j.block, j.kind))
        .collect()
}

impl GmbPredict {
    /// Returns the [`PREDICTED_PER_JOB`] queues of at least one ray a RayIntersect job of
    /// `rays` rays on `block` is expected to produce, the most rays first, then by queue.
    fn predict(&self, block: BlockId, rays: u64) -> Vec<((JobKind, BlockId), u64)> {
        let Some(outflow) = self.outflow.get(&block).filter(|o| o.rays_in > 0) else {
            return Vec::new();
        };
        let expected = |out: u64| {
            let expected = rays as f64 * out as f64 / outflow.rays_in as f64;
            expected.round() as u64
        };
        // The expected rays fall along the ranking (they grow with the outflow), so the
        // largest are its first; queues past them that round to as many rays as the last
        // kept tie with it, and the order by queue decides among them.
        let mut queues: Vec<((JobKind, BlockId), u64)> = Vec::new();
        for &(queue, out) in &outflow.ranked {
            let n = expected(out);
            let past = queues.len() >= PREDICTED_PER_JOB && n < queues[PREDICTED_PER_JOB - 1].1;
            if n < 1 || past {
                break;
            }
            queues.push((queue, n));
        }
        queues.sort_by_key(|&(queue, n)| (Reverse(n), queue));
        queues.truncate(PREDICTED_PER_JOB);
        queues
    }
}

impl<'v> Calls<'_, 'v> {
    /// Returns the predicted jobs of a RayIntersect job ending at `end` on `device`.
    fn predicted_by(&self, job: &PendingJob, device: DeviceId, end: SimTime) -> Vec<Candidate<'v>> {
        if job.kind != JobKind::RayIntersect {
            return Vec::new();
        }
        let memory = self.view.dcg.device(device).memory;
        let per_ray = gmb::bytes_per_ray(&job.chunks);
        self.policy
            .predict(job.block, job.rays)
            .into_iter()
            .map(|((kind, block), rays)| Candidate {
                kind,
                block,
                rays,
                ready: end,
                origin: Origin::Predicted { source: job.id },
                rays_from: RaysFrom::On(memory, (rays as f64 * per_ray) as u64),
            })
            .collect()
    }
}

impl<'v> Prediction<'v> for Calls<'_, 'v> {
    fn chose(
        &mut self,
        planner: &Planner<'v>,
        device: DeviceId,
        candidates: &[Candidate<'v>],
        choice: &Choice,
    ) {
        let chosen = &candidates[choice.index];
        // Only a chosen job's first selection counts: a later one needs no search of ties.
        let tied: Vec<&Candidate> = match self.policy.misses.wants_ties(chosen) {
            true => (planner.tied(device, candidates, choice).into_iter())
                .map(|i| &candidates[i])
                .collect(),
            false => Vec::new(),
        };
        self.policy
            .misses
            .chose(self.view.timing, device, chosen, &tied);
    }

    fn placed(
        &mut self,
        candidate: &Candidate<'v>,
        device: DeviceId,
        placed: Placed,
    ) -> Vec<Candidate<'v>> {
        match &candidate.origin {
            Origin::Waiting(job) => self.predicted_by(job, device, placed.end),
            Origin::Predicted { .. } => {
                if placed.transfers_block {
                    let memory = self.view.dcg.device(device).memory;
                    let queues = &self.queues;
                    (self.policy.misses).issued(memory, candidate.kind, candidate.block, queues);
                }
                Vec::new()
            }
        }
    }
}

impl Scheduler for GmbPredict {
    fn calls(&self) -> crate::scheduler::Calls {
        self.settings.calls()
    }

    fn recall_at(&self) -> Option<SimTime> {
        self.recall
    }

    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let queues = queues(view);
        self.misses.observe(view, &queues);
        let mut candidates = gmb::waiting(view);
        let mut calls = Calls {
            policy: self,
            view,
            queues,
        };
        // Every RayIntersect job on the timelines predicts: the running ones, and the planned
        // ones the engine keeps from earlier calls (each expected to end after the committed
        // work and those before it on its device, waits for data left out), as well as those
        // this call places.
        for (d, state) in view.devices.iter().enumerate() {
            let device = DeviceId(d as u32);
            if let Some(job) = &state.running {
                candidates.extend(calls.predicted_by(job, device, state.running_until));
            }
            // After the committed work (started plans are not in the view's jobs).
            let mut end = state.busy_until;
            for job in view.replaceable(device) {
                end = end.after(view.timing.exec(device, job.kind, job.block, job.rays));
                candidates.extend(calls.predicted_by(job, device, end));
            }
        }
        let mut tables = std::mem::take(&mut calls.policy.tables);
        let settings = calls.policy.settings;
        let (plans, recall) = gmb::schedule(view, candidates, &mut calls, &mut tables, &settings);
        self.tables = tables;
        self.recall = Some(recall);
        plans
    }

    fn job_finished(
        &mut self,
        job: &PendingJob,
        _device: DeviceId,
        outputs: &[(JobKind, BlockId, u64)],
    ) {
        self.misses.job_finished(job, outputs);
        if job.kind != JobKind::RayIntersect {
            return;
        }
        (self.outflow.entry(job.block).or_default()).add(job.rays, outputs);
    }

    fn figures(&self) -> Vec<(&'static str, f64)> {
        self.misses.figures()
    }
}

#[cfg(test)]
mod tests;
