//! The path tracer as jobs on SceneData blocks: generating camera rays, RayIntersect and
//! ShadowRayIntersect. A job takes the rays queued for one block and returns the rays it
//! routes to other queues, the radiance it adds to the framebuffer, and its counters. Jobs
//! do not depend on where or when they run, which is what lets any schedule give the same image.

use engine::RayQueue;
use glam::{Vec3, Vec3A};
use kernels::{IntersectKernel, KernelError, KernelHit, KernelRay, WorkCounters};
use rayon::prelude::*;
use scenes::blocks::BlockPlace;
use scenes::{BlockSet, SceneBlock};

use super::film::Deposit;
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
    /// Radiance rays by the block they wait for (index: block id).
    rays: Vec<RayQueue<RayWorkItem>>,
    /// Shadow rays by the block they wait for (index: block id).
    shadows: Vec<RayQueue<ShadowWorkItem>>,
    deposits: Vec<Deposit>,
    stats: RayStats,
    /// A reused buffer for new rays' block lists.
    scratch: Vec<BlockPlace>,
}

/// Rays handled by one parallel task. Fixed, so that outputs are merged in the same order on
/// any number of threads.
const RAYS_PER_TASK: usize = 2048;

impl TaskOutput {
    fn new(blocks: usize) -> Self {
        Self {
            rays: (0..blocks).map(|_| RayQueue::new()).collect(),
            shadows: (0..blocks).map(|_| RayQueue::new()).collect(),
            deposits: Vec::new(),
            stats: RayStats::default(),
            scratch: Vec::new(),
        }
    }

    fn deposit(&mut self, pixel: u32, radiance: Vec3) {
        self.deposits.extend(Deposit::new(pixel, radiance));
    }

    /// Queues a radiance ray at the block it waits for.
    fn push_ray(&mut self, item: RayWorkItem) {
        self.rays[item.blocks.block().index()].push(item);
    }

    /// Queues a shadow ray at the block it waits for.
    fn push_shadow(&mut self, item: ShadowWorkItem) {
        self.shadows[item.blocks.block().index()].push(item);
    }

    /// Creates a radiance ray: queued at the first block on its list, or finished in the sky.
    fn spawn_ray(&mut self, ctx: &JobContext, ray: PathRay) {
        self.stats.radiance_created_at(ray.depth);
        ctx.blocks.top_level.blocks_along_into(
            ray.origin,
            ray.direction,
            f32::INFINITY,
            &mut self.scratch,
        );
        match BlockList::new(&self.scratch) {
            Some(blocks) => self.push_ray(RayWorkItem::new(ray, ClosestHit::NONE, blocks)),
            None => {
                self.stats.radiance_finished += 1;
                self.deposit(ray.pixel, ctx.shading.escape(&ray));
            }
        }
    }

    /// Creates a shadow ray: queued at the first block on its list, or finished unoccluded.
    fn spawn_shadow(&mut self, ctx: &JobContext, ray: ShadowRay) {
        self.stats.shadow_created_at(ray.depth);
        ctx.blocks.top_level.blocks_along_into(
            ray.origin,
            ray.direction,
            ray.tmax,
            &mut self.scratch,
        );
        match BlockList::new(&self.scratch) {
            Some(blocks) => self.push_shadow(ShadowWorkItem::new(ray, blocks)),
            None => {
                self.stats.shadow_finished += 1;
                self.deposit(ray.pixel, ray.contribution);
            }
        }
    }

    /// Finishes a radiance ray: shaded at its hit, or gone to the sky.
    fn finish_ray(&mut self, ctx: &JobContext, ray: &PathRay, hit: Option<&SurfaceHit>) {
        self.stats.radiance_finished += 1;
        let Some(hit) = hit else {
            self.deposit(ray.pixel, ctx.shading.escape(ray));
            return;
        };
        let shaded = ctx.shading.shade(ray, hit);
        self.deposit(ray.pixel, shaded.emitted);
        if let Some(shadow) = shaded.shadow {
            self.spawn_shadow(ctx, shadow);
        }
        if let Some(bounce) = shaded.bounce {
            self.spawn_ray(ctx, bounce);
        }
    }
}

