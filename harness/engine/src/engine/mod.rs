//! The loop: events in time order, the policy called when a decision is due, and after each,
//! the heartbeat ([`Engine::advance`]) that starts what can start. [`Engine`] holds the parts
//! and what they share (the clock, the events, the residency, the backend); the loop's other
//! files are its handlers: `starts` (jobs and hops started, completions, the ways out of a
//! wait no event ends), `arrivals` (outputs delivered, passes and the compose) and `loss` (a
//! fault step, last copies moved out of a head's way).

mod arrivals;
mod loss;
mod starts;

use schedulers::dcg::MemoryKind;
use schedulers::platform::PlatformInstance;

use schedulers::{Residency, SimTime, TimingModel};

use crate::backend::Backend;
use crate::devices::{Devices, Placing, Snapshot};
use crate::events::{Event, EventQueue};
use crate::faults::Faults;
use crate::frame::Frame;
use crate::jobs::BlockQueues;
use crate::media::Media;
use crate::metrics::Metrics;
use crate::policy::Policy;
use crate::trace::Trace;
use crate::workload::Workload;
use crate::{EngineError, EngineRun, EngineSetup, PROGRESS_EVERY, Progress, Run};

/// Runs one frame on `backend`.
pub(crate) fn run<W: Workload, B: Backend<W>>(
    setup: EngineSetup<W>,
    backend: B,
) -> Result<Run<W>, EngineError<W::Error>> {
    let mut engine = Engine::new(setup, backend);
    engine.run()?;
    engine.finish()
}

/// Events after which a run is declared stuck.
const MAX_EVENTS: u64 = 200_000_000;

/// One frame's run: the parts, and what they share.
struct Engine<'a, W: Workload, B: Backend<W>> {
    /// What runs.
    workload: &'a W,
    /// The platform as it stands (a fault step switches it).
    platform: &'a PlatformInstance,
    /// How jobs run and data move.
    backend: B,
    /// The clock.
    now: SimTime,
    /// Events to come, by time and scheduling order.
    events: EventQueue,
    /// Jobs and moves handed to the backend that have not completed.
    handed: usize,
    /// Which blocks each memory holds and awaits, with pins and holds: the policy reads it,
    /// the parts the loop lends it to change it.
    residency: Residency,
    /// Rays waiting in per-block queues, as jobs no device has taken.
    queues: BlockQueues<W>,
    /// The scheduler, and when it is called.
    policy: Policy,
    /// The devices' plans, prefetches and running jobs.
    devices: Devices<W>,
    /// The media's hops.
    media: Media,
    /// The images, counters, passes and compose.
    frame: Frame<W>,
    /// What the run counted.
    metrics: Metrics,
    /// The spans, if kept.
    trace: Trace,
    /// A run with a fault schedule: what faults need kept.
    faults: Option<Faults<'a>>,
    /// Whom to tell of the run's progress, and when it was last told.
    progress: Option<(&'a dyn Fn(Progress), std::time::Instant)>,
}

impl<'a, W: Workload, B: Backend<W>> Engine<'a, W, B> {
    fn new(setup: EngineSetup<'a, W>, backend: B) -> Self {
        let platform = setup.platform;
        let dcg = &platform.dcg;
        let blocks = setup.workload.blocks();
        let workload = setup.workload;
        let devices = dcg.devices.len();
        let mut events = EventQueue::default();
        let faults = setup
            .faults
            .map(|plan| Faults::new(plan, workload.paths(), devices, &mut events));
        Self {
            workload,
            platform,
            policy: Policy::new(setup.scheduler, devices),
            backend,
            now: SimTime::ZERO,
            events,
            handed: 0,
            residency: Residency::new(dcg, setup.block_bytes),
            queues: BlockQueues::new(blocks, setup.ray_weight, setup.wire.rays),
            devices: Devices::new(devices, TimingModel::new(&platform.costs, blocks)),
            media: Media::new(dcg.media as usize),
            frame: Frame::new(
                workload,
                devices,
                setup.progressive,
                setup.wire.framebuffers,
            ),
            metrics: Metrics::default(),
            trace: Trace::new(platform, setup.record_spans),
            faults,
            progress: setup.progress.map(|p| (p, std::time::Instant::now())),
        }
    }

