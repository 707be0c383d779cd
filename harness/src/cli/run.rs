//! `harness run`: one scheduler on one platform composition, simulated or live.

use std::io::IsTerminal;
use std::path::PathBuf;

use clap::Args;
use schedulers::platform::{Capacity, Overrides};

use super::args::{ImageArgs, KnobArgs, SceneArgs, check_png};
use crate::black;
use crate::error::HarnessError;
use crate::faults::FaultSchedule;
use crate::mode::Mode;
use crate::output::image::write_images;
use crate::output::write_atomically;
use crate::run::{RunRequest, run_scene};
use engine::chrome_trace;

/// Arguments of `harness run`.
#[derive(Args, Debug)]
pub struct RunArgs {
    #[command(flatten)]
    scene: SceneArgs,
    #[command(flatten)]
    image: ImageArgs,
    /// Platform: a name from `harness list`, or a platform .toml file.
    #[arg(long, default_value = "workstation")]
    platform: String,
    /// Composition of the platform (its largest when omitted).
    #[arg(long)]
    composition: Option<String>,
    /// Scheduler: a name from `harness list`.
    #[arg(long, default_value = "work-queue")]
    scheduler: String,
    /// SceneData blocks.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    blocks: u32,
    /// Every GPU memory holds this many (largest) blocks, overriding the platform.
    #[arg(long)]
    gpu_memory_blocks: Option<f64>,
    /// Every main memory holds this many (largest) blocks, overriding the platform.
    #[arg(long)]
    main_memory_blocks: Option<f64>,
    /// LAN bandwidth in MB/s, overriding the platform.
    #[arg(long)]
    lan_mb_s: Option<f64>,
    #[command(flatten)]
    knobs: KnobArgs,
    /// Fixed-size pages: every block occupies and moves as many bytes as the largest.
    #[arg(long)]
    pages: bool,
    /// Progressive passes: one sample at a time, the next started when the last one's rays
    /// are done (the summary's `pass_end_s` gives when each ended).
    #[arg(long)]
    progressive: bool,
    /// Relative standard deviation of seeded noise on job durations (0: exact).
    #[arg(long, default_value_t = 0.0)]
    noise: f64,
    /// `simulate` (device models, virtual time) or `live`: this machine's CPU cores and wgpu
    /// adapter on the wall clock, blocks read from files under --block-dir, memories held to
    /// the platform's capacities (--main-memory-blocks, --gpu-memory-blocks set budgets).
    #[arg(long, value_enum, default_value_t = Mode::Simulate)]
    mode: Mode,
    /// Live runs: where the block files are kept (each block set in a subdirectory; files are
    /// written once and checked before they are trusted).
    #[arg(long)]
    block_dir: Option<PathBuf>,
    /// A JSON summary to write.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// A PNG of the image to write (a PFM beside it).
    #[arg(long)]
    image_out: Option<PathBuf>,
    /// A Chrome trace-event JSON of every job and transfer (opens in Perfetto).
    #[arg(long)]
    trace: Option<PathBuf>,
    /// Faults to inject, `;`-separated: `device NAME @ TIME`, `node NAME @ TIME`,
    /// `slow FROM->TO xFACTOR @ TIME..TIME`; a TIME is `0.02s`, `20ms` or a share of the
    /// fault-free frame (`50%`). The image must come out the same.
    #[arg(long)]
    faults: Option<String>,
}

/// Runs the engine and writes the outputs.
pub fn run(args: &RunArgs) -> Result<(), HarnessError> {
    if let Some(path) = &args.image_out {
        check_png("image-out", path)?;
    }
    let knobs = args.knobs.knobs()?;
    let faults = args
        .faults
        .as_deref()
        .map(FaultSchedule::parse)
        .transpose()?;
    let scheduler = schedulers::registry::PolicySpec::parse(&args.scheduler)
        .map_err(HarnessError::UnknownScheduler)?;
    let settings = args.image.settings()?;
    let request = RunRequest {
        settings,
        blocks: args.blocks as usize,
        subdivision: args.scene.subdivision,
        platform: args.platform.clone(),
        composition: args.composition.clone(),
        scheduler,
        overrides: Overrides {
            gpu_memory: args.gpu_memory_blocks.map(Capacity::blocks),
            main_memory: args.main_memory_blocks.map(Capacity::blocks),
            lan_bandwidth_mb_s: args.lan_mb_s,
            ..Overrides::default()
        },
        knobs,
        noise: args.noise,
        threads: args.scene.threads.map(|t| t as usize),
        kernel: args.scene.kernel,
        record_spans: args.trace.is_some(),
        pages: args.pages,
        progressive: args.progressive,
        mode: args.mode,
        block_dir: args.block_dir.clone(),
        faults,
        progress: std::io::stderr().is_terminal(),
    };
    request.check()?;
    let scene = args.scene.load()?;
    let result = run_scene(&scene, &request)?;
    if request.progress {
        // The progress line is written over; clear it before the result.
        eprint!("\r\x1b[K");
    }
    let s = &result.summary;
    println!(
        "{} on {}/{} with {}: frame {:.4} s {}, {:.2} M rays/s; {} jobs, {:.1} MB moved, stall {:.4} s; wall {:.2} s{}; image {}",
        s.scene,
        s.platform,
        s.composition,
        s.scheduler,
        s.frame_time_s,
        match args.mode {
            Mode::Simulate => "simulated",
            Mode::Live => "live",
        },
        s.throughput_rays_per_s / 1e6,
        s.jobs,
        s.bytes_moved as f64 / 1e6,
        s.fetch_stall_s,
        s.wall_s,
        s.cost
            .peak_rss_bytes
            .map(|b| format!(", peak {:.0} MB", b as f64 / 1e6))
            .unwrap_or_default(),
        &s.image_hash[..16]
    );
    let radiance = result.run.film.radiance(s.spp);
    if let Some(warning) = black::warning(&scene, &radiance, s.shadow_rays) {
        eprintln!("{warning}");
    }
    if let Some(path) = &args.image_out {
        write_images(
            path,
            &result.run.film.radiance(settings.spp),
            settings.width,
            settings.height,
            args.image.exposure,
        )?;
    }
    if let Some(path) = &args.trace {
        write_atomically(path, &chrome_trace(&result.run.tracks, &result.run.spans))?;
    }
    if let Some(path) = &args.summary {
        write_atomically(
            path,
            &serde_json::to_vec_pretty(s).expect("summaries serialise"),
        )?;
    }
    Ok(())
}