/// Runs `step` over the items of `inputs` in fixed-size tasks in parallel, then groups the
/// tasks' rays by block in input order, so the result does not depend on the thread count.
/// `step` gets the item's index in the queue.
fn par_steps<'a, T: Sync, F>(ctx: &JobContext<'a>, inputs: &RayQueue<T>, step: F) -> JobOutput<'a>
where
    F: Fn(&mut TaskOutput, usize, &T) + Sync,
{
    let blocks = ctx.blocks.blocks.len();
    let parts: Vec<TaskOutput> = inputs
        .runs(RAYS_PER_TASK)
        .into_par_iter()
        .enumerate()
        .map(|(task, run)| {
            let mut part = TaskOutput::new(blocks);
            let start = task * RAYS_PER_TASK;
            for (i, item) in run.into_iter().flatten().enumerate() {
                step(&mut part, start + i, item);
            }
            part
        })
        .collect();
    let mut output = JobOutput {
        rays: (0..blocks).map(|_| RayQueue::new()).collect(),
        shadows: (0..blocks).map(|_| RayQueue::new()).collect(),
        ..JobOutput::default()
    };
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
    output
}

/// Records the kernel work of a job and the time it took.
fn with_work<'a>(mut output: JobOutput<'a>, hits: &[KernelHit], kernel_s: f64) -> JobOutput<'a> {
    output.kernel_s = kernel_s;
    let work = WorkCounters::of(hits);
    output.stats.ray_block_intersections += work.rays;
    output.stats.work.add(&work);
    output
}

/// Returns the kernel rays of a job's items, in order, built in parallel.
fn kernel_rays<T: Sync>(
    inputs: &RayQueue<T>,
    ray: impl Fn(&T) -> KernelRay + Sync,
) -> Vec<KernelRay> {
    let mut rays = vec![KernelRay::new(Vec3A::ZERO, Vec3A::ZERO, 0.0); inputs.len()];
    rays.par_chunks_mut(RAYS_PER_TASK)
        .zip(inputs.runs(RAYS_PER_TASK))
        .for_each(|(out, run)| {
            for (slot, item) in out.iter_mut().zip(run.into_iter().flatten()) {
                *slot = ray(item);
            }
        });
    rays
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
    chunks: &RayQueue<RayWorkItem>,
) -> Result<JobOutput<'a>, KernelError> {
    let block = scene_block.id;
    let rays = kernel_rays(chunks, |item: &RayWorkItem| {
        let (origin, direction) = item.line();
        KernelRay::new(origin, direction, item.hit.t)
    });
    let mut hits = vec![KernelHit::MISS; rays.len()];
    let kernel_start = std::time::Instant::now();
    ctx.kernel.closest_hit(scene_block, &rays, &mut hits)?;
    let kernel_s = kernel_start.elapsed().as_secs_f64();
    let output = par_steps(ctx, chunks, |output, i, item| {
        let kernel_hit = &hits[i];
        debug_assert_eq!(item.blocks.block(), block, "ray queued at the wrong block");
        let mut hit = item.hit;
        if kernel_hit.is_hit() && (!hit.is_hit() || kernel_hit.t < hit.t) {
            hit = ClosestHit {
                t: kernel_hit.t,
                block,
                triangle: kernel_hit.triangle,
            };
        }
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
    });
    Ok(with_work(output, &hits, kernel_s))
}

/// ShadowRayIntersect(block, rays): an occluded shadow ray dies; an unoccluded one moves on
/// to its next block, or, leaving its last block, adds its contribution to the framebuffer.
/// The block's geometry is `scene_block`, as for [`ray_intersect`].
pub fn shadow_ray_intersect<'a>(
    ctx: &JobContext<'a>,
    scene_block: &SceneBlock,
    chunks: &RayQueue<ShadowWorkItem>,
) -> Result<JobOutput<'a>, KernelError> {
    let rays = kernel_rays(chunks, |item: &ShadowWorkItem| {
        let ray = item.ray();
        KernelRay::new(ray.origin, ray.direction, ray.tmax)
    });
    let mut hits = vec![KernelHit::MISS; rays.len()];
    let kernel_start = std::time::Instant::now();
    ctx.kernel.any_hit(scene_block, &rays, &mut hits)?;
    let kernel_s = kernel_start.elapsed().as_secs_f64();
    let output = par_steps(ctx, chunks, |output, i, item| {
        if hits[i].is_hit() {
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
            output.deposit(shadow.pixel, shadow.contribution);
        }
    });
    Ok(with_work(output, &hits, kernel_s))
}
