//! The engine driven by a synthetic workload, with no scene and no path tracer: rays that hop
//! from block to block by a hash of their id, cast one shadow ray each, and deposit a known
//! value when they end. Whatever the policy and the memories, every ray must finish once and
//! the image must be the one the rays' rules give.

mod support;

use engine::{EngineSetup, Fault, FaultPlan, Run, Wire};
use schedulers::platform::{Capacity, Overrides, Platform, SceneSize};
use schedulers::registry::POLICIES;
use schedulers::{
    Assignment, Calls, DeviceId, DevicePlan, Scheduler, SchedulerView, scheduler::fetch_on_demand,
};
use support::{BLOCK_BYTES, BLOCKS, Walk, kept_plans};

/// Returns workstation/2cpu+4gpu with the memory overrides, sized for the walk's blocks.
fn workstation(overrides: &Overrides) -> schedulers::platform::PlatformInstance {
    let size = SceneSize {
        total_bytes: BLOCK_BYTES * BLOCKS as u64,
        largest_block: BLOCK_BYTES,
    };
    Platform::load("workstation")
        .unwrap()
        .instantiate(Some("2cpu+4gpu"), size, overrides)
        .unwrap()
}

/// Runs `walk` on workstation/2cpu+4gpu with `scheduler` and the memory overrides.
fn run(walk: &Walk, scheduler: Box<dyn Scheduler>, overrides: &Overrides) -> Run<Walk> {
    run_on(walk, scheduler, &workstation(overrides), None)
}

/// Runs `walk` on `platform` with `scheduler` and the faults of `plan`.
fn run_on(
    walk: &Walk,
    scheduler: Box<dyn Scheduler>,
    platform: &schedulers::platform::PlatformInstance,
    faults: Option<&FaultPlan>,
) -> Run<Walk> {
    run_wired(walk, scheduler, platform, faults, Wire::default())
}

/// Runs `walk` as [`run_on`] does, its rays and framebuffers weighing `wire` on the wire.
fn run_wired(
    walk: &Walk,
    scheduler: Box<dyn Scheduler>,
    platform: &schedulers::platform::PlatformInstance,
    faults: Option<&FaultPlan>,
    wire: Wire,
) -> Run<Walk> {
    let setup = EngineSetup {
        workload: walk,
        platform,
        scheduler,
        record_spans: false,
        block_bytes: vec![BLOCK_BYTES; BLOCKS],
        progressive: false,
        ray_weight: 1,
        faults,
        wire,
        progress: None,
    };
    engine::simulate(setup, &|_| 1.0).expect("the run finishes")
}

/// A similar frame whose queues are exactly 1/L of the large frame's (every route walked by
/// L times fewer paths) is the large frame's schedule in time units of 1/L: the same jobs,
/// the same bytes moved, L times less time. This is the argument of similar frames without
/// the statistics of small queues, which is what the `similarity` experiment measures.
#[test]
fn a_frame_with_every_queue_cut_l_fold_and_its_fixed_costs_divided_is_the_schedule_in_units_of_1_over_l()
 {
    const L: u32 = 4;
    let large = Walk {
        paths: 2000 * L,
        hops: 5,
        routes: 2000,
    };
    let small = Walk {
        paths: 2000,
        ..large
    };
    let memories = Overrides {
        gpu_memory: Some(Capacity::blocks(2.0)),
        main_memory: Some(Capacity::blocks(3.0)),
        ..Overrides::default()
    };
    let platform = workstation(&memories);
    let mut scaled = platform.clone();
    scaled.divide_fixed_costs(f64::from(L));
    let wire = Wire {
        rays: u64::from(L),
        framebuffers: 1,
    };
    for entry in POLICIES {
        let policy = |scale: f64| schedulers::registry::build_scaled(entry.name, scale).unwrap();
        let truth = run_on(&large, policy(1.0), &platform, None);
        let similar = run_wired(&small, policy(1.0 / f64::from(L)), &scaled, None, wire);
        let error = (similar.frame_time.secs() * f64::from(L) - truth.frame_time.secs()).abs()
            / truth.frame_time.secs();
        assert!(error < 1e-4, "{}: frame time off by {error}", entry.name);
        assert_eq!(similar.metrics.jobs, truth.metrics.jobs, "{}", entry.name);
        assert_eq!(
            similar.metrics.bytes_moved, truth.metrics.bytes_moved,
            "{}",
            entry.name
        );
    }
}

const WALK: Walk = Walk {
    paths: 3000,
    hops: 5,
    routes: 3000,
};

