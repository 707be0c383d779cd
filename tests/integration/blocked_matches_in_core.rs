//! Blocked renders agree with the in-core reference, and no ray is lost.
//!
//! Tolerance: with one block the image is the in-core one bit for bit (the block's BVH is the
//! in-core BVH). With more blocks, a ray whose closest distance is shared by triangles of two
//! blocks (a shared edge) may take the other triangle, which changes its path from there on.
//! We allow a relative RMSE of 1%, a largest per-pixel difference of 50% of the mean radiance,
//! and require at least 99% of the pixels to be bit-identical.

use harness::tracer::shading::RenderSettings;

use crate::common::{relative_difference, render, scene};

const SETTINGS: RenderSettings = RenderSettings {
    width: 32,
    height: 32,
    spp: 2,
    max_depth: 4,
    seed: 11,
};

fn check(name: &str, triangles: usize) {
    let scene = scene(name, triangles);
    let reference = render(&scene, SETTINGS, None, 2);
    let reference_radiance = reference.film.radiance(SETTINGS.spp);
    for blocks in [1, 8, 64] {
        let blocked = render(&scene, SETTINGS, Some(blocks), 2);
        let s = &blocked.summary;
        assert_eq!(
            s.rays_created, s.rays_finished,
            "{name}, {blocks} blocks: rays lost"
        );
        if blocks == 1 {
            assert_eq!(
                s.image_hash, reference.summary.image_hash,
                "{name}: one block is not the in-core image"
            );
            assert_eq!(s.rays, reference.summary.rays);
            continue;
        }
        let radiance = blocked.film.radiance(SETTINGS.spp);
        let (rmse, largest) = relative_difference(&reference_radiance, &radiance);
        let identical = reference_radiance
            .iter()
            .zip(&radiance)
            .filter(|(a, b)| a == b)
            .count();
        let share = identical as f64 / radiance.len() as f64;
        assert!(
            rmse < 0.01,
            "{name}, {blocks} blocks: relative RMSE {rmse:.4}"
        );
        assert!(
            largest < 0.5,
            "{name}, {blocks} blocks: largest difference {largest:.3} of the mean"
        );
        assert!(
            share >= 0.99,
            "{name}, {blocks} blocks: {:.2}% of pixels identical",
            share * 100.0
        );
    }
}

#[test]
fn cornell() {
    check("cornell", 0);
}

#[test]
fn kitchen() {
    check("kitchen", 0);
}

#[test]
fn atrium() {
    check("atrium", 20_000);
}

#[test]
fn aircraft() {
    check("aircraft", 20_000);
}
