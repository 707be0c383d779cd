//! The simulated engine: it renders the image of `harness render --blocks B` on every shipped
//! platform and composition, loses no ray, repeats itself byte for byte, and survives memory
//! pressure by evicting and reloading.

use harness::render::RenderRequest;
use harness::run::{RunRequest, RunResult, run_scene};
use harness::tracer::shading::RenderSettings;
use scenes::{Scene, Subdivision};
use schedulers::platform::{Capacity, Overrides, Platform, SHIPPED};

use crate::common::scene;

const SETTINGS: RenderSettings = RenderSettings {
    width: 16,
    height: 16,
    spp: 2,
    max_depth: 4,
    seed: 9,
};
const BLOCKS: usize = 12;

fn request(platform: &str, composition: Option<String>, overrides: Overrides) -> RunRequest {
    RunRequest {
        composition,
        overrides,
        threads: Some(2),
        ..RunRequest::new(SETTINGS, BLOCKS, platform, "work-queue")
    }
}

fn blocked_render_hash(name: &str, triangles: usize) -> String {
    let request = RenderRequest {
        settings: SETTINGS,
        blocks: Some(BLOCKS),
        subdivision: Subdivision::KdTree,
        threads: Some(2),
        kernel: Default::default(),
    };
    harness::render::render_scene(&scene(name, triangles), &request, 0.0)
        .unwrap()
        .summary
        .image_hash
}

fn check_run(result: &RunResult, expected_hash: &str, what: &str) {
    let s = &result.summary;
    assert_eq!(s.rays_created, s.rays_finished, "{what}: rays lost");
    assert_eq!(
        s.image_hash, expected_hash,
        "{what}: not the image of harness render --blocks"
    );
    assert!(s.frame_time_s > 0.0 && s.jobs > 0, "{what}");
}

#[test]
fn every_platform_and_composition_renders_the_blocked_image() {
    let cornell = scene("cornell", 0);
    let expected = blocked_render_hash("cornell", 0);
    for (name, _) in SHIPPED {
        for composition in Platform::load(name).unwrap().compositions() {
            let result = run_scene(
                &cornell,
                &request(name, Some(composition.clone()), Overrides::default()),
            )
            .unwrap();
            check_run(&result, &expected, &format!("{name}/{composition}"));
        }
    }
}

#[test]
fn the_same_inputs_give_the_same_summary_wall_clock_aside() {
    let atrium = scene("atrium", 10_000);
    let runs: Vec<serde_json::Value> = (0..2)
        .map(|_| {
            let mut r = request("cluster4a", None, Overrides::default());
            r.noise = 0.2;
            let mut json = serde_json::to_value(&run_scene(&atrium, &r).unwrap().summary).unwrap();
            json.as_object_mut()
                .unwrap()
                .retain(|k, _| !harness::cost::measured_here(k));
            json
        })
        .collect();
    assert_eq!(runs[0], runs[1]);
}

#[test]
fn memory_pressure_evicts_reloads_and_renders_the_same_image() {
    let atrium = scene("atrium", 10_000);
    let expected = blocked_render_hash("atrium", 10_000);
    for gpu_blocks in [1.0, 2.0] {
        let overrides = Overrides {
            gpu_memory: Some(Capacity::blocks(gpu_blocks)),
            main_memory: Some(Capacity::blocks(3.0)),
            ..Overrides::default()
        };
        let result = run_scene(
            &atrium,
            &request("workstation", Some("2cpu+4gpu".into()), overrides),
        )
        .unwrap();
        check_run(
            &result,
            &expected,
            &format!("{gpu_blocks} blocks of GPU memory"),
        );
        let s = &result.summary;
        assert!(
            s.evictions > 0,
            "memories of {gpu_blocks} blocks must evict"
        );
        let blocks = scenes::BlockSet::build(&atrium, BLOCKS, Subdivision::KdTree).unwrap();
        let largest = blocks.blocks.iter().map(|b| b.byte_size()).max().unwrap();
        for (memory, &peak) in &s.peak_resident_bytes {
            let capacity = if memory == "ws/main" { 3.0 } else { gpu_blocks } * largest as f64;
            assert!(
                peak > 0 && peak as f64 <= capacity,
                "{memory}: peak {peak} bytes, capacity {capacity}"
            );
        }
    }
}

/// A policy that breaks the contract in a chosen way.
struct Broken(fn(&schedulers::SchedulerView) -> Vec<schedulers::DevicePlan>);

