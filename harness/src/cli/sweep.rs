//! `harness sweep`: an experiment's grid of runs, as CSV and plots.

use clap::Args;

use super::args::BatchArgs;
use crate::error::HarnessError;
use crate::sweep::{check, run_experiment};

/// Arguments of `harness sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// The experiment: a shipped name from `harness list`, or an experiment .toml file.
    experiment: String,
    #[command(flatten)]
    batch: BatchArgs,
}

/// Checks the experiment, runs it, and writes its outputs.
pub fn run(args: &SweepArgs) -> Result<(), HarnessError> {
    let experiment = check::load(&args.experiment)?;
    let outcome = run_experiment(&experiment, &args.batch.out, args.batch.options())?;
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
            r.scene,
            r.platform,
            r.composition,
            r.scheduler,
            r.settings.max_depth,
            r.settings.seed,
            r.status
        );
    }
    Ok(())
}
