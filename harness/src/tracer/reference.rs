//! The in-core reference: one BVH over the whole scene, each path traced to its end before the
//! next, no queues. It shares shading with the blocked execution, not routing, so it checks it.

use glam::Vec3;
use kernels::{KernelHit, KernelRay, WorkCounters, cpu};
use rayon::prelude::*;
use scenes::{BlockId, SceneBlock};

use super::film::{Deposit, Film};
use super::shading::ShadingContext;
use super::stats::RayStats;
use super::work_items::SurfaceHit;

/// Renders the image path by path against `whole`, a block holding the whole scene, with the
/// CPU kernel. Returns the film and the ray counters.
pub fn render_in_core(shading: &ShadingContext, whole: &SceneBlock) -> (Film, RayStats) {
    let settings = shading.settings;
    let frame = shading.camera.frame(settings.width, settings.height);
    let per_pixel: Vec<(Vec<Deposit>, RayStats)> = (0..settings.width * settings.height)
        .into_par_iter()
        .map(|pixel| {
            let mut deposits = Vec::new();
            let mut stats = RayStats::default();
            let mut deposit = |radiance: Vec3| deposits.extend(Deposit::new(pixel, radiance));
            for sample in 0..settings.spp {
                let mut next = Some(shading.camera_ray(&frame, pixel, sample));
                while let Some(ray) = next.take() {
                    stats.radiance_created_at(ray.depth);
                    stats.radiance_finished += 1;
                    let hit = count(
                        &mut stats,
                        cpu::closest_hit(
                            whole,
                            &KernelRay::new(ray.origin, ray.direction, f32::INFINITY),
                        ),
                    );
                    if !hit.is_hit() {
                        deposit(shading.escape(&ray));
                        continue;
                    }
                    let shaded = shading.shade(&ray, &whole_surface(whole, &hit));
                    deposit(shaded.emitted);
                    if let Some(shadow) = shaded.shadow {
                        stats.shadow_created_at(shadow.depth);
                        stats.shadow_finished += 1;
                        let occluder = count(
                            &mut stats,
                            cpu::any_hit(
                                whole,
                                &KernelRay::new(shadow.origin, shadow.direction, shadow.tmax),
                            ),
                        );
                        if !occluder.is_hit() {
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
