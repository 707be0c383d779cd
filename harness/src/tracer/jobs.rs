//! The path tracer as jobs on SceneData blocks: generating camera rays, RayIntersect and
//! ShadowRayIntersect. A job takes the rays queued for one block and returns the rays it
//! routes to other queues, the radiance it adds to the framebuffer, and its counters. Jobs
//! do not depend on where or when they run, which is what lets any schedule give the same image.

use std::cell::Cell;
use std::convert::Infallible;
use std::sync::Mutex;
use std::time::Instant;

use engine::RayQueue;
use glam::Vec3;
use kernels::{IntersectKernel, KernelError, KernelHit, KernelRay, WorkCounters};
use rayon::prelude::*;
use scenes::blocks::BlockPlace;
use scenes::{BlockSet, SceneBlock};

use super::film::{Deposit, DepositOrigin};
use super::shading::ShadingContext;
use super::stats::RayStats;
use super::work_items::{
    BlockList, ClosestHit, PathRay, RayWorkItem, ShadowRay, ShadowWorkItem, SurfaceHit,
};

/// What every job reads.
#[derive(Clone, Copy)]
pub struct JobContext<'a> {
    /// The blocks and the top level.
    pub blocks: &'a BlockSet,
    /// The replicated shading data.
    pub shading: ShadingContext<'a>,
    /// The kernel that intersects rays with blocks.
    pub kernel: &'a dyn IntersectKernel,
}

/// What a job produced: rays by the block they wait for, radiance for the framebuffer of the
/// device that ran it, its counters and its kernel's wall time.
pub type JobOutput<'a> = engine::JobOutput<JobContext<'a>>;

/// What one parallel task of a job produced, in ray order.
struct TaskOutput {
    /// Radiance rays by the block they wait for (index: block id), once parted
    /// ([`TaskOutput::part`]).
    rays: Vec<RayQueue<RayWorkItem>>,
    /// Shadow rays by the block they wait for (index: block id), once parted.
    shadows: Vec<RayQueue<ShadowWorkItem>>,
    /// The rays queued so far, in order, each at the block it waits for, before they are
    /// parted by block.
    queued: Queued,
    deposits: Vec<Deposit>,
    stats: RayStats,
    /// A reused buffer for new rays' block lists.
    scratch: Vec<BlockPlace>,
}

/// Radiance and shadow rays in the order a task queued them.
type Queued = (Vec<RayWorkItem>, Vec<ShadowWorkItem>);

thread_local! {
    /// The queued rays' buffers, kept from task to task on this thread (taken out, as
    /// [`KERNEL_BUFFERS`] are: a task nested on this thread finds them empty).
    static QUEUED: Cell<Queued> = const { Cell::new((Vec::new(), Vec::new())) };
}

/// Rays handled by one parallel task. Fixed, so that outputs are merged in the same order on
/// any number of threads.
const RAYS_PER_TASK: usize = 1024;

impl TaskOutput {
    fn new(blocks: usize) -> Self {
        Self {
            rays: (0..blocks).map(|_| RayQueue::new()).collect(),
            shadows: (0..blocks).map(|_| RayQueue::new()).collect(),
            queued: QUEUED.take(),
            deposits: Vec::new(),
            stats: RayStats::default(),
            scratch: Vec::new(),
        }
    }

    /// Parts the queued rays by the block they wait for, into segments that hold just them
    /// ([`RayQueue::part_into`]), and gives their buffers back to this thread.
    fn part(&mut self) {
        let (mut rays, mut shadows) = std::mem::take(&mut self.queued);
        RayQueue::part_into(&mut rays, &mut self.rays, |r| r.blocks.block().index());
        RayQueue::part_into(&mut shadows, &mut self.shadows, |r| {
            r.blocks.block().index()
        });
        QUEUED.set((rays, shadows));
    }

    /// Adds a radiance ray's own contribution (emission, or the sky) at its vertex.
    fn deposit(&mut self, ray: &PathRay, radiance: Vec3) {
        let origin = DepositOrigin {
            sample: ray.sample,
            depth: ray.depth,
            shadow: false,
            replay: ray.replay,
        };
        self.deposits
            .extend(Deposit::new(ray.pixel, radiance).map(|d| Deposit { origin, ..d }));
    }

    /// Adds an unoccluded shadow ray's contribution.
    fn deposit_shadow(&mut self, ray: &ShadowRay) {
        let origin = DepositOrigin {
            sample: ray.sample,
            depth: ray.depth,
            shadow: true,
            replay: ray.replay,
        };
        self.deposits
            .extend(Deposit::new(ray.pixel, ray.contribution).map(|d| Deposit { origin, ..d }));
    }

    /// Queues a radiance ray at the block it waits for.
    fn push_ray(&mut self, item: RayWorkItem) {
        self.queued.0.push(item);
    }

