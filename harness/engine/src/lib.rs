//! The engine of out-of-core ray batching: it runs a [`Workload`]'s jobs on a platform's
//! devices as a [`Scheduler`] plans them, moving blocks and rays over the platform's channels,
//! and measures the frame.
//!
//! Its parts, in the manner of a discrete-event simulator's kernel (one file each):
//! - `queue` and `jobs`: rays waiting in per-block queues ([`RayQueue`]), and the E-jobs made
//!   of them; `arrivals`: a job's outputs queued at their blocks;
//! - `resources`: compute devices, and media (what moves one transfer at a time);
//! - `view`: the scheduler's view and its call, its answer checked by
//!   [`schedulers::contract`]; `projection`: the truthful timelines the view gives (committed
//!   work with its waits for data); `plans`: that answer applied, each device's head promoted
//!   (its block pinned); `holds`: later plans' blocks held, and yielded to a head that needs
//!   the room; `hops`: the planned transfers' hops; `prefetch`: blocks brought ahead of jobs
//!   that do not exist yet;
//! - `execution`: jobs started and finished; `passes` and `compose`: the frame's first rays
//!   and its end (AdditiveCompose);
//! - `backend`: what differs between a simulated run ([`Simulated`]: virtual time, durations
//!   from the device models) and a live one (wall-clock time, real devices, implemented by the
//!   harness): the clock, and how a job and a block's hop complete ([`Backend`]);
//! - `metrics`, `trace`: what a run counted ([`Metrics`]), and its spans ([`Span`]);
//!   `diagnosis`: what a run that cannot go on waits for.
//!
//! Same-time events are handled in the order they were scheduled; within an instant the
//! engine goes device by device in id order, starting a ready job and then its next job's
//! transfers, then starts the later plans' transfers by their job's place in its device's
//! list, then by device. The scheduler is called
//! after the events of an instant, when its [`schedulers::Calls`] make a call due; plans are
//! kept between calls.
//!
//! Words of the paper: an E-job is a job that computes (RayIntersect, ShadowRayIntersect on a
//! block), a T-job a transfer of data over a channel; the DCG is the device connectivity graph
//! (devices, memories and the channels between them) of [`schedulers::dcg`].
#![warn(missing_docs)]

mod arrivals;
mod backend;
mod compose;
mod diagnosis;
mod engine;
mod events;
mod execution;
mod faults;
mod holds;
mod hops;
mod jobs;
mod loss;
mod metrics;
mod passes;
mod plans;
mod prefetch;
mod projection;
mod queue;
mod recovery;
mod resources;
mod sim;
mod trace;
mod transit;
mod view;
mod workload;

use schedulers::platform::PlatformInstance;
use schedulers::{Scheduler, SimTime};

pub use backend::{
    Backend, Cargo, Completion, Completions, JobStart, MeasuredPeak, MoveStart, TransferSample,
};
pub use faults::{Fault, FaultError, FaultPlan, FaultStep, node_name};
pub use metrics::{JobSample, Metrics};
pub use passes::PassSample;
pub use prefetch::PrefetchCounts;
pub use queue::RayQueue;
pub use recovery::RecoveryCounts;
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
    let mut engine = engine::Engine::new(setup, backend);
    engine.run()?;
    engine.finish()
}
