//! `harness reproduce`: the paper's experiments on embedded defaults, into one directory.

use std::path::PathBuf;

use clap::Args;

use crate::error::HarnessError;
use crate::reproduce::reproduce;
use crate::sweep::SweepOptions;

/// Arguments of `harness reproduce`.
#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// The quick size (minutes on two cores) instead of the full one.
    #[arg(long)]
    quick: bool,
    /// Directory for the CSVs, plots, timelines and REPORT.md (created if missing).
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Worker threads shared by the runs (all cores when omitted).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1024))]
    threads: Option<u32>,
    /// No progress bars.
    #[arg(long)]
    quiet: bool,
}

/// Runs every shipped experiment and writes the report.
pub fn run(args: &ReproduceArgs) -> Result<(), HarnessError> {
    let files = reproduce(
        &args.out,
        args.quick,
        SweepOptions {
            threads: args.threads.map(|t| t as usize),
            progress: !args.quiet,
        },
    )?;
    eprintln!(
        "wrote {} files; read {}",
        files.len(),
        args.out.join("REPORT.md").display()
    );
    Ok(())
}
