//! The engine of out-of-core ray batching: it runs a [`Workload`]'s jobs on a platform's
//! devices as a [`Scheduler`] plans them, moving blocks and rays over the platform's channels,
//! and measures the frame.
//!
//! `Engine` (`engine`) keeps the loop: events in time order, the policy called when a
//! decision is due, and the heartbeat that starts what can start after each. Its parts own
//! their state behind methods that take what they need and return their effects; none of them
//! sees the loop:
//! - `BlockQueues` (`jobs`): rays waiting in per-block queues ([`RayQueue`], `queue`), the
//!   E-jobs made of them that no device has taken, each kind and block's open job, and the ids
//!   of jobs and ray chunks;
//! - `Policy` (`policy`): the scheduler; when it is due a call (new jobs, an idle device, the
//!   instant a planning policy asked for, or its planned work running short); the view it is
//!   handed, built in buffers kept between calls, and its answer checked against it by
//!   [`schedulers::contract`]; what it learns of finished jobs and lost devices; its figures
//!   and its own wall time;
//! - `Devices` (`devices`): each compute device's planned jobs with their transfers, pins and
//!   holds (later plans hold their blocks and yield them to a head that needs the room), its
//!   prefetches, its running job and what it spent computing and waiting; the timing model of
//!   their jobs; the prefetch ledger; the hops of planned transfers and prefetches as the plans
//!   see them (prepared, left, landed); the truthful timelines of the policy's view
//!   (`devices::projection`: committed work with its waits for data); what a stalled run's
//!   devices wait for;
//! - `Media` (`media`): when each medium (what moves one hop at a time) is busy, and the hop it
//!   moves for the backend;
//! - `Frame` (`frame`): the client's image and every device's partial framebuffer, the jobs'
//!   counters, the sample passes, and AdditiveCompose's framebuffers on their way;
//! - `Faults` (`faults`), held only by a run with a fault schedule: the steps still to come,
//!   the plan epoch, events made moot, orphan hops, the last copies of blocks, and exact
//!   recovery's state (`recovery`); `schedule`: the schedule resolved against the platform
//!   ([`FaultPlan`]);
//! - `backend`: what differs between a simulated run ([`Simulated`], `sim`: virtual time,
//!   durations from the device models) and a live one (wall-clock time, real devices,
//!   implemented by the harness): the clock, and how a job and a block's hop complete
//!   ([`Backend`]);
//! - `metrics`, `trace`: what a run counted ([`Metrics`]), and its spans ([`Span`]); `events`:
//!   the event queue. The loop holds these, the residency ([`schedulers::Residency`]), the
//!   clock and the backend, and lends them to the parts.
//!
//! The loop's own files are under `engine/`: `mod.rs` (the loop, its heartbeat and the events'
//! handling), `starts` (jobs and hops started on the devices, the media and the backend; jobs
//! finished; completions), `arrivals` (outputs delivered to the frame and the queues, the
//! passes' camera rays, the compose started) and `loss` (a fault step, across the parts).
//!
//! Same-time events are handled in the order they were scheduled; within an instant the
//! engine goes device by device in id order, starting a ready job and then its next job's
//! transfers, then starts the later plans' transfers by their job's place in its device's
//! list, then by device, then the prefetches, then the framebuffers. The scheduler is called
//! after the events of an instant, when its [`schedulers::Calls`] make a call due; plans are
//! kept between calls.
//!
//! Words of the paper: an E-job is a job that computes (RayIntersect, ShadowRayIntersect on a
//! block), a T-job a transfer of data over a channel; the DCG is the device connectivity graph
//! (devices, memories and the channels between them) of [`schedulers::dcg`].
#![warn(missing_docs)]

mod backend;
mod devices;
mod engine;
mod events;
mod faults;
mod frame;
mod jobs;
mod media;
mod metrics;
mod policy;
mod queue;
mod recovery;
mod schedule;
mod sim;
mod trace;
mod workload;

use schedulers::platform::PlatformInstance;
use schedulers::{Scheduler, SimTime};

pub use backend::{
    Backend, Cargo, Completion, Completions, JobStart, MeasuredPeak, MoveStart, TransferSample,
};
pub use devices::PrefetchCounts;
pub use frame::PassSample;
pub use metrics::{JobSample, Metrics};
pub use queue::RayQueue;
pub use recovery::RecoveryCounts;
pub use schedule::{Fault, FaultError, FaultPlan, FaultStep, node_name};
pub use sim::Simulated;
pub use trace::{Span, chrome_trace};
pub use workload::{Counters, Film, GivenUp, JobInput, JobOutput, PathPlace, Workload};

/// What a run needs, whatever its backend.
pub struct EngineSetup<'a, W: Workload> {
    /// What runs: its camera rays and its jobs.
    pub workload: &'a W,
    /// The platform composition, sized for the scene.
    pub platform: &'a PlatformInstance,
    /// The policy.
    pub scheduler: Box<dyn Scheduler>,
    /// Whether to record every job and transfer as a span.
    pub record_spans: bool,
    /// Bytes each block occupies in a memory and moves over a channel, by block id.
    pub block_bytes: Vec<u64>,
    /// Progressive passes: each sample's camera rays are created when the previous sample's
    /// rays have all finished, and the image is kept at the end of every pass. Otherwise
    /// every sample's camera rays are created at time zero.
    pub progressive: bool,
    /// How many rays each traced ray stands for (1: each ray is itself). A weighted ray counts
    /// that many times in its job's work and duration, its chunk's bytes and the ray counts
    /// policies see; it is traced once, so the image and the rays' paths are those of the
    /// unweighted frame.
    pub ray_weight: u64,
    /// Faults to inject (simulated runs): devices and nodes lost, channels slowed. A run
    /// with a schedule keeps what exact recovery needs from its start.
    pub faults: Option<&'a FaultPlan>,
    /// What rays and framebuffers weigh on the wire, as multiples of their bytes.
    pub wire: Wire,
    /// Told how the run stands every [`PROGRESS_EVERY`] of wall time, if given (a long run's
    /// progress line).
    pub progress: Option<&'a dyn Fn(Progress)>,
}

