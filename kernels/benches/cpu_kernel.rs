//! Rays per second of the CPU kernel on the kitchen: camera rays and diffuse-bounce rays,
//! against the whole scene and as block-local batches (each ray against the first block on
//! its list) for a few block counts, on one thread and on every core. Beside it, obvhs's own
//! CWBVH traversal (`CwBvh::ray_traverse`, uncounted) on the same rays and BVH, one thread,
//! so that the ratio of the two is measured in one run.
//!
//! `cargo bench -p kernels --bench cpu_kernel`; criterion prints each case's throughput in
//! elements (rays) per second.

use std::f32::consts::PI;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use glam::{Vec3, Vec3A};
use kernels::{CpuKernel, IntersectKernel, KernelHit, KernelRay};
use obvhs::ray::{Ray, RayHit};
use scenes::kitchen::kitchen;
use scenes::{BlockSet, Subdivision};

const WIDTH: u32 = 256;
const HEIGHT: u32 = 256;

/// A tiny deterministic hash for the bench's random directions.
fn hash(i: u32, k: u32) -> f32 {
    let mut x = i.wrapping_mul(0x9e37_79b9) ^ k.wrapping_mul(0x85eb_ca6b);
    x ^= x >> 16;
    x = x.wrapping_mul(0x7feb_352d);
    x ^= x >> 15;
    (x >> 8) as f32 / (1 << 24) as f32
}

/// Returns the kitchen's camera rays and, from their hits, one cosine-distributed bounce ray each.
fn kitchen_rays(whole: &BlockSet) -> (Vec<KernelRay>, Vec<KernelRay>) {
    let scene_camera = kitchen(None)
        .expect("the kitchen is in the cargo registry")
        .camera;
    let frame = scene_camera.frame(WIDTH, HEIGHT);
    let camera: Vec<KernelRay> = (0..WIDTH * HEIGHT)
        .map(|p| {
            let (o, d) = frame.ray((p % WIDTH) as f32 + 0.5, (p / WIDTH) as f32 + 0.5);
            KernelRay::new(Vec3A::from(o), Vec3A::from(d), f32::INFINITY)
        })
        .collect();
    let block = &whole.blocks[0];
    let mut hits = vec![KernelHit::MISS; camera.len()];
    CpuKernel.closest_hit(block, &camera, &mut hits).unwrap();
    let diffuse = camera
        .iter()
        .zip(&hits)
        .enumerate()
        .filter(|(_, (_, h))| h.is_hit())
        .map(|(i, (ray, h))| {
            let d = Vec3::from(ray.direction);
            let mut n = Vec3::from(block.normal(h.triangle));
            if n.dot(d) > 0.0 {
                n = -n;
            }
            let p = Vec3::from(ray.origin) + d * h.t + n * 1e-3;
            let (u, v) = (hash(i as u32, 1), hash(i as u32, 2));
            let (t, b) = n.any_orthonormal_pair();
            let (r, phi) = (u.sqrt(), 2.0 * PI * v);
            let dir = t * r * phi.cos() + b * r * phi.sin() + n * (1.0 - u).sqrt();
            KernelRay::new(Vec3A::from(p), Vec3A::from(dir.normalize()), f32::INFINITY)
        })
        .collect();
    (camera, diffuse)
}

/// Groups rays by the first block on their list.
fn block_local(blocks: &BlockSet, rays: &[KernelRay]) -> Vec<Vec<KernelRay>> {
    let mut groups = vec![Vec::new(); blocks.blocks.len()];
    for ray in rays {
        if let Some(place) = blocks.top_level.first(
            Vec3A::from(ray.origin),
            Vec3A::from(ray.direction),
            ray.tmax,
        ) {
            groups[place.block.index()].push(*ray);
        }
    }
    groups
}

fn bench(c: &mut Criterion) {
    let scene = kitchen(None).expect("the kitchen is in the cargo registry");
    let whole = BlockSet::build(&scene, 1, Subdivision::KdTree).unwrap();
    let (camera, diffuse) = kitchen_rays(&whole);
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
