//! The paper's Table 2 as an instrument beside gmb-predict: its two kinds of prediction
//! misses (the text of the table), measured on what the policy sees. It decides nothing: the
//! policy tells it of each choice, each prefetch for a predicted job, each view and each
//! finished job, and it reports the rates as the policy's figures.
//!
//! **Mis-ordering**, "the ratio of wrong choices on the predicted E-job selection": predicted
//! ray counts can make NextJob prefer a job of lower granularity among jobs with the same
//! fetching overhead.
//! - A *selection* is a NextJob choice that fell to the TExec tie-break (other candidates'
//!   data could be on the device's memory at the same instant as the chosen one's) with a
//!   predicted job among the tied ones, chosen or not. A tie of waiting jobs alone is no
//!   selection: their counts are known, so the tie-break cannot get it wrong.
//! - Its jobs' actual rays: a waiting job's rays; a predicted job's, what its source job
//!   produced for that kind and block (none if it produced none), known once the source has
//!   finished. A selection is *decided* once every job in it is known.
//! - It is *wrong* when one of the others has the larger actual TExec on the device chosen
//!   for (the timing model's seconds per ray at the choice, times the actual rays; TSetup is
//!   the device's, the same for all).
//! - `mis_ordering_rate` is the wrong selections over the decided ones. Each chosen job (a
//!   waiting job, or a predicted one: source, kind, block) counts once, at its first
//!   selection, however many calls choose it again (each call replans). Selections not
//!   decided by the frame's end are not counted.
//!
//! **Mis-fetching**, "the ratio of T-jobs for predicted E-jobs that are non-existent":
//! imaginary queues make the policy fetch blocks no job needs.
//! - A *T-job* is a placed predicted job's block transfer to its device's memory (a block
//!   already on, or bound for, that memory needs none, and is not counted). It is one per
//!   (memory, block), from its first issue until its landing is seen: a later call that plans
//!   the block to that memory again for a predicted job re-issues the same T-job, adding the
//!   job's kind to the kinds it is for.
//! - It is a *hit* when a job of one of its kinds on its block, from any source, existed at
//!   some point from its issue to its landing: in a call's view (pending, planned or running)
//!   or reported as an output to `job_finished` (rays of any job, at its end).
//! - Its *landing* is seen by a later call: the block is on the memory, or a call saw it on
//!   its way there and it is gone now (the residency's only way from arriving to absent is
//!   landing, then eviction). It is a *miss* when it landed with no such queue seen.
//! - Between two calls the policy cannot tell whether a queue or the landing came first: the
//!   queues in the view of the call that first sees the landing, and the outputs reported
//!   since the call before, count as before it (a hit: the engine reports outputs when their
//!   job ends, and the block is there for them).
//! - The policy cannot tell which transfer brought the block: any landing on the memory
//!   settles the T-job, another job's fetch of the block included.
//! - `mis_fetching_rate` is the misses over the T-jobs settled. T-jobs not seen landed by the
//!   frame's last call (never started, replaced, landed after it, or landed and evicted
//!   between two calls before any call saw them on their way) are counted neither way.
//!
//! `prediction_miss_rate` is the sum of the two rates; `predicted_jobs` the predicted jobs
//! (source, kind, block) NextJob chose at least once.

use std::collections::BTreeMap;
use std::collections::hash_map::Entry;

use rustc_hash::{FxHashMap, FxHashSet};

use super::{Key, Kinds, Queues, grown};
use crate::dcg::{DeviceId, MemoryId};
use crate::job::{BlockId, JobId, JobKind};
use crate::params::Figure;
use crate::policies::gmb::{Candidate, Origin};
use crate::scheduler::{PendingJob, SchedulerView};
use crate::timing::TimingModel;

/// The figures the instrument reports, declared for the registry.
pub const FIGURES: &[Figure] = &[
    Figure {
        name: "predicted_jobs",
        doc: "Predicted jobs (source, kind, block) NextJob chose at least once.",
    },
    Figure {
        name: "mis_ordering_rate",
        doc: "Table 2's mis-ordering: wrong choices among jobs of the same fetching overhead with a predicted job among them, over those decided.",
    },
    Figure {
        name: "mis_fetching_rate",
        doc: "Table 2's mis-fetching: T-jobs for predicted jobs whose queue never came, over those settled.",
    },
    Figure {
        name: "prediction_miss_rate",
        doc: "Table 2's total prediction miss rate: mis-ordering plus mis-fetching.",
    },
];

/// A job NextJob chose: a waiting one, or a predicted one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Pick {
    /// A pending or planned job.
    Waiting(JobId),
    /// A predicted job.
    Predicted(Key),
}

/// One side of a selection: rays known now, or a predicted job's (known later).
#[derive(Clone, Copy, Debug)]
enum Rays {
    /// A waiting job's rays.
    Known(u64),
    /// A predicted job's: what its source produces for its kind and block.
    Predicted(Key),
}

