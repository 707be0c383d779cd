//! The Scheduler trait: what a policy sees and what it answers.
//!
//! The engine calls [`Scheduler::schedule`] when a decision is due ([`Calls`] says when). The
//! policy reads a [`SchedulerView`] and answers with [`DevicePlan`]s: for each device it
//! names, the jobs of its plan it keeps and the ordered list of jobs that replaces the rest of
//! what that device had planned but not started. For every job, the assignment carries the
//! transfers (a path through the graph for each datum not yet on the device's memory) that
//! bring its data there. The engine keeps every plan between calls, starts a transfer as soon
//! as its channel and its source allow (or, for a plan that fetches on demand, once its job is
//! next and the device free), and a job when all its data are there.

use crate::dcg::{ChannelId, Dcg, DeviceId, MemoryId};
use crate::job::{BlockId, ChunkId, Datum, JobId, JobKind};
use crate::residency::Residency;
use crate::time::SimTime;
use crate::timing::TimingModel;

/// A chunk of a job's rays, where it lies.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RayChunk {
    /// The chunk.
    pub id: ChunkId,
    /// The memory holding it (where the job that produced it ran).
    pub memory: MemoryId,
    /// Rays in it.
    pub rays: u64,
    /// Bytes a transfer of it moves.
    pub bytes: u64,
}

/// A job waiting for a device: its kind, block and rays.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PendingJob {
    /// The job.
    pub id: JobId,
    /// RayIntersect or ShadowRayIntersect.
    pub kind: JobKind,
    /// The block it needs.
    pub block: BlockId,
    /// Rays in it.
    pub rays: u64,
    /// Its rays, by where they lie.
    pub chunks: Vec<RayChunk>,
    /// When it was created.
    pub created: SimTime,
}

impl PendingJob {
    /// Returns the data the job needs on its device's memory: its block, then its chunks.
    pub fn data(&self) -> impl Iterator<Item = Datum> + '_ {
        std::iter::once(Datum::Block(self.block))
            .chain(self.chunks.iter().map(|c| Datum::RayChunk(c.id)))
    }
}

/// A device as schedulers see it.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct DeviceState {
    /// The job running, if any (its chunks as they were when it started).
    pub running: Option<PendingJob>,
    /// When the timing model believes the running job ends (now when none runs).
    pub running_until: SimTime,
    /// When the device is believed to be free for work a plan gives it: the timing model's
    /// end of the running job, then of the planned jobs a plan can no longer replace, each
    /// started when the device is free and its data are expected there (now when it has
    /// neither). [`SimTime::NEVER`] in the view of a policy that does not read the committed
    /// timelines ([`Reads::committed`]).
    pub busy_until: SimTime,
    /// When the device is believed to be free after all its planned work, the jobs a plan may
    /// still replace included, each started when the device is free and its data are expected
    /// there (see [`SchedulerView::media_planned_until`]). [`SimTime::NEVER`] in the view of a
    /// policy that does not read the planned timelines ([`Reads::planned`]).
    pub planned_until: SimTime,
    /// Jobs assigned and not yet running, in order. Those none of whose transfers has left
    /// are also in [`SchedulerView::planned_jobs`], and a plan for this device replaces them;
    /// the others stay at the front of its list.
    pub planned: Vec<JobId>,
}

impl DeviceState {
    /// Returns true when the device runs nothing and has nothing planned.
    pub fn is_idle(&self) -> bool {
        self.running.is_none() && self.planned.is_empty()
    }
}

