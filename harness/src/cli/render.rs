//! `harness render`.

use std::path::PathBuf;
use std::time::Instant;

use clap::Args;

use super::args::{ImageArgs, SceneArgs, check_png};
use crate::black;
use crate::error::HarnessError;
use crate::output::image::write_images;
use crate::output::write_atomically;
use crate::render::{RenderRequest, render_scene};

/// Arguments of `harness render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    image: ImageArgs,
    /// Runs the blocked execution on this many SceneData blocks; without it, renders in core
    /// with one BVH over the whole scene.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    blocks: Option<u32>,
    /// The PNG to write; a PFM of the linear radiance is written beside it.
    #[arg(long, default_value = "render.png")]
    out: PathBuf,
    /// A JSON summary to write.
    #[arg(long)]
    summary: Option<PathBuf>,
}

/// Loads the scene, renders it and writes the outputs.
pub fn run(args: &RenderArgs) -> Result<(), HarnessError> {
    check_png("out", &args.out)?;
    let settings = args.image.settings()?;
    let start = Instant::now();
    let scene = args.scene.load()?;
    let scene_s = start.elapsed().as_secs_f64();
    let request = RenderRequest {
        settings,
        blocks: args.blocks.map(|b| b as usize),
        subdivision: args.scene.subdivision,
        threads: args.scene.threads.map(|t| t as usize),
        kernel: args.scene.kernel,
    };
    let result = render_scene(&scene, &request, scene_s)?;
    write_images(
        &args.out,
        &result.film.radiance(settings.spp),
        settings.width,
        settings.height,
        args.image.exposure,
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
    if let Some(warning) =
        black::warning(&scene, &result.film.radiance(settings.spp), s.shadow_rays)
    {
        eprintln!("{warning}");
    }
    if let Some(path) = &args.summary {
        write_atomically(
            path,
            &serde_json::to_vec_pretty(&result.summary).expect("summaries serialise"),
        )?;
    }
    Ok(())
}
