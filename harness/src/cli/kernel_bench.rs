//! `harness kernel-bench`: the wgpu kernel beside the CPU kernel on batches of the kitchen's
//! rays, as a CSV and a plot.

use std::path::PathBuf;

use clap::Args;
use kernels::WgpuKernel;
use scenes::catalog::{SceneOptions, load_scene};

use crate::error::HarnessError;
use crate::kernel_bench::{BenchRequest, bench};

/// The largest batch: 512 MiB of rays.
const MAX_BATCH: usize = 1 << 24;

/// Arguments of `harness kernel-bench`.
#[derive(Args, Debug)]
pub struct KernelBenchArgs {
    /// Path of kitchen.obj.zst, instead of $HARNESS_KITCHEN or a search of the cargo registry.
    #[arg(long)]
    kitchen: Option<PathBuf>,
    /// Batch sizes in rays, comma-separated; each is timed with camera and with diffuse rays.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "1024,4096,16384,65536,262144,1048576,4194304"
    )]
    sizes: Vec<usize>,
    /// Least wall seconds each kernel is timed for on each batch (whole calls, one at least).
    #[arg(long, default_value_t = 0.5)]
    min_seconds: f64,
    /// The CSV to write; the plot goes beside it (the same name, .svg and .png).
    #[arg(long, default_value = "kernel-bench.csv")]
    out: PathBuf,
}

/// Opens the adapter, times the kernels, and writes the CSV and the plot.
pub fn run(args: &KernelBenchArgs) -> Result<(), HarnessError> {
    let bad = |name: &str, message: String| HarnessError::Argument {
        name: name.into(),
        message,
    };
    if args.out.extension().is_none_or(|e| e != "csv") {
        return Err(bad(
            "out",
            format!("{} does not end in .csv", args.out.display()),
        ));
    }
    if let Some(&n) = args.sizes.iter().find(|&&n| n == 0 || n > MAX_BATCH) {
        return Err(bad(
            "sizes",
            format!("{n}: a batch has 1 to {MAX_BATCH} rays"),
        ));
    }
    if !(args.min_seconds.is_finite() && args.min_seconds >= 0.0) {
        return Err(bad(
            "min-seconds",
            format!(
                "{}: must be a number of seconds, 0 or more",
                args.min_seconds
            ),
        ));
    }
    if let Some(dir) = args.out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| HarnessError::Output {
            path: dir.to_owned(),
            message: e.to_string(),
        })?;
    }
    let gpu = WgpuKernel::new()?;
    eprintln!("adapter: {}", gpu.adapter_description());
    let scene = load_scene(
        "kitchen",
        &SceneOptions {
            kitchen: args.kitchen.clone(),
            ..SceneOptions::default()
        },
    )?;
    let request = BenchRequest {
        sizes: args.sizes.clone(),
        min_seconds: args.min_seconds,
    };
    let files = bench(&scene, &gpu, &request, &args.out)?;
    let files: Vec<String> = files.iter().map(|f| f.display().to_string()).collect();
    eprintln!("wrote {}", files.join(", "));
    Ok(())
}
