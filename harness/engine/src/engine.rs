//! The engine's state and its loop: events in time order, the scheduler called when a
//! decision is due, and what can start started after each.

use schedulers::dcg::MemoryKind;
use schedulers::platform::PlatformInstance;
use std::collections::{BTreeMap, BTreeSet};

use schedulers::{BlockId, Calls, MemoryId, Residency, Scheduler, SimTime, TimingModel};

use crate::backend::Backend;
use crate::compose::Compose;
use crate::events::{Event, EventQueue};
use crate::faults::FaultPlan;
use crate::jobs::BlockQueues;
use crate::metrics::Metrics;
use crate::passes::Passes;
use crate::prefetch::PrefetchLedger;
use crate::recovery::Recovery;
use crate::resources::{DeviceRuntime, Media};
use crate::trace::Trace;
use crate::view::ViewBuffers;
use crate::workload::Workload;
use crate::{EngineError, EngineRun, EngineSetup, Run};

/// Events after which a run is declared stuck.
const MAX_EVENTS: u64 = 200_000_000;

/// One frame's run: the workload's rays in their queues, the devices and media with what
/// they run and move, the policy and the backend.
pub(crate) struct Engine<'a, W: Workload, B: Backend<W>> {
    pub(crate) workload: &'a W,
    pub(crate) platform: &'a PlatformInstance,
    pub(crate) scheduler: Box<dyn Scheduler>,
    /// When the policy is called.
    pub(crate) calls: Calls,
    /// A planning policy's devices: when each one's planned work was expected to end, as
    /// placed after the last call (when the policy asked for no instant).
    pub(crate) plan_ends: Vec<SimTime>,
    /// The instant a planning policy asked for its next call, if it did.
    pub(crate) recall: Option<SimTime>,
    pub(crate) backend: B,
    pub(crate) now: SimTime,
    pub(crate) events: EventQueue,
    pub(crate) timing: TimingModel,
    pub(crate) residency: Residency,
    pub(crate) queues: BlockQueues<W>,
    pub(crate) devices: Vec<DeviceRuntime<W>>,
    pub(crate) media: Media,
    pub(crate) compose: Compose<W::Film>,
    pub(crate) passes: Passes<W::Film>,
    /// New jobs arrived since the scheduler's last call.
    pub(crate) new_jobs: bool,
    /// A device ran out of work since the scheduler's last call.
    pub(crate) fell_idle: bool,
    /// The jobs' counters, summed.
    pub(crate) stats: W::Stats,
    pub(crate) metrics: Metrics,
    pub(crate) prefetches: PrefetchLedger,
    /// The scheduler's view, kept for its room.
    pub(crate) views: ViewBuffers,
    pub(crate) trace: Trace,
    /// Jobs and moves handed to the backend that have not completed.
    pub(crate) handed: usize,
    /// The fault schedule's steps, if the run has one.
    pub(crate) faults: Option<&'a FaultPlan>,
    /// Exact recovery's state: kept when the run has a fault schedule.
    pub(crate) recovery: Option<Recovery>,
    /// Fault steps not yet handled.
    pub(crate) faults_waiting: usize,
    /// Events a fault made moot, not yet handled: they are ignored, and the frame does not
    /// wait for them.
    pub(crate) stale: usize,
    /// The plan epoch: faults that lose something give up every plan and start a new one.
    pub(crate) epoch: u32,
    /// Block hops between memories no fault touched, in flight when their plan was given up:
    /// each lands its block, for no plan, by the event it raises (source, destination, block).
    pub(crate) orphans: BTreeMap<Event, (MemoryId, MemoryId, BlockId)>,
    /// Blocks whose every disk copy a fault lost, and the memory that keeps one for them.
    pub(crate) last_copies: BTreeSet<(MemoryId, BlockId)>,
}

impl<'a, W: Workload, B: Backend<W>> Engine<'a, W, B> {
    pub(crate) fn new(setup: EngineSetup<'a, W>, backend: B) -> Self {
        let platform = setup.platform;
        let dcg = &platform.dcg;
        let blocks = setup.workload.blocks();
        let workload = setup.workload;
        let recovery = setup
            .faults
            .map(|f| Recovery::new(workload.paths(), dcg.devices.len(), f.loses()));
        let mut events = EventQueue::default();
        for (i, step) in setup.faults.iter().flat_map(|f| f.steps.iter()).enumerate() {
            events.push(step.at, Event::Fault(i));
        }
        Self {
            workload,
            platform,
            calls: setup.scheduler.calls(),
            plan_ends: vec![SimTime::ZERO; dcg.devices.len()],
            recall: None,
            scheduler: setup.scheduler,
            backend,
            now: SimTime::ZERO,
            events,
            timing: TimingModel::new(&platform.costs, blocks),
            residency: Residency::new(dcg, setup.block_bytes),
            queues: BlockQueues::new(blocks, setup.ray_weight, setup.wire.rays),
            devices: dcg
                .devices
                .iter()
                .map(|_| DeviceRuntime::new(workload.film()))
                .collect(),
            media: Media::new(dcg.media as usize),
            compose: Compose::new(workload.film(), setup.wire.framebuffers),
            passes: Passes::new(setup.progressive),
            new_jobs: false,
            fell_idle: false,
            stats: W::Stats::default(),
            metrics: Metrics::default(),
            prefetches: PrefetchLedger::default(),
            views: ViewBuffers::default(),
            trace: Trace::new(platform, setup.record_spans),
            handed: 0,
            faults_waiting: setup.faults.map_or(0, |f| f.steps.len()),
            stale: 0,
            faults: setup.faults,
            recovery,
            epoch: 0,
            orphans: BTreeMap::new(),
            last_copies: BTreeSet::new(),
        }
    }

