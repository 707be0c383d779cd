//! A shard's part file, `<name>.part-K-of-N.cbor`: what the experiment's grid was, which part
//! of it the shard ran, and each of its runs whole (status, summary, RMSE and detail rows) by
//! its index in the grid, so that a merge rebuilds the very records an unsharded sweep holds.
//!
//! It is CBOR (one item): every real comes back bit for bit, NaN and infinities included
//! (JSON has neither, and a JSON reader may round a real's last digit). A run's parameters are
//! not stored: the merge takes them from the grid at the run's index, after checking that the
//! part was written for the same grid.

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::Ran;
use super::detail::DetailRow;
use super::grid::RunSpec;
use super::record::RunRecord;
use crate::error::HarnessError;
use crate::output::write_atomically;
use crate::run::RunSummary;
use crate::schema::TableKind;
use crate::schema::experiment::Experiment;

/// The K-th of N parts of a grid; K counts from 1. Stored as its text, `K/N`, and checked
/// when read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Shard {
    /// K, from 1 to N.
    pub index: u32,
    /// N, the number of parts.
    pub count: u32,
}

impl FromStr for Shard {
    type Err = String;

    /// Reads `K/N`: K from 1 to N, N at least 1.
    fn from_str(text: &str) -> Result<Self, String> {
        let whole = |part: &str| part.trim().parse::<u32>().ok();
        let Some((Some(index), Some(count))) =
            text.split_once('/').map(|(k, n)| (whole(k), whole(n)))
        else {
            return Err(format!(
                "`{text}` is not K/N with whole numbers K and N (e.g. 2/3: the second of three parts)"
            ));
        };
        if count == 0 {
            return Err(format!(
                "`{text}`: N, the number of parts, must be at least 1"
            ));
        }
        if !(1..=count).contains(&index) {
            return Err(format!(
                "`{text}`: K counts from 1 to N (1/{count} to {count}/{count})"
            ));
        }
        Ok(Self { index, count })
    }
}

impl TryFrom<String> for Shard {
    type Error = String;

    fn try_from(text: String) -> Result<Self, String> {
        text.parse()
    }
}