    /// Tells whoever asked how the run stands, once every [`PROGRESS_EVERY`] of wall time
    /// (the clock is read every few thousand events).
    fn report_progress(&mut self) {
        let Some((report, last)) = &mut self.progress else {
            return;
        };
        if !self.events.handled().is_multiple_of(4096) || last.elapsed() < PROGRESS_EVERY {
            return;
        }
        *last = std::time::Instant::now();
        report(Progress {
            time_s: self.now.secs(),
            rays_finished: self.frame.rays_finished(),
            events: self.events.handled(),
        });
    }

    fn run(&mut self) -> Result<(), EngineError<W::Error>> {
        self.create_first_passes();
        loop {
            self.advance()?;
            if self.call_due() {
                self.call_policy()?;
                self.advance()?;
            }
            if !self.frame.compose_started() && self.drained() {
                if self.frame.never_composed() && self.next_pass() {
                    continue;
                }
                self.start_compose();
                self.advance()?;
            }
            if self.frame.compose_started()
                && !self.frame.compose_unfinished()
                && self.drained()
                && self.handed == 0
                && self.events.waiting() == self.faults.as_ref().map_or(0, Faults::ignored_events)
            {
                // The frame is done: faults still to come happen after it.
                break;
            }
            if self.handed > 0 && self.events.next_time().is_none() {
                self.await_completions()?;
            }
            let Some(time) = self.events.next_time() else {
                if !self.drained() && self.break_wait()? {
                    continue;
                }
                break;
            };
            // Completions are queued when they happen, so the clock is at or past them.
            self.now = self.now.max(time);
            while let Some(event) = self.events.pop_at(time) {
                self.handle(event)?;
                self.report_progress();
            }
            if self.events.handled() > MAX_EVENTS {
                return Err(self.stuck("the event bound was reached"));
            }
        }
        if !self.drained() || self.frame.compose_unfinished() {
            return Err(self.stuck("no event is pending"));
        }
        Ok(())
    }

    /// The heartbeat: starts every transfer hop and job that can start now, until nothing
    /// more can. Device by device, a ready job starts before its next job's copies (which on
    /// a GPU that cannot overlap copies would otherwise hold it back); then the later plans'
    /// transfers by their place in their device's list, then by device: every device's next
    /// job's data before any device's later ones'; then the prefetches, then the
    /// framebuffers.
    fn advance(&mut self) -> Result<(), EngineError<W::Error>> {
        loop {
            let mut progressed = false;
            for d in 0..self.devices.len() {
                progressed |= self.try_start_job(d)?;
                if self.devices.planned(d) > 0 && self.devices.may_fetch(d, 0) {
                    progressed |= self.try_waiting_hops(d, 0)?;
                }
            }
            for p in 1..self.devices.deepest() {
                for d in 0..self.devices.len() {
                    if p < self.devices.planned(d) && self.devices.may_fetch(d, p) {
                        progressed |= self.try_waiting_hops(d, p)?;
                    }
                }
            }
            for d in 0..self.devices.len() {
                progressed |= self.try_prefetch_hops(d)?;
            }
            for f in 0..self.frame.film_transfers() {
                progressed |= self.try_film_hop(f)?;
            }
            if !progressed {
                break;
            }
        }
        self.devices.note_waiting(self.now);
        Ok(())
    }

    /// Returns true when the policy is due a call after this instant's events.
    fn call_due(&self) -> bool {
        let dcg = &self.platform.dcg;
        let waiting = self.queues.waiting() > 0;
        self.policy
            .due(self.now, dcg, waiting, self.devices.any_idle(dcg))
    }

    /// Calls the policy and applies its answer; a planning policy then says when to call it
    /// again, or is told when each device's planned work is now expected to end.
    fn call_policy(&mut self) -> Result<(), EngineError<W::Error>> {
        let at = Snapshot {
            now: self.now,
            dcg: &self.platform.dcg,
            residency: &self.residency,
            media: &self.media,
        };
        let plans = self
            .policy
            .call(at, &self.queues, &self.devices)
            .map_err(EngineError::Contract)?;
        self.devices.apply(
            plans,
            self.now,
            &self.platform.dcg,
            &mut self.residency,
            &mut self.queues,
        );
        let at = Snapshot {
            now: self.now,
            dcg: &self.platform.dcg,
            residency: &self.residency,
            media: &self.media,
        };
        let devices = &self.devices;
        self.policy
            .planned(|| devices.project(Placing::Everything, at).devices);
        Ok(())
    }

