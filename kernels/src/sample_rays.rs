//! Ray sets for the kernel benches and agreement tests: camera rays, diffuse bounce rays from
//! hits, block-local batches.
//!
//! Everything here is deterministic: the same scene and arguments give the same rays on every
//! run and machine, so that timings and agreement counts compare across runs.

use std::f32::consts::PI;

use glam::{Vec3, Vec3A};
use scenes::rng::{GOLDEN_GAMMA, mix};
use scenes::{BlockSet, Camera, SceneBlock};

use crate::{CpuKernel, IntersectKernel, KernelError, KernelHit, KernelRay};

/// Distance a bounce ray's origin is pushed off its hit, along the normal facing the incoming
/// ray, so that it does not find its own triangle again.
pub const BOUNCE_OFFSET: f32 = 1e-4;

/// Hashes (`i`, `k`) to a number in [0, 1): a deterministic stand-in for a random number
/// (SplitMix64's finaliser, keeping 24 bits).
pub fn unit_hash(i: usize, k: u64) -> f32 {
    let x = mix((i as u64) ^ k.wrapping_mul(GOLDEN_GAMMA));
    (x >> 40) as f32 / (1u64 << 24) as f32
}

/// Returns `camera`'s `width` x `height` camera rays, one through each pixel's centre, in
/// row-major order, each over `[0, inf]`.
pub fn camera_rays(camera: &Camera, width: u32, height: u32) -> Vec<KernelRay> {
    let frame = camera.frame(width, height);
    (0..width * height)
        .map(|p| {
            let (o, d) = frame.ray((p % width) as f32 + 0.5, (p / width) as f32 + 0.5);
            KernelRay::new(Vec3A::from(o), Vec3A::from(d), f32::INFINITY)
        })
        .collect()
}

/// Returns one cosine-distributed bounce ray for each ray of `rays` whose hit in `hits` (its
/// closest hit in `block`, `hits[i]` answering `rays[i]`) is a hit, in the order of `rays`;
/// misses give none.
///
/// A bounce ray starts [`BOUNCE_OFFSET`] off the hit point, on the side of the triangle the ray
/// came from, and goes into that hemisphere over `[0, inf]`. Ray `i`'s direction comes from
/// [`unit_hash`] of `i` with two keys drawn from `seed`, so that different seeds give
/// independent sets.
pub fn bounce_rays(
    block: &SceneBlock,
    rays: &[KernelRay],
    hits: &[KernelHit],
    seed: u32,
) -> Vec<KernelRay> {
    let keys = [1, 2].map(|k| (u64::from(seed) << 32) | k);
    rays.iter()
        .zip(hits)
        .enumerate()
        .filter(|(_, (_, hit))| hit.is_hit())
        .map(|(i, (ray, hit))| {
            let d = Vec3::from(ray.direction);
            let n = Vec3::from(block.normal(hit.triangle));
            let n = if n.dot(d) > 0.0 { -n } else { n };
            let origin = Vec3::from(ray.origin) + d * hit.t + n * BOUNCE_OFFSET;
            let (u, v) = (unit_hash(i, keys[0]), unit_hash(i, keys[1]));
            let (t, b) = n.any_orthonormal_pair();
            let (r, phi) = (u.sqrt(), 2.0 * PI * v);
            let dir = t * r * phi.cos() + b * r * phi.sin() + n * (1.0 - u).sqrt();
            KernelRay::new(
                Vec3A::from(origin),
                Vec3A::from(dir.normalize()),
                f32::INFINITY,
            )
        })
        .collect()
}

/// Returns `camera`'s `width` x `height` camera rays and, from their closest hits in `block`
/// found by the CPU kernel, their bounce rays ([`bounce_rays`] with seed 0).
pub fn camera_and_bounce_rays(
    camera: &Camera,
    block: &SceneBlock,
    width: u32,
    height: u32,
) -> Result<(Vec<KernelRay>, Vec<KernelRay>), KernelError> {
    let camera = camera_rays(camera, width, height);
    let hits = cpu_closest_hits(block, &camera)?;
    let bounce = bounce_rays(block, &camera, &hits, 0);
    Ok((camera, bounce))
}

