//! The path tracer as jobs on SceneData blocks: generating camera rays, RayIntersect and
//! ShadowRayIntersect. A job takes the rays queued for one block and returns the rays it
//! routes to other queues, the radiance it adds to the framebuffer, and its counters. Jobs
//! do not depend on where or when they run, which is what lets any schedule give the same image.

use glam::Vec3;
use kernels::{IntersectKernel, KernelError, KernelHit, KernelRay, WorkCounters};
use rayon::prelude::*;
use scenes::{BlockId, BlockSet};

use super::film::Deposit;
use super::shading::ShadingContext;
use super::stats::RayStats;
use super::work_items::{PathRay, RayWorkItem, ShadowRay, ShadowWorkItem, SurfaceHit};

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

/// What a job produced.
#[derive(Debug, Default)]
pub struct JobOutput {
    /// Radiance rays to enqueue, each at the block of its place.
    pub rays: Vec<RayWorkItem>,
    /// Shadow rays to enqueue, each at the block of its place.
    pub shadows: Vec<ShadowWorkItem>,
    /// Radiance for the framebuffer of the device that ran the job.
    pub deposits: Vec<Deposit>,
    /// Rays created, finished and tested.
    pub stats: RayStats,
}

/// Rays handled by one parallel task. Fixed, so that outputs are merged in the same order on
/// any number of threads.
const RAYS_PER_TASK: usize = 2048;

impl JobOutput {
    fn deposit(&mut self, pixel: u32, radiance: Vec3) {
        self.deposits.extend(Deposit::new(pixel, radiance));
    }

    /// Creates a radiance ray: queued at the first block on its list, or finished in the sky.
    fn spawn_ray(&mut self, ctx: &JobContext, ray: PathRay) {
        self.stats.radiance_created_at(ray.depth);
        match ctx
            .blocks
            .top_level
            .first(ray.origin, ray.direction, f32::INFINITY)
        {
            Some(place) => self.rays.push(RayWorkItem {
                ray,
                hit: None,
                place,
            }),
            None => {
                self.stats.radiance_finished += 1;
                self.deposit(ray.pixel, ctx.shading.escape(&ray));
            }
        }
    }

    /// Creates a shadow ray: queued at the first block on its list, or finished unoccluded.
    fn spawn_shadow(&mut self, ctx: &JobContext, ray: ShadowRay) {
        self.stats.shadow_created_at(ray.depth);
        match ctx
            .blocks
            .top_level
            .first(ray.origin, ray.direction, ray.tmax)
        {
            Some(place) => self.shadows.push(ShadowWorkItem { ray, place }),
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

    /// Appends another output after this one's.
    fn append(&mut self, mut other: JobOutput) {
        self.rays.append(&mut other.rays);
        self.shadows.append(&mut other.shadows);
        self.deposits.append(&mut other.deposits);
        self.stats.add(&other.stats);
    }

    /// Runs `step` over `items` in fixed-size tasks in parallel and merges the tasks' outputs
    /// in item order, so the result does not depend on the thread count.
    fn par_steps<T: Sync, F>(items: &[T], step: F) -> JobOutput
    where
        F: Fn(&mut JobOutput, usize, &T) + Sync,
    {
        let parts: Vec<JobOutput> = items
            .par_chunks(RAYS_PER_TASK)
            .enumerate()
            .map(|(chunk, items)| {
                let mut output = JobOutput::default();
                for (i, item) in items.iter().enumerate() {
                    step(&mut output, chunk * RAYS_PER_TASK + i, item);
                }
                output
            })
            .collect();
        let mut output = JobOutput::default();
        for part in parts {
            output.append(part);
        }
        output
    }

    /// Records the kernel work of a job.
    fn with_work(mut self, hits: &[KernelHit]) -> Self {
        let work = WorkCounters::of(hits);
        self.stats.ray_block_intersections += work.rays;
        self.stats.work.add(&work);
        self
    }
}

/// Creates the camera rays of one sample pass over every pixel.
pub fn camera_rays(ctx: &JobContext, sample: u32) -> JobOutput {
    let settings = ctx.shading.settings;
    let frame = ctx.shading.camera.frame(settings.width, settings.height);
    let pixels: Vec<u32> = (0..settings.width * settings.height).collect();
    JobOutput::par_steps(&pixels, |output, _, &pixel| {
        output.spawn_ray(ctx, ctx.shading.camera_ray(&frame, pixel, sample))
    })
}

/// RayIntersect(block, rays): intersects the rays with the block; each ray either moves on
/// to the next block on its list or, when its best hit is closer than that block's entry (or
/// no block is left), finishes: shaded at its hit, or gone to the sky.
pub fn ray_intersect(
    ctx: &JobContext,
    block: BlockId,
    items: Vec<RayWorkItem>,
) -> Result<JobOutput, KernelError> {
    let scene_block = ctx.blocks.block(block);
    let rays: Vec<KernelRay> = items
        .iter()
        .map(|item| {
            KernelRay::new(
                item.ray.origin,
                item.ray.direction,
                item.hit.map_or(f32::INFINITY, |h| h.t),
            )
        })
        .collect();
    let mut hits = vec![KernelHit::MISS; rays.len()];
    ctx.kernel.closest_hit(scene_block, &rays, &mut hits)?;
    let output = JobOutput::par_steps(&items, |output, i, item| {
        let (mut item, kernel_hit) = (*item, &hits[i]);
        debug_assert_eq!(item.place.block, block, "ray queued at the wrong block");
        if kernel_hit.is_hit() && item.hit.is_none_or(|h| kernel_hit.t < h.t) {
            item.hit = Some(SurfaceHit {
                t: kernel_hit.t,
                block,
                triangle: kernel_hit.triangle,
                normal: Vec3::from(scene_block.normal(kernel_hit.triangle)),
                material: scene_block.material_ids[kernel_hit.triangle as usize],
            });
        }
        let best = item.hit.map_or(f32::INFINITY, |h| h.t);
        match ctx
            .blocks
            .top_level
            .next(item.ray.origin, item.ray.direction, item.place, best)
        {
            Some(place) => output.rays.push(RayWorkItem { place, ..item }),
            None => output.finish_ray(ctx, &item.ray, item.hit.as_ref()),
        }
    });
    Ok(output.with_work(&hits))
}

/// ShadowRayIntersect(block, rays): an occluded shadow ray dies; an unoccluded one moves on
/// to its next block, or, leaving its last block, adds its contribution to the framebuffer.
pub fn shadow_ray_intersect(
    ctx: &JobContext,
    block: BlockId,
    items: Vec<ShadowWorkItem>,
) -> Result<JobOutput, KernelError> {
    let scene_block = ctx.blocks.block(block);
    let rays: Vec<KernelRay> = items
        .iter()
        .map(|item| KernelRay::new(item.ray.origin, item.ray.direction, item.ray.tmax))
        .collect();
    let mut hits = vec![KernelHit::MISS; rays.len()];
    ctx.kernel.any_hit(scene_block, &rays, &mut hits)?;
    let output = JobOutput::par_steps(&items, |output, i, item| {
        if hits[i].is_hit() {
            output.stats.shadow_finished += 1;
            return;
        }
        match ctx.blocks.top_level.next(
            item.ray.origin,
            item.ray.direction,
            item.place,
            item.ray.tmax,
        ) {
            Some(place) => output.shadows.push(ShadowWorkItem { place, ..*item }),
            None => {
                output.stats.shadow_finished += 1;
                output.deposit(item.ray.pixel, item.ray.contribution);
            }
        }
    });
    Ok(output.with_work(&hits))
}
