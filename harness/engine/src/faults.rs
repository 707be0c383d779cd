//! What a run with a fault schedule keeps, and only such a run: the schedule's steps and how
//! many are still to come, the plan epoch (faults that lose something give up every plan and
//! start a new one), the events a fault made moot, the hops that still land their blocks for
//! no plan (orphans), the last copies of blocks whose every disk copy was lost, and exact
//! recovery's state ([`Recovery`]).

use std::collections::{BTreeMap, BTreeSet};

use schedulers::dcg::{Dcg, MemoryKind};
use schedulers::{BlockId, JobId, MemoryId, Residency, SimTime};

use crate::events::{Event, EventQueue};
use crate::jobs::Job;
use crate::recovery::{Recovery, RecoveryCounts};
use crate::schedule::{FaultPlan, FaultStep};
use crate::workload::{JobOutput, Workload};

/// The state of a run with a fault schedule.
pub(crate) struct Faults<'a> {
    /// The schedule's steps.
    plan: &'a FaultPlan,
    /// Exact recovery's state.
    recovery: Recovery,
    /// Fault steps not yet handled.
    waiting: usize,
    /// Events a fault made moot, not yet handled: they are ignored, and the frame does not
    /// wait for them.
    stale: usize,
    /// The plan epoch.
    epoch: u32,
    /// Block hops between memories no fault touched, in flight when their plan was given up:
    /// each lands its block, for no plan, by the event it raises (source, destination, block).
    orphans: BTreeMap<Event, (MemoryId, MemoryId, BlockId)>,
    /// Blocks whose every disk copy a fault lost, and the memory that keeps one for them.
    last_copies: BTreeSet<(MemoryId, BlockId)>,
    /// The jobs the engine gave to another device in place of the policy, and how often.
    reassigned: BTreeMap<JobId, usize>,
}

impl<'a> Faults<'a> {
    /// Returns the state of a run of `paths` paths on `devices` devices with fault schedule
    /// `plan`, nothing lost; each step's event is queued on `events`.
    pub(crate) fn new(
        plan: &'a FaultPlan,
        paths: u64,
        devices: usize,
        events: &mut EventQueue,
    ) -> Self {
        let recovery = Recovery::new(paths, devices, plan.loses());
        for (i, step) in plan.steps.iter().enumerate() {
            events.push(step.at, Event::Fault(i));
        }
        Self {
            plan,
            recovery,
            waiting: plan.steps.len(),
            stale: 0,
            epoch: 0,
            orphans: BTreeMap::new(),
            last_copies: BTreeSet::new(),
            reassigned: BTreeMap::new(),
        }
    }