    /// Queues a shadow ray at the block it waits for.
    fn push_shadow(&mut self, item: ShadowWorkItem) {
        self.queued.1.push(item);
    }

    /// Creates a radiance ray: queued at the first block on its list, or finished in the sky.
    fn spawn_ray(&mut self, ctx: &JobContext, ray: PathRay) {
        self.stats.radiance_created_at(ray.depth);
        self.stats.retraced += u64::from(ray.replay);
        let line = (ray.origin, ray.direction, f32::INFINITY);
        match BlockList::along(&ctx.blocks.top_level, line, &mut self.scratch) {
            Some(blocks) => self.push_ray(RayWorkItem::new(ray, ClosestHit::NONE, blocks)),
            None => {
                self.stats.radiance_finished += 1;
                self.deposit(&ray, ctx.shading.escape(&ray));
            }
        }
    }

    /// Creates a shadow ray: queued at the first block on its list, or finished unoccluded.
    fn spawn_shadow(&mut self, ctx: &JobContext, ray: ShadowRay) {
        self.stats.shadow_created_at(ray.depth);
        self.stats.retraced += u64::from(ray.replay);
        let line = (ray.origin, ray.direction, ray.tmax);
        match BlockList::along(&ctx.blocks.top_level, line, &mut self.scratch) {
            Some(blocks) => self.push_shadow(ShadowWorkItem::new(ray, blocks)),
            None => {
                self.stats.shadow_finished += 1;
                self.deposit_shadow(&ray);
            }
        }
    }

    /// Finishes a radiance ray: shaded at its hit, or gone to the sky.
    fn finish_ray(&mut self, ctx: &JobContext, ray: &PathRay, hit: Option<&SurfaceHit>) {
        self.stats.radiance_finished += 1;
        let Some(hit) = hit else {
            self.deposit(ray, ctx.shading.escape(ray));
            return;
        };
        let shaded = ctx.shading.shade(ray, hit);
        self.deposit(ray, shaded.emitted);
        if let Some(shadow) = shaded.shadow {
            self.spawn_shadow(ctx, shadow);
        }
        if let Some(bounce) = shaded.bounce {
            self.spawn_ray(ctx, bounce);
        }
    }
}

/// Rays a job with a kernel that takes small batches traces in one parallel pass before it
/// drops them: its input gives back its memory wave by wave while its output grows.
const RAYS_PER_WAVE: usize = 64 * RAYS_PER_TASK;

/// Returns a job's output with no ray, deposit or count yet.
fn empty_output<'a>(ctx: &JobContext<'a>) -> JobOutput<'a> {
    let blocks = ctx.blocks.blocks.len();
    JobOutput {
        rays: (0..blocks).map(|_| RayQueue::new()).collect(),
        shadows: (0..blocks).map(|_| RayQueue::new()).collect(),
        ..JobOutput::default()
    }
}

/// Runs `task` on the items of `inputs` in fixed-size runs in parallel (each with the index
/// of its run's first item and an output of its own), then adds the tasks' rays to `output`
/// by block in input order, so the result does not depend on the thread count.
fn par_tasks<T: Sync, E: Send>(
    ctx: &JobContext,
    inputs: &RayQueue<T>,
    output: &mut JobOutput,
    task: impl Fn(&mut TaskOutput, usize, &[&[T]]) -> Result<(), E> + Sync,
) -> Result<(), E> {
    let blocks = ctx.blocks.blocks.len();
    let parts: Vec<TaskOutput> = inputs
        .runs(RAYS_PER_TASK)
        .into_par_iter()
        .enumerate()
        .map(|(k, run)| {
            let mut part = TaskOutput::new(blocks);
            task(&mut part, k * RAYS_PER_TASK, &run)?;
            // Parted here, in parallel, while the task's rays are in this core's cache.
            part.part();
            Ok(part)
        })
        .collect::<Result<_, E>>()?;
    for part in parts {
        output.deposits.extend(part.deposits);
        output.stats.add(&part.stats);
        for (queue, into) in part.rays.into_iter().zip(&mut output.rays) {
            into.append(queue);
        }
        for (queue, into) in part.shadows.into_iter().zip(&mut output.shadows) {
            into.append(queue);
        }
    }
    Ok(())
}

/// Runs `step` on every item of `inputs` in parallel tasks, as [`par_tasks`]; `step` gets the
/// item's index in the queue.
fn par_steps<'a, T: Sync>(
    ctx: &JobContext<'a>,
    inputs: &RayQueue<T>,
    step: impl Fn(&mut TaskOutput, usize, &T) + Sync,
) -> JobOutput<'a> {
    let mut output = empty_output(ctx);
    let steps = par_tasks(ctx, inputs, &mut output, |part, first, run| {
        for (i, item) in run.iter().copied().flatten().enumerate() {
            step(part, first + i, item);
        }
        Ok::<(), Infallible>(())
    });
    match steps {
        Ok(()) => output,
    }
}