/// What a scheduler may read. Everything is as of `now`.
pub struct SchedulerView<'a> {
    /// Current simulated (or wall-clock) time.
    pub now: SimTime,
    /// The device connectivity graph.
    pub dcg: &'a Dcg,
    /// The timing model.
    pub timing: &'a TimingModel,
    /// Which memory holds or awaits which block.
    pub residency: &'a Residency,
    /// Each device, by id.
    pub devices: &'a [DeviceState],
    /// When each medium is believed free of committed work, by medium id (`now` or earlier
    /// when it is free): the hop on it now, then the hops still to go of the transfers of
    /// plans that can no longer be replaced (each placed, in plan order, when its medium is
    /// free and its datum there). Empty in the view of a policy that does not read the
    /// committed timelines ([`Reads::committed`]).
    pub media_busy_until: &'a [SimTime],
    /// As [`SchedulerView::media_busy_until`], with the hops of every planned transfer, those
    /// of plans that may still be replaced included: what a policy that keeps its plans
    /// extends. Empty in the view of a policy that does not read the planned timelines
    /// ([`Reads::planned`]).
    pub media_planned_until: &'a [SimTime],
    /// Blocks on their way to a memory by a planned transfer that has not brought them there
    /// yet, with when they are expected (from the same placement as
    /// [`SchedulerView::media_planned_until`]); one entry per memory and block, the earliest.
    /// Empty in the view of a policy that does not read the planned timelines.
    pub planned_loads: &'a [PlannedLoad],
    /// Jobs not assigned to any device (assigned, unstarted jobs are in `planned_jobs`).
    pub pending: &'a [PendingJob],
    /// Jobs assigned but not started, which a plan may reassign.
    pub planned_jobs: &'a [PendingJob],
}

impl SchedulerView<'_> {
    /// Returns a pending or planned job by id.
    pub fn job(&self, id: JobId) -> Option<&PendingJob> {
        self.pending
            .iter()
            .chain(self.planned_jobs)
            .find(|j| j.id == id)
    }

    /// Returns true when the memory holds the block or a transfer of it to there is on its way.
    pub fn holds_or_awaits(&self, memory: MemoryId, block: BlockId) -> bool {
        self.residency.holds_or_awaits(memory, block)
    }

    /// Returns true when the memory holds the block, awaits it, or a planned transfer will
    /// bring it there ([`SchedulerView::planned_loads`]): a transfer may start from there (the
    /// engine waits for the block, and fetches it from elsewhere if the plan that was to bring
    /// it no longer does by the time its job is next).
    pub fn holds_awaits_or_plans(&self, memory: MemoryId, block: BlockId) -> bool {
        self.holds_or_awaits(memory, block)
            || self
                .planned_loads
                .iter()
                .any(|l| l.memory == memory && l.block == block)
    }

    /// Returns the device's planned jobs that a plan for it would replace, in order. Each is
    /// looked for from where the one before it was found, so that a view that lists the
    /// planned jobs device by device in plan order (the engine's) is read once.
    pub fn replaceable(&self, device: DeviceId) -> impl Iterator<Item = &PendingJob> + '_ {
        let jobs = self.planned_jobs;
        let mut at = 0;
        self.devices[device.0 as usize]
            .planned
            .iter()
            .filter_map(move |&id| {
                let (after, before) = (at..jobs.len(), 0..at);
                let i = after.chain(before).find(|&i| jobs[i].id == id)?;
                at = i + 1;
                Some(&jobs[i])
            })
    }

    /// Returns the statically estimated seconds of a job's transfers (each hop's latency and
    /// bytes over bandwidth, ignoring what else is on the channels).
    pub fn transfer_estimate(&self, job: &PendingJob, transfers: &[TransferPlan]) -> f64 {
        transfers
            .iter()
            .map(|t| {
                let bytes = match t.datum {
                    Datum::Block(b) => self.residency.block_bytes(b),
                    Datum::RayChunk(id) => job
                        .chunks
                        .iter()
                        .find(|c| c.id == id)
                        .map_or(0, |c| c.bytes),
                };
                t.path
                    .iter()
                    .map(|&c| self.dcg.channel(c).transfer_time(bytes))
                    .sum::<f64>()
            })
            .sum()
    }

    /// Returns when a channel can start a new transfer, by its medium.
    pub fn channel_free_at(&self, channel: ChannelId) -> SimTime {
        self.media_busy_until[self.dcg.channel(channel).medium.0 as usize].max(self.now)
    }
}

/// A block expected on a memory by a planned transfer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PlannedLoad {
    /// The memory.
    pub memory: MemoryId,
    /// The block.
    pub block: BlockId,
    /// When it is expected there.
    pub arrival: SimTime,
}

/// One transfer a job needs: a datum and the channels it takes to the device's memory.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct TransferPlan {
    /// The block or ray chunk.
    pub datum: Datum,
    /// The path, from a memory that holds (or will hold) the datum to the device's memory.
    pub path: Vec<ChannelId>,
}

