//! `harness reproduce`: the paper's experiments on embedded defaults, into one directory.

use clap::Args;

use super::args::BatchArgs;
use crate::error::HarnessError;
use crate::reproduce::reproduce;

/// Arguments of `harness reproduce`.
#[derive(Args, Debug)]
pub struct ReproduceArgs {
    /// The quick size (minutes on two cores) instead of the full one.
    #[arg(long)]
    quick: bool,
    #[command(flatten)]
    batch: BatchArgs,
}

/// Runs every shipped experiment and writes the report.
pub fn run(args: &ReproduceArgs) -> Result<(), HarnessError> {
    let files = reproduce(&args.batch.out, args.quick, args.batch.options())?;
    eprintln!(
        "wrote {} files; read {}",
        files.len(),
        args.batch.out.join("REPORT.md").display()
    );
    Ok(())
}
