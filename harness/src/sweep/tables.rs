//! Detail tables: rows finer than one per run, written beside the runs' CSV when an experiment
//! asks for them. Each row repeats its run's parameter columns, then gives its own:
//!
//! - `jobs`: every E-job as it ran (device, device model, kind, rays, simulated and predicted
//!   seconds), for calibration plots (the paper's Fig. 2);
//! - `passes`: every progressive pass (samples so far, when its last ray finished, the image's
//!   RMSE against the reference), for speed against accuracy;
//! - `bounces`: rays created at each bounce and their rate over the frame, for throughput per
//!   bounce (the paper's Fig. 4);
//! - `weights`: derived from every run rather than one run's own: each run at the frame's
//!   samples against its truth, the run with its ray weight times the samples unweighted
//!   ([`super::weights`]);
//! - `similarity`: derived likewise: each similar frame against its truth, the frame it
//!   stands for run whole ([`super::similarity`]).

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::experiment::Experiment;
use super::record::{PARAMETERS, RunRecord};
use crate::run::RunResult;

/// A kind of detail table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TableKind {
    /// One row per E-job.
    Jobs,
    /// One row per progressive pass.
    Passes,
    /// One row per bounce.
    Bounces,
    /// One row per run at the frame's samples that has a truth, derived from every run.
    Weights,
    /// One row per similar frame that has a truth, derived from every run.
    Similarity,
}

impl TableKind {
    /// Every kind.
    pub const ALL: [TableKind; 5] = [
        TableKind::Jobs,
        TableKind::Passes,
        TableKind::Bounces,
        TableKind::Weights,
        TableKind::Similarity,
    ];

    /// Its name in experiment files and in the CSV's name (`<experiment>-<name>.csv`).
    pub fn name(self) -> &'static str {
        match self {
            TableKind::Jobs => "jobs",
            TableKind::Passes => "passes",
            TableKind::Bounces => "bounces",
            TableKind::Weights => "weights",
            TableKind::Similarity => "similarity",
        }
    }

    /// Returns the kind of a name.
    pub fn parse(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

    /// Returns the detail tables an experiment writes.
    pub fn of(experiment: &Experiment) -> Vec<Self> {
        experiment
            .tables
            .iter()
            .map(|t| Self::parse(t).expect("checked when loaded"))
            .collect()
    }

    /// Its own columns (after the run's parameters).
    pub fn own_columns(self) -> &'static [&'static str] {
        match self {
            TableKind::Jobs => &[
                "device",
                "model",
                "kind",
                "rays",
                "seconds",
                "predicted_seconds",
            ],
            TableKind::Passes => &["samples", "time_s", "rmse"],
            TableKind::Bounces => &[
                "bounce",
                "radiance_rays",
                "shadow_rays",
                "rays",
                "rays_per_s",
            ],
            TableKind::Weights => &super::weights::COLUMNS,
            TableKind::Similarity => &super::similarity::COLUMNS,
        }
    }

    /// Every column: the run's parameters, then its own.
    pub fn columns(self) -> Vec<&'static str> {
        let mut columns: Vec<&str> = PARAMETERS.iter().map(|c| c.name).collect();
        columns.extend(self.own_columns());
        columns
    }

    /// Returns the rows of one successful run (none for a table derived from every run).
    /// `reference` is the image passes are measured against, if the experiment has one.
    pub fn rows(
        self,
        record: &RunRecord,
        result: &RunResult,
        reference: Option<&[Vec3]>,
    ) -> Vec<DetailRow> {
        let row = |own: Vec<String>| DetailRow::new(self, record, own);
        match self {
            TableKind::Jobs => result
                .run
                .metrics
                .job_samples
                .iter()
                .map(|s| {
                    let (name, model) = &result.devices[s.device];
                    row(vec![
                        name.clone(),
                        model.clone(),
                        s.kind.label().to_owned(),
                        s.rays.to_string(),
                        s.seconds.to_string(),
                        s.predicted_seconds.to_string(),
                    ])
                })
                .collect(),
            TableKind::Passes => result
                .run
                .passes
                .iter()
                .map(|p| {
                    let rmse = reference.map(|r| p.film.rmse(p.samples, r).to_string());
                    row(vec![
                        p.samples.to_string(),
                        p.time_s.to_string(),
                        rmse.unwrap_or_default(),
                    ])
                })
                .collect(),
            TableKind::Bounces => {
                let frame = result.summary.frame_time_s.max(1e-12);
                result
                    .run
                    .stats
                    .per_depth
                    .iter()
                    .enumerate()
                    .map(|(bounce, d)| {
                        let rays = d.radiance_rays + d.shadow_rays;
                        row(vec![
                            bounce.to_string(),
                            d.radiance_rays.to_string(),
                            d.shadow_rays.to_string(),
                            rays.to_string(),
                            (rays as f64 / frame).to_string(),
                        ])
                    })
                    .collect()
            }
            TableKind::Weights | TableKind::Similarity => Vec::new(),
        }
    }

    /// Whether its rows are each run's own rather than derived from every run (a shard's part
    /// writes these; the merge derives the others).
    pub fn of_each_run(self) -> bool {
        !matches!(self, TableKind::Weights | TableKind::Similarity)
    }

    /// Returns the rows of a table derived from every run of the experiment (`None` for a
    /// table of each run's own rows).
    pub fn derived(self, experiment: &Experiment, records: &[RunRecord]) -> Option<Vec<DetailRow>> {
        match self {
            TableKind::Weights => Some(super::weights::rows(records, experiment.render.spp)),
            TableKind::Similarity => Some(super::similarity::rows(records)),
            TableKind::Jobs | TableKind::Passes | TableKind::Bounces => None,
        }
    }
}

/// One row of a detail table, as the text of each of its kind's columns.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetailRow {
    kind: TableKind,
    cells: Vec<String>,
}

impl DetailRow {
    /// Returns the row of `record`'s parameters and `own`, the kind's own columns.
    pub(super) fn new(kind: TableKind, record: &RunRecord, own: Vec<String>) -> Self {
        debug_assert_eq!(own.len(), kind.own_columns().len());
        let mut cells: Vec<String> = PARAMETERS.iter().map(|c| c.cell(record).text()).collect();
        cells.extend(own);
        Self { kind, cells }
    }

    /// The text of each column, in the kind's order.
    pub fn cells(&self) -> &[String] {
        &self.cells
    }

    /// Returns a column's value as text, or `None` for a column the table lacks.
    pub fn text(&self, column: &str) -> Option<String> {
        let i = match PARAMETERS.iter().position(|c| c.name == column) {
            Some(i) => i,
            None => PARAMETERS.len() + self.kind.own_columns().iter().position(|c| *c == column)?,
        };
        Some(self.cells[i].clone())
    }

    /// Returns a column's value as a number, if it is one.
    pub fn number(&self, column: &str) -> Option<f64> {
        self.text(column)?.parse().ok()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_back_and_columns_start_with_the_parameters() {
        for kind in TableKind::ALL {
            assert_eq!(TableKind::parse(kind.name()), Some(kind));
            let columns = kind.columns();
            assert_eq!(columns[0], "experiment");
            assert_eq!(columns.len(), PARAMETERS.len() + kind.own_columns().len());
        }
        assert_eq!(TableKind::parse("runs"), None);
    }
}
