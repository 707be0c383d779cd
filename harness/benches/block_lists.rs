//! What finding a new ray's blocks costs: the kitchen's top level over 64 blocks giving
//! rays their block lists as the jobs do when they create one (every block the ray meets, the
//! first `LISTED` in order). The rays are a frame's own: every radiance and shadow ray of
//! one sample of 4,096 pixels spread over a 512x512 frame, depth 5, traced in core.
//!
//! `cargo bench -p harness --bench block_lists`.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3A;
use harness::tracer::reference::whole_surface;
use harness::tracer::shading::ShadingContext;
use harness::tracer::work_items::LISTED;
use kernels::{KernelRay, cpu};
use scenes::blocks::{SceneBlock, Subdivision};
use scenes::{BlockId, BlockSet, LightSet};

mod support;

/// Pixels whose paths give the rays: one in every `STRIDE` of the frame's.
const STRIDE: u32 = 64;

/// A ray as the top level takes it: origin, direction and how far it goes.
type Line = (Vec3A, Vec3A, f32);

/// Returns every ray of the paths of one sample through the chosen pixels, traced in core
/// against `whole`.
fn frame_rays(shading: &ShadingContext, whole: &SceneBlock) -> Vec<Line> {
    let settings = shading.settings;
    let frame = shading.camera.frame(settings.width, settings.height);
    let mut lines = Vec::new();
    for pixel in (0..settings.width * settings.height).step_by(STRIDE as usize) {
        let mut next = Some(shading.camera_ray(&frame, pixel, 0));
        while let Some(ray) = next.take() {
            lines.push((ray.origin, ray.direction, f32::INFINITY));
            let kernel_ray = KernelRay::new(ray.origin, ray.direction, f32::INFINITY);
            let hit = cpu::closest_hit(whole, &kernel_ray);
            if !hit.is_hit() {
                continue;
            }
            let shaded = shading.shade(&ray, &whole_surface(whole, &hit));
            if let Some(shadow) = shaded.shadow {
                lines.push((shadow.origin, shadow.direction, shadow.tmax));
            }
            next = shaded.bounce;
        }
    }
    lines
}

fn bench(c: &mut Criterion) {
    let scene = support::kitchen();
    let settings = support::settings(512, 1);
    let blocks = BlockSet::build(&scene, 64, Subdivision::KdTree).unwrap();
    let all: Vec<u32> = (0..scene.triangles.len() as u32).collect();
    let whole = SceneBlock::build(BlockId(0), &scene, &all);
    let lights = LightSet::new(&scene);
    let shading = ShadingContext::new(&scene, &lights, settings);
    let lines = frame_rays(&shading, &whole);
    let top = &blocks.top_level;
    let mut places = Vec::new();
    let met: usize = lines
        .iter()
        .map(|&(o, d, tmax)| {
            top.blocks_along_into(o, d, tmax, LISTED, &mut places);
            places.len()
        })
        .sum();
    println!(
        "block_lists: {} rays meet {:.1} of {} blocks on average",
        lines.len(),
        met as f64 / lines.len() as f64,
        blocks.blocks.len()
    );
    let mut group = c.benchmark_group("block_lists/kitchen-64");
    group.throughput(Throughput::Elements(lines.len() as u64));
    group.bench_function("listed", |b| {
        b.iter(|| {
            for &(o, d, tmax) in &lines {
                top.blocks_along_into(o, d, tmax, LISTED, &mut places);
                black_box(&places);
            }
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
