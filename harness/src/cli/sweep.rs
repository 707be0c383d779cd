//! `harness sweep`: an experiment's grid of runs, as CSV and plots; or one part of it
//! (`--shard K/N`), or the parts joined (`--merge`); at its full size (`--full`), on a
//! calibrated platform file (`--calibrated`).

use std::path::PathBuf;

use clap::Args;

use super::args::BatchArgs;
use crate::error::HarnessError;
use crate::sweep::part::Shard;
use crate::sweep::shard;
use crate::sweep::{check, merge, run_experiment};

/// Arguments of `harness sweep`.
#[derive(Args, Debug)]
pub struct SweepArgs {
    /// The experiment: a shipped name from `harness list`, or an experiment .toml file.
    experiment: String,
    /// Runs only the K-th of N disjoint parts of the grid; K counts from 1 (1/3, 2/3 and 3/3
    /// are the three parts). Writes `<name>.part-K-of-N.*` into --out (the part's rows, and
    /// its records for --merge), no plots.
    #[arg(long, value_name = "K/N", conflicts_with = "merge")]
    shard: Option<Shard>,
    /// Runs nothing: joins the N parts that --shard K/N wrote, found in these directories (or
    /// given as part files), into the files one unsharded sweep writes into --out, plots
    /// included. Refused, writing nothing, unless the parts are this experiment's grid, each
    /// K once, none missing.
    #[arg(long, value_name = "DIR", num_args = 1..)]
    merge: Vec<PathBuf>,
    /// Runs the experiment at its full size (its `[full]`: `reproduce` without --quick).
    #[arg(long)]
    full: bool,
    /// Runs a `calibrated = true` experiment on this platform file (what `harness calibrate`
    /// wrote) in place of `local`, as `reproduce` runs it on its own calibration.
    #[arg(long, value_name = "FILE.toml")]
    calibrated: Option<PathBuf>,
    #[command(flatten)]
    batch: BatchArgs,
}

/// Checks the experiment, runs it (or its part, or merges its parts), and writes its outputs.
pub fn run(args: &SweepArgs) -> Result<(), HarnessError> {
    let mut experiment = check::load(&args.experiment)?;
    if args.full {
        experiment = experiment.at_full_size();
    }
    if let Some(file) = &args.calibrated {
        let refuse = |message: String| HarnessError::Argument {
            name: "calibrated".into(),
            message,
        };
        if file.extension().is_none_or(|e| e != "toml") {
            return Err(refuse(format!("{} does not end in .toml", file.display())));
        }
        experiment = experiment
            .on_platform_file(&file.to_string_lossy())
            .map_err(|e| refuse(e.to_string()))?;
    }
    let out = &args.batch.out;
    let (outcome, what) = match args.shard {
        Some(part) => (
            shard::run(&experiment, part, out, args.batch.options())?,
            format!(" shard {part}"),
        ),
        None if !args.merge.is_empty() => (
            merge::merge(&experiment, &args.merge, out)?,
            " merged".to_owned(),
        ),
        None => (
            run_experiment(&experiment, out, args.batch.options())?,
            String::new(),
        ),
    };
    let failed: Vec<_> = outcome
        .records
        .iter()
        .filter(|r| r.status != "ok")
        .collect();
    eprintln!(
        "{}{what}: {} runs ({} failed); wrote {}",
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
