//! A render of one scene: in core (one BVH over the whole scene, path by path) or blocked
//! (SceneData blocks processed as job queues by the engine on the `serial` platform: one CPU
//! device, memory for the whole scene, `work-queue`), with its checks and its summary.

use std::time::Instant;

use scenes::blocks::SceneBlock;
use scenes::{BlockId, LightSet, Scene, Subdivision};

use crate::error::HarnessError;
use crate::kernel_choice::KernelChoice;
use crate::output::summary::RenderSummary;
use crate::pool::in_pool;
use crate::run::{RunRequest, run_scene};
use crate::tracer::film::Film;
use crate::tracer::reference::render_in_core;
use crate::tracer::shading::{RenderSettings, ShadingContext};
use crate::tracer::stats::RayStats;

/// How to render.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenderRequest {
    /// Image size, samples, depth and seed.
    pub settings: RenderSettings,
    /// SceneData blocks for the blocked execution; `None` renders in core.
    pub blocks: Option<usize>,
    /// How the scene is cut into blocks.
    pub subdivision: Subdivision,
    /// Worker threads (all cores when `None`).
    pub threads: Option<usize>,
    /// The intersection kernel. The in-core reference traces path by path on the CPU, so a
    /// render with another kernel and no blocks runs the blocked execution on one block.
    pub kernel: KernelChoice,
}

/// A finished render.
#[derive(Debug)]
pub struct RenderResult {
    /// The accumulated image.
    pub film: Film,
    /// Ray counters.
    pub stats: RayStats,
    /// The summary written with `--summary`.
    pub summary: RenderSummary,
}

/// An in-core render: one BVH over the whole scene, path by path.
pub struct InCore {
    /// The accumulated image.
    pub film: Film,
    /// Ray counters.
    pub stats: RayStats,
    /// Bytes of the whole-scene block.
    pub scene_bytes: u64,
    /// Wall seconds to build the whole-scene BVH.
    pub build_s: f64,
    /// Wall seconds of the render.
    pub wall_s: f64,
}

/// Renders `scene` in core on the current rayon pool (the reference the blocked execution
/// is checked against, and the reference image of RMSE measurements).
pub fn in_core(scene: &Scene, settings: RenderSettings) -> InCore {
    let build_start = Instant::now();
    let all: Vec<u32> = (0..scene.triangles.len() as u32).collect();
    let whole = SceneBlock::build(BlockId(0), scene, &all);
    let build_s = build_start.elapsed().as_secs_f64();
    let lights = LightSet::new(scene);
    let shading = ShadingContext::new(scene, &lights, settings);
    let start = Instant::now();
    let (film, stats) = render_in_core(&shading, &whole);
    InCore {
        film,
        stats,
        scene_bytes: whole.byte_size(),
        build_s,
        wall_s: start.elapsed().as_secs_f64(),
    }
}

/// Renders `scene`, checks that no ray was lost, and summarises the run. `scene_s` is the time
/// it took to get the scene, for the summary.
pub fn render_scene(
    scene: &Scene,
    request: &RenderRequest,
    scene_s: f64,
) -> Result<RenderResult, HarnessError> {
    let settings = request.settings;
    let blocks = match (request.blocks, request.kernel) {
        (None, KernelChoice::Cpu) => None,
        (None, _) => Some(1),
        (blocks, _) => blocks,
    };
    let (film, stats, blocks, subdivision, scene_bytes, build_s, wall_s) = match blocks {
        Some(count) => {
            let run = run_scene(
                scene,
                &RunRequest {
                    subdivision: request.subdivision,
                    threads: request.threads,
                    kernel: request.kernel,
                    ..RunRequest::new(settings, count, "serial", "work-queue")
                },
            )?;
            let s = &run.summary;
            let subdivision = format!("{:?}", request.subdivision).to_lowercase();
            (
                run.run.film,
                run.run.stats,
                s.blocks,
                subdivision,
                s.scene_bytes,
                s.build_wall_s,
                s.wall_s,
            )
        }
        None => in_pool(request.threads, || {
            let r = in_core(scene, settings);
            (
                r.film,
                r.stats,
                1,
                "none".to_owned(),
                r.scene_bytes,
                r.build_s,
                r.wall_s,
            )
        })?,
    };
    stats.check_conservation(engine::GivenUp::default())?;
    let summary = RenderSummary {
        scene: scene.name.clone(),
        triangles: scene.triangles.len(),
        blocks,
        subdivision,
        scene_bytes,
        kernel: format!("{:?}", request.kernel).to_lowercase(),
        width: settings.width,
        height: settings.height,
        spp: settings.spp,
        depth: settings.max_depth,
        seed: settings.seed,
        radiance_rays: stats.radiance_created,
        shadow_rays: stats.shadow_created,
        rays: stats.rays(),
        ray_block_intersections: stats.ray_block_intersections,
        bvh_nodes_visited: stats.work.nodes,
        triangles_tested: stats.work.triangles,
        rays_created: stats.radiance_created + stats.shadow_created,
        rays_finished: stats.radiance_finished + stats.shadow_finished,
        scene_s,
        build_s,
        wall_s,
        throughput_rays_per_s: stats.rays() as f64 / wall_s.max(1e-9),
        image_hash: film.hash(),
        per_depth: stats.per_depth.clone(),
    };
    Ok(RenderResult {
        film,
        stats,
        summary,
    })
}
