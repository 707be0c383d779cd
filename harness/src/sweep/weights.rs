//! The `weights` table: each run at the frame's samples set against its truth, the run that
//! differs from it only in tracing W times the samples with every ray counted once (W its
//! ray weight). A ray weight is approximate (weighted rays move in lockstep); this is what it
//! costs, and what it saves:
//!
//! - `frame_time_error`: |weighted - truth| / truth of the frame time;
//! - `ratio_weighted`, `ratio_truth`: the frame time over budge2009's in the same
//!   configuration, under the weight and in the truth, and `ratio_error`, |weighted - truth| /
//!   truth of that ratio (empty without a budge2009 run);
//! - `swapped_pairs`, `order_kept`: the pairs of policies of the configuration and weight that
//!   one is strictly faster than the other under the weight and strictly slower in the truth,
//!   and 1 when there are none (0 otherwise); the same in every row of the configuration;
//! - `jobs_over_truth`, `disk_bytes_over_truth`: the weighted run's E-jobs and bytes read
//!   from disk over the truth's (below 1: its rays gathered into fewer jobs and blocks);
//! - `wall_saved`: the truth's wall seconds over the weighted run's.
//!
//! A configuration is every parameter but the policy, the samples and the weight. A weight of
//! 1 is its own truth (the baseline row). Runs that failed, and runs without a truth, have no
//! row.

use super::detail::DetailRow;
use super::record::RunRecord;
use super::truth::{Keyed, Pair, pairs};
use crate::schema::TableKind;

pub use super::truth::REFERENCE_POLICY;

/// The columns that do not make a configuration: the policy, the samples and the weight (and
/// the experiment, the same in every row).
const NOT_CONFIGURATION: [&str; 4] = ["experiment", "scheduler", "spp", "ray_weight"];

/// Returns the table's rows: one per successful run at `frame_spp` samples (the frame's) with
/// a truth among `records`, in the records' order. A run's truth is of the same configuration
/// and policy, W times the samples, weight 1.
pub fn rows(records: &[RunRecord], frame_spp: u32) -> Vec<DetailRow> {
    let keyed: Vec<Keyed> = records
        .iter()
        .filter_map(|r| {
            let frame_s = r.summary.as_ref()?.frame_time_s;
            Keyed::of(r, &NOT_CONFIGURATION, r.knobs.ray_weight, frame_s)
        })
        .collect();
    let pairs: Vec<Pair> = pairs(
        &keyed,
        |w| w.record.settings.spp == frame_spp,
        |w, t| {
            w.alike(t)
                && t.factor == 1
                && u64::from(t.record.settings.spp) == u64::from(w.record.settings.spp) * w.factor
        },
    );
    pairs
        .iter()
        .map(|p| {
            let mut own = p.compared_cells(&pairs);
            own.extend(p.over_truth_cells());
            own.extend(p.wall_cells());
            DetailRow::new(TableKind::Weights, p.scaled.record, own)
        })
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::schema::experiment::Experiment;
    use crate::sweep::{SweepOptions, SweepOutcome, run_experiment};

    /// Returns the experiment file of two policies on the Cornell box, weighted by 1 and 2,
    /// and the truth of 2.
    fn weighed_file() -> String {
        let grid = |knob: &str| {
            format!(
                "[[grid]]\nscenes = [\"cornell\"]\nplatforms = [\"workstation\"]\n\
                 compositions = [\"2cpu\"]\nschedulers = [\"work-queue\", \"budge2009\"]\n\
                 depths = [2]\nseeds = [1]\n{knob}\n"
            )
        };
        format!(
            "description = \"weights\"\ntables = [\"weights\"]\n\
             [render]\nwidth = 4\nheight = 4\nspp = 1\nblocks = 4\n{}{}",
            grid("ray_weight = [1, 2]"),
            grid("spp_scale = [2]")
        )
    }

    /// Returns the experiment of two policies weighted by 1 and 2 with the truth of 2, and
    /// its outcome, written into `out`.
    pub(crate) fn weighed(out: &std::path::Path) -> (Experiment, SweepOutcome) {
        let experiment = Experiment::parse("weights", &weighed_file()).unwrap();
        let options = SweepOptions {
            threads: Some(1),
            progress: false,
        };
        let outcome = run_experiment(&experiment, out, options).unwrap();
        (experiment, outcome)
    }

    #[test]
    fn each_weighted_run_is_set_against_its_truth_and_budge2009() {
        let out = tempfile::tempdir().unwrap();
        let (_, outcome) = weighed(out.path());
        let rows = &outcome.tables["weights"];
        assert_eq!(
            rows.len(),
            4,
            "two policies at weights 1 and 2; no row of a truth"
        );
        let frame = |policy: &str, spp: u32, weight: u64| {
            let record = outcome.records.iter().find(|r| {
                r.scheduler == policy && r.settings.spp == spp && r.knobs.ray_weight == weight
            });
            record.unwrap().summary.as_ref().unwrap().frame_time_s
        };
        for row in rows {
            let n = |c: &str| row.number(c).unwrap();
            let policy = row.text("scheduler").unwrap();
            let weight = n("ray_weight") as u64;
            assert_eq!(n("spp"), 1.0);
            assert_eq!(n("truth_frame_time_s"), frame(&policy, weight as u32, 1));
            if weight == 1 {
                assert_eq!((n("frame_time_error"), n("wall_saved")), (0.0, 1.0));
                assert_eq!(n("jobs_over_truth"), 1.0);
            }
            let truth = frame(&policy, 2, 1) / frame(REFERENCE_POLICY, 2, 1);
            if policy == REFERENCE_POLICY {
                assert_eq!((n("ratio_weighted"), n("ratio_truth")), (1.0, 1.0));
            } else if weight == 2 {
                assert_eq!(n("ratio_truth"), truth);
            }
            assert_eq!(
                n("order_kept"),
                f64::from(u8::from(n("swapped_pairs") == 0.0))
            );
        }
        let csv = std::fs::read_to_string(out.path().join("weights-weights.csv")).unwrap();
        assert_eq!(csv.lines().count(), 5, "{csv}");
    }
}