/// How a job's items meet the kernel: each item's kernel ray, and the kernel's query (closest
/// or any hit in the job's block) on a batch of them.
struct Tracing<R, Q> {
    ray: R,
    query: Q,
}

thread_local! {
    /// Kernel rays and hits kept from batch to batch on this thread, so that a batch reuses
    /// their memory instead of faulting in fresh pages.
    static KERNEL_BUFFERS: Cell<(Vec<KernelRay>, Vec<KernelHit>)> =
        const { Cell::new((Vec::new(), Vec::new())) };
}

impl<R, Q> Tracing<R, Q> {
    /// Answers the items of `run` (a run of slices) with the kernel, counts the kernel's work
    /// into `stats`, hands every hit (in item order) to `f`, and returns the seconds the query
    /// took. The rays and hits live in this thread's reused buffers, taken out rather than
    /// borrowed: a batch nested on this thread (a rayon worker stealing one) finds them empty
    /// and allocates its own.
    fn answer<T>(
        &self,
        run: &[&[T]],
        stats: &mut RayStats,
        f: impl FnOnce(&[KernelHit]),
    ) -> Result<f64, KernelError>
    where
        R: Fn(&T) -> KernelRay,
        Q: Fn(&[KernelRay], &mut [KernelHit]) -> Result<(), KernelError>,
    {
        let (mut rays, mut hits) = KERNEL_BUFFERS.take();
        rays.clear();
        for items in run {
            rays.extend(items.iter().map(&self.ray));
        }
        hits.clear();
        hits.resize(rays.len(), KernelHit::MISS);
        let start = Instant::now();
        let answered = (self.query)(&rays, &mut hits);
        let seconds = start.elapsed().as_secs_f64();
        if answered.is_ok() {
            let work = WorkCounters::of(&hits);
            stats.ray_block_intersections += work.rays;
            stats.work.add(&work);
            f(&hits);
        }
        KERNEL_BUFFERS.set((rays, hits));
        answered.map(|()| seconds)
    }
}

/// Traces a job's items with the kernel and runs `step` on each with its hit, in parallel
/// tasks as [`par_tasks`], with the kernel's work and wall time in the output.
///
/// A kernel that takes small batches well (the CPU's) is called by each task on its own
/// items, so that a ray is traced and moved on while it is in cache, in parallel passes of
/// [`RAYS_PER_WAVE`] items, each dropped when done; its wall time is then the job's, scaled
/// by the share of the tasks' time spent in it. Any
/// other kernel (a GPU's) answers the whole job in one batch before the steps. Answers do
/// not depend on how rays are batched, so the output is the same either way.
fn traced_steps<'a, T: Sync, R, Q>(
    ctx: &JobContext<'a>,
    inputs: RayQueue<T>,
    tracing: Tracing<R, Q>,
    step: impl Fn(&mut TaskOutput, &KernelHit, &T) + Sync,
) -> Result<JobOutput<'a>, KernelError>
where
    R: Fn(&T) -> KernelRay + Sync,
    Q: Fn(&[KernelRay], &mut [KernelHit]) -> Result<(), KernelError> + Sync,
{
    if !ctx.kernel.small_batches() {
        let whole: Vec<&[T]> = inputs.segments().iter().map(Vec::as_slice).collect();
        let mut stats = RayStats::default();
        let mut steps = None;
        let kernel_s = tracing.answer(&whole, &mut stats, |hits| {
            steps = Some(par_steps(ctx, &inputs, |part, i, item| {
                step(part, &hits[i], item)
            }));
        })?;
        let mut output = steps.expect("the steps ran after the kernel answered");
        output.stats.add(&stats);
        output.kernel_s = kernel_s;
        return Ok(output);
    }
    let start = Instant::now();
    // Kernel seconds and task seconds, summed over the tasks.
    let seconds = Mutex::new((0.0, 0.0));
    let mut output = empty_output(ctx);
    for wave in inputs.into_waves(RAYS_PER_WAVE) {
        par_tasks(ctx, &wave, &mut output, |part, _, run| {
            let task_start = Instant::now();
            let mut stats = RayStats::default();
            let kernel_s = tracing.answer(run, &mut stats, |hits| {
                for (item, hit) in run.iter().copied().flatten().zip(hits) {
                    step(part, hit, item);
                }
            })?;
            part.stats.add(&stats);
            let mut sums = seconds.lock().expect("no task panicked");
            sums.0 += kernel_s;
            sums.1 += task_start.elapsed().as_secs_f64();
            Ok(())
        })?;
    }
    let (kernel_s, tasks_s): (f64, f64) = seconds.into_inner().expect("no task panicked");
    output.kernel_s = start.elapsed().as_secs_f64() * kernel_s / tasks_s.max(f64::MIN_POSITIVE);
    Ok(output)
}

