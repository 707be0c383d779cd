//! The CPU kernel: obvhs's compressed wide BVH traversal, counted, over the block's precomputed
//! triangles, compiled for the CPU it runs on ([`scenes::cpu_features`]), parallel over rays with rayon.

use glam::{UVec2, Vec3A};
use obvhs::cwbvh::CwBvh;
use obvhs::ray::Ray;
use obvhs::traverse;
use rayon::prelude::*;
use scenes::SceneBlock;
use scenes::cpu_features::on_this_cpu;

use crate::{IntersectKernel, KernelError, KernelHit, KernelRay};

/// Rays per rayon task: large enough that scheduling costs vanish beside traversal.
const RAYS_PER_TASK: usize = 256;

/// Batches of at most this many rays are traced on the calling thread: a caller that hands
/// the kernel small batches from its own parallel tasks has spread the work already.
const SERIAL_BATCH: usize = 4 * RAYS_PER_TASK;

/// Traverses block BVHs on the CPU, in parallel over the rays of a batch on the current rayon pool.
#[derive(Clone, Copy, Debug, Default)]
pub struct CpuKernel;

impl IntersectKernel for CpuKernel {
    fn name(&self) -> &str {
        "cpu"
    }

    fn small_batches(&self) -> bool {
        true
    }

    fn closest_hit(
        &self,
        block: &SceneBlock,
        rays: &[KernelRay],
        hits: &mut [KernelHit],
    ) -> Result<(), KernelError> {
        for_each_ray(
            rays,
            hits,
            #[inline(always)]
            |ray| closest_in(block, ray),
        );
        Ok(())
    }

    fn any_hit(
        &self,
        block: &SceneBlock,
        rays: &[KernelRay],
        hits: &mut [KernelHit],
    ) -> Result<(), KernelError> {
        for_each_ray(
            rays,
            hits,
            #[inline(always)]
            |ray| any_in(block, ray),
        );
        Ok(())
    }
}

// The traversal runs in two compilations, each inlined into its caller's `on_this_cpu`: a
// task's rays in a loop (the batches above) and one ray ([`closest_hit`], [`any_hit`]). The
// triangles are reached through the block, not a slice taken first: held in registers across
// the traversal, the slice's pointer and length leave the node loop short of registers, and
// it ran 20% slower (kitchen, one thread; `cargo bench -p kernels --bench cpu_kernel` shows
// ours beside obvhs's traversal).

/// Answers every ray, a small batch on this thread and a larger one in parallel, a task's rays
/// in one call compiled for this CPU.
fn for_each_ray(
    rays: &[KernelRay],
    hits: &mut [KernelHit],
    trace: impl Fn(&KernelRay) -> KernelHit + Sync,
) {
    assert_eq!(rays.len(), hits.len(), "one hit slot per ray");
    let serial = |rays: &[KernelRay], hits: &mut [KernelHit]| {
        on_this_cpu(
            #[inline(always)]
            || {
                for (ray, hit) in rays.iter().zip(hits) {
                    *hit = trace(ray);
                }
            },
        )
    };
    if rays.len() <= SERIAL_BATCH {
        serial(rays, hits);
        return;
    }
    rays.par_chunks(RAYS_PER_TASK)
        .zip(hits.par_chunks_mut(RAYS_PER_TASK))
        .for_each(|(rays, hits)| serial(rays, hits));
}

/// Returns one ray's closest hit in `block`, with its work counts.
pub fn closest_hit(block: &SceneBlock, ray: &KernelRay) -> KernelHit {
    on_this_cpu(
        #[inline(always)]
        || closest_in(block, ray),
    )
}

/// Returns whether anything in `block` blocks one ray, with its work counts.
pub fn any_hit(block: &SceneBlock, ray: &KernelRay) -> KernelHit {
    on_this_cpu(
        #[inline(always)]
        || any_in(block, ray),
    )
}

/// [`closest_hit`] over the block's precomputed triangles, compiled as its caller is.
#[inline(always)]
fn closest_in(block: &SceneBlock, ray: &KernelRay) -> KernelHit {
    closest_hit_with(
        &block.bvh,
        ray,
        #[inline(always)]
        |ray, i| block.intersection[i as usize].intersect(ray),
    )
}

/// [`any_hit`] over the block's precomputed triangles, compiled as its caller is.
#[inline(always)]
fn any_in(block: &SceneBlock, ray: &KernelRay) -> KernelHit {
    any_hit_with(
        &block.bvh,
        ray,
        #[inline(always)]
        |ray, i| block.intersection[i as usize].intersect(ray),
    )
}

/// Converts a kernel ray into obvhs's.
#[inline(always)]
fn obvhs_ray(ray: &KernelRay) -> Ray {
    Ray::new(
        Vec3A::from(ray.origin),
        Vec3A::from(ray.direction),
        ray.tmin,
        ray.tmax,
    )
}

