//! The policy as the engine calls it: when a call is due, the view it is handed (built in
//! buffers kept from call to call) and its answer checked against that view, when it asked
//! to be called again, what it learns of finished jobs and lost devices, and its figures.

use schedulers::contract::check_answer;
use schedulers::dcg::Dcg;
use schedulers::scheduler::{Reads, on_demand};
use schedulers::{
    BlockId, Calls, DeviceId, DevicePlan, DeviceState, JobId, JobKind, PendingJob, Scheduler,
    SchedulerView, SimTime,
};

use crate::devices::{Devices, Placing, Projection, Snapshot};
use crate::jobs::{BlockQueues, Job};
use crate::workload::Workload;

/// The scheduler, when it is called, and what it was told since its last call.
pub(crate) struct Policy {
    scheduler: Box<dyn Scheduler>,
    /// When it is called.
    calls: Calls,
    /// The timelines its view has.
    reads: Reads,
    /// A planning policy's devices: when each one's planned work was expected to end, as
    /// placed after the last call (when the policy asked for no instant).
    plan_ends: Vec<SimTime>,
    /// The instant a planning policy asked for its next call, if it did.
    recall: Option<SimTime>,
    /// New jobs arrived since its last call.
    new_jobs: bool,
    /// A device ran out of work since its last call.
    fell_idle: bool,
    /// Its view, kept for its room.
    views: ViewBuffers,
    /// Wall seconds inside it: its calls, and what it does with the news it is told
    /// (finished jobs, lost devices).
    wall_s: f64,
    /// Its calls.
    called: u64,
}

/// The jobs, devices and timelines of the scheduler's view, kept from call to call so that
/// building the next view reuses their room.
#[derive(Debug, Default)]
struct ViewBuffers {
    /// Jobs not assigned to any device.
    pending: Vec<PendingJob>,
    /// Jobs assigned and not started.
    planned: Vec<PendingJob>,
    /// Each device's state.
    devices: Vec<DeviceState>,
    /// The committed work placed (if the policy reads it).
    committed: Projection,
    /// All planned work placed (if the policy reads it).
    everything: Projection,
}

/// Writes the views of `jobs` over `views`, reusing the room of those there.
fn refill<'j, W: Workload + 'j>(
    views: &mut Vec<PendingJob>,
    jobs: impl Iterator<Item = &'j Job<W>>,
) {
    let mut n = 0;
    for job in jobs {
        match views.get_mut(n) {
            Some(view) => job.view_into(view),
            None => views.push(job.view()),
        }
        n += 1;
    }
    views.truncate(n);
}

impl Policy {
    /// Returns `scheduler` for a platform of `devices` devices, not yet called.
    pub(crate) fn new(scheduler: Box<dyn Scheduler>, devices: usize) -> Self {
        Self {
            calls: scheduler.calls(),
            reads: scheduler.reads(),
            plan_ends: vec![SimTime::ZERO; devices],
            recall: None,
            scheduler,
            new_jobs: false,
            fell_idle: false,
            views: ViewBuffers::default(),
            wall_s: 0.0,
            called: 0,
        }
    }

    /// Returns true when the policy is due a call at `now`, after the instant's events: with
    /// jobs `waiting` for a device, and an `idle` device (one neither lost nor with work).
    pub(crate) fn due(&self, now: SimTime, dcg: &Dcg, waiting: bool, idle: bool) -> bool {
        match self.calls {
            Calls::OnEvents => self.new_jobs || self.fell_idle || (idle && waiting),
            Calls::Ahead { lead_s } => {
                let short = match self.recall {
                    Some(at) => now >= at,
                    None => self
                        .plan_ends
                        .iter()
                        .zip(&dcg.devices)
                        .any(|(&end, c)| end < now.after(lead_s) && !dcg.device_lost(c.id)),
                };
                waiting && (idle || short)
            }
        }
    }

    /// Runs `f` on the scheduler, its wall time counted as the policy's (by the CPU's counter:
    /// a clock read at every call and every finished job, for policies that do nothing with
    /// the news too, so it has to cost little beside them).
    fn timed<R>(&mut self, f: impl FnOnce(&mut dyn Scheduler) -> R) -> R {
        let start = quanta::Instant::now();
        let answer = f(self.scheduler.as_mut());
        self.wall_s += start.elapsed().as_secs_f64();
        answer
    }

    /// New jobs arrived.
    pub(crate) fn jobs_arrived(&mut self) {
        self.new_jobs = true;
    }

    /// A device ran out of work.
    pub(crate) fn device_fell_idle(&mut self) {
        self.fell_idle = true;
    }

