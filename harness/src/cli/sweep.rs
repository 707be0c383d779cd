//! `harness sweep`: an experiment's grid of runs, as CSV and plots.

use std::path::PathBuf;

use clap::Args;

use crate::error::HarnessError;
use crate::sweep::experiment::Experiment;
use crate::sweep::{SweepOptions, run_experiment};

/// Arguments of `harness sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// The experiment: a shipped name from `harness list`, or an experiment .toml file.
    experiment: String,
    /// Directory for the CSV and the plots (created if missing).
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Worker threads shared by the runs (all cores when omitted).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// Checks the experiment, runs it, and writes its outputs.
pub fn run(args: &SweepArgs) -> Result<(), HarnessError> {
    let experiment = Experiment::load(&args.experiment)?;
    let outcome = run_experiment(
        &experiment,
        &args.out,
        SweepOptions {
            threads: args.threads.map(|t| t as usize),
            progress: !args.quiet,
        },
    )?;
    let failed: Vec<_> = outcome
        .records
        .iter()
        .filter(|r| r.status != "ok")
        .collect();
    eprintln!(
        "{}: {} runs ({} failed); wrote {}",
        experiment.name,
        outcome.records.len(),
        failed.len(),
        outcome
            .files
            .iter()
            .map(|f| f.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    for r in failed {
        eprintln!(
            "  failed: {} on {}/{} with {}, depth {}, seed {}: {}",
            r.scene, r.platform, r.composition, r.scheduler, r.depth, r.seed, r.status
        );
    }
    Ok(())
}