/// A job for a device, with the transfers that bring its data.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Assignment {
    /// The job.
    pub job: JobId,
    /// Its transfers; data already on the device's memory need none.
    pub transfers: Vec<TransferPlan>,
}

/// When a plan's transfers leave.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Fetch {
    /// As soon as their channel and source allow, however deep the job is in the plan: the
    /// data of later jobs arrive while earlier ones run (prefetching).
    #[default]
    Ahead,
    /// Once their job is the device's next and the device runs nothing: no transfer of the
    /// plan overlaps the device's work (the device's prefetches are dropped too).
    OnDemand,
}

/// The new list of not-yet-started jobs of one device, and the blocks to bring to its memory
/// ahead of jobs that do not exist yet.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DevicePlan {
    /// The device.
    pub device: DeviceId,
    /// How many of the device's replaceable jobs ([`SchedulerView::replaceable`]), from the
    /// first, stay planned, with their transfers, before `jobs`; the rest are replaced.
    pub kept: usize,
    /// Its new jobs, in the order it runs them, after the kept ones.
    pub jobs: Vec<Assignment>,
    /// Block transfers to the device's memory for jobs a policy expects (prediction). The
    /// engine runs them after every planned job's transfers, each evicting the least recently
    /// used block that no job holds, and drops one whose source copy is evicted before it
    /// leaves. A plan replaces the device's prefetches that have not left.
    pub prefetch: Vec<TransferPlan>,
    /// When the transfers of the device's plan (kept jobs included) leave.
    pub fetch: Fetch,
}

impl DevicePlan {
    /// Returns a plan of these jobs, replacing every replaceable one, with no prefetch and
    /// transfers that leave ahead.
    pub fn new(device: DeviceId, jobs: Vec<Assignment>) -> Self {
        Self {
            device,
            kept: 0,
            jobs,
            prefetch: Vec::new(),
            fetch: Fetch::Ahead,
        }
    }

    /// Returns a plan that keeps every replaceable job of `device` in `view` and adds `jobs`
    /// after them, with no prefetch and transfers that leave ahead.
    pub fn after_kept(view: &SchedulerView, device: DeviceId, jobs: Vec<Assignment>) -> Self {
        Self {
            kept: view.replaceable(device).count(),
            ..Self::new(device, jobs)
        }
    }
}

/// The timelines of a view that a policy reads ([`Scheduler::reads`]). Each costs the engine a
/// placement of the devices' planned work at every call, so a view has only those its policy
/// reads; the others are [`SimTime::NEVER`] (a device's) or empty (the media's and the planned
/// loads).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Reads {
    /// The committed work's: [`DeviceState::busy_until`] and
    /// [`SchedulerView::media_busy_until`].
    pub committed: bool,
    /// All planned work's: [`DeviceState::planned_until`],
    /// [`SchedulerView::media_planned_until`] and [`SchedulerView::planned_loads`].
    pub planned: bool,
}

impl Reads {
    /// Every timeline (what a policy reads unless it says otherwise).
    pub const ALL: Self = Self {
        committed: true,
        planned: true,
    };
    /// No timeline: the jobs, the devices' plans and running jobs, the residency, the graph
    /// and the timing model only.
    pub const NONE: Self = Self {
        committed: false,
        planned: false,
    };
    /// The committed work's timelines only.
    pub const COMMITTED: Self = Self {
        committed: true,
        planned: false,
    };
    /// All planned work's timelines only.
    pub const PLANNED: Self = Self {
        committed: false,
        planned: true,
    };
}

/// When the engine calls a policy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Calls {
    /// A dispatching policy: whenever new jobs have arrived, a device has run out of work, or
    /// a device is idle while jobs wait.
    OnEvents,
    /// A planning policy, whose plans are kept: while jobs wait, when a device is idle, or
    /// from the instant it asks for ([`Scheduler::recall_at`]), by default when some
    /// device's planned work (as placed after the last call, see
    /// [`DeviceState::planned_until`]) ends before now + `lead_s`.
    Ahead {
        /// Seconds of planned work below which a device asks for more.
        lead_s: f64,
    },
}