    /// Calls the policy at `now` with the view of the waiting jobs and the devices (built in
    /// the buffers kept from the last call), and checks its answer against that view. Its own
    /// wall time is counted; the view's building is the engine's.
    pub(crate) fn call<W: Workload>(
        &mut self,
        at: Snapshot,
        queues: &BlockQueues<W>,
        devices: &Devices<W>,
    ) -> Result<Vec<DevicePlan>, String> {
        self.new_jobs = false;
        self.fell_idle = false;
        self.with_view(at, queues, devices, |policy, view| {
            let plans = policy.timed(|scheduler| scheduler.schedule(view));
            policy.called += 1;
            check_answer(view, &plans).map(|()| plans)
        })
    }

    /// The engine's own answer, in place of the policy's, to a wait no event ends: the
    /// waiting job `job` goes to `device`, after the device's planned jobs, its data fetched
    /// on demand. Checked against the view as the policy's answers are; `None` if the job
    /// does not wait or the answer fails the check.
    pub(crate) fn assign<W: Workload>(
        &mut self,
        at: Snapshot,
        queues: &BlockQueues<W>,
        devices: &Devices<W>,
        job: JobId,
        device: DeviceId,
    ) -> Option<Vec<DevicePlan>> {
        self.with_view(at, queues, devices, |_, view| {
            let job = view.pending.iter().find(|j| j.id == job)?;
            let plans = vec![DevicePlan::after_kept(
                view,
                device,
                vec![on_demand(view, device, job)],
            )];
            check_answer(view, &plans).ok().map(|()| plans)
        })
    }

    /// Builds the view at `now` of the waiting jobs and the devices, in the buffers kept
    /// from call to call, with only the timelines the policy reads, and hands it to `answer`.
    fn with_view<W: Workload, R>(
        &mut self,
        at: Snapshot,
        queues: &BlockQueues<W>,
        devices: &Devices<W>,
        answer: impl FnOnce(&mut Self, &SchedulerView) -> R,
    ) -> R {
        let mut views = std::mem::take(&mut self.views);
        refill(&mut views.pending, queues.jobs());
        refill(&mut views.planned, devices.unstarted_jobs());
        // Only the timelines the policy reads are placed.
        let place = |placing, read, projection: &mut Projection| {
            if read {
                devices.project_into(placing, at, projection);
            }
            read
        };
        let committed = place(
            Placing::Committed,
            self.reads.committed,
            &mut views.committed,
        )
        .then_some(&views.committed);
        let everything = place(
            Placing::Everything,
            self.reads.planned,
            &mut views.everything,
        )
        .then_some(&views.everything);
        devices.fill_states(
            &mut views.devices,
            at.now,
            committed.map(|p| &p.devices[..]),
            everything.map(|p| &p.devices[..]),
        );
        let planned_loads = everything.map_or_else(Vec::new, |p| p.planned_loads(at.residency));
        let view = SchedulerView {
            now: at.now,
            dcg: at.dcg,
            timing: devices.timing(),
            residency: at.residency,
            devices: &views.devices,
            media_busy_until: committed.map_or(&[], |p| &p.media[..]),
            media_planned_until: everything.map_or(&[], |p| &p.media[..]),
            planned_loads: &planned_loads,
            pending: &views.pending,
            planned_jobs: &views.planned,
        };
        let answer = answer(self, &view);
        self.views = views;
        answer
    }

    /// The policy's answer was applied: a planning policy says when to call it again or, if it
    /// does not, when each device's planned work is now expected to end (`ends`).
    pub(crate) fn planned(&mut self, ends: impl FnOnce() -> Vec<SimTime>) {
        if let Calls::Ahead { .. } = self.calls {
            self.recall = self.scheduler.recall_at();
            if self.recall.is_none() {
                self.plan_ends = ends();
            }
        }
    }

    /// Tells the policy that `job` finished on `device`, with the rays it sent to each kind
    /// and block.
    pub(crate) fn job_finished(
        &mut self,
        job: &PendingJob,
        device: DeviceId,
        outputs: &[(JobKind, BlockId, u64)],
    ) {
        self.timed(|scheduler| scheduler.job_finished(job, device, outputs));
    }

    /// Device `d` is lost: its planned work never ends.
    pub(crate) fn device_lost(&mut self, d: usize) {
        self.plan_ends[d] = SimTime::NEVER;
    }

    /// Tells the policy that `devices` were lost at `now` and every plan given up: it is due a
    /// call now.
    pub(crate) fn devices_lost(&mut self, devices: &[DeviceId], now: SimTime) {
        self.timed(|scheduler| scheduler.devices_lost(devices));
        self.new_jobs = true;
        self.fell_idle = true;
        self.recall = Some(now);
    }

    /// Returns the policy's own figures (name, value), the wall seconds inside it (its calls
    /// and its news), and its calls.
    pub(crate) fn figures(&self) -> (Vec<(&'static str, f64)>, f64, u64) {
        (self.scheduler.figures(), self.wall_s, self.called)
    }
}