#[test]
fn every_policy_finishes_every_ray_and_gives_the_image_of_the_rules() {
    for entry in POLICIES {
        let policy = schedulers::registry::build(entry.name).unwrap();
        let run = run(&WALK, policy, &Overrides::default());
        assert_eq!(run.film, WALK.expected(), "{}", entry.name);
        assert_eq!(run.stats.created, [3000, 3000], "{}", entry.name);
        assert!(run.metrics.jobs > 0 && run.frame_time.secs() > 0.0);
        check_prefetch_counts(&run, entry.name);
    }
}

#[test]
fn every_policy_recovers_exactly_what_a_lost_gpu_and_a_slow_link_cost() {
    for entry in POLICIES {
        let clean = run(
            &WALK,
            schedulers::registry::build(entry.name).unwrap(),
            &Overrides::default(),
        );
        let platform = workstation(&Overrides::default());
        let mid = schedulers::SimTime::from_secs(clean.frame_time.secs() / 2.0);
        let channel = platform.dcg.channels[0].id;
        let faults = [
            Fault::Slow {
                channel,
                factor: 4.0,
                from: schedulers::SimTime::ZERO,
                until: mid,
            },
            Fault::Device {
                device: DeviceId(5),
                at: mid,
            },
        ];
        let plan = FaultPlan::new(&platform, &faults).unwrap();
        let run = run_on(
            &WALK,
            schedulers::registry::build(entry.name).unwrap(),
            &platform,
            Some(&plan),
        );
        assert_eq!(run.film, WALK.expected(), "{}", entry.name);
        let recovery = run.recovery.expect("a run with faults counts its recovery");
        // The slowdown starts; it ends when the GPU is lost: one step at that instant.
        assert_eq!(recovery.faults, 2, "{}", entry.name);
        assert_eq!(recovery.devices_lost, 1, "{}", entry.name);
        assert!(recovery.deposits_recovered <= recovery.deposits_lost);
        check_prefetch_counts(&run, entry.name);
    }
}

/// Checks that every prefetch issued is accounted for once.
fn check_prefetch_counts(run: &Run<Walk>, what: &str) {
    let p = run.prefetches;
    assert_eq!(
        p.issued,
        p.arrived + p.never_started + p.dropped,
        "{what}: {p:?}"
    );
    assert_eq!(
        p.arrived,
        p.used + p.evicted_unused + p.unused_at_end,
        "{what}: {p:?}"
    );
}

/// Runs every job on device 0 on demand, and prefetches every block to every other device's
/// memory.
struct PrefetchEverywhere;

impl Scheduler for PrefetchEverywhere {
    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let mut plans = AllOnFirst.schedule(view);
        for device in view.dcg.devices.iter().skip(1) {
            let mut plan = DevicePlan::new(device.id, Vec::new());
            for b in 0..BLOCKS as u32 {
                let block = schedulers::BlockId(b);
                if !view.holds_or_awaits(device.memory, block) {
                    let path = schedulers::scheduler::block_fetch_path(
                        view.dcg,
                        view.residency,
                        block,
                        device.memory,
                    );
                    plan.prefetch.push(schedulers::TransferPlan {
                        datum: schedulers::Datum::Block(block),
                        path,
                    });
                }
            }
            plans.push(plan);
        }
        plans
    }
}

#[test]
fn every_prefetch_is_accounted_for_once() {
    let overrides = Overrides {
        gpu_memory: Some(Capacity::blocks(2.0)),
        ..Overrides::default()
    };
    let run = run(&WALK, Box::new(PrefetchEverywhere), &overrides);
    assert_eq!(run.film, WALK.expected());
    let p = run.prefetches;
    // Prefetches evict what no plan holds: on GPU memories of two blocks they evict one
    // another, so some arrive and are evicted unused; every call replaces those that have
    // not left.
    assert!(
        p.arrived > 0 && p.evicted_unused > 0 && p.never_started > 0,
        "{p:?}"
    );
    check_prefetch_counts(&run, "prefetch everywhere");
}

/// Plans every waiting job at once on device 0 alone, several deep.
struct AllOnFirst;

impl Scheduler for AllOnFirst {
    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let device = DeviceId(0);
        let jobs = view
            .pending
            .iter()
            .chain(view.replaceable(device))
            .map(|job| Assignment {
                job: job.id,
                transfers: fetch_on_demand(view, device, job),
            })
            .collect();
        vec![DevicePlan::new(device, jobs)]
    }
}

#[test]
fn plans_are_applied_as_answered() {
    let run = run(&WALK, Box::new(AllOnFirst), &Overrides::default());
    assert_eq!(run.film, WALK.expected());
    assert!(run.metrics.job_samples.iter().all(|s| s.device == 0));
    assert!(run.utilisation[0].1 > 0.0);
    assert!(run.utilisation[1..].iter().all(|(_, u)| *u == 0.0));
}

/// Plans every waiting job round-robin over the devices, several per device.
struct RoundRobin;

