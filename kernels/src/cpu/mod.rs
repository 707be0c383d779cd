//! The CPU kernel: obvhs's compressed wide BVH traversal, counted, parallel over rays with rayon.

use glam::{UVec2, Vec3A};
use obvhs::ray::Ray;
use obvhs::traverse;
use rayon::prelude::*;
use scenes::SceneBlock;

use crate::{IntersectKernel, KernelError, KernelHit, KernelRay, NO_HIT};

/// Rays per rayon task: large enough that scheduling costs vanish beside traversal.
const RAYS_PER_TASK: usize = 256;

/// Traverses block BVHs on the CPU, in parallel over the rays of a batch on the current rayon pool.
#[derive(Clone, Copy, Debug, Default)]
pub struct CpuKernel;

impl IntersectKernel for CpuKernel {
    fn name(&self) -> &str {
        "cpu"
    }

    fn closest_hit(
        &self,
        block: &SceneBlock,
        rays: &[KernelRay],
        hits: &mut [KernelHit],
    ) -> Result<(), KernelError> {
        for_each_ray(rays, hits, |ray| closest_hit(block, ray));
        Ok(())
    }

    fn any_hit(
        &self,
        block: &SceneBlock,
        rays: &[KernelRay],
        hits: &mut [KernelHit],
    ) -> Result<(), KernelError> {
        for_each_ray(rays, hits, |ray| any_hit(block, ray));
        Ok(())
    }
}

/// Answers every ray in parallel.
fn for_each_ray(
    rays: &[KernelRay],
    hits: &mut [KernelHit],
    trace: impl Fn(&KernelRay) -> KernelHit + Sync,
) {
    assert_eq!(rays.len(), hits.len(), "one hit slot per ray");
    rays.par_iter()
        .zip(hits.par_iter_mut())
        .with_min_len(RAYS_PER_TASK)
        .for_each(|(ray, hit)| *hit = trace(ray));
}

/// Converts a kernel ray into obvhs's.
fn obvhs_ray(ray: &KernelRay) -> Ray {
    Ray::new(
        Vec3A::from(ray.origin),
        Vec3A::from(ray.direction),
        ray.tmin,
        ray.tmax,
    )
}

/// Returns one ray's closest hit in `block`, with its work counts.
pub fn closest_hit(block: &SceneBlock, ray: &KernelRay) -> KernelHit {
    let mut traverse_ray = obvhs_ray(ray);
    let mut hit = KernelHit {
        t: f32::INFINITY,
        triangle: NO_HIT,
        nodes: 0,
        triangles: 0,
    };
    let bvh = &block.bvh;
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
            let t = block.triangles[state.primitive_id as usize].intersect(&traverse_ray);
            if t < traverse_ray.tmax {
                hit.t = t;
                hit.triangle = state.primitive_id;
                traverse_ray.tmax = t;
            }
        }
    );
    hit
}

/// Returns whether anything in `block` blocks one ray, with its work counts.
pub fn any_hit(block: &SceneBlock, ray: &KernelRay) -> KernelHit {
    let traverse_ray = obvhs_ray(ray);
    let mut hit = KernelHit {
        t: f32::INFINITY,
        triangle: NO_HIT,
        nodes: 0,
        triangles: 0,
    };
    let bvh = &block.bvh;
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
                let t = block.triangles[state.primitive_id as usize].intersect(&traverse_ray);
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
    use scenes::cornell::cornell;
    use scenes::{BlockSet, Subdivision};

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
}