/// Returns one ray's closest hit in `bvh`, with its work counts; `intersect(ray, i)` is the
/// distance to triangle `i` (infinite for a miss).
#[inline(always)]
fn closest_hit_with(
    bvh: &CwBvh,
    ray: &KernelRay,
    intersect: impl Fn(&Ray, u32) -> f32,
) -> KernelHit {
    let mut traverse_ray = obvhs_ray(ray);
    let mut hit = KernelHit::MISS;
    let mut state = bvh.new_traversal(traverse_ray.direction);
    let mut node;
    traverse!(
        bvh,
        node,
        state,
        {
            hit.nodes += 1;
            node.intersect_ray(&traverse_ray, state.oct_inv4)
        },
        {
            hit.triangles += 1;
            let t = intersect(&traverse_ray, state.primitive_id);
            if t < traverse_ray.tmax {
                hit.t = t;
                hit.triangle = state.primitive_id;
                traverse_ray.tmax = t;
            }
        }
    );
    hit
}

/// Returns whether anything in `bvh` blocks one ray, with its work counts; `intersect` as for
/// [`closest_hit_with`].
#[inline(always)]
fn any_hit_with(bvh: &CwBvh, ray: &KernelRay, intersect: impl Fn(&Ray, u32) -> f32) -> KernelHit {
    let traverse_ray = obvhs_ray(ray);
    let mut hit = KernelHit::MISS;
    let mut state = bvh.new_traversal(traverse_ray.direction);
    let mut node;
    'search: {
        traverse!(
            bvh,
            node,
            state,
            {
                hit.nodes += 1;
                node.intersect_ray(&traverse_ray, state.oct_inv4)
            },
            {
                hit.triangles += 1;
                let t = intersect(&traverse_ray, state.primitive_id);
                if t != f32::INFINITY {
                    hit.t = t;
                    hit.triangle = state.primitive_id;
                    break 'search;
                }
            }
        );
    }
    hit
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample_rays::{block_local, camera_and_bounce_rays, unit_hash};
    use scenes::cornell::cornell;
    use scenes::procedural::{ProceduralParams, atrium};
    use scenes::{BlockSet, Scene, Subdivision};

    #[test]
    fn finds_the_back_wall_and_counts_work() {
        let blocks = BlockSet::build(&cornell(), 1, Subdivision::KdTree).unwrap();
        let block = &blocks.blocks[0];
        // x = 0.05 passes left of both boxes (they start at x = 0.082) to the back wall at z = 0.5592.
        let ray = KernelRay::new(Vec3A::new(0.05, 0.1, -1.0), Vec3A::Z, f32::INFINITY);
        let hit = closest_hit(block, &ray);
        assert!(hit.is_hit());
        assert!((hit.t - 1.5592).abs() < 1e-4, "{}", hit.t);
        assert!(hit.nodes > 0 && hit.triangles > 0);
        let shadow = any_hit(block, &KernelRay { tmax: 1.0, ..ray });
        assert!(!shadow.is_hit());
        assert!(any_hit(block, &ray).is_hit());
    }

    /// The kernel (precomputed triangles, compiled for this CPU) answers every ray bit for bit
    /// as the portable traversal over the plain triangles does, the kernel before them: the
    /// same distance bits, triangle and counts, for closest and any hits, camera and bounce
    /// rays, whole scenes and block-local batches of eight blocks.
    #[test]
    fn answers_as_plain_triangles_do() {
        let atrium = atrium(&ProceduralParams {
            triangles: 20_000,
            seed: 1,
        });
        for (scene, side) in [(cornell(), 32), (atrium, 48)] {
            identical_on(&scene, side);
        }
    }

    /// Checks [`answers_as_plain_triangles_do`] on `scene` with `side` x `side` camera rays.
    fn identical_on(scene: &Scene, side: u32) {
        let whole = BlockSet::build(scene, 1, Subdivision::KdTree).unwrap();
        let (camera, bounce) =
            camera_and_bounce_rays(&scene.camera, &whole.blocks[0], side, side).unwrap();
        let eight = BlockSet::build(scene, 8, Subdivision::KdTree).unwrap();
        let mut checked = 0;
        for blocks in [&whole, &eight] {
            for rays in [&camera, &bounce] {
                for (block, rays) in blocks.blocks.iter().zip(block_local(blocks, rays)) {
                    let plain = |ray: &Ray, i: u32| block.triangles[i as usize].intersect(ray);
                    let bits = |h: KernelHit| (h.t.to_bits(), h.triangle, h.nodes, h.triangles);
                    for (i, ray) in rays.iter().enumerate() {
                        let closest = closest_hit(block, ray);
                        assert_eq!(
                            bits(closest),
                            bits(closest_hit_with(&block.bvh, ray, plain))
                        );
                        let reach = if closest.is_hit() { closest.t } else { 1.0 };
                        let shadow = KernelRay {
                            tmax: reach * (0.5 + unit_hash(i, 3)),
                            ..*ray
                        };
                        let any = any_hit(block, &shadow);
                        assert_eq!(bits(any), bits(any_hit_with(&block.bvh, &shadow, plain)));
                        checked += usize::from(closest.is_hit()) + usize::from(any.is_hit());
                    }
                }
            }
        }
        assert!(checked > side as usize * side as usize, "{checked} hits");
    }
}
