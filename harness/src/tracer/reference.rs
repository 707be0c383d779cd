//! The in-core references: each path traced to its end before the next, no queues, against
//! one BVH over the whole scene or through the blocks ray by ray. The first shares shading
//! with the blocked execution, not routing, so it checks routing. The second shares routing
//! too (the top level's block lists, taken in the jobs' order), so it checks what the blocked
//! execution adds to it: queues, jobs, merges and the engine (a fault-free run with the CPU
//! kernel has its image and counters bit for bit); and it measures what the blocks alone
//! cost.

use glam::Vec3;
use kernels::{KernelHit, KernelRay, WorkCounters, cpu};
use rayon::prelude::*;
use scenes::blocks::BlockPlace;
use scenes::{BlockId, BlockSet, SceneBlock};

use super::film::{Deposit, Film};
use super::shading::ShadingContext;
use super::stats::RayStats;
use super::work_items::{BlockList, ClosestHit, PathRay, ShadowRay, SurfaceHit};

/// Renders the image path by path against `whole`, a block holding the whole scene, with the
/// CPU kernel. Returns the film and the ray counters.
pub fn render_in_core(shading: &ShadingContext, whole: &SceneBlock) -> (Film, RayStats) {
    render_paths(
        shading,
        |ray, stats, _| {
            let line = KernelRay::new(ray.origin, ray.direction, f32::INFINITY);
            let hit = count(stats, cpu::closest_hit(whole, &line));
            hit.is_hit().then(|| whole_surface(whole, &hit))
        },
        |shadow, stats, _| {
            let line = KernelRay::new(shadow.origin, shadow.direction, shadow.tmax);
            count(stats, cpu::any_hit(whole, &line)).is_hit()
        },
    )
}

/// Renders the image path by path through `blocks` with the CPU kernel, as the blocked
/// execution traces each ray but with no queues: every ray walks its own block list (the
/// replicated top level's, in the order the jobs use) to its end before the next ray starts.
/// Its image and counters are those of a fault-free blocked run with the CPU kernel, and its
/// time is what the blocks alone cost beside [`render_in_core`].
pub fn render_through_blocks(shading: &ShadingContext, blocks: &BlockSet) -> (Film, RayStats) {
    let top = &blocks.top_level;
    render_paths(
        shading,
        |ray, stats, scratch| {
            let line = (ray.origin, ray.direction, f32::INFINITY);
            let mut list = BlockList::along(top, line, scratch)?;
            let mut hit = ClosestHit::NONE;
            loop {
                let block = list.block();
                let kernel_ray = KernelRay::new(ray.origin, ray.direction, hit.t);
                let found = cpu::closest_hit(&blocks.blocks[block.index()], &kernel_ray);
                hit = hit.nearer(block, &count(stats, found));
                if !list.advance(top, line, hit.t, scratch) {
                    return hit.surface(blocks);
                }
            }
        },
        |shadow, stats, scratch| {
            let line = (shadow.origin, shadow.direction, shadow.tmax);
            let Some(mut list) = BlockList::along(top, line, scratch) else {
                return false;
            };
            let kernel_ray = KernelRay::new(line.0, line.1, line.2);
            loop {
                let block = &blocks.blocks[list.block().index()];
                if count(stats, cpu::any_hit(block, &kernel_ray)).is_hit() {
                    return true;
                }
                if !list.advance(top, line, f32::INFINITY, scratch) {
                    return false;
                }
            }
        },
    )
}

