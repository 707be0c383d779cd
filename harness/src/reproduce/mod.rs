//! `harness reproduce`: every shipped experiment on its embedded scenes and platforms, a
//! timeline of one run of each policy, and `REPORT.md`, which shows the plots and sets the
//! paper's figures beside ours.

mod calibration;
mod report;
mod timelines;

use std::path::{Path, PathBuf};
use std::time::Instant;

use crate::error::HarnessError;
use crate::output::write_atomically;
use crate::sweep::experiment::{Experiment, SHIPPED};
use crate::sweep::record::RunRecord;
use crate::sweep::{SweepOptions, run_experiment};

/// One experiment's outcome.
pub struct Finished {
    /// The experiment, at the size it ran.
    pub experiment: Experiment,
    /// Its rows.
    pub records: Vec<RunRecord>,
    /// Its files, relative to the output directory.
    pub files: Vec<PathBuf>,
    /// Wall seconds it took.
    pub wall_s: f64,
}

/// Runs everything and writes `out/`: each experiment's CSV and plots, `timelines/`, and
/// `REPORT.md`. Returns the files written.
pub fn reproduce(
    out: &Path,
    quick: bool,
    options: SweepOptions,
) -> Result<Vec<PathBuf>, HarnessError> {
    let mut finished = Vec::new();
    for (name, _) in SHIPPED {
        let shipped = Experiment::load(name)?;
        let experiment = if quick {
            shipped
        } else {
            shipped.at_full_size()
        };
        let start = Instant::now();
        let outcome = run_experiment(&experiment, out, options)?;
        finished.push(Finished {
            files: outcome
                .files
                .iter()
                .map(|f| f.strip_prefix(out).unwrap_or(f).to_owned())
                .collect(),
            records: outcome.records,
            wall_s: start.elapsed().as_secs_f64(),
            experiment,
        });
    }
    let start = Instant::now();
    let mut timeline_files = timelines::draw(out, options)?;
    let calibration = calibration::run(out, options)?;
    let timelines_wall_s = start.elapsed().as_secs_f64();
    let report = report::write(
        &finished,
        &timeline_files,
        &calibration,
        timelines_wall_s,
        quick,
    );
    timeline_files.extend(calibration.files.iter().cloned());
    let path = out.join("REPORT.md");
    write_atomically(&path, report.as_bytes())?;
    let mut files: Vec<PathBuf> = finished
        .iter()
        .flat_map(|f| f.files.iter().map(|p| out.join(p)))
        .collect();
    files.extend(timeline_files.iter().map(|p| out.join(p)));
    files.push(path);
    Ok(files)
}
