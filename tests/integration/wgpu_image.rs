//! The wgpu kernel renders the CPU kernel's image. On lavapipe the two agree bit for bit (the
//! shader follows obvhs's traversal and arithmetic step for step); a real GPU may fuse
//! multiply-adds, so the test allows a relative RMSE of 1% and 1% of pixels that differ.
//!
//! Without an adapter the test says it was skipped and why; with `REQUIRE_WGPU=1` (as CI
//! sets) a missing adapter fails it.

use harness::kernel_choice::KernelChoice;
use harness::render::{RenderRequest, render_scene};
use harness::tracer::shading::RenderSettings;
use scenes::Subdivision;

use crate::common::{relative_difference, scene};

#[test]
fn wgpu_renders_the_cpu_image() {
    if let Err(e) = kernels::WgpuKernel::new() {
        assert!(
            std::env::var("REQUIRE_WGPU").as_deref() != Ok("1"),
            "REQUIRE_WGPU=1 but {e}"
        );
        eprintln!("skipped: {e}");
        return;
    }
    let settings = RenderSettings {
        width: 24,
        height: 24,
        spp: 2,
        max_depth: 4,
        seed: 4,
    };
    let atrium = scene("atrium", 10_000);
    let render = |kernel| {
        let request = RenderRequest {
            settings,
            blocks: Some(4),
            subdivision: Subdivision::KdTree,
            threads: Some(2),
            kernel,
        };
        render_scene(&atrium, &request, 0.0).unwrap()
    };
    let (cpu, gpu) = (render(KernelChoice::Cpu), render(KernelChoice::Wgpu));
    assert_eq!(gpu.summary.kernel, "wgpu");
    assert_eq!(gpu.summary.rays_created, gpu.summary.rays_finished);
    let (a, b) = (
        cpu.film.radiance(settings.spp),
        gpu.film.radiance(settings.spp),
    );
    let (rmse, _) = relative_difference(&a, &b);
    let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count() as f64 / a.len() as f64;
    assert!(rmse <= 0.01, "relative RMSE {rmse:.4}");
    assert!(
        differing <= 0.01,
        "{:.2}% of pixels differ",
        differing * 100.0
    );
}
