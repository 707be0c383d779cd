//! The scheduler's own cost: wall time of one decision (one call of
//! [`Scheduler::schedule`](schedulers::Scheduler::schedule) on a fresh instance, built and
//! dropped outside the measurement) for every policy in [`POLICIES`], on synthetic views with
//! no scene.
//!
//! The views are [`schedulers::synthetic`]'s. Three sweeps:
//!
//! - `decision/jobs/{policy}/{n}`: 10, 100, 1 000 and 10 000 pending jobs on 6 devices;
//! - `decision/devices/{policy}/{n}`: 2, 6, 16, 32 and 64 devices with 1 000 pending jobs;
//! - `decision/queued/{policy}/{n}`: 10, 100 and 1 000 pending jobs on the shipped cluster8h
//!   (8 nodes on a LAN, 16 devices) with every medium busy for 0 to 6 ms, as in a run: the
//!   other sweeps' media are free, so queue-aware bounds prune nothing there.
//!
//! `cargo bench -p schedulers --bench decision` (add `-- decision/jobs/work-queue` to run
//! one policy's sweep, or `-- --quick` for a fast pass).

use std::time::Duration;

use criterion::{BatchSize, BenchmarkId, Criterion, criterion_group, criterion_main};
use schedulers::platform::Platform;
use schedulers::registry::POLICIES;
use schedulers::synthetic::Fixture;

/// Pending-job counts of the jobs sweep.
const JOB_COUNTS: [usize; 4] = [10, 100, 1_000, 10_000];
/// Devices of the jobs sweep.
const JOBS_SWEEP_DEVICES: usize = 6;
/// Device counts of the devices sweep.
const DEVICE_COUNTS: [usize; 5] = [2, 6, 16, 32, 64];
/// Pending jobs of the devices sweep.
const DEVICES_SWEEP_JOBS: usize = 1_000;
/// Pending-job counts of the queued sweep.
const QUEUED_JOB_COUNTS: [usize; 3] = [10, 100, 1_000];

/// Measures one decision of every policy on each case of a sweep, as
/// `decision/{sweep}/{policy}/{n}`; `case` turns `n` into its view's fixture. Prints, per
/// case, what one decision answers (plans, jobs assigned, transfers), to read the times
/// against.
fn sweep(c: &mut Criterion, name: &str, counts: &[usize], case: impl Fn(usize) -> Fixture) {
    let fixtures: Vec<(usize, Fixture)> = counts.iter().map(|&n| (n, case(n))).collect();
    for policy in POLICIES {
        let build = || schedulers::registry::build(policy.name).expect("registered");
        let mut group = c.benchmark_group(format!("decision/{name}/{}", policy.name));
        group.sample_size(10);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(1));
        for (n, fixture) in &fixtures {
            let view = fixture.view();
            let plans = build().schedule(&view);
            let assigned: usize = plans.iter().map(|p| p.jobs.len()).sum();
            let transfers: usize = plans
                .iter()
                .flat_map(|p| &p.jobs)
                .map(|a| a.transfers.len())
                .sum();
            println!(
                "decision/{name}/{}/{n}: {} plans, {assigned} jobs, {transfers} transfers",
                policy.name,
                plans.len()
            );
            group.bench_with_input(BenchmarkId::from_parameter(n), &view, |b, view| {
                b.iter_batched_ref(
                    build,
                    |scheduler| scheduler.schedule(view),
                    BatchSize::SmallInput,
                )
            });
        }
        group.finish();
    }
}

/// The three sweeps.
fn bench(c: &mut Criterion) {
    sweep(c, "jobs", &JOB_COUNTS, |n| {
        Fixture::new(JOBS_SWEEP_DEVICES, n)
    });
    sweep(c, "devices", &DEVICE_COUNTS, |n| {
        Fixture::new(n, DEVICES_SWEEP_JOBS)
    });
    let cluster = Platform::load("cluster8h").expect("a shipped platform");
    sweep(c, "queued", &QUEUED_JOB_COUNTS, |n| {
        let mut fixture = Fixture::on(&cluster, n);
        fixture.busy_media();
        fixture
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
