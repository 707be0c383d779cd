//! The white furnace: inside a closed diffuse enclosure whose walls all emit radiance E and
//! reflect albedo a, a path of at most D radiance rays (each hit sending one shadow ray) sees
//! E (1 + a + ... + a^D) in expectation, whatever the enclosure's shape.
//!
//! The enclosure is a finely tessellated sphere seen from inside: there, area sampling of the
//! emitters has almost no variance (the geometry term cos cos / d^2 is 1 / 4R^2 everywhere on a
//! true sphere), so the test checks the estimator's bias, not its noise. A box would put
//! heavy-tailed variance into next-event estimation near its edges.

use glam::Vec3;
use harness::tracer::shading::RenderSettings;
use scenes::mesh::MeshBuilder;
use scenes::{Camera, Environment, Material, Scene, Sun};

use crate::common::render;

/// Relative tolerance on the image mean: about four standard errors at depth 6 (flat facets
/// and Russian roulette add noise, not bias).
const TOLERANCE: f64 = 0.01;

/// Returns the inside of a latitude-longitude sphere of radius 1 whose every facet emits
/// `emission` and reflects `albedo`.
fn furnace(emission: f32, albedo: f32) -> Scene {
    let (rings, segments) = (32, 64);
    let mut m = MeshBuilder::new();
    let wall = m.material(Material::emitter(
        "wall",
        Vec3::splat(albedo),
        Vec3::splat(emission),
    ));
    let point = |ring: u32, segment: u32| {
        let theta = std::f32::consts::PI * ring as f32 / rings as f32;
        let phi = 2.0 * std::f32::consts::PI * segment as f32 / segments as f32;
        Vec3::new(
            theta.sin() * phi.cos(),
            theta.cos(),
            theta.sin() * phi.sin(),
        )
    };
    for ring in 0..rings {
        for segment in 0..segments {
            let (a, b) = (point(ring, segment), point(ring, segment + 1));
            let (c, d) = (point(ring + 1, segment + 1), point(ring + 1, segment));
            if ring > 0 {
                m.triangle(a, b, c, wall);
            }
            if ring + 1 < rings {
                m.triangle(a, c, d, wall);
            }
        }
    }
    let camera = Camera {
        eye: Vec3::new(0.1, 0.2, 0.3),
        look_at: Vec3::new(-0.3, 0.0, -1.0),
        up: Vec3::Y,
        vfov_deg: 100.0,
    };
    // A sun the closed sphere always hides: half the shadow rays go to it and must all be
    // occluded (across blocks too), and the other half must carry the 1/2 choice weight.
    let sun = Some(Sun {
        direction: Vec3::new(0.3, 0.9, 0.2).normalize(),
        irradiance: Vec3::splat(50.0),
    });
    m.build(
        "furnace",
        Environment {
            sky: Vec3::ZERO,
            sun,
        },
        camera,
    )
}

#[test]
fn converges_to_the_geometric_series() {
    let (emission, albedo) = (0.5f32, 0.6f32);
    let scene = furnace(emission, albedo);
    for depth in [1u32, 3, 6] {
        let settings = RenderSettings {
            width: 16,
            height: 16,
            spp: 32,
            max_depth: depth,
            seed: 2,
        };
        for blocks in [None, Some(4)] {
            let result = render(&scene, settings, blocks, 2);
            let radiance = result.film.radiance(settings.spp);
            let mean = radiance.iter().map(|c| f64::from(c.x)).sum::<f64>() / radiance.len() as f64;
            let expected: f64 = (0..=depth)
                .map(|k| f64::from(emission) * f64::from(albedo).powi(k as i32))
                .sum();
            let error = (mean - expected).abs() / expected;
            assert!(
                error < TOLERANCE,
                "depth {depth}, {blocks:?}: mean {mean:.5}, expected {expected:.5}"
            );
        }
    }
}
