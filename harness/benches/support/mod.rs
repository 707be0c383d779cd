//! What the harness's benches share: the kitchen and the settings of a square frame.

use harness::tracer::shading::RenderSettings;
use scenes::Scene;
use scenes::catalog::{SceneOptions, load_scene};

/// Returns the kitchen, from the obvhs package in the cargo registry.
pub fn kitchen() -> Scene {
    load_scene("kitchen", &SceneOptions::default()).expect("the kitchen is in the cargo registry")
}

/// Returns the settings of a `side` x `side` frame of `spp` samples, depth 5, seed 1.
pub fn settings(side: u32, spp: u32) -> RenderSettings {
    RenderSettings {
        width: side,
        height: side,
        spp,
        max_depth: 5,
        seed: 1,
    }
}
