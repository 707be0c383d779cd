//! Helpers shared by the integration tests.

use glam::Vec3;
use harness::render::{RenderRequest, RenderResult, render_scene};
use harness::tracer::shading::RenderSettings;
use scenes::catalog::{SceneOptions, load_scene};
use scenes::{Scene, Subdivision};

/// Loads a named scene; procedural scenes get `triangles`.
pub fn scene(name: &str, triangles: usize) -> Scene {
    load_scene(
        name,
        &SceneOptions {
            triangles: Some(triangles),
            scene_seed: 3,
            kitchen: None,
        },
    )
    .expect("scene loads")
}

/// Renders in core (`blocks` is `None`) or blocked, on `threads` threads.
pub fn render(
    scene: &Scene,
    settings: RenderSettings,
    blocks: Option<usize>,
    threads: usize,
) -> RenderResult {
    let request = RenderRequest {
        settings,
        blocks,
        subdivision: Subdivision::KdTree,
        threads: Some(threads),
        kernel: Default::default(),
    };
    render_scene(scene, &request, 0.0).expect("render succeeds")
}

/// Returns the RMSE and the largest per-channel difference of two images, both relative to
/// the mean radiance of the first.
pub fn relative_difference(a: &[Vec3], b: &[Vec3]) -> (f64, f64) {
    let mean: f64 = a
        .iter()
        .map(|c| f64::from(c.element_sum()) / 3.0)
        .sum::<f64>()
        / a.len() as f64;
    let mut sum = 0.0;
    let mut largest = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        let d = (*x - *y).abs();
        sum += f64::from((d * d).element_sum()) / 3.0;
        largest = largest.max(f64::from(d.max_element()));
    }
    ((sum / a.len() as f64).sqrt() / mean, largest / mean)
}