/// Renders the image path by path, each path to its end before the next, with `closest`
/// giving a radiance ray's hit and `occluded` whether a shadow ray is blocked; both count
/// their kernel calls and may use a buffer of block places that rayon's split of the
/// pixels reuses. Deposits are
/// added pixel by pixel, in path order.
fn render_paths<C, O>(shading: &ShadingContext, closest: C, occluded: O) -> (Film, RayStats)
where
    C: Fn(&PathRay, &mut RayStats, &mut Vec<BlockPlace>) -> Option<SurfaceHit> + Sync,
    O: Fn(&ShadowRay, &mut RayStats, &mut Vec<BlockPlace>) -> bool + Sync,
{
    let settings = shading.settings;
    let frame = shading.camera.frame(settings.width, settings.height);
    let per_pixel: Vec<(Vec<Deposit>, RayStats)> = (0..settings.width * settings.height)
        .into_par_iter()
        .map_init(Vec::new, |scratch, pixel| {
            let mut deposits = Vec::new();
            let mut stats = RayStats::default();
            let mut deposit = |radiance: Vec3| deposits.extend(Deposit::new(pixel, radiance));
            for sample in 0..settings.spp {
                let mut next = Some(shading.camera_ray(&frame, pixel, sample));
                while let Some(ray) = next.take() {
                    stats.radiance_created_at(ray.depth);
                    stats.radiance_finished += 1;
                    let Some(hit) = closest(&ray, &mut stats, scratch) else {
                        deposit(shading.escape(&ray));
                        continue;
                    };
                    let shaded = shading.shade(&ray, &hit);
                    deposit(shaded.emitted);
                    if let Some(shadow) = shaded.shadow {
                        stats.shadow_created_at(shadow.depth);
                        stats.shadow_finished += 1;
                        if !occluded(&shadow, &mut stats, scratch) {
                            deposit(shadow.contribution);
                        }
                    }
                    next = shaded.bounce;
                }
            }
            (deposits, stats)
        })
        .collect();
    let mut film = Film::new(settings.width, settings.height);
    let mut stats = RayStats::default();
    for (deposits, pixel_stats) in &per_pixel {
        deposits.iter().for_each(|d| film.add(d));
        stats.add(pixel_stats);
    }
    (film, stats)
}

/// Returns what shading needs of a hit (there must be one) on `whole`, a block holding the
/// whole scene.
pub fn whole_surface(whole: &SceneBlock, hit: &KernelHit) -> SurfaceHit {
    SurfaceHit {
        t: hit.t,
        block: BlockId(0),
        triangle: hit.triangle,
        normal: Vec3::from(whole.normal(hit.triangle)),
        material: whole.material_ids[hit.triangle as usize],
    }
}

/// Counts one kernel call's work and passes its hit on.
fn count(stats: &mut RayStats, hit: KernelHit) -> KernelHit {
    stats.ray_block_intersections += 1;
    stats
        .work
        .add(&WorkCounters::of(std::slice::from_ref(&hit)));
    hit
}

#[cfg(test)]
mod tests {
    use scenes::catalog::{SceneOptions, load_scene};
    use scenes::{LightSet, Subdivision};

    use super::*;
    use crate::run::{RunRequest, run_with_blocks};
    use crate::tracer::shading::RenderSettings;
    use crate::tracer::work_items::LISTED;

    /// A ray walked through its blocks to its end renders what the jobs render: the same
    /// image bit for bit and the same counters, kernel work included, with two policies, on
    /// blocks some camera rays meet more of than a work item lists (so that lists are made
    /// again on the way).
    #[test]
    fn paths_through_blocks_are_the_blocked_runs() {
        let options = SceneOptions {
            triangles: Some(10_000),
            scene_seed: 1,
            kitchen: None,
        };
        let scene = load_scene("atrium", &options).unwrap();
        let blocks = BlockSet::build(&scene, 64, Subdivision::KdTree).unwrap();
        let settings = RenderSettings {
            width: 24,
            height: 16,
            spp: 2,
            max_depth: 4,
            seed: 3,
        };
        let lights = LightSet::new(&scene);
        let shading = ShadingContext::new(&scene, &lights, settings);
        let frame = shading.camera.frame(settings.width, settings.height);
        let mut places = Vec::new();
        let relisted = (0..settings.width * settings.height).any(|pixel| {
            let ray = shading.camera_ray(&frame, pixel, 0);
            let top = &blocks.top_level;
            top.blocks_along_into(
                ray.origin,
                ray.direction,
                f32::INFINITY,
                LISTED,
                &mut places,
            );
            places.len() > LISTED
        });
        assert!(
            relisted,
            "no camera ray meets more blocks than a list holds"
        );
        let (film, stats) = render_through_blocks(&shading, &blocks);
        assert!(stats.ray_block_intersections > stats.radiance_created);
        for scheduler in ["work-queue", "gmb"] {
            let request = RunRequest::new(settings, 64, "workstation", scheduler);
            let run = run_with_blocks(&scene, &blocks, &request, 0.0).unwrap();
            assert_eq!(run.run.film.hash(), film.hash(), "{scheduler}");
            assert_eq!(run.run.stats, stats, "{scheduler}");
        }
    }
}