    pub(crate) fn run(&mut self) -> Result<(), EngineError<W::Error>> {
        self.create_first_passes();
        loop {
            self.advance()?;
            if self.call_due() {
                self.new_jobs = false;
                self.fell_idle = false;
                self.call_scheduler()?;
                self.advance()?;
            }
            if !self.compose.started() && self.drained() {
                if self.compose.rounds == 0 && self.next_pass() {
                    continue;
                }
                self.start_compose();
                self.advance()?;
            }
            if self.compose.started()
                && !self.compose.unfinished()
                && self.drained()
                && self.handed == 0
                && self.events.waiting() == self.faults_waiting + self.stale
            {
                // The frame is done: faults still to come happen after it.
                break;
            }
            if self.handed > 0 && self.events.next_time().is_none() {
                self.await_completions()?;
            }
            let Some(time) = self.events.next_time() else {
                if !self.drained() && self.break_transit_wait()? {
                    continue;
                }
                break;
            };
            // Completions are queued when they happen, so the clock is at or past them.
            self.now = self.now.max(time);
            while let Some(event) = self.events.pop_at(time) {
                self.handle(event)?;
            }
            if self.events.handled() > MAX_EVENTS {
                return Err(self.stuck("the event bound was reached"));
            }
        }
        if !self.drained() || self.compose.unfinished() {
            return Err(self.stuck("no event is pending"));
        }
        Ok(())
    }

    /// Returns true when no job waits, is planned or runs.
    pub(crate) fn drained(&self) -> bool {
        self.queues.pending.is_empty()
            && self
                .devices
                .iter()
                .all(|d| d.running.is_none() && d.plan.is_empty())
    }

    fn handle(&mut self, event: Event) -> Result<(), EngineError<W::Error>> {
        if !self.orphans.is_empty()
            && let Some((_, to, block)) = self.orphans.remove(&event)
        {
            self.residency.land(to, block);
            return Ok(());
        }
        match event {
            Event::TransferHop {
                device,
                job,
                transfer,
                epoch,
            } => {
                // A hop of a plan a fault gave up lands for nothing.
                if epoch == self.epoch {
                    self.land_transfer_hop(device.0 as usize, job, transfer);
                } else {
                    self.stale -= 1;
                }
            }
            Event::JobEnd(device) => {
                // A lost device's job ended with it.
                if self.platform.dcg.device_lost(device) {
                    self.stale -= 1;
                } else {
                    self.finish_job(device.0 as usize);
                }
            }
            Event::PrefetchHop { device, id } => {
                if !self.land_prefetch_hop(device.0 as usize, id) {
                    self.stale -= 1;
                }
            }
            Event::FilmHop(device) => {
                if !self.land_film_hop(device) {
                    self.stale -= 1;
                }
            }
            Event::Fault(step) => self.apply_fault(step)?,
        }
        Ok(())
    }

    /// Counts blocks evicted from a memory.
    pub(crate) fn note_evicted(&mut self, memory: schedulers::MemoryId, evicted: &[BlockId]) {
        self.metrics.evictions += evicted.len() as u64;
        self.backend
            .evicted(evicted, self.platform.dcg.memory(memory).kind);
        for &block in evicted {
            self.prefetches.evicted(memory, block);
        }
        self.yield_holds(memory, evicted);
    }

    pub(crate) fn finish(mut self) -> Result<Run<W>, EngineError<W::Error>> {
        let recovery = self.recovery.as_ref().map(|r| r.counts);
        let given_up = recovery.map(|r| r.given_up()).unwrap_or_default();
        self.workload
            .check(&self.stats, given_up)
            .map_err(EngineError::Workload)?;
        let left = self
            .devices
            .iter()
            .flat_map(|d| d.prefetch.iter().map(|p| p.transfer.moved));
        let (wasted_prefetch_bytes, prefetches) = self.prefetches.finish(left);
        let frame = self.now.secs().max(1e-12);
        let dcg = &self.platform.dcg;
        Ok(EngineRun {
            frame_time: self.now,
            compose_s: self
                .compose
                .started_at
                .map_or(0.0, |t| (self.now - t).secs()),
            fetch_stall_s: self.devices.iter().map(|d| d.stall_s).sum(),
            utilisation: dcg
                .devices
                .iter()
                .zip(&self.devices)
                .map(|(d, rt)| (d.name.clone(), rt.busy_s / frame))
                .collect(),
            peak_resident: dcg
                .memories
                .iter()
                .filter(|m| m.kind != MemoryKind::Disk)
                .map(|m| (m.name.clone(), self.residency.peak(m.id)))
                .collect(),
            wasted_prefetch_bytes,
            prefetches,
            scheduler_figures: self.scheduler.figures(),
            events: self.events.handled(),
            passes: self.passes.samples,
            film: self.compose.film,
            stats: self.stats,
            tracks: self.trace.tracks,
            spans: self.trace.spans,
            measured_peak: self.backend.measured_peak(),
            recovery,
            metrics: self.metrics,
        })
    }
}
