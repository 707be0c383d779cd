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

use super::detail::DetailRow;
use super::record::RunRecord;
use crate::run::RunResult;
use crate::schema::{Experiment, TableKind};
use glam::Vec3;

impl TableKind {
    /// Returns the detail tables an experiment writes.
    pub fn of(experiment: &Experiment) -> Vec<Self> {
        experiment
            .tables
            .iter()
            .map(|t| Self::parse(t).expect("checked when loaded"))
            .collect()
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
