//! Faults survived: every registered policy, with the workstation's fastest GPU lost mid-frame,
//! one node of cluster8h lost mid-frame, and a link slowed, renders the fault-free image bit
//! for bit and loses no ray (the engine checks that every ray created finished or was given
//! up to the fault, on every run). A frame that loses every device, or names what the
//! platform does not have, fails with an error that says so.

use harness::faults::{FaultSchedule, fastest_gpu};
use harness::run::{RunRequest, RunResult, run_with_blocks};
use harness::scale::Knobs;
use harness::tracer::shading::RenderSettings;
use scenes::{BlockSet, Scene, Subdivision};
use schedulers::dcg::Placement;
use schedulers::platform::{Overrides, Platform, SceneSize};
use schedulers::registry::POLICIES;

use crate::common::scene;

const SETTINGS: RenderSettings = RenderSettings {
    width: 24,
    height: 24,
    spp: 2,
    max_depth: 4,
    seed: 5,
};
const BLOCKS: usize = 16;

fn run(scene: &Scene, blocks: &BlockSet, platform: &str, policy: &str, faults: &str) -> RunResult {
    run_as(
        scene,
        blocks,
        RunRequest::new(SETTINGS, BLOCKS, platform, policy),
        faults,
    )
}

/// Runs `request` with the faults of `faults` (none when empty).
fn run_as(scene: &Scene, blocks: &BlockSet, request: RunRequest, faults: &str) -> RunResult {
    let request = RunRequest {
        faults: (!faults.is_empty()).then(|| FaultSchedule::parse(faults).unwrap()),
        ..request
    };
    run_with_blocks(scene, blocks, &request, 0.0).unwrap_or_else(|e| {
        panic!(
            "{} on {} with `{faults}`: {e}",
            request.scheduler, request.platform
        )
    })
}

/// Runs every policy fault-free and with each schedule; returns the rays and contributions
/// the faults lost over all runs.
fn survives(platform: &str, schedules: &[String]) -> u64 {
    let atrium = scene("atrium", 6_000);
    let blocks = BlockSet::build(&atrium, BLOCKS, Subdivision::KdTree).unwrap();
    let mut lost = 0;
    for policy in POLICIES.iter().map(|p| p.name) {
        let clean = run(&atrium, &blocks, platform, policy, "");
        assert!(
            clean.summary.faults.is_none(),
            "no schedule, no fault section"
        );
        for schedule in schedules {
            let faulty = run(&atrium, &blocks, platform, policy, schedule);
            let s = &faulty.summary;
            assert_eq!(
                s.image_hash, clean.summary.image_hash,
                "{policy} on {platform} with `{schedule}` changed the image"
            );
            let f = s.faults.as_ref().expect("a fault section");
            assert_eq!(f.schedule, *schedule);
            let given_up = f.recovery.given_up();
            assert_eq!(
                s.rays_created,
                s.rays_finished + given_up.radiance + given_up.shadow,
                "{policy}: every ray finished or was given up to the fault"
            );
            lost += f.recovery.radiance_lost + f.recovery.shadow_lost + f.recovery.deposits_lost;
            assert!(
                f.recovery.deposits_recovered <= f.recovery.deposits_lost,
                "{policy}: more contributions made again than lost"
            );
        }
    }
    lost
}

#[test]
fn every_policy_survives_losing_the_fastest_gpu_and_a_slow_disk() {
    let platform = Platform::load("workstation")
        .unwrap()
        .instantiate(
            None,
            SceneSize {
                total_bytes: 1 << 20,
                largest_block: 1 << 16,
            },
            &Overrides::default(),
        )
        .unwrap();
    let gpu = fastest_gpu(&platform, 1.0).expect("the workstation has GPUs");
    let lost = survives(
        "workstation",
        &[
            format!("device {gpu} @ 50%"),
            "slow ws/disk->ws/main x8 @ 10%..60%".to_owned(),
        ],
    );
    assert!(lost > 0, "the faults lost nothing: the test shows nothing");
}

