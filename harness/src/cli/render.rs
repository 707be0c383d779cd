//! `harness render`.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;
use scenes::Subdivision;
use scenes::catalog::{SceneOptions, load_scene};

use crate::error::HarnessError;
use crate::output::image::write_images;
use crate::output::write_atomically;
use crate::render::{RenderRequest, render_scene};
use crate::tracer::shading::RenderSettings;

/// Arguments of `harness render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Scene: a name from `harness list`, or a .obj, .obj.zst or .toml file.
    #[arg(long, default_value = "cornell")]
    scene: String,
    /// Triangle count of a procedural scene.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    triangles: Option<u64>,
    /// Layout seed of a procedural scene.
    #[arg(long, default_value_t = 1)]
    scene_seed: u64,
    /// Path of kitchen.obj.zst, instead of $HARNESS_KITCHEN or a search of the cargo registry.
    #[arg(long)]
    kitchen: Option<PathBuf>,
    /// Image width in pixels.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=16384))]
    width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=16384))]
    height: u32,
    /// Samples per pixel.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    spp: u32,
    /// Maximum radiance rays per path, the camera ray included.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=64))]
    depth: u32,
    /// Seed of the random numbers.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Runs the blocked execution on this many SceneData blocks; without it, renders in core
    /// with one BVH over the whole scene.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    blocks: Option<u32>,
    /// How blocks are cut: kdtree or grid.
    #[arg(long, default_value = "kdtree")]
    subdivision: Subdivision,
    /// Worker threads (all cores by default).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// Exposure applied before tone mapping the PNG.
    #[arg(long, default_value_t = 1.0)]
    exposure: f32,
    /// The PNG to write; a PFM of the linear radiance is written beside it.
    #[arg(long, default_value = "render.png")]
    out: PathBuf,
    /// A JSON summary to write.
    #[arg(long)]
    summary: Option<PathBuf>,
}

/// Loads the scene, renders it and writes the outputs.
pub fn run(args: &RenderArgs) -> Result<(), HarnessError> {
    if args.out.extension().is_none_or(|e| e != "png") {
        return Err(HarnessError::Argument {
            name: "out".into(),
            message: format!("{} does not end in .png", args.out.display()),
        });
    }
    if !(args.exposure.is_finite() && args.exposure > 0.0) {
        return Err(HarnessError::Argument {
            name: "exposure".into(),
            message: "must be a positive number".into(),
        });
    }
    let start = Instant::now();
    let options = SceneOptions {
        triangles: args.triangles.map(|t| t as usize),
        scene_seed: args.scene_seed,
        kitchen: args.kitchen.clone(),
    };
    let scene = load_scene(&args.scene, &options)?;
    let scene_s = start.elapsed().as_secs_f64();
    let request = RenderRequest {
        settings: RenderSettings {
            width: args.width,
            height: args.height,
            spp: args.spp,
            max_depth: args.depth,
            seed: args.seed,
        },
        blocks: args.blocks.map(|b| b as usize),
        subdivision: args.subdivision,
        threads: args.threads.map(|t| t as usize),
    };
    let result = render_scene(&scene, &request, scene_s)?;
    write_images(
        &args.out,
        &result.film.radiance(args.spp),
        args.width,
        args.height,
        args.exposure,
    )?;
    let s = &result.summary;
    eprintln!(
        "{}: {} triangles, {} block(s), {}x{} at {} spp, depth {}: {} rays in {:.2} s ({:.2} M rays/s); image {}",
        s.scene,
        s.triangles,
        s.blocks,
        s.width,
        s.height,
        s.spp,
        s.depth,
        s.rays,
        s.wall_s,
        s.throughput_rays_per_s / 1e6,
        &s.image_hash[..16]
    );
    if let Some(path) = &args.summary {
        let json = serde_json::to_vec_pretty(&result.summary).expect("summaries serialise");
        write_atomically(path, &json)?;
    }
    Ok(())
}
