//! The narrow interface between the engine and what it runs: the camera rays of a pass, and
//! a job on a block that returns its outputs by kind and block. The path tracer implements it;
//! so does the synthetic workload the engine's tests drive it with.

use schedulers::{BlockId, JobId, JobKind};

use crate::queue::RayQueue;

/// What the engine schedules: rays of two kinds waiting in per-block queues, jobs that take a
/// block's queue and return new rays for other blocks, and partial framebuffers summed at the
/// end (AdditiveCompose). A job's outputs must not depend on where or when it runs.
pub trait Workload: Sync {
    /// A radiance ray waiting for a block (a RayIntersect job's item).
    type Ray: Send + Sync;
    /// A shadow ray waiting for a block (a ShadowRayIntersect job's item).
    type Shadow: Send + Sync;
    /// A device's partial framebuffer, or the client's image.
    type Film: Film;
    /// A job's counters, summed over the run.
    type Stats: Counters;
    /// Why a job failed, or why the run's counters do not add up.
    type Error: std::fmt::Display + std::fmt::Debug + Send;

    /// Bytes one radiance ray moves over a channel.
    const RAY_BYTES: u64;
    /// Bytes one shadow ray moves over a channel.
    const SHADOW_RAY_BYTES: u64;

    /// Returns the number of blocks (queue indices run from 0 to it).
    fn blocks(&self) -> usize;

    /// Returns the number of sample passes of a frame.
    fn samples(&self) -> u32;

    /// Returns a black framebuffer.
    fn film(&self) -> Self::Film;

    /// Creates the camera rays of sample pass `sample`, on the client.
    fn camera_rays(&self, sample: u32) -> JobOutput<Self>;

    /// Runs job `job`: intersects its rays (of the job's kind) with `block`. The job is
    /// the workload's to drop, ray by ray if it likes, as it goes.
    fn run(&self, job: JobInput<Self>) -> Result<JobOutput<Self>, Self::Error>;

    /// Checks the run's summed counters: no ray lost or duplicated, every ray created either
    /// finished or `given_up` to a fault.
    fn check(&self, stats: &Self::Stats, given_up: GivenUp) -> Result<(), Self::Error>;

    /// Exact recovery after a fault: the number of paths (a [`PathPlace::path`] is below it).
    fn paths(&self) -> u64;

    /// Returns where a radiance ray stands on its path.
    fn ray_place(&self, ray: &Self::Ray) -> PathPlace;

    /// Returns where a shadow ray stands on its path (the depth of the vertex that sent it).
    fn shadow_place(&self, ray: &Self::Shadow) -> PathPlace;

    /// Returns where a deposit comes from on its path, and whether a shadow ray made it (a
    /// vertex makes at most one deposit of each sort).
    fn deposit_place(&self, deposit: &<Self::Film as Film>::Deposit) -> (PathPlace, bool);

    /// Clears a traced-again radiance ray's replay mark: it stands for a ray a fault lost.
    fn keep_ray(ray: &mut Self::Ray);

    /// Clears a traced-again shadow ray's replay mark, likewise.
    fn keep_shadow(ray: &mut Self::Shadow);

    /// Creates again, on the client, the camera rays of `paths` (ascending), marked as traced
    /// again: the rays and deposits they lead to carry the mark, and are kept only where a
    /// fault lost them. The counter-based random numbers make them the same rays.
    fn replay(&self, paths: &[u64]) -> JobOutput<Self>;
}

/// Where a ray or a deposit stands on its path: what exact recovery after a fault needs to
/// know of it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PathPlace {
    /// The path, below [`Workload::paths`].
    pub path: u64,
    /// The ray's segment (0: the camera ray), or the vertex a deposit or shadow ray comes from.
    pub depth: u32,
    /// True for a path traced again after a fault.
    pub replay: bool,
}

/// Rays created and never finished because of faults, by kind: lost with a device's memory or
/// a job it ran, or traced again and dropped because nothing they lead to was lost.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GivenUp {
    /// Radiance rays.
    pub radiance: u64,
    /// Shadow rays.
    pub shadow: u64,
}

/// A partial framebuffer: deposits added in any order give the same bits.
pub trait Film: Clone + Send {
    /// One contribution to a pixel.
    type Deposit: Send;

    /// Adds a deposit.
    fn add(&mut self, deposit: &Self::Deposit);

    /// Adds another framebuffer of the same size.
    fn add_film(&mut self, other: &Self);

    /// Returns the bytes it moves over a channel.
    fn wire_bytes(&self) -> u64;
}

/// A job's counters.
pub trait Counters: Default + Send {
    /// Adds another job's counters.
    fn add(&mut self, other: &Self);

    /// Returns the kernel's work: BVH nodes visited and triangles tested, which a simulated
    /// device's model turns into a duration.
    fn work(&self) -> (u64, u64);

    /// Returns the rays created, of both kinds, each counted once: what throughput counts.
    fn rays(&self) -> u64;

    /// Returns the rays finished, of both kinds.
    fn finished(&self) -> u64;
}

/// A job as the engine hands it over: its kind, its block and its rays (those of the job's
/// kind; the other queue is empty).
pub struct JobInput<W: Workload + ?Sized> {
    /// The job's id (seeds its noise in simulated runs).
    pub id: JobId,
    /// RayIntersect or ShadowRayIntersect.
    pub kind: JobKind,
    /// The block.
    pub block: BlockId,
    /// Radiance rays, in the order their chunks were made.
    pub rays: RayQueue<W::Ray>,
    /// Shadow rays, likewise.
    pub shadows: RayQueue<W::Shadow>,
}

/// What a job produced: rays for other blocks' queues, contributions to the framebuffer of
/// the device that ran it, and its counters.
pub struct JobOutput<W: Workload + ?Sized> {
    /// Radiance rays to enqueue, by the block they wait for (index: block id).
    pub rays: Vec<RayQueue<W::Ray>>,
    /// Shadow rays to enqueue, by the block they wait for (index: block id).
    pub shadows: Vec<RayQueue<W::Shadow>>,
    /// Contributions to the framebuffer of the device that ran the job.
    pub deposits: Vec<<W::Film as Film>::Deposit>,
    /// Its counters.
    pub stats: W::Stats,
    /// Wall seconds spent inside the intersection kernel.
    pub kernel_s: f64,
}

impl<W: Workload + ?Sized> Default for JobOutput<W> {
    fn default() -> Self {
        Self {
            rays: Vec::new(),
            shadows: Vec::new(),
            deposits: Vec::new(),
            stats: W::Stats::default(),
            kernel_s: 0.0,
        }
    }
}

impl<W: Workload + ?Sized> std::fmt::Debug for JobOutput<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("JobOutput")
            .field("rays", &self.rays.iter().map(RayQueue::len).sum::<usize>())
            .field(
                "shadows",
                &self.shadows.iter().map(RayQueue::len).sum::<usize>(),
            )
            .field("deposits", &self.deposits.len())
            .field("kernel_s", &self.kernel_s)
            .finish()
    }
}
