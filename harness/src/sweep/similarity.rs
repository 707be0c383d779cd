//! The `similarity` table: each similar frame (`similar` = L above 1, standing for the frame
//! with 1/L of its paths traced) set against its truth, the same frame run whole (L = 1). A
//! similar frame is exact but for the statistics of its smaller queues; this is what it
//! costs, and what it saves:
//!
//! - `throughput_error`: |similar - truth| / truth of the throughput (the invariant figure),
//!   and `frame_time_error` of the frame time the similar frame reports for the large frame;
//! - `ratio_similar`, `ratio_truth`, `ratio_error`: the throughput over budge2009's in the
//!   same configuration, under L and in the truth, and the error of the first against the
//!   second (empty without a budge2009 run);
//! - `swapped_pairs`, `order_kept`: pairs of policies of the configuration and L ordered one
//!   way by throughput under L and the other way in the truth, and 1 when there are none;
//! - `rays_per_job`, `truth_rays_per_job`: the mean rays of the small frame's own E-jobs
//!   (what its queues held, the statistics that break similarity) and of the truth's;
//! - `jobs_over_truth`, `disk_bytes_over_truth`: the similar frame's E-jobs and disk bytes
//!   over the truth's (jobs and block reads are invariant: below 1, small queues vanished);
//! - `truth_jobs_below_l`: the share of the truth's jobs with fewer than L rays (in powers
//!   of two), the queues that a frame L times smaller cannot hold;
//! - `wall_saved`: the truth's wall seconds over the similar frame's.
//!
//! A configuration is every parameter but the policy and L. L = 1 is its own truth (the
//! baseline row). Runs that failed, and runs without a truth, have no row.

use super::detail::DetailRow;
use super::record::RunRecord;
use super::truth::{Keyed, Pair, error, pairs, text};
use crate::schema::TableKind;

/// The columns that do not make a configuration: the policy and L (and the experiment, the
/// same in every row).
const NOT_CONFIGURATION: [&str; 3] = ["experiment", "scheduler", "similar"];

/// Returns the rays of the run's own E-jobs on average: the small frame's queues.
fn own_rays_per_job(record: &RunRecord) -> Option<f64> {
    let summary = record.summary.as_ref()?;
    Some(summary.regime.rays_per_job / record.knobs.similar as f64)
}

/// Returns the frame time the run reports for the frame it stands for.
fn large_frame_s(record: &RunRecord) -> Option<f64> {
    record.number("similar_frame_time_s")
}

/// Returns the table's rows: one per successful run with a truth among `records`, in the
/// records' order.
pub fn rows(records: &[RunRecord]) -> Vec<DetailRow> {
    let keyed: Vec<Keyed> = records
        .iter()
        .filter_map(|r| {
            let throughput = r.summary.as_ref()?.throughput_rays_per_s;
            Keyed::of(r, &NOT_CONFIGURATION, r.knobs.similar, throughput)
        })
        .collect();
    let pairs: Vec<Pair> = pairs(&keyed, |_| true, |s, t| s.alike(t) && t.factor == 1);
    pairs
        .iter()
        .map(|p| {
            let (large, truth) = (
                large_frame_s(p.scaled.record),
                large_frame_s(p.truth.record),
            );
            let mut own = vec![
                text(large),
                text(truth),
                text(large.zip(truth).map(|(l, t)| error(l, t))),
            ];
            own.extend(p.compared_cells(&pairs));
            own.extend([
                text(own_rays_per_job(p.scaled.record)),
                text(own_rays_per_job(p.truth.record)),
            ]);
            own.extend(p.over_truth_cells());
            own.push(text(
                p.truth
                    .record
                    .summary
                    .as_ref()
                    .and_then(|s| s.share_of_jobs_below(p.scaled.factor)),
            ));
            own.extend(p.wall_cells());
            DetailRow::new(TableKind::Similarity, p.scaled.record, own)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use crate::schema::experiment::Experiment;
    use crate::sweep::{SweepOptions, run_experiment};

    #[test]
    fn each_similar_frame_is_set_against_its_truth_and_budge2009() {
        let file = "description = \"similar\"\ntables = [\"similarity\"]\n\
             [render]\nwidth = 8\nheight = 8\nspp = 4\nblocks = 4\n\
             [[grid]]\nscenes = [\"cornell\"]\nplatforms = [\"workstation\"]\n\
             compositions = [\"2cpu+1gpu\"]\nschedulers = [\"work-queue\", \"budge2009\"]\n\
             depths = [3]\nseeds = [1]\nsimilar = [1, 4, 16]\n";
        let experiment = Experiment::parse("similar", file).unwrap();
        let out = tempfile::tempdir().unwrap();
        let options = SweepOptions {
            threads: Some(1),
            progress: false,
        };
        let outcome = run_experiment(&experiment, out.path(), options).unwrap();
        let rows = &outcome.tables["similarity"];
        assert_eq!(rows.len(), 6, "two policies at L = 1, 4 and 16");
        for row in rows {
            let n = |c: &str| row.number(c).unwrap();
            let l = n("similar");
            if l == 1.0 {
                assert_eq!((n("throughput_error"), n("wall_saved")), (0.0, 1.0));
                assert_eq!(n("frame_time_error"), 0.0);
            }
            let policy = row.text("scheduler").unwrap();
            let record = outcome
                .records
                .iter()
                .find(|r| r.scheduler == policy && r.knobs.similar as f64 == l)
                .unwrap();
            let summary = record.summary.as_ref().unwrap();
            assert_eq!(n("similar_frame_time_s"), summary.frame_time_s * l);
            assert_eq!(n("throughput_rays_per_s"), summary.throughput_rays_per_s);
            assert_eq!(summary.width as f64 * (l / 4.0).max(1.0).sqrt(), 8.0);
            assert_eq!(n("width_px"), 8.0, "a row names the frame it stands for");
            if policy == "budge2009" {
                assert_eq!((n("ratio_similar"), n("ratio_truth")), (1.0, 1.0));
            }
        }
        let csv = std::fs::read_to_string(out.path().join("similar-similarity.csv")).unwrap();
        assert_eq!(csv.lines().count(), 7, "{csv}");
    }
}
