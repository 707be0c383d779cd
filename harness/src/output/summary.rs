//! The JSON summary of a render.

use serde::Serialize;

use crate::tracer::stats::DepthStats;

/// What `harness render --summary` writes.
#[derive(Clone, Debug, Serialize)]
pub struct RenderSummary {
    /// Scene name.
    pub scene: String,
    /// Triangles in the scene.
    pub triangles: usize,
    /// SceneData blocks (1 with subdivision `none`: in core, one BVH over the whole scene).
    pub blocks: usize,
    /// How the scene was subdivided (`none` in core).
    pub subdivision: String,
    /// Sum of the blocks' byte sizes.
    pub scene_bytes: u64,
    /// Kernel used.
    pub kernel: String,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Maximum radiance rays per path.
    pub depth: u32,
    /// Seed.
    pub seed: u64,
    /// Radiance rays shot (camera and bounce rays).
    pub radiance_rays: u64,
    /// Shadow rays shot.
    pub shadow_rays: u64,
    /// All rays shot, each counted once however many blocks it visited.
    pub rays: u64,
    /// Ray-block intersection tests.
    pub ray_block_intersections: u64,
    /// BVH nodes visited over all tests.
    pub bvh_nodes_visited: u64,
    /// Triangles tested over all tests.
    pub triangles_tested: u64,
    /// Rays created (radiance and shadow).
    pub rays_created: u64,
    /// Rays finished (radiance and shadow): equal to `rays_created`, or the run fails.
    pub rays_finished: u64,
    /// Seconds to load or build the scene.
    pub scene_s: f64,
    /// Seconds to subdivide it and build the BVHs.
    pub build_s: f64,
    /// Seconds of rendering.
    pub wall_s: f64,
    /// Rays per second of rendering.
    pub throughput_rays_per_s: f64,
    /// SHA-256 of the accumulated fixed-point image.
    pub image_hash: String,
    /// Rays created per depth.
    pub per_depth: Vec<DepthStats>,
}
