//! The engine's own speed: simulated rays per wall second and events per wall second, for
//! work-queue on the workstation's largest composition with the kitchen (small image, so a
//! sample takes well under a second). The blocks and their BVHs are built once, outside the
//! measurement.
//!
//! `cargo bench -p harness --bench engine`.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use harness::run::{RunRequest, run_with_blocks};
use scenes::BlockSet;

mod support;

fn bench(c: &mut Criterion) {
    let scene = support::kitchen();
    let settings = support::settings(96, 1);
    let request = RunRequest {
        composition: Some("2cpu+4gpu".into()),
        ..RunRequest::new(settings, 64, "workstation", "work-queue")
    };
    let blocks = BlockSet::build(&scene, request.blocks, request.subdivision).unwrap();
    let run = || run_with_blocks(&scene, &blocks, &request, 0.0).unwrap();
    let first = run().summary;
    println!(
        "engine: {} rays, {} events, {} jobs per run; wall {:.3} s, kernels {:.3} s, jobs {:.3} s, scheduler {:.3} s",
        first.rays,
        first.events,
        first.jobs,
        first.wall_s,
        first.kernel_wall_s,
        first.job_wall_s,
        first.scheduler_wall_s
    );
    let mut group = c.benchmark_group("engine/kitchen/workstation/work-queue");
    group.sample_size(10);
    group.throughput(Throughput::Elements(first.rays));
    group.bench_function("simulated rays", |b| b.iter(run));
    group.throughput(Throughput::Elements(first.events));
    group.bench_function("events", |b| b.iter(run));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