impl schedulers::Scheduler for Broken {
    fn schedule(&mut self, view: &schedulers::SchedulerView) -> Vec<schedulers::DevicePlan> {
        (self.0)(view)
    }
}

/// Simulates `scene` cut into `blocks` blocks on a workstation composition with `policy`.
fn simulate_policy(
    scene: &Scene,
    blocks: usize,
    composition: &str,
    overrides: &Overrides,
    policy: Box<dyn schedulers::Scheduler>,
) -> Result<harness::tracer::workload::FrameRun, harness::HarnessError> {
    let blocks = scenes::BlockSet::build(scene, blocks, Subdivision::KdTree).unwrap();
    let size = schedulers::platform::SceneSize {
        total_bytes: blocks.total_bytes(),
        largest_block: blocks.blocks.iter().map(|b| b.byte_size()).max().unwrap(),
    };
    let instance = Platform::load("workstation")
        .unwrap()
        .instantiate(Some(composition), size, overrides)
        .unwrap();
    let lights = scenes::LightSet::new(scene);
    let shading = harness::tracer::shading::ShadingContext::new(scene, &lights, SETTINGS);
    let ctx = harness::tracer::jobs::JobContext {
        blocks: &blocks,
        shading,
        kernel: &kernels::CpuKernel,
    };
    let setup = engine::EngineSetup {
        workload: &ctx,
        platform: &instance,
        scheduler: policy,
        record_spans: false,
        block_bytes: harness::run::wire_bytes(&blocks, false),
        progressive: false,
        ray_weight: 1,
        faults: None,
        wire: Default::default(),
        progress: None,
    };
    Ok(engine::simulate(setup, &|_| 1.0)?)
}

fn simulate_with(
    policy: Broken,
) -> Result<harness::tracer::workload::FrameRun, harness::HarnessError> {
    simulate_policy(
        &scene("cornell", 0),
        4,
        "2cpu+1gpu",
        &Overrides::default(),
        Box::new(policy),
    )
}

#[test]
fn a_policy_that_never_assigns_fails_the_run_loudly() {
    let error = simulate_with(Broken(|_| Vec::new())).unwrap_err();
    assert!(matches!(error, harness::HarnessError::Engine(_)), "{error}");
    assert!(error.to_string().contains("stalled"), "{error}");
}

#[test]
fn a_policy_that_breaks_the_contract_is_refused() {
    // Assigns the GPU a job with no transfers, although its block is only on disk.
    let error = simulate_with(Broken(|view| {
        let job = view.pending[0].id;
        vec![schedulers::DevicePlan::new(
            schedulers::DeviceId(2),
            vec![schedulers::Assignment {
                job,
                transfers: vec![],
            }],
        )]
    }))
    .unwrap_err();
    assert!(
        matches!(error, harness::HarnessError::Scheduler(_)),
        "{error}"
    );
}

/// A policy that plans every waiting job at once, round-robin over the devices, several per
/// device: the later ones prefetch while the first runs.
struct PlanEverything;

impl schedulers::Scheduler for PlanEverything {
    fn schedule(&mut self, view: &schedulers::SchedulerView) -> Vec<schedulers::DevicePlan> {
        let devices = view.dcg.devices.len();
        let mut plans: Vec<schedulers::DevicePlan> = (0..devices)
            .map(|d| schedulers::DevicePlan::new(schedulers::DeviceId(d as u32), Vec::new()))
            .collect();
        for (i, job) in view.pending.iter().chain(view.planned_jobs).enumerate() {
            let device = schedulers::DeviceId((i % devices) as u32);
            let transfers = schedulers::scheduler::fetch_on_demand(view, device, job);
            plans[i % devices].jobs.push(schedulers::Assignment {
                job: job.id,
                transfers,
            });
        }
        plans
    }
}

#[test]
fn plans_of_several_jobs_per_device_survive_memories_of_one_block() {
    let atrium = scene("atrium", 10_000);
    let expected = blocked_render_hash("atrium", 10_000);
    for gpu_blocks in [1.0, 2.0] {
        let overrides = Overrides {
            gpu_memory: Some(Capacity::blocks(gpu_blocks)),
            main_memory: Some(Capacity::blocks(2.0)),
            ..Overrides::default()
        };
        let run = simulate_policy(
            &atrium,
            BLOCKS,
            "2cpu+4gpu",
            &overrides,
            Box::new(PlanEverything),
        )
        .unwrap();
        assert_eq!(run.film.hash(), expected, "{gpu_blocks} GPU blocks");
        assert!(run.metrics.evictions > 0);
    }
}
