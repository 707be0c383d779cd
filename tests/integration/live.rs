//! Live mode: on this machine's CPU cores (and its wgpu adapter where there is one), with blocks
//! read from files into a main-memory cache held to a budget several times smaller than the
//! scene, every policy renders the simulated image, loses no ray, keeps its budgets, and reads
//! blocks again after evicting them.
//!
//! Without an adapter the GPU composition is skipped and says so, unless `REQUIRE_WGPU=1`.

use harness::mode::Mode;
use harness::run::{RunRequest, RunResult, run_scene};
use harness::tracer::shading::RenderSettings;
use schedulers::platform::{Capacity, Overrides};

use crate::common::scene;

const SETTINGS: RenderSettings = RenderSettings {
    width: 24,
    height: 24,
    spp: 2,
    max_depth: 4,
    seed: 5,
};
const BLOCKS: usize = 16;
/// Main memory holds three blocks of sixteen: the scene is over five times the budget.
const MAIN_BLOCKS: f64 = 3.0;

fn request(composition: &str, scheduler: &str, mode: Mode, dir: &std::path::Path) -> RunRequest {
    RunRequest {
        composition: Some(composition.into()),
        overrides: Overrides {
            gpu_memory: Some(Capacity::blocks(2.0)),
            main_memory: Some(Capacity::blocks(MAIN_BLOCKS)),
            lan_bandwidth_mb_s: None,
        },
        threads: Some(2),
        mode,
        block_dir: Some(dir.to_owned()),
        ..RunRequest::new(SETTINGS, BLOCKS, "local", scheduler)
    }
}

/// Checks a live run against the simulated one of the same configuration.
fn check(live: &RunResult, simulated: &RunResult, what: &str) {
    let (l, s) = (&live.summary, &simulated.summary);
    assert_eq!(l.mode, "live", "{what}");
    assert_eq!(l.rays_created, l.rays_finished, "{what}: rays lost");
    assert_eq!(l.image_hash, s.image_hash, "{what}: live image differs");
    assert_eq!(l.rays, s.rays, "{what}");
    let budget = l.budget_bytes["local/main"];
    assert!(
        l.scene_bytes > 5 * budget,
        "{what}: the scene ({} bytes) is not over five times the budget ({budget})",
        l.scene_bytes
    );
    let measured = l.measured_peak_bytes["main"];
    assert!(measured > 0, "{what}: nothing was read into main memory");
    assert!(
        measured <= budget,
        "{what}: the cache held {measured} bytes, over its budget {budget}"
    );
    assert!(
        l.peak_resident_bytes["local/main"] <= budget,
        "{what}: residency over budget"
    );
    assert!(l.evictions > 0, "{what}: a scene over its budget evicts");
    assert!(
        l.bytes_moved_by_kind["disk"] > l.scene_bytes,
        "{what}: evicted blocks are read again"
    );
    assert!(l.frame_time_s > 0.0, "{what}");
}

#[test]
fn live_runs_render_the_simulated_image_within_their_budgets() {
    let atrium = scene("atrium", 6_000);
    let dir = tempfile::tempdir().unwrap();
    let adapter = kernels::WgpuKernel::new().map(drop);
    let mut compositions = vec!["2cpu"];
    match &adapter {
        Ok(()) => compositions.push("2cpu+gpu"),
        Err(e) => {
            assert!(
                std::env::var("REQUIRE_WGPU").as_deref() != Ok("1"),
                "REQUIRE_WGPU=1 but {e}"
            );
            eprintln!("skipped 2cpu+gpu: {e}");
        }
    }
    for composition in compositions {
        for scheduler in ["work-queue", "gmb"] {
            let what = format!("{composition}/{scheduler}");
            let run = |mode| run_scene(&atrium, &request(composition, scheduler, mode, dir.path()));
            let simulated = run(Mode::Simulate).expect("simulated run");
            let live = run(Mode::Live).unwrap_or_else(|e| panic!("{what}: live run failed: {e}"));
            check(&live, &simulated, &what);
            if composition == "2cpu+gpu" {
                let gpu = live.summary.measured_peak_bytes["gpu"];
                assert!(gpu > 0, "{what}: the adapter held no block");
                assert!(
                    gpu <= live.summary.budget_bytes["local/gpu"],
                    "{what}: GPU budget"
                );
            }
        }
    }
}

#[test]
fn live_mode_refuses_what_this_machine_is_not() {
    let cornell = scene("cornell", 0);
    let dir = tempfile::tempdir().unwrap();
    let mut cluster = request("2cpu", "work-queue", Mode::Live, dir.path());
    cluster.platform = "cluster8h".into();
    cluster.composition = None;
    let e = run_scene(&cornell, &cluster).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(e.to_string().contains("one node"), "{e}");
    let mut noisy = request("2cpu", "work-queue", Mode::Live, dir.path());
    noisy.noise = 0.1;
    let e = run_scene(&cornell, &noisy).unwrap_err();
    assert!(e.to_string().contains("--noise"), "{e}");
}
