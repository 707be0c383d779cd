//! The `harness` command line.

mod args;
mod calibrate;
mod kernel_bench;
mod list;
mod render;
mod reproduce;
mod run;
mod sweep;

use std::ffi::OsString;
use std::io::Write;

use clap::{Parser, Subcommand};

/// Compares schedulers for out-of-core ray batching on heterogeneous devices.
#[derive(Parser, Debug)]
#[command(name = "harness", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Renders a scene, in core or as SceneData block queues, and writes PNG, PFM and a summary.
    Render(render::RenderArgs),
    /// Runs one scheduler on one platform composition: simulated, or live on this machine's devices.
    Run(Box<run::RunArgs>),
    /// Runs every shipped experiment and writes results/: CSVs, plots, timelines, REPORT.md.
    Reproduce(reproduce::ReproduceArgs),
    /// Runs an experiment's grid of runs in parallel; writes one CSV row per run and its plots
    /// (or runs one part of the grid, --shard K/N, or joins the parts, --merge).
    Sweep(sweep::SweepArgs),
    /// Times this machine's devices (jobs, disk reads, uploads) and writes a platform file.
    Calibrate(calibrate::CalibrateArgs),
    /// Times the wgpu kernel beside the CPU kernel on batches of the kitchen's camera and
    /// diffuse rays; writes rays/s and the hits' agreement as CSV and a plot.
    KernelBench(kernel_bench::KernelBenchArgs),
    /// Lists what can be chosen: scenes, schedulers, platforms, experiments and subdivisions.
    List,
}

/// Runs the command line on `args` (the program name first) and returns the exit code: 0 on
/// success, 2 for bad input, 1 when the harness itself failed.
pub fn run<I, T>(args: I) -> u8
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return e.exit_code() as u8;
        }
    };
    let result = match cli.command {
        Command::Render(args) => render::run(&args),
        Command::Run(args) => run::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::Reproduce(args) => reproduce::run(&args),
        Command::Calibrate(args) => calibrate::run(&args),
        Command::KernelBench(args) => kernel_bench::run(&args),
        Command::List => {
            list::print(&mut std::io::stdout().lock());
            Ok(())
        }
    };
    match result {
        Ok(()) => 0,
        Err(e) => {
            let _ = writeln!(std::io::stderr(), "error: {e}");
            e.exit_code()
        }
    }
}