#[test]
fn every_policy_survives_losing_a_node_of_cluster8h() {
    let lost = survives(
        "cluster8h",
        &[
            "node a3 @ 50%".to_owned(),
            "device b/titan @ 30%; node c @ 70%".to_owned(),
        ],
    );
    assert!(lost > 0, "the faults lost nothing: the test shows nothing");
}

#[test]
fn every_policy_survives_a_lost_cpu_faults_at_one_instant_and_a_device_lost_twice() {
    let lost = survives(
        "cluster8h",
        &[
            "device a1/cpu @ 50%".to_owned(),
            "device a2/titan @ 40%; device a3/cpu @ 40%; node b @ 40%".to_owned(),
            "device a1/titan @ 30%; device a1/titan @ 60%".to_owned(),
        ],
    );
    assert!(lost > 0, "the faults lost nothing: the test shows nothing");
}

/// Runs every policy on `platform` as `with` changes its request, fault-free and with
/// `schedule`: the images must be equal.
fn same_image_with(platform: &str, schedule: &str, with: impl Fn(RunRequest) -> RunRequest) {
    let atrium = scene("atrium", 6_000);
    let blocks = BlockSet::build(&atrium, BLOCKS, Subdivision::KdTree).unwrap();
    for policy in POLICIES.iter().map(|p| p.name) {
        let request = with(RunRequest::new(SETTINGS, BLOCKS, platform, policy));
        let clean = run_as(&atrium, &blocks, request.clone(), "");
        let faulty = run_as(&atrium, &blocks, request, schedule);
        assert_eq!(
            faulty.summary.image_hash, clean.summary.image_hash,
            "{policy} on {platform} with `{schedule}` changed the image"
        );
        assert_eq!(
            faulty.summary.pass_end_s.len(),
            clean.summary.pass_end_s.len()
        );
    }
}

#[test]
fn blocks_whose_only_home_is_lost_keep_their_last_copy_or_the_frame_says_so() {
    // Blocks dealt over the disks: a node's blocks live on its disk alone. Those a cache still
    // holds are kept there; the frame fails, naming the block, when one has no copy left.
    let atrium = scene("atrium", 6_000);
    let blocks = BlockSet::build(&atrium, BLOCKS, Subdivision::KdTree).unwrap();
    let spread = |policy| RunRequest {
        overrides: Overrides {
            placement: Some(Placement::Spread),
            ..Overrides::default()
        },
        ..RunRequest::new(SETTINGS, BLOCKS, "cluster8h", policy)
    };
    for policy in POLICIES.iter().map(|p| p.name) {
        let clean = run_as(&atrium, &blocks, spread(policy), "");
        let request = RunRequest {
            faults: Some(FaultSchedule::parse("node a3 @ 50%").unwrap()),
            ..spread(policy)
        };
        match run_with_blocks(&atrium, &blocks, &request, 0.0) {
            Ok(faulty) => assert_eq!(
                faulty.summary.image_hash, clean.summary.image_hash,
                "{policy}: the image changed"
            ),
            Err(e) => assert!(e.to_string().contains("no copy of block"), "{policy}: {e}"),
        }
    }
}

#[test]
fn weighted_rays_and_progressive_passes_survive_a_lost_gpu() {
    same_image_with("workstation", "device fastest-gpu @ 50%", |r| RunRequest {
        knobs: Knobs {
            ray_weight: 4,
            ..Knobs::default()
        },
        ..r
    });
    same_image_with("workstation", "device fastest-gpu @ 50%", |r| RunRequest {
        progressive: true,
        ..r
    });
}

#[test]
fn a_fault_after_the_frame_changes_nothing() {
    let atrium = scene("atrium", 6_000);
    let blocks = BlockSet::build(&atrium, BLOCKS, Subdivision::KdTree).unwrap();
    for policy in POLICIES.iter().map(|p| p.name) {
        let clean = run(&atrium, &blocks, "workstation", policy, "");
        let after = format!("device fastest-gpu @ {}s", clean.summary.frame_time_s * 2.0);
        let late = run(&atrium, &blocks, "workstation", policy, &after);
        assert_eq!(
            late.summary.frame_time_s, clean.summary.frame_time_s,
            "{policy}"
        );
        assert_eq!(
            late.summary.image_hash, clean.summary.image_hash,
            "{policy}"
        );
        assert_eq!(late.summary.faults.unwrap().recovery.faults, 0, "{policy}");
    }
}