/// Creates again the camera rays of `paths` (each `sample * pixels + pixel`, as
/// [`engine::Workload::ray_place`] numbers them), marked as traced again after a fault.
pub fn replay_rays<'a>(ctx: &JobContext<'a>, paths: &[u64]) -> JobOutput<'a> {
    let settings = ctx.shading.settings;
    let pixels = u64::from(settings.width * settings.height);
    let frame = ctx.shading.camera.frame(settings.width, settings.height);
    let paths = RayQueue::from_vec(paths.to_vec());
    par_steps(ctx, &paths, |output, _, &path| {
        let (pixel, sample) = ((path % pixels) as u32, (path / pixels) as u32);
        let ray = ctx.shading.camera_ray(&frame, pixel, sample);
        output.spawn_ray(
            ctx,
            PathRay {
                replay: true,
                ..ray
            },
        )
    })
}

/// Creates the camera rays of one sample pass over every pixel.
pub fn camera_rays<'a>(ctx: &JobContext<'a>, sample: u32) -> JobOutput<'a> {
    let settings = ctx.shading.settings;
    let frame = ctx.shading.camera.frame(settings.width, settings.height);
    let pixels = RayQueue::from_vec((0..settings.width * settings.height).collect());
    par_steps(ctx, &pixels, |output, _, &pixel| {
        output.spawn_ray(ctx, ctx.shading.camera_ray(&frame, pixel, sample))
    })
}

/// RayIntersect(block, rays): intersects the rays with the block; each ray either moves on
/// to the next block on its list or, when its best hit is closer than that block's entry (or
/// no block is left), finishes: shaded at its hit, or gone to the sky. The block's geometry
/// is `scene_block`, wherever the caller holds it (the block set's, or a copy read from disk).
pub fn ray_intersect<'a>(
    ctx: &JobContext<'a>,
    scene_block: &SceneBlock,
    chunks: RayQueue<RayWorkItem>,
) -> Result<JobOutput<'a>, KernelError> {
    let block = scene_block.id;
    let tracing = Tracing {
        ray: |item: &RayWorkItem| {
            let (origin, direction) = item.line();
            KernelRay::new(origin, direction, item.hit.t)
        },
        query: |rays: &[KernelRay], hits: &mut [KernelHit]| {
            ctx.kernel.closest_hit(scene_block, rays, hits)
        },
    };
    traced_steps(ctx, chunks, tracing, |output, kernel_hit, item| {
        debug_assert_eq!(item.blocks.block(), block, "ray queued at the wrong block");
        let hit = item.hit.nearer(block, kernel_hit);
        let mut next = *item;
        next.hit = hit;
        let (origin, direction) = item.line();
        let ray = (origin, direction, f32::INFINITY);
        if next
            .blocks
            .advance(&ctx.blocks.top_level, ray, hit.t, &mut output.scratch)
        {
            output.push_ray(next);
        } else {
            let surface = hit.surface(ctx.blocks);
            output.finish_ray(ctx, &item.ray(), surface.as_ref());
        }
    })
}

/// ShadowRayIntersect(block, rays): an occluded shadow ray dies; an unoccluded one moves on
/// to its next block, or, leaving its last block, adds its contribution to the framebuffer.
/// The block's geometry is `scene_block`, as for [`ray_intersect`].
pub fn shadow_ray_intersect<'a>(
    ctx: &JobContext<'a>,
    scene_block: &SceneBlock,
    chunks: RayQueue<ShadowWorkItem>,
) -> Result<JobOutput<'a>, KernelError> {
    let tracing = Tracing {
        ray: |item: &ShadowWorkItem| {
            let ray = item.ray();
            KernelRay::new(ray.origin, ray.direction, ray.tmax)
        },
        query: |rays: &[KernelRay], hits: &mut [KernelHit]| {
            ctx.kernel.any_hit(scene_block, rays, hits)
        },
    };
    traced_steps(ctx, chunks, tracing, |output, hit, item| {
        if hit.is_hit() {
            output.stats.shadow_finished += 1;
            return;
        }
        // Its list was made within its tmax, so it enters every block left on it in time.
        let mut next = *item;
        let shadow = item.ray();
        let ray = (shadow.origin, shadow.direction, shadow.tmax);
        if next.blocks.advance(
            &ctx.blocks.top_level,
            ray,
            f32::INFINITY,
            &mut output.scratch,
        ) {
            output.push_shadow(next);
        } else {
            output.stats.shadow_finished += 1;
            output.deposit_shadow(&shadow);
        }
    })
}