    /// Returns true when no job waits, is planned or runs.
    fn drained(&self) -> bool {
        self.queues.waiting() == 0 && self.devices.drained()
    }

    fn handle(&mut self, event: Event) -> Result<(), EngineError<W::Error>> {
        if let Some(faults) = &mut self.faults
            && faults.land_orphan(&event, &mut self.residency)
        {
            return Ok(());
        }
        let platform = self.platform;
        let dcg = &platform.dcg;
        match event {
            Event::TransferHop {
                device,
                job,
                transfer,
                epoch,
            } => {
                // A hop of a plan a fault gave up lands for nothing.
                if epoch == self.faults.as_ref().map_or(0, Faults::epoch) {
                    let d = device.0 as usize;
                    self.devices
                        .land_transfer_hop(d, job, transfer, dcg, &mut self.residency);
                } else {
                    self.moot_handled();
                }
            }
            Event::JobEnd(device) => {
                // A lost device's job ended with it.
                if dcg.device_lost(device) {
                    self.moot_handled();
                } else {
                    self.finish_job(device.0 as usize);
                }
            }
            Event::PrefetchHop { device, id } => {
                let d = device.0 as usize;
                if !self
                    .devices
                    .land_prefetch_hop(d, id, dcg, &mut self.residency)
                {
                    self.moot_handled();
                }
            }
            Event::FilmHop(device) => match self.frame.land_film_hop(device) {
                Some(true) => self.composed(device.0 as usize),
                Some(false) => {}
                None => self.moot_handled(),
            },
            Event::Fault(step) => self.apply_fault(step)?,
            // One that lands is an orphan's; one a fault voided comes to nothing.
            Event::LastCopyHop(_) => self.moot_handled(),
        }
        Ok(())
    }

    /// A moot event (one a fault made so) was handled.
    fn moot_handled(&mut self) {
        self.faults
            .as_mut()
            .expect("only faults make events moot")
            .moot_handled();
    }

    /// Returns the error of a run that cannot go on, naming what each device's next job
    /// waits for.
    fn stuck(&self, why: &str) -> EngineError<W::Error> {
        EngineError::Stalled(self.devices.stalled(
            why,
            self.now,
            self.queues.waiting(),
            &self.platform.dcg,
            &self.residency,
        ))
    }

    fn finish(mut self) -> Result<Run<W>, EngineError<W::Error>> {
        let recovery = self.faults.as_ref().map(Faults::counts);
        let given_up = recovery.map(|r| r.given_up()).unwrap_or_default();
        let made = self.frame.finish(self.now);
        self.workload
            .check(&made.stats, given_up)
            .map_err(EngineError::Workload)?;
        let (wasted_prefetch_bytes, prefetches) = self.devices.prefetch_outcome();
        let (fetch_stall_s, busy_s) = self.devices.spent();
        let (scheduler_figures, scheduler_wall_s, scheduler_calls) = self.policy.figures();
        self.metrics.scheduler_wall_s = scheduler_wall_s;
        self.metrics.scheduler_calls = scheduler_calls;
        let frame = self.now.secs().max(1e-12);
        let dcg = &self.platform.dcg;
        let (tracks, spans) = self.trace.finish();
        Ok(EngineRun {
            frame_time: self.now,
            compose_s: made.compose_s,
            fetch_stall_s,
            utilisation: dcg
                .devices
                .iter()
                .zip(busy_s)
                .map(|(d, busy)| (d.name.clone(), busy / frame))
                .collect(),
            peak_resident: dcg
                .memories
                .iter()
                .filter(|m| m.kind != MemoryKind::Disk)
                .map(|m| (m.name.clone(), self.residency.peak(m.id)))
                .collect(),
            wasted_prefetch_bytes,
            prefetches,
            scheduler_figures,
            events: self.events.handled(),
            passes: made.passes,
            film: made.film,
            stats: made.stats,
            tracks,
            spans,
            measured_peak: self.backend.measured_peak(),
            recovery,
            metrics: self.metrics,
        })
    }
}