#[test]
fn a_loss_during_the_compose_is_traced_again_and_composed_again() {
    let atrium = scene("atrium", 6_000);
    let blocks = BlockSet::build(&atrium, BLOCKS, Subdivision::KdTree).unwrap();
    let mut lost = 0;
    for (platform, what) in [
        ("workstation", "device fastest-gpu"),
        ("cluster8h", "node a3"),
    ] {
        for policy in POLICIES.iter().map(|p| p.name) {
            let clean = run(&atrium, &blocks, platform, policy, "");
            let s = &clean.summary;
            assert!(
                s.compose_s > 0.0,
                "{policy} on {platform}: a compose to fault in"
            );
            // Halfway through the framebuffers' trip to the client.
            let at = s.frame_time_s - s.compose_s / 2.0;
            let schedule = format!("{what} @ {at}s");
            let faulty = run(&atrium, &blocks, platform, policy, &schedule);
            assert_eq!(
                faulty.summary.image_hash, s.image_hash,
                "{policy} on {platform} with `{schedule}` changed the image"
            );
            lost += faulty.summary.faults.unwrap().recovery.deposits_lost;
        }
    }
    assert!(
        lost > 0,
        "no framebuffer was lost on its way: the test shows nothing"
    );
}

#[test]
fn a_frame_with_no_device_left_fails_and_names_the_fault() {
    let atrium = scene("atrium", 2_000);
    let blocks = BlockSet::build(&atrium, 4, Subdivision::KdTree).unwrap();
    let request = RunRequest {
        faults: Some(FaultSchedule::parse("device serial/cpu @ 10%").unwrap()),
        ..RunRequest::new(SETTINGS, 4, "serial", "gmb")
    };
    let error = run_with_blocks(&atrium, &blocks, &request, 0.0)
        .unwrap_err()
        .to_string();
    assert!(error.contains("no device is left"), "{error}");
    for (schedule, says) in [
        ("device ws/gtx999 @ 10%", "no device `ws/gtx999`"),
        ("node ws @ 1ms", "client"),
        ("slow ws/main->ws/disk x2 @ 1ms..2ms", "no channel"),
    ] {
        let request = RunRequest {
            faults: Some(FaultSchedule::parse(schedule).unwrap()),
            ..RunRequest::new(SETTINGS, 4, "workstation", "gmb")
        };
        let error = run_with_blocks(&atrium, &blocks, &request, 0.0).unwrap_err();
        assert_eq!(error.exit_code(), 2, "{schedule}: {error}");
        assert!(error.to_string().contains(says), "{schedule}: {error}");
    }
}

/// A hop between memories a first fault left alone lands for no plan (an orphan); a second
/// fault that loses its memory makes its landing moot, and the frame neither waits for it
/// nor counts it twice (the whole-run suite found the case; in a build with overflow checks
/// the landing's count went below zero).
#[test]
fn an_orphan_hop_whose_memory_a_second_fault_loses_lands_for_nothing() {
    let platform = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/integration/platforms/orphan-then-lost.toml"
    );
    // The scene as `harness run --scene atrium --triangles 10000` loads it.
    let options = scenes::catalog::SceneOptions {
        triangles: Some(10_000),
        scene_seed: 1,
        kitchen: None,
    };
    let atrium = scenes::catalog::load_scene("atrium", &options).unwrap();
    let blocks = BlockSet::build(&atrium, 4, Subdivision::KdTree).unwrap();
    let settings = harness::tracer::shading::RenderSettings {
        width: 2,
        height: 3,
        spp: 1,
        max_depth: 3,
        seed: 0,
    };
    let request = RunRequest {
        knobs: harness::scale::Knobs {
            block_scale: 1000.0,
            ..Default::default()
        },
        ..RunRequest::new(settings, 4, platform, "work-queue")
    };
    let clean = run_as(&atrium, &blocks, request.clone(), "");
    let faulty = run_as(
        &atrium,
        &blocks,
        request,
        "device n0/c0 @ 88%; device n0/g0 @ 89%",
    );
    // Every run checks its ray ledger; the image is the fault-free one.
    assert_eq!(faulty.summary.image_hash, clean.summary.image_hash);
}