/// One side of a selection: its rays, and the timing model's seconds per ray for it on the
/// device chosen for (so that sides compare by TExec, as the tie-break did).
#[derive(Clone, Copy, Debug)]
struct Side {
    /// Its rays.
    rays: Rays,
    /// Seconds per ray on the device chosen for, at the choice.
    per_ray: f64,
}

/// A choice on the TExec tie-break with a predicted job in it: the chosen side and the others.
#[derive(Clone, Debug)]
struct Selection {
    /// The chosen job.
    chosen: Side,
    /// The jobs tied with it.
    others: Vec<Side>,
}

/// A T-job for predicted jobs on one memory, from its issue until its landing is seen.
#[derive(Clone, Debug, Default)]
struct TJob {
    /// The kinds of the predicted jobs it was issued for.
    kinds: Kinds,
    /// The kinds of the jobs on its block seen since its issue.
    seen: Kinds,
    /// True once a call saw the block on its way to the memory.
    in_flight: bool,
}

/// The ledger of the paper's misses.
#[derive(Debug, Default)]
pub(super) struct Misses {
    /// What finished RayIntersect jobs produced, as they finished: read only for the
    /// figures, so kept as it comes and summed up there ([`Misses::actual`]).
    produced: Produced,
    /// Predicted jobs chosen (counted, never walked: hashed, as they are looked up at every
    /// choice).
    chosen: FxHashSet<Key>,
    /// Each chosen job's first selection (counted, never walked in an order that matters).
    selections: FxHashMap<Pick, Selection>,
    /// T-jobs not yet seen landed, by block (its index), then memory (in issue order: only
    /// counts are taken of them, so their order does not matter).
    tjobs: Vec<Vec<(MemoryId, TJob)>>,
    /// T-jobs seen landed: (misses, settled).
    fetches: (u64, u64),
}

/// Returns what a choice of the candidate picks.
fn pick(c: &Candidate) -> Pick {
    match c.origin {
        Origin::Waiting(job) => Pick::Waiting(job.id),
        Origin::Predicted { source, .. } => Pick::Predicted((source, c.kind, c.block)),
    }
}

/// Returns a candidate's predicted-job key, if it is predicted.
pub(super) fn key(c: &Candidate) -> Option<Key> {
    match c.origin {
        Origin::Predicted { source, .. } => Some((source, c.kind, c.block)),
        Origin::Waiting(_) => None,
    }
}

/// What finished RayIntersect jobs produced, in the order they finished.
#[derive(Debug, Default)]
struct Produced {
    /// The jobs.
    jobs: Vec<JobId>,
    /// Their outputs: (job, kind, block, rays).
    outputs: Vec<(JobId, JobKind, BlockId, u64)>,
}

/// The rays each finished RayIntersect job produced, summed by (kind, block).
pub(super) struct Actual(BTreeMap<JobId, BTreeMap<(JobKind, BlockId), u64>>);

impl Actual {
    /// Returns the actual rays of a predicted job, once its source has finished.
    pub(super) fn of(&self, key: Key) -> Option<u64> {
        let (source, kind, block) = key;
        (self.0.get(&source)).map(|out| out.get(&(kind, block)).copied().unwrap_or(0))
    }

    /// Returns the actual rays of one side of a selection, once known.
    fn rays(&self, rays: Rays) -> Option<u64> {
        match rays {
            Rays::Known(n) => Some(n),
            Rays::Predicted(key) => self.of(key),
        }
    }
}

impl Misses {
    /// Returns what the finished RayIntersect jobs produced, summed by job, kind and block.
    pub(super) fn actual(&self) -> Actual {
        let mut actual = BTreeMap::<JobId, BTreeMap<_, u64>>::new();
        for &job in &self.produced.jobs {
            actual.entry(job).or_default();
        }
        for &(job, kind, block, rays) in &self.produced.outputs {
            *actual
                .entry(job)
                .or_default()
                .entry((kind, block))
                .or_default() += rays;
        }
        Actual(actual)
    }

    /// Returns (wrong, decided) of the selections: decided once every side's actual rays are
    /// known, wrong when another side's actual TExec exceeds the chosen one's.
    pub(super) fn ordering_misses(&self) -> (u64, u64) {
        let (mut misses, mut decided) = (0, 0);
        let actual = self.actual();
        let exec = |side: &Side| actual.rays(side.rays).map(|n| n as f64 * side.per_ray);
        for selection in self.selections.values() {
            let Some(chosen) = exec(&selection.chosen) else {
                continue;
            };
            let Some(others) = selection
                .others
                .iter()
                .map(exec)
                .collect::<Option<Vec<_>>>()
            else {
                continue;
            };
            decided += 1;
            if others.iter().any(|&other| other > chosen) {
                misses += 1;
            }
        }
        (misses, decided)
    }

