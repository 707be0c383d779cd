//! Rays per second of the CPU kernel on the kitchen: camera rays and diffuse-bounce rays,
//! against the whole scene and as block-local batches (each ray against the first block on
//! its list) for a few block counts, on one thread and on every core. Beside it, obvhs's own
//! CWBVH traversal (`CwBvh::ray_traverse`, uncounted) on the same rays and BVH, one thread,
//! so that the ratio of the two is measured in one run.
//!
//! `cargo bench -p kernels --bench cpu_kernel`; criterion prints each case's throughput in
//! elements (rays) per second.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3A;
use kernels::sample_rays::{block_local, camera_and_bounce_rays};
use kernels::{CpuKernel, IntersectKernel, KernelHit};
use obvhs::ray::{Ray, RayHit};
use scenes::kitchen::kitchen;
use scenes::{BlockSet, Subdivision};

const WIDTH: u32 = 256;
const HEIGHT: u32 = 256;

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
        group.throughput(Throughput::Elements(rays.len() as u64));
        let block = &whole.blocks[0];
        group.bench_function(
            BenchmarkId::new("obvhs_ray_traverse/threads=1", "blocks=1"),
            |b| {
                b.iter(|| {
                    let mut found = 0u32;
                    for ray in rays.iter() {
                        let ray = Ray::new(
                            Vec3A::from(ray.origin),
                            Vec3A::from(ray.direction),
                            ray.tmin,
                            ray.tmax,
                        );
                        let mut hit = RayHit::none();
                        found +=
                            u32::from(block.bvh.ray_traverse(ray, &mut hit, |r, id| {
                                block.triangles[id].intersect(r)
                            }));
                    }
                    found
                })
            },
        );
        for &threads in &thread_counts {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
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
