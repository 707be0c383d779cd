//! Arguments shared by the commands: the scene and the image for those that render, and the
//! output directory and workers for those that run many.

use std::path::PathBuf;

use clap::Args;
use scenes::catalog::{SceneOptions, load_scene};
use scenes::{Scene, Subdivision};

use crate::error::HarnessError;
use crate::kernel_choice::KernelChoice;
use crate::scale::Knobs;
use crate::tracer::shading::RenderSettings;

/// Which scene, and its parameters.
#[derive(Args, Debug, Clone)]
pub struct SceneArgs {
    /// Scene: a name from `harness list`, or a .obj, .obj.zst or .toml file.
    #[arg(long, default_value = "cornell")]
    pub scene: String,
    /// Triangle count of a procedural scene.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..))]
    pub triangles: Option<u64>,
    /// Layout seed of a procedural scene.
    #[arg(long, default_value_t = 1)]
    pub scene_seed: u64,
    /// Path of kitchen.obj.zst, instead of $HARNESS_KITCHEN or a search of the cargo registry.
    #[arg(long)]
    pub kitchen: Option<PathBuf>,
    /// How blocks are cut: kdtree or grid.
    #[arg(long, default_value = "kdtree")]
    pub subdivision: Subdivision,
    /// Worker threads for the kernels (all cores by default).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub threads: Option<u32>,
    /// The intersection kernel: cpu, or wgpu (the GPU, or lavapipe where there is none).
    #[arg(long, value_enum, default_value_t = KernelChoice::Cpu)]
    pub kernel: KernelChoice,
}

impl SceneArgs {
    /// Loads the scene.
    pub fn load(&self) -> Result<Scene, HarnessError> {
        let options = SceneOptions {
            triangles: self.triangles.map(|t| t as usize),
            scene_seed: self.scene_seed,
            kitchen: self.kitchen.clone(),
        };
        Ok(load_scene(&self.scene, &options)?)
    }
}

/// The image: size, samples, depth and seed.
#[derive(Args, Debug, Clone)]
pub struct ImageArgs {
    /// Image width in pixels.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=16384))]
    pub height: u32,
    /// Samples per pixel.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    pub spp: u32,
    /// Maximum radiance rays per path, the camera ray included.
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub depth: u32,
    /// Seed of the random numbers.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Exposure applied before tone mapping the PNG.
    #[arg(long, default_value_t = 1.0)]
    pub exposure: f32,
}

impl ImageArgs {
    /// Returns the render settings.
    pub fn settings(&self) -> Result<RenderSettings, HarnessError> {
        if !(self.exposure.is_finite() && self.exposure > 0.0) {
            return Err(HarnessError::Argument {
                name: "exposure".into(),
                message: "must be a positive number".into(),
            });
        }
        Ok(RenderSettings {
            width: self.width,
            height: self.height,
            spp: self.spp,
            max_depth: self.depth,
            seed: self.seed,
        })
    }
}

/// Checks that an image path ends in `.png`.
pub fn check_png(name: &str, path: &std::path::Path) -> Result<(), HarnessError> {
    if path.extension().is_none_or(|e| e != "png") {
        return Err(HarnessError::Argument {
            name: name.into(),
            message: format!("{} does not end in .png", path.display()),
        });
    }
    Ok(())
}

/// Where many runs write and how many workers they share (`sweep`, `reproduce`).
#[derive(Args, Debug)]
pub struct BatchArgs {
    /// Directory for the CSVs, plots and report (created if missing).
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Worker threads shared by the runs (all cores when omitted).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    pub threads: Option<u32>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

impl BatchArgs {
    /// Returns the sweep options these arguments ask for.
    pub fn options(&self) -> crate::sweep::SweepOptions {
        crate::sweep::SweepOptions {
            threads: self.threads.map(|t| t as usize),
            progress: !self.quiet,
        }
    }
}

/// The scale knobs of a run (see docs/scale.md): simulated runs only.
#[derive(Args, Debug)]
pub struct KnobArgs {
    /// Blocks occupy and move this many times their bytes (exact: the same geometry, heavier).
    #[arg(long, default_value_t = 1.0)]
    block_scale: f64,
    /// Every device's per-job setup is this many times its model's (exact).
    #[arg(long, default_value_t = 1.0)]
    setup_scale: f64,
    /// Each traced ray stands for this many rays in work, bytes, the counts policies see and
    /// throughput (approximate: `scale-model` measures its error).
    #[arg(long, default_value_t = 1)]
    ray_weight: u64,
    /// Every main memory holds this many GB, overriding the platform.
    #[arg(long, conflicts_with = "main_memory_blocks")]
    main_memory_gb: Option<f64>,
    /// Every GPU memory holds this many GB, overriding the platform.
    #[arg(long, conflicts_with = "gpu_memory_blocks")]
    gpu_memory_gb: Option<f64>,
    /// Size the platform's memory shares for a scene of this many GB (memories in the
    /// absolute bytes the platform file was written for).
    #[arg(long)]
    memory_scene_gb: Option<f64>,
    /// A disk of `harness list` on every node, in place of the platform's.
    #[arg(long)]
    disk: Option<String>,
    /// Where the blocks live: `every-disk` (the default) or `spread` over the nodes' disks.
    #[arg(long)]
    placement: Option<String>,
    /// A preset of the paper's regime (`harness list`): it fills the knobs left neutral.
    #[arg(long)]
    regime: Option<String>,
    /// Stand for the frame given with 1/L of its paths traced (cut in samples, then in
    /// pixels) and every fixed cost divided by L: the large frame's schedule in time units
    /// of 1/L (`similarity` measures its error).
    #[arg(long, value_name = "L", default_value_t = 1)]
    similar: u64,
}

impl KnobArgs {
    /// Returns the knobs, checked: a bad value is refused naming its option.
    pub fn knobs(&self) -> Result<Knobs, HarnessError> {
        let knobs = Knobs {
            block_scale: self.block_scale,
            setup_scale: self.setup_scale,
            ray_weight: self.ray_weight,
            main_memory_gb: self.main_memory_gb,
            gpu_memory_gb: self.gpu_memory_gb,
            memory_scene_gb: self.memory_scene_gb,
            disk: self.disk.clone(),
            placement: self.placement.clone(),
            regime: self.regime.clone(),
            similar: self.similar,
        };
        knobs.check()?;
        Ok(knobs)
    }
}