/// Returns `count` camera rays of `camera` and `count` diffuse bounce rays from their closest
/// hits in `block` found by the CPU kernel: a batch of each kind, for timing a kernel on
/// batches of a given size.
///
/// The camera rays are those of a square frame of side `ceil(sqrt(count))`, in row-major order,
/// cut at `count` (a whole frame when `count` is a square). The bounce rays are
/// [`bounce_rays`]' sets of seeds 0, 1, 2, ... in turn, cut at `count`; there are fewer only
/// when no camera ray hits.
pub fn camera_and_bounce_batches(
    camera: &Camera,
    block: &SceneBlock,
    count: usize,
) -> Result<(Vec<KernelRay>, Vec<KernelRay>), KernelError> {
    let side = count.isqrt() + usize::from(count.isqrt().pow(2) < count);
    let side = u32::try_from(side).expect("a frame side fits in u32");
    let mut camera = camera_rays(camera, side, side);
    camera.truncate(count);
    let hits = cpu_closest_hits(block, &camera)?;
    let mut bounce = Vec::with_capacity(count);
    for seed in 0.. {
        let more = bounce_rays(block, &camera, &hits, seed);
        if more.is_empty() {
            break;
        }
        bounce.extend(more);
        if bounce.len() >= count {
            break;
        }
    }
    bounce.truncate(count);
    Ok((camera, bounce))
}

/// Returns the CPU kernel's closest hits of `rays` in `block`.
fn cpu_closest_hits(block: &SceneBlock, rays: &[KernelRay]) -> Result<Vec<KernelHit>, KernelError> {
    let mut hits = vec![KernelHit::MISS; rays.len()];
    CpuKernel.closest_hit(block, rays, &mut hits)?;
    Ok(hits)
}

/// Groups `rays` by the first block on their block list: entry `b` holds, in the order of
/// `rays`, the rays whose first block is `blocks.blocks[b]`. Rays that meet no block are
/// dropped.
pub fn block_local(blocks: &BlockSet, rays: &[KernelRay]) -> Vec<Vec<KernelRay>> {
    let mut groups = vec![Vec::new(); blocks.blocks.len()];
    let mut places = Vec::new();
    for ray in rays {
        let (origin, direction) = (Vec3A::from(ray.origin), Vec3A::from(ray.direction));
        blocks
            .top_level
            .blocks_along_into(origin, direction, ray.tmax, 1, &mut places);
        if let Some(first) = places.first() {
            groups[first.block().index()].push(*ray);
        }
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batches_have_the_rays_asked_for() {
        let scene = scenes::cornell::cornell();
        let blocks = BlockSet::build(&scene, 1, scenes::Subdivision::KdTree).unwrap();
        let block = &blocks.blocks[0];
        for count in [1, 10, 1024] {
            let (camera, bounce) = camera_and_bounce_batches(&scene.camera, block, count).unwrap();
            assert_eq!((camera.len(), bounce.len()), (count, count));
        }
        // A square count is a whole frame, and its first bounce rays are seed 0's.
        let (camera, bounce) = camera_and_bounce_batches(&scene.camera, block, 32 * 32).unwrap();
        let (frame, seed0) = camera_and_bounce_rays(&scene.camera, block, 32, 32).unwrap();
        assert_eq!(camera, frame);
        assert_eq!(bounce[..seed0.len()], seed0[..]);
    }

    #[test]
    fn unit_hash_keeps_its_values() {
        let bits = |i, k| unit_hash(i, k) * (1u64 << 24) as f32;
        assert_eq!(bits(0, 1), 14_819_496.0);
        assert_eq!(bits(5, (9 << 32) | 2), 14_356_146.0);
        assert_eq!(bits(123_456, 3), 8_052_185.0);
    }
}
