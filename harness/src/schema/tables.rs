//! The detail tables an experiment may write beside its runs (`tables = [...]`): their names
//! and their own columns (after the run's parameters). The sweep builds their rows.

use serde::{Deserialize, Serialize};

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
            TableKind::Weights => &WEIGHTS_COLUMNS,
            TableKind::Similarity => &SIMILARITY_COLUMNS,
        }
    }

    /// Whether its rows are each run's own rather than derived from every run (a shard's part
    /// writes these; the merge derives the others).
    pub fn of_each_run(self) -> bool {
        !matches!(self, TableKind::Weights | TableKind::Similarity)
    }
}

/// The table's own columns (after the weighted run's parameters).
const WEIGHTS_COLUMNS: [&str; 13] = [
    "frame_time_s",
    "truth_frame_time_s",
    "frame_time_error",
    "ratio_weighted",
    "ratio_truth",
    "ratio_error",
    "swapped_pairs",
    "order_kept",
    "jobs_over_truth",
    "disk_bytes_over_truth",
    "wall_s",
    "truth_wall_s",
    "wall_saved",
];

/// The table's own columns (after the similar frame's parameters).
const SIMILARITY_COLUMNS: [&str; 19] = [
    "similar_frame_time_s",
    "truth_frame_time_s",
    "frame_time_error",
    "throughput_rays_per_s",
    "truth_throughput_rays_per_s",
    "throughput_error",
    "ratio_similar",
    "ratio_truth",
    "ratio_error",
    "swapped_pairs",
    "order_kept",
    "rays_per_job",
    "truth_rays_per_job",
    "jobs_over_truth",
    "disk_bytes_over_truth",
    "truth_jobs_below_l",
    "wall_s",
    "truth_wall_s",
    "wall_saved",
];