    /// Returns step `s` of the schedule, now handled.
    pub(crate) fn step(&mut self, s: usize) -> &'a FaultStep {
        self.waiting -= 1;
        &self.plan.steps[s]
    }

    /// A step lost `devices` devices (and maybe memories): every plan is given up. Returns the
    /// epoch of the plans given up.
    pub(crate) fn lose(&mut self, devices: usize) -> u32 {
        self.recovery.count_step(devices);
        self.epoch += 1;
        self.epoch - 1
    }

    /// The engine gave `job` to another device in place of the policy (`engine/loss.rs`).
    pub(crate) fn reassign(&mut self, job: JobId) {
        *self.reassigned.entry(job).or_default() += 1;
        self.recovery.count_reassigned();
    }

    /// How often the engine gave `job` to another device already (it does so fewer times
    /// than there are devices, so that a wait it cannot end is reported as a stall, not
    /// tried for ever).
    pub(crate) fn times_reassigned(&self, job: JobId) -> usize {
        self.reassigned.get(&job).copied().unwrap_or(0)
    }

    /// A step lost nothing (it only changed channels' speeds).
    pub(crate) fn lose_nothing(&mut self) {
        self.recovery.count_step(0);
    }

    /// Returns the plan epoch.
    pub(crate) fn epoch(&self) -> u32 {
        self.epoch
    }

    /// Returns the events the frame does not wait for: steps still to come, and moot events.
    pub(crate) fn ignored_events(&self) -> usize {
        self.waiting + self.stale
    }

    /// `n` events queued became moot.
    pub(crate) fn moot(&mut self, n: usize) {
        self.stale += n;
    }

    /// A moot event was handled.
    pub(crate) fn moot_handled(&mut self) {
        self.stale -= 1;
    }

    /// A hop from `from` to `to` of `block` lands for no plan, by `event`.
    pub(crate) fn orphan(&mut self, event: Event, from: MemoryId, to: MemoryId, block: BlockId) {
        self.orphans.insert(event, (from, to, block));
    }

    /// Lands the orphan hop `event`, if it is one (false if not): its block is on its
    /// destination, and a last copy moving out of a memory ([`Faults::move_last_copy`]) is
    /// kept there now, the copy it left an ordinary one.
    pub(crate) fn land_orphan(&mut self, event: &Event, residency: &mut Residency) -> bool {
        if self.orphans.is_empty() {
            return false;
        }
        let Some((from, to, block)) = self.orphans.remove(event) else {
            return false;
        };
        residency.land(to, block);
        if let Event::LastCopyHop(_) = event {
            self.keep_on(from, to, block, residency);
        }
        true
    }

    /// Keeps the last copy of `block` on `to`, which holds a copy of it, instead of on
    /// `from` (if `from` keeps it): the copy on `from` becomes an ordinary one.
    pub(crate) fn keep_on(
        &mut self,
        from: MemoryId,
        to: MemoryId,
        block: BlockId,
        residency: &mut Residency,
    ) {
        if self.last_copies.remove(&(from, block)) {
            residency.unpin(from, block);
            residency.pin(to, block);
            self.last_copies.insert((to, block));
        }
    }

    /// Returns the blocks whose last copy `memory` keeps.
    pub(crate) fn last_copies_on(&self, memory: MemoryId) -> Vec<BlockId> {
        self.last_copies
            .range((memory, BlockId(0))..=(memory, BlockId(u32::MAX)))
            .map(|&(_, block)| block)
            .collect()
    }

    /// The last copy of `block` kept on `from` leaves for `to` (room reserved there) by the
    /// hop whose landing raises [`Event::LastCopyHop`]: it stays kept on `from` until then, and
    /// a fault that loses either memory meanwhile voids the hop as any orphan's.
    pub(crate) fn move_last_copy(&mut self, from: MemoryId, to: MemoryId, block: BlockId) {
        self.orphan(Event::LastCopyHop(block), from, to, block);
    }

    /// Orphan hops from or to a memory now lost are void: the room one reserved on a memory
    /// still there is given back.
    pub(crate) fn settle_orphans(&mut self, dcg: &Dcg, residency: &mut Residency) {
        let before = self.orphans.len();
        self.orphans.retain(|_, &mut (from, to, block)| {
            if !dcg.memory_lost(from) && !dcg.memory_lost(to) {
                return true;
            }
            if !dcg.memory_lost(to) {
                residency.cancel(to, block);
            }
            false
        });
        // A dropped orphan's landing is still among the events, and comes to nothing.
        self.stale += before - self.orphans.len();
    }

    /// A block whose every disk copy is lost (its only home was on a lost node) keeps a copy
    /// where one is left: the first memory that holds it pins it for the rest of the frame, so
    /// that no eviction takes the last one.
    pub(crate) fn keep_last_copies(&mut self, dcg: &Dcg, residency: &mut Residency) {
        for b in 0..residency.blocks() {
            let block = BlockId(b as u32);
            let holders = residency.holders(block);
            let kept = |m: &MemoryId| {
                dcg.memory(*m).kind == MemoryKind::Disk || self.last_copies.contains(&(*m, block))
            };
            if holders.iter().any(kept) {
                continue;
            }
            if let Some(&memory) = holders.first() {
                residency.pin(memory, block);
                self.last_copies.insert((memory, block));
            }
        }
    }

    /// Keeps of a job's output only what recovery needs (see [`Recovery::filter`]).
    pub(crate) fn filter<W: Workload>(
        &mut self,
        workload: &W,
        output: &mut JobOutput<W>,
        device: Option<usize>,
    ) {
        self.recovery.filter(workload, output, device);
    }

    /// Hands a job's chunks on lost memories to recovery: their rays are lost.
    pub(crate) fn lose_chunks<W: Workload>(&mut self, workload: &W, dcg: &Dcg, job: &mut Job<W>) {
        let recovery = &mut self.recovery;
        job.chunks.retain(|chunk| {
            let lost = dcg.memory_lost(chunk.memory);
            if lost {
                recovery.lose_rays(workload, &chunk.rays);
            }
            !lost
        });
    }

    /// The output of a job a lost device ran is lost, with its `rays` rays (radiance ones if
    /// `radiance`).
    pub(crate) fn lose_output<W: Workload>(
        &mut self,
        workload: &W,
        output: &JobOutput<W>,
        radiance: bool,
        rays: u64,
    ) {
        self.recovery.lose_output(workload, output, radiance, rays);
    }

    /// Device `d`'s framebuffer is lost.
    pub(crate) fn lose_film(&mut self, d: usize) {
        self.recovery.lose_film(d);
    }

    /// Device `d`'s framebuffer reached the client: its contributions are safe there.
    pub(crate) fn film_composed(&mut self, d: usize) {
        self.recovery.film_composed(d);
    }

    /// Returns true when device `d`'s framebuffer holds a contribution not yet composed.
    pub(crate) fn film_holds_any(&self, d: usize) -> bool {
        self.recovery.film_holds_any(d)
    }

    /// Returns the paths to trace again for what the faults so far lost, ascending.
    pub(crate) fn take_replays(&mut self) -> Vec<u64> {
        self.recovery.take_replays()
    }

    /// Returns what the faults lost and recovery made again.
    pub(crate) fn counts(&self) -> RecoveryCounts {
        self.recovery.counts()
    }
}

/// Returns why the frame cannot finish after step `label` at `now`: no device is left, or
/// some block has no copy left (or none that every device left can reach).
pub(crate) fn unsurvivable(
    label: &str,
    now: SimTime,
    dcg: &Dcg,
    residency: &Residency,
) -> Option<String> {
    let at = now.secs();
    if dcg.live_devices().next().is_none() {
        return Some(format!(
            "{label} at {at:.6} s: no device is left to finish the frame"
        ));
    }
    for b in 0..residency.blocks() {
        let block = BlockId(b as u32);
        let holders = residency.holders(block);
        if holders.is_empty() {
            return Some(format!(
                "{label} at {at:.6} s: no copy of block {b} is left (its only home was lost)"
            ));
        }
        let bytes = residency.block_bytes(block);
        if let Some(device) = dcg
            .live_devices()
            .find(|d| dcg.fastest_path(&holders, d.memory, bytes).is_none())
        {
            return Some(format!(
                "{label} at {at:.6} s: {} can no longer reach a copy of block {b}",
                device.name
            ));
        }
    }
    None
}
