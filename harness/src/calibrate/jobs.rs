//! Timing real E-jobs: ray queues taken from a real frame, run as RayIntersect and
//! ShadowRayIntersect jobs of growing size on one device of this machine, timed by the wall
//! clock, with the work the kernel counted.

use std::time::Instant;

use scenes::BlockId;
use schedulers::JobKind;

use crate::error::HarnessError;
use engine::RayQueue;

use crate::tracer::jobs::{
    JobContext, JobOutput, camera_rays, ray_intersect, shadow_ray_intersect,
};
use crate::tracer::work_items::{RayWorkItem, ShadowWorkItem};

/// One timed job.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct JobTiming {
    /// RayIntersect or ShadowRayIntersect.
    #[serde(serialize_with = "kind_label")]
    pub kind: JobKind,
    /// The block.
    pub block: u32,
    /// Rays in the job.
    pub rays: u64,
    /// BVH nodes the kernel visited.
    pub nodes: u64,
    /// Triangles it tested.
    pub triangles: u64,
    /// Wall seconds of the job (the median of its repeats).
    pub seconds: f64,
}

fn kind_label<S: serde::Serializer>(kind: &JobKind, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(kind.label())
}

/// Real ray queues of one block: the radiance rays that wait for it after the camera, and the
/// shadow rays that wait for it after the first bounce.
pub struct Queues {
    /// The block.
    pub block: BlockId,
    rays: Vec<RayWorkItem>,
    shadows: Vec<ShadowWorkItem>,
}

/// Rounds of RayIntersect over every queue when gathering rays, at most: camera rays move
/// through the blocks around the camera together, so they spread over the scene only after
/// several rounds.
const ROUNDS: usize = 64;

/// Returns the queues of the `count` blocks that saw the most radiance rays, gathered from
/// `samples` sample passes of camera rays traced in rounds of RayIntersect over every block
/// until no radiance ray is left (each block keeps every ray and shadow ray that waited for
/// it in any round; shadow rays are gathered, not traced).
pub fn queues(ctx: &JobContext, samples: u32, count: usize) -> Result<Vec<Queues>, HarnessError> {
    let blocks = ctx.blocks.blocks.len();
    let mut wave: Vec<RayQueue<RayWorkItem>> = (0..blocks).map(|_| RayQueue::new()).collect();
    for sample in 0..samples {
        absorb(&mut wave, camera_rays(ctx, sample).rays);
    }
    let mut rays: Vec<Vec<RayWorkItem>> = vec![Vec::new(); blocks];
    let mut shadows: Vec<RayQueue<ShadowWorkItem>> = (0..blocks).map(|_| RayQueue::new()).collect();
    for _ in 0..ROUNDS {
        if wave.iter().all(RayQueue::is_empty) {
            break;
        }
        let mut next: Vec<RayQueue<RayWorkItem>> = (0..blocks).map(|_| RayQueue::new()).collect();
        for (b, (queue, kept)) in wave.into_iter().zip(&mut rays).enumerate() {
            kept.extend(queue.iter().copied());
            if !queue.is_empty() {
                let output = ray_intersect(ctx, ctx.blocks.block(BlockId(b as u32)), queue)?;
                absorb(&mut next, output.rays);
                absorb(&mut shadows, output.shadows);
            }
        }
        wave = next;
    }
    let mut order: Vec<usize> = (0..blocks).filter(|&b| !rays[b].is_empty()).collect();
    order.sort_by_key(|&b| (std::cmp::Reverse(rays[b].len()), b));
    Ok(order
        .into_iter()
        .take(count)
        .map(|b| Queues {
            block: BlockId(b as u32),
            rays: std::mem::take(&mut rays[b]),
            shadows: shadows[b].iter().copied().collect(),
        })
        .collect())
}

/// Appends a job's output queues to `into`, by block.
fn absorb<T>(into: &mut [RayQueue<T>], output: Vec<RayQueue<T>>) {
    for (queue, rays) in into.iter_mut().zip(output) {
        queue.append(rays);
    }
}

/// Returns the first `n` items of `queue`, going round it again when it is shorter.
fn take_round<T: Clone>(queue: &[T], n: usize) -> Vec<T> {
    queue.iter().cycle().take(n).cloned().collect()
}

/// Times every job kind on every queue at every size, `repeats` times each (the median is
/// kept), on the current rayon pool with the context's kernel. A queue with no rays of a
/// kind is skipped for it.
pub fn time_jobs(
    ctx: &JobContext,
    queues: &[Queues],
    sizes: &[usize],
    repeats: usize,
) -> Result<Vec<JobTiming>, HarnessError> {
    let mut timings = Vec::new();
    for q in queues {
        for &n in sizes {
            if !q.rays.is_empty() {
                let chunk = RayQueue::from_vec(take_round(&q.rays, n));
                timings.push(median_of(
                    repeats,
                    (JobKind::RayIntersect, q.block),
                    &chunk,
                    |chunk| ray_intersect(ctx, ctx.blocks.block(q.block), chunk),
                )?);
            }
            if !q.shadows.is_empty() {
                let chunk = RayQueue::from_vec(take_round(&q.shadows, n));
                timings.push(median_of(
                    repeats,
                    (JobKind::ShadowRayIntersect, q.block),
                    &chunk,
                    |chunk| shadow_ray_intersect(ctx, ctx.blocks.block(q.block), chunk),
                )?);
            }
        }
    }
    Ok(timings)
}

/// Runs a job of a kind on a block `repeats` times, each on its own copy of `chunk` (made
/// before its clock starts), and returns its timing with the median wall time.
fn median_of<'a, T: Clone>(
    repeats: usize,
    (kind, block): (JobKind, BlockId),
    chunk: &RayQueue<T>,
    job: impl Fn(RayQueue<T>) -> Result<JobOutput<'a>, kernels::KernelError>,
) -> Result<JobTiming, HarnessError> {
    let mut seconds = Vec::with_capacity(repeats);
    let mut output = None;
    for _ in 0..repeats.max(1) {
        let rays = chunk.clone();
        let start = Instant::now();
        let out = job(rays)?;
        seconds.push(start.elapsed().as_secs_f64());
        output = Some(out);
    }
    seconds.sort_by(f64::total_cmp);
    let work = output.expect("one repeat at least").stats.work;
    Ok(JobTiming {
        kind,
        block: block.0,
        rays: work.rays,
        nodes: work.nodes,
        triangles: work.triangles,
        seconds: seconds[seconds.len() / 2],
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn taking_round_a_queue_repeats_it_in_order() {
        assert_eq!(take_round(&[1, 2, 3], 7), [1, 2, 3, 1, 2, 3, 1]);
        assert_eq!(take_round(&[1, 2, 3], 2), [1, 2]);
        assert!(take_round::<u8>(&[], 3).is_empty());
    }
}