/// A scene as the whole-run suite loads it: 10 000 triangles where it takes a count, seed 1.
fn suite_scene(name: &str) -> Scene {
    let options = scenes::catalog::SceneOptions {
        triangles: Some(10_000),
        scene_seed: 1,
        kitchen: None,
    };
    scenes::catalog::load_scene(name, &options).unwrap()
}

/// Runs `scene` (as [`suite_scene`] loads it) cut in `blocks` with
/// `policy` on the platform file `platform` of tests/integration/platforms/ fault-free and
/// with `faults`, and checks that both finish with the same image: the shape of a case the
/// whole-run suite found stalling. Returns the faulty run's jobs the engine reassigned.
fn finishes_as_fault_free(
    scene: &str,
    platform: &str,
    policy: &str,
    blocks: usize,
    settings: RenderSettings,
    request: impl Fn(RunRequest) -> RunRequest,
    faults: &str,
) -> u64 {
    let platform = format!(
        "{}/integration/platforms/{platform}",
        env!("CARGO_MANIFEST_DIR")
    );
    let scene = suite_scene(scene);
    let set = BlockSet::build(&scene, blocks, Subdivision::KdTree).unwrap();
    let request = request(RunRequest::new(settings, blocks, &platform, policy));
    let clean = run_as(&scene, &set, request.clone(), "");
    let faulty = run_as(&scene, &set, request, faults);
    assert_eq!(faulty.summary.image_hash, clean.summary.image_hash);
    let faults = faulty
        .summary
        .faults
        .expect("a run with faults reports them");
    faults.recovery.jobs_reassigned
}

/// A node lost with the only home of a block leaves its last copy pinned on a GPU of one
/// block's memory, where a job planned on that GPU needs room for another block: the last copy
/// moves out to the GPU's main memory and the frame finishes (the whole-run suite found the
/// case; before, the run stalled with the job waiting for room nothing would free).
#[test]
fn a_last_copy_that_fills_a_small_gpu_moves_out_of_its_jobs_way() {
    let settings = RenderSettings {
        width: 3,
        height: 6,
        spp: 1,
        max_depth: 4,
        seed: 1,
    };
    let request = |r: RunRequest| RunRequest {
        noise: 0.3,
        knobs: Knobs {
            block_scale: 10.0,
            ..Default::default()
        },
        overrides: Overrides {
            placement: Some(Placement::Spread),
            ..Default::default()
        },
        ..r
    };
    let reassigned = finishes_as_fault_free(
        "atrium",
        "last-copy-on-a-small-gpu.toml",
        "work-queue",
        3,
        settings,
        request,
        "node n1 @ 24%",
    );
    assert_eq!(reassigned, 0, "the policy had its way in every decision");
}

/// The node with the only disk is lost, and the last copy of a block is kept on a main memory
/// of one block (the first memory that held it), where a CPU's job needs room for the other
/// block, while a larger main memory holds a copy of the kept block too: that copy is kept
/// instead and the frame finishes (the whole-run suite found the case; before, it stalled).
#[test]
fn a_last_copy_kept_in_a_jobs_way_is_kept_on_another_copy_instead() {
    let settings = RenderSettings {
        width: 5,
        height: 4,
        spp: 1,
        max_depth: 2,
        seed: 2,
    };
    let request = |r: RunRequest| RunRequest {
        pages: true,
        overrides: Overrides {
            placement: Some(Placement::EveryDisk),
            ..Default::default()
        },
        ..r
    };
    let reassigned = finishes_as_fault_free(
        "atrium",
        "last-copy-in-a-small-main-memory.toml",
        "gmb-predict(ties=within)",
        2,
        settings,
        request,
        "node n1 @ 86%; device n2/g0 @ 0s",
    );
    assert_eq!(reassigned, 0, "the policy had its way in every decision");
}