/// A scheduling policy.
pub trait Scheduler: Send {
    /// Returns plans for the devices whose unstarted work should change.
    ///
    /// Called at an instant [`Scheduler::calls`] makes due.
    /// Must leave true: each job named is pending or planned (not started, and not among the
    /// jobs its device's plan keeps); no job appears twice; a plan keeps no more jobs than
    /// its device has replaceable; each path leads from a memory that holds the datum, or
    /// awaits it, to the device's memory. A device named gets its kept jobs then exactly the
    /// list given; one not named keeps its plan. Returning no plan while devices are idle and jobs wait is allowed, but the engine
    /// fails a run in which jobs wait forever.
    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan>;

    /// Returns when the engine calls the policy; the default dispatches.
    fn calls(&self) -> Calls {
        Calls::OnEvents
    }

    /// Returns the timelines of the view the policy reads, asked once before its first
    /// call; the default reads them all.
    fn reads(&self) -> Reads {
        Reads::ALL
    }

    /// A planning policy's ask, read after each call: the instant from which it wants its
    /// next call (at the first event then or later, while jobs wait), for example when the
    /// timelines it planned, its own reservations included, run short. `None` (the default):
    /// when some device's planned work ends within the lead of [`Calls::Ahead`].
    fn recall_at(&self) -> Option<SimTime> {
        None
    }

    /// Told when a job has finished, with the jobs its rays went to (kind, block, rays).
    /// Optional: prediction and online learning hook in here; the default does nothing.
    fn job_finished(
        &mut self,
        _job: &PendingJob,
        _device: DeviceId,
        _outputs: &[(JobKind, BlockId, u64)],
    ) {
    }

    /// Told when devices are lost to a fault (a device, or a node with its memories), after
    /// the engine has dropped them from the graph ([`crate::dcg::Dcg::device_lost`]) and
    /// returned their unstarted work to the pending jobs. Optional: a policy that keeps state
    /// per device may forget it here; the default does nothing.
    fn devices_lost(&mut self, _devices: &[DeviceId]) {}

    /// Returns the policy's own figures for the run summary (name, value), read once when
    /// the frame ends; the default has none. Each becomes a column `figure.<name>` of a
    /// sweep's CSV, which plots may name: a policy reports the same names on every run, a
    /// fresh instance's included (experiments check plots against those).
    fn figures(&self) -> Vec<(&'static str, f64)> {
        Vec::new()
    }
}

/// Returns the statically fastest path that brings `block` to `target` from the memories that
/// hold it now (empty when `target` holds it).
pub fn block_fetch_path(
    dcg: &Dcg,
    residency: &Residency,
    block: BlockId,
    target: MemoryId,
) -> Vec<ChannelId> {
    let (path, _) = dcg
        .fastest_path(
            &residency.holders(block),
            target,
            residency.block_bytes(block),
        )
        .expect("every device reaches a disk, and disks hold every block");
    path
}

/// Returns the assignment of a job to a device with its data fetched on demand
/// ([`fetch_on_demand`]).
pub fn on_demand(view: &SchedulerView, device: DeviceId, job: &PendingJob) -> Assignment {
    Assignment {
        job: job.id,
        transfers: fetch_on_demand(view, device, job),
    }
}

/// Returns the transfers that fetch a job's data on demand over the statically fastest paths
/// (latency + bytes / bandwidth, ignoring queues), from the memories that hold each datum now
/// (a block already on its way to the device needs no transfer).
pub fn fetch_on_demand(
    view: &SchedulerView,
    device: DeviceId,
    job: &PendingJob,
) -> Vec<TransferPlan> {
    let target = view.dcg.device(device).memory;
    let mut transfers = Vec::new();
    let block = job.block;
    if !view.holds_or_awaits(target, block) {
        let path = block_fetch_path(view.dcg, view.residency, block, target);
        transfers.push(TransferPlan {
            datum: Datum::Block(block),
            path,
        });
    }
    for chunk in &job.chunks {
        if chunk.memory != target {
            let (path, _) = view
                .dcg
                .fastest_path(&[chunk.memory], target, chunk.bytes)
                .expect("memories are connected");
            transfers.push(TransferPlan {
                datum: Datum::RayChunk(chunk.id),
                path,
            });
        }
    }
    transfers
}
