//! What a simulated run costs beside an in-core render of the same frame: the kitchen at
//! 512x512, 4 samples, depth 5, rendered in core (one BVH over the scene, path by path) and
//! run simulated on the workstation's 2cpu+4gpu composition with work-queue and with gmb.
//! Between the two, the same frame path by path through the 64 blocks (each ray walks its
//! block list with no queues: the image of the simulated runs), which parts what the blocks
//! cost from what the queues, jobs and engine cost. Blocks and BVHs are built once, outside
//! the measurement. Each case runs inside one rayon pool (all cores), as `harness run` runs
//! a frame: its code on a worker, so that a job's tasks start there rather than being sent to
//! the pool from outside it and waited for, once a job.
//!
//! Before criterion's own cases, the four are run in turn for a few rounds and the ratios of
//! their median wall times printed, so that the ratio comes from one run on a shared machine,
//! and the median of each round's own ratios, which a drift of the machine's speed from round
//! to round moves less; and how many cores each case kept busy (the process's CPU time over
//! its wall), which parts a case's wall into the work it does and the time a core waits.
//!
//! `cargo bench -p harness --bench render_cost`.

use std::time::Instant;

use cpu_time::ProcessTime;
use criterion::{Criterion, criterion_group, criterion_main};
use harness::run::{RunRequest, run_with_blocks};
use harness::tracer::reference::{render_in_core, render_through_blocks};
use harness::tracer::shading::ShadingContext;
use scenes::blocks::SceneBlock;
use scenes::{BlockId, BlockSet, LightSet};

mod support;

/// Rounds of the interleaved ratio measurement.
const ROUNDS: usize = 5;

fn median(mut seconds: Vec<f64>) -> f64 {
    seconds.sort_by(f64::total_cmp);
    seconds[seconds.len() / 2]
}

fn bench(c: &mut Criterion) {
    let scene = support::kitchen();
    let settings = support::settings(512, 4);
    let request = |scheduler: &str| RunRequest {
        composition: Some("2cpu+4gpu".into()),
        ..RunRequest::new(settings, 64, "workstation", scheduler)
    };
    let (work_queue, gmb) = (request("work-queue"), request("gmb"));
    let blocks = BlockSet::build(&scene, work_queue.blocks, work_queue.subdivision).unwrap();
    let all: Vec<u32> = (0..scene.triangles.len() as u32).collect();
    let whole = SceneBlock::build(BlockId(0), &scene, &all);
    let lights = LightSet::new(&scene);
    let shading = ShadingContext::new(&scene, &lights, settings);
    let pool = rayon::ThreadPoolBuilder::new().build().unwrap();
    let render = || pool.install(|| render_in_core(&shading, &whole));
    let through_blocks = || pool.install(|| render_through_blocks(&shading, &blocks));
    let run = |r: &RunRequest| pool.install(|| run_with_blocks(&scene, &blocks, r, 0.0).unwrap());
    // A case's wall time, and the cores it kept busy: the process's CPU time over that wall.
    let mut busy = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    let mut timed = |case: usize, f: &dyn Fn()| {
        let (start, cpu) = (Instant::now(), ProcessTime::now());
        f();
        let wall_s = start.elapsed().as_secs_f64();
        busy[case].push(cpu.elapsed().as_secs_f64() / wall_s);
        wall_s
    };
    let mut times = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    for _ in 0..ROUNDS {
        times[0].push(timed(0, &|| drop(render())));
        times[1].push(timed(1, &|| drop(through_blocks())));
        times[2].push(timed(2, &|| drop(run(&work_queue))));
        times[3].push(timed(3, &|| drop(run(&gmb))));
    }
    // Each round's ratio to its own in-core render: steadier than the ratio of medians where
    // the machine's speed drifts from round to round.
    let paired = |case: usize| {
        median(
            times[case]
                .iter()
                .zip(&times[0])
                .map(|(t, r)| t / r)
                .collect(),
        )
    };
    let (blocks_r, wq_r, gmb_r) = (paired(1), paired(2), paired(3));
    let [render_s, blocks_s, wq_s, gmb_s] = times.map(median);
    println!(
        "render_cost: median of {ROUNDS} rounds: in-core render {render_s:.3} s, through the \
         blocks {blocks_s:.3} s ({:.2}x), simulated work-queue {wq_s:.3} s ({:.2}x; {:.2}x the \
         blocks'), gmb {gmb_s:.3} s ({:.2}x; {:.2}x the blocks')",
        blocks_s / render_s,
        wq_s / render_s,
        wq_s / blocks_s,
        gmb_s / render_s,
        gmb_s / blocks_s
    );
    println!(
        "render_cost: median of the {ROUNDS} rounds' own ratios to the in-core render: through \
         the blocks {blocks_r:.2}x, simulated work-queue {wq_r:.2}x, gmb {gmb_r:.2}x"
    );
    let [render_b, blocks_b, wq_b, gmb_b] = busy.map(median);
    println!(
        "render_cost: cores kept busy (CPU time over wall, median of {ROUNDS} rounds, of {} \
         threads): in-core render {render_b:.2}, through the blocks {blocks_b:.2}, simulated \
         work-queue {wq_b:.2}, gmb {gmb_b:.2}",
        pool.current_num_threads()
    );
    let mut group = c.benchmark_group("render_cost/kitchen-512x512x4");
    group.sample_size(10);
    group.bench_function("in-core render", |b| b.iter(render));
    group.bench_function("through the blocks", |b| b.iter(through_blocks));
    group.bench_function("simulated work-queue", |b| b.iter(|| run(&work_queue)));
    group.bench_function("simulated gmb", |b| b.iter(|| run(&gmb)));
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
