//! The sequential blocked execution: block queues processed one job at a time until none is
//! left, with no devices and no scheduler. The engine generalises it to devices and schedules.

use kernels::KernelError;
use scenes::BlockId;
use schedulers::JobKind;

use super::film::Film;
use super::jobs::{JobContext, JobOutput, camera_rays, ray_intersect, shadow_ray_intersect};
use super::stats::RayStats;
use super::work_items::{RayQueue, ShadowQueue};

/// The radiance and shadow queues of every block.
struct BlockQueues {
    rays: Vec<RayQueue>,
    shadows: Vec<ShadowQueue>,
}

impl BlockQueues {
    fn new(blocks: usize) -> Self {
        Self {
            rays: vec![RayQueue::default(); blocks],
            shadows: vec![ShadowQueue::default(); blocks],
        }
    }

    /// Enqueues a job's output rays and adds its deposits and counters.
    fn absorb(&mut self, output: JobOutput, film: &mut Film, stats: &mut RayStats) {
        for item in output.rays {
            self.rays[item.place.block.index()].push(item);
        }
        for item in output.shadows {
            self.shadows[item.place.block.index()].push(item);
        }
        output.deposits.iter().for_each(|d| film.add(d));
        stats.add(&output.stats);
    }

    /// Returns the longest queue (radiance before shadow, then lower block id, on ties).
    fn longest(&self) -> Option<(JobKind, BlockId)> {
        let rays = self
            .rays
            .iter()
            .enumerate()
            .map(|(b, q)| (q.len(), JobKind::RayIntersect, b));
        let shadows = self
            .shadows
            .iter()
            .enumerate()
            .map(|(b, q)| (q.len(), JobKind::ShadowRayIntersect, b));
        rays.chain(shadows)
            .filter(|(len, _, _)| *len > 0)
            .max_by_key(|&(len, kind, b)| (len, std::cmp::Reverse((kind, b))))
            .map(|(_, kind, b)| (kind, BlockId(b as u32)))
    }
}

/// Renders one sample pass at a time: its camera rays, then the longest queue until every
/// queue is empty. Returns the film and the ray counters.
pub fn render_blocked(ctx: &JobContext) -> Result<(Film, RayStats), KernelError> {
    let settings = ctx.shading.settings;
    let mut film = Film::new(settings.width, settings.height);
    let mut stats = RayStats::default();
    let mut queues = BlockQueues::new(ctx.blocks.blocks.len());
    for sample in 0..settings.spp {
        queues.absorb(camera_rays(ctx, sample), &mut film, &mut stats);
        while let Some((kind, block)) = queues.longest() {
            let output = match kind {
                JobKind::RayIntersect => {
                    ray_intersect(ctx, block, queues.rays[block.index()].take())?
                }
                JobKind::ShadowRayIntersect => {
                    shadow_ray_intersect(ctx, block, queues.shadows[block.index()].take())?
                }
            };
            queues.absorb(output, &mut film, &mut stats);
        }
    }
    Ok((film, stats))
}
