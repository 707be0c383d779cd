//! Rays per second of the CPU kernel on the kitchen: camera rays and diffuse-bounce rays,
//! against the whole scene and as block-local batches (each ray against the first block on
//! its list) for a few block counts, on one thread and on every core. Beside it on the whole
//! scene, on the same rays and BVH and the same thread counts, obvhs's fastest CPU
//! configuration: its CWBVH traversal (`CwBvh::ray_traverse`'s closest-hit loop, uncounted)
//! over its precomputed `RtTriangle`s, compiled for this CPU as ours is
//! ([`kernels::cpu::features`]), so that the ratio of the two is measured in one run; and the
//! same traversal compiled with FMA too (`obvhs-fma`), as `-C target-cpu=native` would build
//! it here, which our kernel leaves out because it changes results.
//!
//! `cargo bench -p kernels --bench cpu_kernel`; criterion prints each case's throughput in
//! elements (rays) per second. `-- blocks=1` runs the whole-scene cases only.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::{UVec2, Vec3A};
use kernels::sample_rays::{block_local, camera_and_bounce_rays};
use kernels::{CpuKernel, IntersectKernel, KernelHit, KernelRay};
use obvhs::ray::Ray;
use obvhs::traverse;
use rayon::prelude::*;
use scenes::cpu_features::on_this_cpu;
use scenes::kitchen::kitchen;
use scenes::{BlockSet, SceneBlock, Subdivision};

const WIDTH: u32 = 256;
const HEIGHT: u32 = 256;

/// Rays per rayon task (one call compiled for this CPU) in obvhs's cases, as in ours.
const RAYS_PER_TASK: usize = 256;

/// obvhs's closest hit of one ray: `CwBvh::ray_traverse`'s loop with `RtTriangle::intersect`,
/// written out with its `traverse!` so that it inlines into [`on_this_cpu`] (the library's
/// function does not). Returns whether the ray hit.
#[inline(always)]
fn obvhs_closest_hit(block: &SceneBlock, ray: &KernelRay) -> bool {
    let bvh = &block.bvh;
    let ray = Ray::new(
        Vec3A::from(ray.origin),
        Vec3A::from(ray.direction),
        ray.tmin,
        ray.tmax,
    );
    let mut traverse_ray = ray;
    let mut state = bvh.new_traversal(ray.direction);
    let mut node;
    traverse!(
        bvh,
        node,
        state,
        node.intersect_ray(&traverse_ray, state.oct_inv4),
        {
            let t = block.intersection[state.primitive_id as usize].intersect(&traverse_ray);
            if t < traverse_ray.tmax {
                traverse_ray.tmax = t;
            }
        }
    );
    traverse_ray.tmax < ray.tmax
}

/// Counts the rays of a batch that hit, in one of obvhs's compilations.
type HitCount<'a> = &'a (dyn Fn(&[KernelRay]) -> usize + Sync);

/// How many of `rays` hit `block`, by [`obvhs_closest_hit`].
#[inline(always)]
fn obvhs_hits(block: &SceneBlock, rays: &[KernelRay]) -> usize {
    let mut hits = 0;
    for ray in rays {
        hits += usize::from(obvhs_closest_hit(block, ray));
    }
    hits
}

/// Calls `f` compiled with [`on_this_cpu`]'s features and FMA as well, as
/// `-C target-cpu=native` compiles obvhs on this kind of CPU (FMA moves hit distances by an
/// ulp, so our kernel leaves it out); the portable build where the CPU lacks them.
#[inline(always)]
fn with_fma<R>(f: impl FnOnce() -> R) -> R {
    #[cfg(target_arch = "x86_64")]
    {
        #[target_feature(enable = "avx2,bmi1,bmi2,lzcnt,popcnt,fma")]
        fn compiled<R>(f: impl FnOnce() -> R) -> R {
            f()
        }
        use std::arch::is_x86_feature_detected as has;
        if has!("avx2")
            && has!("bmi1")
            && has!("bmi2")
            && has!("lzcnt")
            && has!("popcnt")
            && has!("fma")
        {
            // SAFETY: the CPU has every feature `compiled` is compiled with.
            return unsafe { compiled(f) };
        }
    }
    f()
}

fn bench(c: &mut Criterion) {
    let scene = kitchen(None).expect("the kitchen is in the cargo registry");
    let whole = BlockSet::build(&scene, 1, Subdivision::KdTree).unwrap();
    let (camera, diffuse) =
        camera_and_bounce_rays(&scene.camera, &whole.blocks[0], WIDTH, HEIGHT).unwrap();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut thread_counts = vec![1];
    if cores > 1 {
        thread_counts.push(cores);
    }
    for (kind, rays) in [("camera", &camera), ("diffuse", &diffuse)] {
        let mut group = c.benchmark_group(format!("cpu_kernel/{kind}"));
        group.sample_size(10);
        for &threads in &thread_counts {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let block = &whole.blocks[0];
            group.throughput(Throughput::Elements(rays.len() as u64));
            let obvhs_cases: [(&str, HitCount); 2] = [
                ("obvhs", &|rays| {
                    on_this_cpu(
                        #[inline(always)]
                        || obvhs_hits(block, rays),
                    )
                }),
                ("obvhs-fma", &|rays| {
                    with_fma(
                        #[inline(always)]
                        || obvhs_hits(block, rays),
                    )
                }),
            ];
            for (name, traverse) in obvhs_cases {
                group.bench_function(
                    BenchmarkId::new(format!("{name}/threads={threads}"), "blocks=1"),
                    |b| {
                        b.iter(|| {
                            pool.install(|| {
                                rays.par_chunks(RAYS_PER_TASK).map(traverse).sum::<usize>()
                            })
                        })
                    },
                );
            }
            for blocks in [1usize, 8, 64] {
                let set = if blocks == 1 {
                    None
                } else {
                    Some(BlockSet::build(&scene, blocks, Subdivision::KdTree).unwrap())
                };
                let set = set.as_ref().unwrap_or(&whole);
                let groups = if blocks == 1 {
                    vec![rays.clone()]
                } else {
                    block_local(set, rays)
                };
                let total: usize = groups.iter().map(Vec::len).sum();
                let mut hits: Vec<Vec<KernelHit>> = groups
                    .iter()
                    .map(|g| vec![KernelHit::MISS; g.len()])
                    .collect();
                group.throughput(Throughput::Elements(total as u64));
                let id = BenchmarkId::new(format!("threads={threads}"), format!("blocks={blocks}"));
                group.bench_function(id, |b| {
                    b.iter(|| {
                        pool.install(|| {
                            for ((block, rays), hits) in
                                set.blocks.iter().zip(&groups).zip(&mut hits)
                            {
                                CpuKernel.closest_hit(block, rays, hits).unwrap();
                            }
                        })
                    })
                });
            }
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
