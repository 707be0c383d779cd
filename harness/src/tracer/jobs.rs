//! The path tracer as jobs on SceneData blocks: generating camera rays, RayIntersect and
//! ShadowRayIntersect. A job takes the rays queued for one block and returns the rays it
//! routes to other queues, the radiance it adds to the framebuffer, and its counters. Jobs
//! do not depend on where or when they run, which is what lets any schedule give the same image.

use glam::Vec3;
use kernels::{IntersectKernel, KernelError, KernelHit, KernelRay, WorkCounters};
use rayon::prelude::*;
use scenes::blocks::BlockPlace;
use scenes::{BlockId, BlockSet};

use super::film::Deposit;
use super::shading::ShadingContext;
use super::stats::RayStats;
use super::work_items::{BlockList, PathRay, RayWorkItem, ShadowRay, ShadowWorkItem, SurfaceHit};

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
    /// Radiance rays to enqueue, grouped by the block they wait for (index: block id).
    pub rays: Vec<Vec<RayWorkItem>>,
    /// Shadow rays to enqueue, grouped by the block they wait for (index: block id).
    pub shadows: Vec<Vec<ShadowWorkItem>>,
    /// Radiance for the framebuffer of the device that ran the job.
    pub deposits: Vec<Deposit>,
    /// Rays created, finished and tested.
    pub stats: RayStats,
    /// Wall seconds spent inside the intersection kernel.
    pub kernel_s: f64,
}

/// What one parallel task of a job produced, in ray order.
#[derive(Default)]
struct Part {
    rays: Vec<RayWorkItem>,
    shadows: Vec<ShadowWorkItem>,
    deposits: Vec<Deposit>,
    stats: RayStats,
    /// A reused buffer for new rays' block lists.
    scratch: Vec<BlockPlace>,
}

/// Rays handled by one parallel task. Fixed, so that outputs are merged in the same order on
/// any number of threads.
const RAYS_PER_TASK: usize = 2048;

