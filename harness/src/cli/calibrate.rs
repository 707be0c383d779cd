//! `harness calibrate`: times this machine's devices and writes them as a platform file.

use std::path::PathBuf;

use clap::Args;
use kernels::WgpuKernel;
use scenes::Subdivision;
use scenes::catalog::{SceneOptions, load_scene};

use crate::calibrate::{CalibrateRequest, Calibration, calibrate, write_jobs};
use crate::error::HarnessError;
use crate::mode::default_block_dir;
use crate::output::write_atomically;
use crate::tracer::shading::RenderSettings;

/// Arguments of `harness calibrate`.
#[derive(Args, Debug)]
pub struct CalibrateArgs {
    /// The scene whose rays fill the job queues: a name from `harness list`.
    #[arg(long, default_value = "kitchen")]
    scene: String,
    /// Path of kitchen.obj.zst, instead of $HARNESS_KITCHEN or a search of the cargo registry.
    #[arg(long)]
    kitchen: Option<PathBuf>,
    /// SceneData blocks.
    #[arg(long, default_value_t = 64, value_parser = clap::value_parser!(u32).range(1..=1_000_000))]
    blocks: u32,
    /// Width and height of the frame whose camera rays fill the queues.
    #[arg(long, default_value_t = 128, value_parser = clap::value_parser!(u32).range(1..=16384))]
    size: u32,
    /// Sample passes of camera rays in the queues.
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=1024))]
    samples: u32,
    /// Job sizes in rays, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "256,512,1024,2048,4096,8192,16384"
    )]
    sizes: Vec<usize>,
    /// Blocks whose queues are timed (those with the most camera rays).
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..=1024))]
    queues: u32,
    /// Runs of each job, upload and read.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    repeats: u32,
    /// Measure the CPU and the disk only, not the wgpu adapter.
    #[arg(long)]
    no_gpu: bool,
    /// Directory for the disk probe's files (removed after).
    #[arg(long)]
    scratch: Option<PathBuf>,
    /// Skip the live frame (jobs, reads and uploads measured while every device works, out of
    /// core); the platform file then takes the isolated measures.
    #[arg(long)]
    no_live_frame: bool,
    /// Where the live frame keeps its block files (default: harness-blocks in the temporary
    /// directory).
    #[arg(long)]
    block_dir: Option<PathBuf>,
    /// The platform file to write.
    #[arg(long, default_value = "local-calibrated.toml")]
    out: PathBuf,
    /// A JSON file of every job timed and every fit.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// A CSV of every job timed, and beside it their plot against rays with each line (the
    /// same name, .svg and .png).
    #[arg(long, value_name = "FILE.csv")]
    jobs: Option<PathBuf>,
}

/// Measures, prints the fits, and writes the platform file (and the summary).
pub fn run(args: &CalibrateArgs) -> Result<(), HarnessError> {
    check(args)?;
    let scene = load_scene(
        &args.scene,
        &SceneOptions {
            kitchen: args.kitchen.clone(),
            ..SceneOptions::default()
        },
    )?;
    let request = CalibrateRequest {
        settings: RenderSettings {
            width: args.size,
            height: args.size,
            spp: args.samples,
            max_depth: 2,
            seed: 1,
        },
        blocks: args.blocks as usize,
        subdivision: Subdivision::KdTree,
        sizes: args.sizes.clone(),
        queues: args.queues as usize,
        repeats: args.repeats as usize,
        scratch: args.scratch.clone().unwrap_or_else(std::env::temp_dir),
        live_frame: (!args.no_live_frame)
            .then(|| args.block_dir.clone().unwrap_or_else(default_block_dir)),
    };
    let gpu = if args.no_gpu {
        None
    } else {
        Some(WgpuKernel::new().map_err(|e| HarnessError::Argument {
            name: "gpu".into(),
            message: format!("{e} (pass --no-gpu to measure the CPU alone)"),
        })?)
    };
    let calibration = calibrate(&scene, &request, gpu.as_ref())?;
    report(&calibration);
    write_atomically(&args.out, calibration.platform_toml().as_bytes())?;
    if let Some(path) = &args.summary {
        write_atomically(
            path,
            &serde_json::to_vec_pretty(&calibration).expect("calibrations serialise"),
        )?;
    }
    if let Some(path) = &args.jobs {
        write_jobs(&calibration, path)?;
    }
    eprintln!(
        "wrote {}; run it with `harness run --platform {}`",
        args.out.display(),
        args.out.display()
    );
    Ok(())
}

/// Checks the arguments: the output names, and sizes enough for a line.
fn check(args: &CalibrateArgs) -> Result<(), HarnessError> {
    let bad = |name: &str, message: String| HarnessError::Argument {
        name: name.into(),
        message,
    };
    if args.out.extension().is_none_or(|e| e != "toml") {
        return Err(bad(
            "out",
            format!("{} does not end in .toml", args.out.display()),
        ));
    }
    if let Some(jobs) = args
        .jobs
        .as_ref()
        .filter(|j| j.extension().is_none_or(|e| e != "csv"))
    {
        return Err(bad(
            "jobs",
            format!("{} does not end in .csv", jobs.display()),
        ));
    }
    if let Some(&n) = args.sizes.iter().find(|&&n| n == 0) {
        return Err(bad("sizes", format!("{n}: a job needs at least one ray")));
    }
    if args.sizes.len() < 2 {
        return Err(bad("sizes", "a line needs two sizes at least".into()));
    }
    Ok(())
}

/// Prints what the calibration measured: each device's lines, the live frames' and the
/// links'.
fn report(calibration: &Calibration) {
    for d in &calibration.devices {
        eprintln!(
            "{} ({}): setup {:.1} us, {:.3} GFLOPS of weighted work, R2 {:.3}",
            d.kind,
            d.device,
            d.work.setup_s * 1e6,
            d.gflops(),
            d.work.r2
        );
        for (kind, line) in &d.per_ray {
            eprintln!(
                "  {kind}: TSetup {:.1} us + {:.2} ns per ray, R2 {:.3} ({} jobs)",
                line.setup_s * 1e6,
                line.slope * 1e9,
                line.r2,
                line.jobs
            );
        }
    }
    if let Some(f) = &calibration.in_frame {
        let frames: Vec<String> = f.frame_s.iter().map(|s| format!("{s:.3} s")).collect();
        eprintln!(
            "live frames ({}; work-queue, out of core):",
            frames.join(", ")
        );
        for (kind, line) in [("cpu", Some(f.cpu)), ("gpu", f.gpu)] {
            if let Some(l) = line {
                eprintln!(
                    "  {kind} jobs: setup {:.1} us, {:.3} GFLOPS of weighted work, R2 {:.3} ({} jobs)",
                    l.setup_s * 1e6,
                    1e-9 / l.slope,
                    l.r2,
                    l.jobs
                );
            }
        }
    }
    let in_frame = calibration.in_frame.as_ref();
    let links = [
        ("disk reads", Some(&calibration.disk)),
        ("uploads", calibration.upload.as_ref()),
        ("block reads in the frame", in_frame.map(|f| &f.disk)),
        (
            "block uploads in the frame",
            in_frame.and_then(|f| f.upload.as_ref()),
        ),
    ];
    for (name, link) in links {
        if let Some(l) = link {
            eprintln!(
                "{name}: {:.1} MB/s, latency {:.1} us, R2 {:.3}{}",
                l.bandwidth_b_s / 1e6,
                l.latency_s * 1e6,
                l.r2,
                if l.trusted {
                    ""
                } else {
                    " (from the page cache)"
                }
            );
        }
    }
}