impl Scheduler for RoundRobin {
    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let devices = view.dcg.devices.len();
        let mut plans: Vec<DevicePlan> = (0..devices)
            .map(|d| DevicePlan::new(DeviceId(d as u32), Vec::new()))
            .collect();
        for (i, job) in view.pending.iter().chain(view.planned_jobs).enumerate() {
            let device = DeviceId((i % devices) as u32);
            plans[i % devices].jobs.push(Assignment {
                job: job.id,
                transfers: fetch_on_demand(view, device, job),
            });
        }
        plans
    }
}

/// A planning policy that keeps its plans: tops every device up to three planned jobs from
/// the pending ones, round-robin, each job's data fetched ahead over the fastest paths.
struct KeptThreeDeep;

impl Scheduler for KeptThreeDeep {
    fn calls(&self) -> Calls {
        Calls::Ahead { lead_s: 1e-3 }
    }

    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let mut plans = kept_plans(view);
        let mut pending = view.pending.iter();
        'fill: loop {
            let mut placed = false;
            for (d, plan) in plans.iter_mut().enumerate() {
                let depth = view.devices[d].planned.len() + plan.jobs.len();
                if depth >= 3 {
                    continue;
                }
                let Some(job) = pending.next() else {
                    break 'fill;
                };
                plan.jobs.push(Assignment {
                    job: job.id,
                    transfers: fetch_on_demand(view, plan.device, job),
                });
                placed = true;
            }
            if !placed {
                break;
            }
        }
        plans
    }
}

#[test]
fn memories_of_one_block_under_plans_several_deep_evict_and_finish() {
    for blocks in [1.0, 2.0] {
        let overrides = Overrides {
            gpu_memory: Some(Capacity::blocks(blocks)),
            main_memory: Some(Capacity::blocks(blocks)),
            ..Overrides::default()
        };
        for policy in [
            Box::new(RoundRobin) as Box<dyn Scheduler>,
            Box::new(AllOnFirst),
            Box::new(KeptThreeDeep),
            schedulers::registry::build("gmb(horizon_ms=50)").unwrap(),
        ] {
            let run = run(&WALK, policy, &overrides);
            assert_eq!(run.film, WALK.expected(), "{blocks} blocks");
            check_prefetch_counts(&run, "under pressure");
            assert!(run.metrics.evictions > 0, "{blocks} blocks: under pressure");
            assert!(
                run.peak_resident
                    .iter()
                    .all(|(_, b)| *b <= blocks as u64 * BLOCK_BYTES)
            );
        }
    }
}

/// What one call of [`TruthRecorder`] saw of device 0: now, its planned end, the end of its
/// running job plus its planned jobs' TExec, and the latest planned load onto its memory.
type Seen = (f64, f64, f64, Option<f64>);

/// Plans every waiting job on device 0 and keeps its plans; records what each call saw.
struct TruthRecorder {
    seen: std::sync::Arc<std::sync::Mutex<Vec<Seen>>>,
}

impl Scheduler for TruthRecorder {
    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let device = DeviceId(0);
        let memory = view.dcg.device(device).memory;
        let state = &view.devices[0];
        let exec: f64 = view
            .replaceable(device)
            .map(|j| view.timing.exec(device, j.kind, j.block, j.rays))
            .sum();
        let load = view
            .planned_loads
            .iter()
            .filter(|l| l.memory == memory)
            .map(|l| l.arrival.secs())
            .reduce(f64::max);
        self.seen.lock().unwrap().push((
            view.now.secs(),
            state.planned_until.secs(),
            state.running_until.secs() + exec,
            load,
        ));
        let jobs = view
            .pending
            .iter()
            .map(|job| Assignment {
                job: job.id,
                transfers: fetch_on_demand(view, device, job),
            })
            .collect();
        vec![DevicePlan::after_kept(view, device, jobs)]
    }
}

#[test]
fn the_view_places_planned_work_after_its_data() {
    let seen = std::sync::Arc::default();
    let policy = TruthRecorder {
        seen: std::sync::Arc::clone(&seen),
    };
    let run = run(&WALK, Box::new(policy), &Overrides::default());
    assert_eq!(run.film, WALK.expected());
    let seen = seen.lock().unwrap();
    let mut waits = 0;
    for &(now, planned_until, exec_only, load) in seen.iter() {
        // No planned work ends before the data it waits for are there.
        if let Some(load) = load {
            assert!(
                planned_until >= load,
                "{planned_until} before a load at {load}"
            );
        }
        assert!(planned_until >= exec_only.max(now) - 1e-9);
        waits += usize::from(planned_until > exec_only + 1e-9);
    }
    assert!(waits > 0, "some planned work waits for its data");
}