impl Part {
    fn deposit(&mut self, pixel: u32, radiance: Vec3) {
        self.deposits.extend(Deposit::new(pixel, radiance));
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
            Some(blocks) => self.rays.push(RayWorkItem {
                ray,
                hit: None,
                blocks,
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
        ctx.blocks.top_level.blocks_along_into(
            ray.origin,
            ray.direction,
            ray.tmax,
            &mut self.scratch,
        );
        match BlockList::new(&self.scratch) {
            Some(blocks) => self.shadows.push(ShadowWorkItem { ray, blocks }),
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

impl JobOutput {
    /// Runs `step` over each slice of `inputs` in fixed-size tasks in parallel, then groups
    /// the tasks' rays by block in input order, so the result does not depend on the thread
    /// count. `step` gets the item's index over all slices.
    fn par_steps<T: Sync, F>(ctx: &JobContext, inputs: &[&[T]], step: F) -> JobOutput
    where
        F: Fn(&mut Part, usize, &T) + Sync,
    {
        let flat: Vec<&T> = inputs.iter().flat_map(|items| items.iter()).collect();
        let parts: Vec<Part> = flat
            .par_chunks(RAYS_PER_TASK)
            .enumerate()
            .map(|(chunk, items)| {
                let mut part = Part::default();
                for (i, item) in items.iter().enumerate() {
                    step(&mut part, chunk * RAYS_PER_TASK + i, item);
                }
                part
            })
            .collect();
        let blocks = ctx.blocks.blocks.len();
        let mut output = JobOutput {
            rays: group(blocks, &parts, |p| &p.rays),
            shadows: group(blocks, &parts, |p| &p.shadows),
            ..JobOutput::default()
        };
        for part in parts {
            output.deposits.extend(part.deposits);
            output.stats.add(&part.stats);
            for item in part.rays {
                let b = item.blocks.block().index();
                output.rays[b].push(item);
            }
            for item in part.shadows {
                let b = item.blocks.block().index();
                output.shadows[b].push(item);
            }
        }
        output
    }

    /// Records the kernel work of a job and the time it took.
    fn with_work(mut self, hits: &[KernelHit], kernel_s: f64) -> Self {
        self.kernel_s = kernel_s;
        let work = WorkCounters::of(hits);
        self.stats.ray_block_intersections += work.rays;
        self.stats.work.add(&work);
        self
    }
}

/// Returns one empty list per block, each with room for the parts' items bound for it.
fn group<T: Routed>(
    blocks: usize,
    parts: &[Part],
    items: impl Fn(&Part) -> &Vec<T>,
) -> Vec<Vec<T>> {
    let mut counts = vec![0usize; blocks];
    for part in parts {
        for item in items(part) {
            counts[item.block().index()] += 1;
        }
    }
    counts.into_iter().map(Vec::with_capacity).collect()
}

/// A work item that waits for a block.
trait Routed {
    fn block(&self) -> BlockId;
}

impl Routed for RayWorkItem {
    fn block(&self) -> BlockId {
        self.blocks.block()
    }
}

impl Routed for ShadowWorkItem {
    fn block(&self) -> BlockId {
        self.blocks.block()
    }
}

/// Creates the camera rays of one sample pass over every pixel.
pub fn camera_rays(ctx: &JobContext, sample: u32) -> JobOutput {
    let settings = ctx.shading.settings;
    let frame = ctx.shading.camera.frame(settings.width, settings.height);
    let pixels: Vec<u32> = (0..settings.width * settings.height).collect();
    JobOutput::par_steps(ctx, &[&pixels], |output, _, &pixel| {
        output.spawn_ray(ctx, ctx.shading.camera_ray(&frame, pixel, sample))
    })
}

/// RayIntersect(block, rays): intersects the rays with the block; each ray either moves on
/// to the next block on its list or, when its best hit is closer than that block's entry (or
/// no block is left), finishes: shaded at its hit, or gone to the sky.
pub fn ray_intersect(
    ctx: &JobContext,
    block: BlockId,
    chunks: &[Vec<RayWorkItem>],
) -> Result<JobOutput, KernelError> {
    let scene_block = ctx.blocks.block(block);
    let rays: Vec<KernelRay> = chunks
        .iter()
        .flatten()
        .map(|item| {
            KernelRay::new(
                item.ray.origin,
                item.ray.direction,
                item.hit.map_or(f32::INFINITY, |h| h.t),
            )
        })
        .collect();
    let mut hits = vec![KernelHit::MISS; rays.len()];
    let kernel_start = std::time::Instant::now();
    ctx.kernel.closest_hit(scene_block, &rays, &mut hits)?;
    let kernel_s = kernel_start.elapsed().as_secs_f64();
    let inputs: Vec<&[RayWorkItem]> = chunks.iter().map(Vec::as_slice).collect();
    let output = JobOutput::par_steps(ctx, &inputs, |output, i, item| {
        let kernel_hit = &hits[i];
        debug_assert_eq!(item.blocks.block(), block, "ray queued at the wrong block");
        let mut hit = item.hit;
        if kernel_hit.is_hit() && hit.is_none_or(|h| kernel_hit.t < h.t) {
            hit = Some(SurfaceHit {
                t: kernel_hit.t,
                block,
                triangle: kernel_hit.triangle,
                normal: Vec3::from(scene_block.normal(kernel_hit.triangle)),
                material: scene_block.material_ids[kernel_hit.triangle as usize],
            });
        }
        match item.blocks.next(hit.map_or(f32::INFINITY, |h| h.t)) {
            Some(blocks) => output.rays.push(RayWorkItem {
                ray: item.ray,
                hit,
                blocks,
            }),
            None => output.finish_ray(ctx, &item.ray, hit.as_ref()),
        }
    });
    Ok(output.with_work(&hits, kernel_s))
}

/// ShadowRayIntersect(block, rays): an occluded shadow ray dies; an unoccluded one moves on
/// to its next block, or, leaving its last block, adds its contribution to the framebuffer.
pub fn shadow_ray_intersect(
    ctx: &JobContext,
    block: BlockId,
    chunks: &[Vec<ShadowWorkItem>],
) -> Result<JobOutput, KernelError> {
    let scene_block = ctx.blocks.block(block);
    let rays: Vec<KernelRay> = chunks
        .iter()
        .flatten()
        .map(|item| KernelRay::new(item.ray.origin, item.ray.direction, item.ray.tmax))
        .collect();
    let mut hits = vec![KernelHit::MISS; rays.len()];
    let kernel_start = std::time::Instant::now();
    ctx.kernel.any_hit(scene_block, &rays, &mut hits)?;
    let kernel_s = kernel_start.elapsed().as_secs_f64();
    let inputs: Vec<&[ShadowWorkItem]> = chunks.iter().map(Vec::as_slice).collect();
    let output = JobOutput::par_steps(ctx, &inputs, |output, i, item| {
        if hits[i].is_hit() {
            output.stats.shadow_finished += 1;
            return;
        }
        match item.blocks.next(item.ray.tmax) {
            Some(blocks) => output.shadows.push(ShadowWorkItem {
                ray: item.ray,
                blocks,
            }),
            None => {
                output.stats.shadow_finished += 1;
                output.deposit(item.ray.pixel, item.ray.contribution);
            }
        }
    });
    Ok(output.with_work(&hits, kernel_s))
}