/// The node with half the disks is lost, and the last copies of its blocks are kept on the
/// other node's main memory (two blocks) and GPU (one and a half): a job the policy planned on
/// that GPU for another block can never have the room, since its block must pass through the
/// full main memory, while the node's CPUs hold that block. The engine gives the job to a CPU
/// and the frame finishes (the whole-run suite found the case; before, it stalled).
#[test]
fn a_job_no_room_will_ever_take_goes_to_a_device_that_holds_its_block() {
    let settings = RenderSettings {
        width: 4,
        height: 2,
        spp: 2,
        max_depth: 2,
        seed: 0,
    };
    let request = |r: RunRequest| RunRequest {
        progressive: true,
        knobs: Knobs {
            block_scale: 10.0,
            setup_scale: 20.0,
            ..Default::default()
        },
        overrides: Overrides {
            placement: Some(Placement::Spread),
            ..Default::default()
        },
        ..r
    };
    let reassigned = finishes_as_fault_free(
        "cornell",
        "kept-copies-fill-a-gpus-way.toml",
        "greedy-locality",
        4,
        settings,
        request,
        "node n1 @ 54%",
    );
    assert_eq!(reassigned, 1);
}

/// Node n3 is lost with the disk copies of a block whose last copy is kept on a GPU of n2,
/// whose jobs on other blocks then never have room; n2 has no CPU, so no device's memory
/// holds their blocks, but n2's other GPU has room no kept copy fills: the engine gives the
/// jobs there (more than once as the kept copies move the wait) and the frame finishes (the
/// whole-run suite found the case; before, it stalled).
#[test]
fn a_job_no_room_will_ever_take_goes_to_a_device_with_room() {
    let settings = RenderSettings {
        width: 2,
        height: 2,
        spp: 1,
        max_depth: 1,
        seed: 0,
    };
    let request = |r: RunRequest| RunRequest {
        pages: true,
        overrides: Overrides {
            placement: Some(Placement::Spread),
            ..Default::default()
        },
        ..r
    };
    let reassigned = finishes_as_fault_free(
        "cornell",
        "kept-copy-on-a-gpu-beside-a-free-one.toml",
        "work-queue",
        3,
        settings,
        request,
        "node n3 @ 1%",
    );
    assert!(reassigned > 0);
}

/// Node n1 is lost with the only disk copy of block 1, whose last copy is then kept on the
/// only device left, a GPU of one block's memory, behind a main memory of one and a half: the
/// GPU can never have block 0 beside it, nor the main memory the kept copy beside block 0 on
/// its way. The run fails as lost, naming why, instead of stalling (the whole-run suite found
/// the case).
#[test]
fn a_frame_whose_kept_copies_fill_the_last_devices_room_fails_as_lost() {
    let platform = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/integration/platforms/one-device-left-full-of-kept-copies.toml"
    );
    let cornell = suite_scene("cornell");
    let blocks = BlockSet::build(&cornell, 2, Subdivision::KdTree).unwrap();
    let settings = RenderSettings {
        width: 2,
        height: 2,
        spp: 1,
        max_depth: 2,
        seed: 0,
    };
    let request = RunRequest {
        pages: true,
        progressive: true,
        noise: 0.3,
        knobs: Knobs {
            block_scale: 10.0,
            setup_scale: 20.0,
            ..Default::default()
        },
        overrides: Overrides {
            placement: Some(Placement::Spread),
            ..Default::default()
        },
        faults: Some(
            FaultSchedule::parse("slow n0/disk->n0/main x100.0 @ 13%..29%; node n1 @ 48%").unwrap(),
        ),
        ..RunRequest::new(settings, 2, platform, "work-queue")
    };
    let Err(error) = run_with_blocks(&cornell, &blocks, &request, 0.0) else {
        panic!("the frame cannot finish");
    };
    let message = error.to_string();
    assert!(
        message.contains("n0/g0, the only device left, needs room on n0/g0 for block 0")
            && message.contains("the memories left cannot finish the frame"),
        "{message}"
    );
}
