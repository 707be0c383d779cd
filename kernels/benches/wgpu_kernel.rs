//! Rays per second of the wgpu kernel beside the CPU kernel on the kitchen (one block): camera
//! rays and diffuse-bounce rays, in one large batch per call, on whatever adapter is present.
//!
//! `cargo bench -p kernels --bench wgpu_kernel`. It prints the adapter first, then criterion
//! prints each case's throughput in elements (rays) per second:
//! - `cpu`: the CPU kernel on every core;
//! - `wgpu`: a whole wgpu call (rays up, dispatch, hits back), timed on the host;
//! - `wgpu-dispatch`: the dispatch alone, timed by GPU timestamp queries (adapters with them).
//!
//! A GPU gets batches of 1024 x 1024 rays of each kind; a CPU adapter (lavapipe) 256 x 256,
//! which keeps the bench to a minute or two there. `scripts/gpu-check.sh` (through
//! `harness kernel-bench`) times the same batches from 1k to 4M rays within a time budget.

use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use kernels::sample_rays::camera_and_bounce_batches;
use kernels::{CpuKernel, IntersectKernel, KernelHit, WgpuKernel};
use scenes::kitchen::kitchen;
use scenes::{BlockSet, Subdivision};

/// Image side for a GPU, and for a CPU adapter.
const GPU_SIDE: u32 = 1024;
const CPU_ADAPTER_SIDE: u32 = 256;

/// Returns the wgpu kernel, or `None` after printing why there is none.
fn wgpu_kernel() -> Option<WgpuKernel> {
    match WgpuKernel::new() {
        Ok(kernel) => {
            println!("adapter: {}", kernel.adapter_description());
            Some(kernel)
        }
        Err(e) => {
            println!("skipped wgpu: {e}");
            None
        }
    }
}

fn bench(c: &mut Criterion) {
    let scene = kitchen(None).expect("the kitchen is in the cargo registry");
    let whole = BlockSet::build(&scene, 1, Subdivision::KdTree).unwrap();
    let block = &whole.blocks[0];
    let gpu = wgpu_kernel();
    let on_cpu_adapter = gpu
        .as_ref()
        .is_some_and(|g| g.adapter_info().device_type == wgpu::DeviceType::Cpu);
    let side = if on_cpu_adapter {
        CPU_ADAPTER_SIDE
    } else {
        GPU_SIDE
    };
    if let Some(gpu) = &gpu {
        gpu.make_resident(block).unwrap();
    }
    let count = (side * side) as usize;
    let (camera, diffuse) = camera_and_bounce_batches(&scene.camera, block, count).unwrap();
    for (kind, rays) in [("camera", camera), ("diffuse", diffuse)] {
        let mut hits = vec![KernelHit::MISS; rays.len()];
        println!("{kind}: {} rays", rays.len());
        let mut group = c.benchmark_group(format!("wgpu_kernel/{kind}"));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_secs(1))
            .measurement_time(Duration::from_secs(4));
        group.throughput(Throughput::Elements(rays.len() as u64));
        group.bench_function("cpu", |b| {
            b.iter(|| CpuKernel.closest_hit(block, &rays, &mut hits).unwrap())
        });
        if let Some(gpu) = &gpu {
            group.bench_function("wgpu", |b| {
                b.iter(|| gpu.closest_hit(block, &rays, &mut hits).unwrap())
            });
            // A call leaves a GPU time exactly when the adapter has timestamps.
            gpu.closest_hit(block, &rays, &mut hits).unwrap();
            if gpu.last_gpu_seconds().is_some() {
                group.bench_function("wgpu-dispatch", |b| {
                    b.iter_custom(|iterations| {
                        (0..iterations)
                            .map(|_| {
                                gpu.closest_hit(block, &rays, &mut hits).unwrap();
                                Duration::from_secs_f64(
                                    gpu.last_gpu_seconds().expect("the adapter has timestamps"),
                                )
                            })
                            .sum()
                    })
                });
            }
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
