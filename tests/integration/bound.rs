//! The frame-time bounds on real runs: for every policy on the workstation and the cluster, the
//! old bound is at most the data bound, which no schedule beats, and the work the bounds are
//! costed from (the jobs' samples, per block) is all the kernels did.

use harness::bound::BlockWork;
use harness::run::{RunRequest, run_scene};
use harness::tracer::shading::RenderSettings;
use schedulers::registry::POLICIES;

use crate::common::scene;

const SETTINGS: RenderSettings = RenderSettings {
    width: 32,
    height: 32,
    spp: 1,
    max_depth: 3,
    seed: 4,
};
/// More than the cluster's 8 disks.
const BLOCKS: usize = 12;

#[test]
fn every_policy_stays_above_the_data_bound_and_the_data_bound_above_the_old_one() {
    let atrium = scene("atrium", 5_000);
    for platform in ["workstation", "cluster8h"] {
        for policy in POLICIES {
            let request = RunRequest {
                threads: Some(2),
                ..RunRequest::new(SETTINGS, BLOCKS, platform, policy.name)
            };
            let result = run_scene(&atrium, &request).unwrap();
            let s = &result.summary;
            let what = format!("{} on {platform}", policy.name);
            assert!(s.lower_bound_s > 0.0, "{what}");
            let data_bound_s = s.data_bound_s.expect("the data bound is computed");
            // A latency per read, more blocks than disks: strictly above the old bound's one.
            assert!(
                s.lower_bound_s < data_bound_s,
                "{what}: {} >= {data_bound_s}",
                s.lower_bound_s,
            );
            assert!(
                data_bound_s <= s.frame_time_s,
                "{what}: the data bound {data_bound_s} beats the frame {}",
                s.frame_time_s
            );
            assert_eq!(
                s.data_efficiency,
                Some(data_bound_s / s.frame_time_s),
                "{what}"
            );
            let mut total = BlockWork::default();
            for w in BlockWork::per_block(&result.run.metrics.job_samples, s.blocks) {
                total += w;
            }
            let work = result.run.stats.work;
            assert_eq!(
                (total.jobs, total.rays, total.nodes, total.triangles),
                (s.jobs, work.rays, work.nodes, work.triangles),
                "{what}"
            );
        }
    }
}