    /// Returns (misses, settled) of the T-jobs.
    pub(super) fn fetching_misses(&self) -> (u64, u64) {
        self.fetches
    }

    /// Records that a job of `kind` on `block` exists: a queue for the T-jobs of the block.
    fn queue_seen(&mut self, kind: JobKind, block: BlockId) {
        for (_, tjob) in self.tjobs.get_mut(block.0 as usize).into_iter().flatten() {
            tjob.seen.add(Kinds::of(kind));
        }
    }

    /// Takes in a call's view: first the queues in it, then the landings it shows, which
    /// settle their T-jobs.
    pub(super) fn observe(&mut self, view: &SchedulerView, queues: &Queues) {
        let (misses, settled) = &mut self.fetches;
        for (b, by_memory) in self.tjobs.iter_mut().enumerate() {
            if by_memory.is_empty() {
                continue;
            }
            let block = BlockId(b as u32);
            let seen = queues.on(block);
            by_memory.retain_mut(|(memory, tjob)| {
                tjob.seen.add(seen);
                let arriving = view.residency.arriving(*memory, block).is_some();
                let landed = view.residency.holds(*memory, block) || (tjob.in_flight && !arriving);
                tjob.in_flight |= arriving;
                if landed {
                    *settled += 1;
                    if tjob.kinds.is_disjoint(tjob.seen) {
                        *misses += 1;
                    }
                }
                !landed
            });
        }
    }

    /// Records a T-job of `block` to `memory` for a predicted job of `kind`, issued now: a
    /// new one, or the re-issue of one not yet seen landed; `queues` are the call's view's.
    pub(super) fn issued(
        &mut self,
        memory: MemoryId,
        kind: JobKind,
        block: BlockId,
        queues: &Queues,
    ) {
        let by_memory = grown(&mut self.tjobs, block.0 as usize, Vec::new());
        let at = match by_memory.iter().position(|&(m, _)| m == memory) {
            Some(at) => at,
            None => {
                by_memory.push((memory, TJob::default()));
                by_memory.len() - 1
            }
        };
        let tjob = &mut by_memory[at].1;
        tjob.kinds.add(Kinds::of(kind));
        tjob.seen.add(queues.on(block));
    }

    /// Returns true when a choice of `chosen` is its first selection or can be: its ties are
    /// wanted. A chosen job counts at its first selection only, so a later choice of it needs
    /// only [`Misses::chose`] with no ties.
    pub(super) fn wants_ties(&self, chosen: &Candidate) -> bool {
        !self.selections.contains_key(&pick(chosen))
    }

    /// Records a NextJob choice on `device` and the candidates tied with it: a selection when
    /// a predicted job is among them (its first, for each chosen job).
    pub(super) fn chose(
        &mut self,
        timing: &TimingModel,
        device: DeviceId,
        chosen: &Candidate,
        tied: &[&Candidate],
    ) {
        let chosen_key = key(chosen);
        if let Some(k) = chosen_key {
            self.chosen.insert(k);
        }
        if tied.is_empty() || (chosen_key.is_none() && tied.iter().all(|c| key(c).is_none())) {
            return;
        }
        let pick = pick(chosen);
        let side = |c: &Candidate| Side {
            rays: key(c).map_or(Rays::Known(c.rays), Rays::Predicted),
            per_ray: timing.per_ray(device, c.kind, c.block),
        };
        if let Entry::Vacant(slot) = self.selections.entry(pick) {
            slot.insert(Selection {
                chosen: side(chosen),
                others: tied.iter().map(|c| side(c)).collect(),
            });
        }
    }

    /// Records a finished job's outputs: the queues they make, and for a RayIntersect job
    /// what it produced for each (kind, block).
    pub(super) fn job_finished(&mut self, job: &PendingJob, outputs: &[(JobKind, BlockId, u64)]) {
        for &(kind, block, rays) in outputs {
            if rays > 0 {
                self.queue_seen(kind, block);
            }
        }
        if job.kind != JobKind::RayIntersect {
            return;
        }
        self.produced.jobs.push(job.id);
        (self.produced.outputs).extend(
            outputs
                .iter()
                .map(|&(kind, block, rays)| (job.id, kind, block, rays)),
        );
    }

    /// Returns the figures: predicted jobs chosen, and the miss rates.
    pub(super) fn figures(&self) -> Vec<(&'static str, f64)> {
        let rate = |(misses, decided): (u64, u64)| misses as f64 / decided.max(1) as f64;
        let ordering = rate(self.ordering_misses());
        let fetching = rate(self.fetching_misses());
        let values = [
            self.chosen.len() as f64,
            ordering,
            fetching,
            ordering + fetching,
        ];
        FIGURES.iter().map(|f| f.name).zip(values).collect()
    }
}