/// Wall time between two reports of a run's progress.
pub const PROGRESS_EVERY: std::time::Duration = std::time::Duration::from_secs(2);

/// How a run stands: its simulated time, the rays finished and the events handled so far.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Progress {
    /// Simulated (or, live, wall-clock) seconds so far.
    pub time_s: f64,
    /// Rays finished so far ([`Counters::finished`]).
    pub rays_finished: u64,
    /// Events handled so far.
    pub events: u64,
}

/// What a traced ray and a framebuffer weigh on the wire, as multiples of their own bytes
/// (1 and 1: themselves). A similar frame, which stands for one L times larger, weighs each
/// ray L times (a chunk of L times fewer rays moves the large chunk's bytes) and each
/// framebuffer the large frame's pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Wire {
    /// Multiple of a ray's bytes (on top of the ray weight).
    pub rays: u64,
    /// Multiple of a framebuffer's bytes.
    pub framebuffers: u64,
}

impl Default for Wire {
    fn default() -> Self {
        Self {
            rays: 1,
            framebuffers: 1,
        }
    }
}

/// What a run measured: its image `F` (a [`Workload::Film`]), its summed counters `S` (a
/// [`Workload::Stats`]), its times and what it moved.
#[derive(Debug)]
pub struct EngineRun<F, S> {
    /// The composed image.
    pub film: F,
    /// The jobs' counters, summed.
    pub stats: S,
    /// Frame time, AdditiveCompose included (simulated, or measured live).
    pub frame_time: SimTime,
    /// Seconds of AdditiveCompose (from the last job's end to the last framebuffer's arrival).
    pub compose_s: f64,
    /// The counters kept during the run.
    pub metrics: Metrics,
    /// Seconds devices' next jobs waited for their data, summed over devices.
    pub fetch_stall_s: f64,
    /// Per device: name and share of the frame time it spent running jobs.
    pub utilisation: Vec<(String, f64)>,
    /// Per memory: name and the most bytes of blocks it held.
    pub peak_resident: Vec<(String, u64)>,
    /// Bytes moved by prefetches (a policy's transfers for jobs it expects) whose block no
    /// job used where it landed before it was evicted or the frame ended.
    pub wasted_prefetch_bytes: u64,
    /// What became of the prefetches.
    pub prefetches: PrefetchCounts,
    /// The policy's own figures (name, value).
    pub scheduler_figures: Vec<(&'static str, f64)>,
    /// Events handled.
    pub events: u64,
    /// With progressive passes, each pass as it ended; otherwise empty.
    pub passes: Vec<PassSample<F>>,
    /// Track names (devices, then media), for traces.
    pub tracks: Vec<String>,
    /// Spans, if recorded.
    pub spans: Vec<Span>,
    /// Live runs: the bytes of blocks the memories really held at most; `None` when
    /// simulated.
    pub measured_peak: Option<MeasuredPeak>,
    /// With a fault schedule: what the faults lost and recovery made again.
    pub recovery: Option<RecoveryCounts>,
}

/// What a run of workload `W` measured.
pub type Run<W> = EngineRun<<W as Workload>::Film, <W as Workload>::Stats>;

/// Why a run could not finish.
#[derive(Debug, thiserror::Error)]
pub enum EngineError<E: std::fmt::Display + std::fmt::Debug> {
    /// The run cannot go on: what waits, and for what.
    #[error("{0}")]
    Stalled(String),
    /// A scheduler answered with an assignment that breaks the trait's contract.
    #[error("scheduler broke its contract: {0}")]
    Contract(String),
    /// The workload (a job, or the counters' check) failed.
    #[error("{0}")]
    Workload(E),
    /// A fault left the frame unable to finish: no device, or no copy of a block, is left.
    #[error("{0}")]
    Lost(String),
}

/// Readies the clock that times the policy ([`Metrics::scheduler_wall_s`]): its first read
/// calibrates the CPU's counter against the OS clock (some milliseconds, once per process).
/// A caller that times a run calls this before it, so that the run's wall time does not hold
/// the calibration.
pub fn ready_policy_clock() {
    quanta::Instant::now();
}

/// Runs one frame in virtual time: durations come from the platform's device models applied
/// to the work each job's kernel counted, times `noise` of the job's id.
pub fn simulate<W: Workload>(
    setup: EngineSetup<W>,
    noise: &dyn Fn(schedulers::JobId) -> f64,
) -> Result<Run<W>, EngineError<W::Error>> {
    let backend = Simulated::new(setup.workload, setup.platform, setup.ray_weight, noise);
    run(setup, backend)
}

/// Runs one frame on `backend`.
pub fn run<W: Workload, B: Backend<W>>(
    setup: EngineSetup<W>,
    backend: B,
) -> Result<Run<W>, EngineError<W::Error>> {
    engine::run(setup, backend)
}