impl From<Shard> for String {
    fn from(shard: Shard) -> Self {
        shard.to_string()
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// Returns the grid indices of the part's runs among `runs`, in the grid's order: the
    /// grid shuffled by a fixed hash of each index, then dealt to the parts in turn.
    pub fn runs(self, runs: usize) -> Vec<usize> {
        let mut shuffled: Vec<usize> = (0..runs).collect();
        shuffled.sort_by_key(|&i| (schedulers::synthetic::mix(i as u64), i));
        let mut mine: Vec<usize> = (shuffled.into_iter())
            .skip(self.index as usize - 1)
            .step_by(self.count as usize)
            .collect();
        mine.sort_unstable();
        mine
    }

    /// Returns the name of the part's file for the unsharded sweep's `<stem>.<extension>`:
    /// `<stem>.part-K-of-N.<extension>`.
    pub fn file(self, stem: &str, extension: &str) -> String {
        format!("{stem}.part-{}-of-{}.{extension}", self.index, self.count)
    }
}

/// The extension of part files.
pub const EXTENSION: &str = "cbor";

/// The version of the file's layout; a part of another version is refused.
const FORMAT: u32 = 1;

/// A part file.
#[derive(Debug, Serialize, Deserialize)]
pub struct Part {
    /// [`FORMAT`] when written.
    format: u32,
    /// The experiment's name.
    pub experiment: String,
    /// The [`fingerprint`] of the experiment's grid.
    grid: String,
    /// Runs in the whole grid.
    runs: usize,
    /// Which part this is.
    pub shard: Shard,
    /// The part's runs, in the grid's order.
    results: Vec<PartRun>,
}

/// One run of a part: its index in the grid and what it gave.
#[derive(Debug, Serialize, Deserialize)]
struct PartRun {
    index: usize,
    status: String,
    summary: Option<RunSummary>,
    rmse: Option<f64>,
    details: Vec<Vec<DetailRow>>,
}

/// Returns a digest of what the runs' results depend on: the frame, the detail tables
/// collected, and every run's parameters in the grid's order (not the plots, the report or
/// the map, which the merge draws from the experiment as it is then).
pub fn fingerprint(experiment: &Experiment, specs: &[RunSpec]) -> String {
    let text = format!(
        "{:?}\n{:?}\n{specs:?}",
        experiment.render, experiment.tables
    );
    let digest = Sha256::digest(text.as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

/// Writes the part file of `shard`'s runs (their grid indices and what they gave) of the
/// experiment whose grid is `specs`.
pub(super) fn write(
    path: &Path,
    experiment: &Experiment,
    specs: &[RunSpec],
    shard: Shard,
    ran: impl IntoIterator<Item = (usize, Ran)>,
) -> Result<(), HarnessError> {
    let part = Part {
        format: FORMAT,
        experiment: experiment.name.clone(),
        grid: fingerprint(experiment, specs),
        runs: specs.len(),
        shard,
        results: (ran.into_iter())
            .map(|(index, ran)| PartRun {
                index,
                status: ran.record.status,
                summary: ran.record.summary,
                rmse: ran.record.rmse,
                details: ran.details,
            })
            .collect(),
    };
    let mut bytes = Vec::new();
    ciborium::into_writer(&part, &mut bytes).map_err(|e| HarnessError::Output {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    write_atomically(path, &bytes)
}

/// Returns the error of a part file that cannot be merged.
pub(super) fn refused(path: &Path, message: impl fmt::Display) -> HarnessError {
    HarnessError::Argument {
        name: "merge".into(),
        message: format!("{}: {message}", path.display()),
    }
}

impl Part {
    /// Reads a part file and checks it against the experiment whose grid is `specs`: its
    /// layout, experiment and grid, and that it holds its shard's runs, each once.
    pub fn read(
        path: &Path,
        experiment: &Experiment,
        specs: &[RunSpec],
    ) -> Result<Self, HarnessError> {
        let bytes = std::fs::read(path).map_err(|e| refused(path, e))?;
        let part: Part = ciborium::from_reader(bytes.as_slice()).map_err(|e| {
            refused(
                path,
                format!("not a part file of `harness sweep --shard` ({e})"),
            )
        })?;
        if part.format != FORMAT {
            return Err(refused(
                path,
                format!(
                    "a part file of layout {}; this harness reads layout {FORMAT}: rerun the shard",
                    part.format
                ),
            ));
        }
        if part.experiment != experiment.name {
            return Err(refused(
                path,
                format!(
                    "a part of experiment `{}`, not `{}`",
                    part.experiment, experiment.name
                ),
            ));
        }
        if part.grid != fingerprint(experiment, specs) || part.runs != specs.len() {
            return Err(refused(
                path,
                format!(
                    "written for another grid of `{}` ({} runs; this one has {}, or its frame, \
                     tables or runs differ): rerun its shard with this experiment",
                    experiment.name,
                    part.runs,
                    specs.len()
                ),
            ));
        }
        let held: Vec<usize> = part.results.iter().map(|r| r.index).collect();
        let tables = TableKind::of(experiment).len();
        if held != part.shard.runs(specs.len())
            || part.results.iter().any(|r| r.details.len() != tables)
        {
            return Err(refused(
                path,
                format!(
                    "does not hold the runs of shard {} (damaged, or written by another harness)",
                    part.shard
                ),
            ));
        }
        Ok(part)
    }

    /// Returns each of its runs with its grid index as the unsharded sweep holds it: the
    /// grid's parameters at the index, and what the run gave.
    pub(super) fn into_runs<'a>(
        self,
        experiment: &'a Experiment,
        specs: &'a [RunSpec],
    ) -> impl Iterator<Item = (usize, Ran)> + 'a {
        self.results.into_iter().map(move |r| {
            let record = RunRecord {
                experiment: experiment.name.clone(),
                spec: specs[r.index].clone(),
                status: r.status,
                summary: r.summary,
                rmse: r.rmse,
            };
            (
                r.index,
                Ran {
                    record,
                    details: r.details,
                },
            )
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::{RunRequest, run_scene};
    use crate::tracer::shading::RenderSettings;
    use scenes::catalog::{SceneOptions, load_scene};

    /// A summary reads back bit for bit: reals that JSON cannot hold, a policy's figures, a
    /// live run's block files.
    #[test]
    fn a_run_reads_back_as_it_was_written() {
        let scene = load_scene("cornell", &SceneOptions::default()).unwrap();
        let settings = RenderSettings {
            width: 4,
            height: 4,
            spp: 1,
            max_depth: 2,
            seed: 1,
        };
        let request = RunRequest::new(settings, 2, "serial", "gmb-predict");
        let mut summary = run_scene(&scene, &request).unwrap().summary;
        summary.efficiency = f64::NAN;
        summary.throughput_rays_per_s = f64::INFINITY;
        summary.data_efficiency = Some(-0.0);
        summary.fetch_stall_s = 0.1 + 0.2;
        summary.block_files = Some(scenes::blocks::StoreReport {
            kept: 1,
            written: 2,
            replaced: 3,
            stale_temporaries: 4,
        });
        assert!(!summary.figures.is_empty());
        let run = PartRun {
            index: 7,
            status: "ok".into(),
            summary: Some(summary),
            rmse: Some(1e-300),
            details: vec![Vec::new()],
        };
        let mut bytes = Vec::new();
        ciborium::into_writer(&run, &mut bytes).unwrap();
        let back: PartRun = ciborium::from_reader(bytes.as_slice()).unwrap();
        assert_eq!(format!("{back:?}"), format!("{run:?}"));
        let (a, b) = (run.summary.unwrap(), back.summary.unwrap());
        assert_eq!(
            a.data_efficiency.map(f64::to_bits),
            b.data_efficiency.map(f64::to_bits)
        );
    }
}
