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
            ..Overrides::default()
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

/// Wraps a policy and records every view it is shown that a simulated run could not show:
/// time going back, or an end the model would never give (a medium or device busy forever).
struct Watch {
    inner: Box<dyn schedulers::Scheduler>,
    last: schedulers::SimTime,
    odd: std::sync::Arc<std::sync::Mutex<Vec<String>>>,
}

impl schedulers::Scheduler for Watch {
    fn schedule(&mut self, view: &schedulers::SchedulerView) -> Vec<schedulers::DevicePlan> {
        let never = schedulers::SimTime::NEVER;
        let mut odd = self.odd.lock().unwrap();
        if view.now < self.last {
            odd.push(format!("time went back from {} to {}", self.last, view.now));
        }
        self.last = view.now;
        if view.media_busy_until.contains(&never) {
            odd.push(format!("a medium is busy forever at {}", view.now));
        }
        if view
            .devices
            .iter()
            .any(|d| d.running_until == never || d.busy_until == never)
        {
            odd.push(format!("a device is busy forever at {}", view.now));
        }
        drop(odd);
        self.inner.schedule(view)
    }

    fn job_finished(
        &mut self,
        job: &schedulers::PendingJob,
        device: schedulers::DeviceId,
        outputs: &[(schedulers::JobKind, schedulers::BlockId, u64)],
    ) {
        self.inner.job_finished(job, device, outputs);
    }
}

#[test]
fn a_policy_sees_the_same_kind_of_view_live() {
    use engine::EngineSetup;
    use harness::live::{LiveSetup, run_live};
    let atrium = scene("atrium", 6_000);
    let dir = tempfile::tempdir().unwrap();
    let blocks = scenes::BlockSet::build(&atrium, BLOCKS, scenes::Subdivision::KdTree).unwrap();
    let bytes = harness::run::wire_bytes(&blocks, false);
    let size = schedulers::platform::SceneSize {
        total_bytes: bytes.iter().sum(),
        largest_block: bytes.iter().copied().max().unwrap(),
    };
    let request = request("2cpu", "gmb", Mode::Live, dir.path());
    let instance = schedulers::platform::Platform::load("local")
        .unwrap()
        .instantiate(Some("2cpu"), size, &request.overrides)
        .unwrap();
    let lights = scenes::LightSet::new(&atrium);
    let shading = harness::tracer::shading::ShadingContext::new(&atrium, &lights, SETTINGS);
    let (store, _) = scenes::blocks::BlockStore::open(dir.path(), &blocks).unwrap();
    let odd = std::sync::Arc::default();
    let ctx = harness::tracer::jobs::JobContext {
        blocks: &blocks,
        shading,
        kernel: &kernels::CpuKernel,
    };
    let setup = EngineSetup {
        workload: &ctx,
        platform: &instance,
        scheduler: Box::new(Watch {
            inner: schedulers::registry::build("gmb").unwrap(),
            last: schedulers::SimTime::ZERO,
            odd: std::sync::Arc::clone(&odd),
        }),
        record_spans: false,
        block_bytes: bytes,
        progressive: false,
        ray_weight: 1,
        faults: None,
        wire: Default::default(),
        progress: None,
    };
    let live = LiveSetup {
        store: &store,
        gpu: None,
    };
    let run = run_live(setup, live).expect("live run");
    assert!(run.metrics.evictions > 0, "the run was out of core");
    let odd = odd.lock().unwrap();
    assert!(odd.is_empty(), "views a simulated run never shows: {odd:?}");
}
