//! The Cornell box, built in code from the measurements published by the Cornell program of
//! computer graphics (in millimetres, scaled to metres), with its two blocks.

use glam::Vec3;

use crate::camera::Camera;
use crate::mesh::MeshBuilder;
use crate::scene::{Environment, Material, Scene};

/// Builds the Cornell box: white, red and green walls, a tall and a short block, and an area
/// light just below the ceiling.
pub fn cornell() -> Scene {
    let mut m = MeshBuilder::new();
    let white = m.material(Material::diffuse("white", Vec3::new(0.73, 0.73, 0.73)));
    let red = m.material(Material::diffuse("red", Vec3::new(0.65, 0.05, 0.05)));
    let green = m.material(Material::diffuse("green", Vec3::new(0.12, 0.45, 0.15)));
    let light = m.material(Material::emitter(
        "light",
        Vec3::splat(0.78),
        Vec3::new(17.0, 12.0, 4.0),
    ));

    let v = |x: f32, y: f32, z: f32| Vec3::new(x, y, z) * 0.001;
    // Floor, ceiling, back wall, left (red) and right (green) walls.
    m.quad(
        v(552.8, 0.0, 0.0),
        v(0.0, 0.0, 0.0),
        v(0.0, 0.0, 559.2),
        v(549.6, 0.0, 559.2),
        white,
    );
    m.quad(
        v(556.0, 548.8, 0.0),
        v(556.0, 548.8, 559.2),
        v(0.0, 548.8, 559.2),
        v(0.0, 548.8, 0.0),
        white,
    );
    m.quad(
        v(549.6, 0.0, 559.2),
        v(0.0, 0.0, 559.2),
        v(0.0, 548.8, 559.2),
        v(556.0, 548.8, 559.2),
        white,
    );
    m.quad(
        v(552.8, 0.0, 0.0),
        v(549.6, 0.0, 559.2),
        v(556.0, 548.8, 559.2),
        v(556.0, 548.8, 0.0),
        red,
    );
    m.quad(
        v(0.0, 0.0, 559.2),
        v(0.0, 0.0, 0.0),
        v(0.0, 548.8, 0.0),
        v(0.0, 548.8, 559.2),
        green,
    );
    // The light, 1 mm below the ceiling.
    m.quad(
        v(343.0, 547.8, 227.0),
        v(343.0, 547.8, 332.0),
        v(213.0, 547.8, 332.0),
        v(213.0, 547.8, 227.0),
        light,
    );
    // Short block.
    block(
        &mut m,
        [
            v(130.0, 0.0, 65.0),
            v(82.0, 0.0, 225.0),
            v(240.0, 0.0, 272.0),
            v(290.0, 0.0, 114.0),
        ],
        0.165,
        white,
    );
    // Tall block.
    block(
        &mut m,
        [
            v(423.0, 0.0, 247.0),
            v(265.0, 0.0, 296.0),
            v(314.0, 0.0, 456.0),
            v(472.0, 0.0, 406.0),
        ],
        0.330,
        white,
    );

    let camera = Camera {
        eye: v(278.0, 273.0, -800.0),
        look_at: v(278.0, 273.0, 0.0),
        up: Vec3::Y,
        vfov_deg: 39.3,
    };
    m.build("cornell", Environment::black(), camera)
}

/// Adds a block standing on the floor: four sides and a top over the footprint `base`.
fn block(m: &mut MeshBuilder, base: [Vec3; 4], height: f32, material: u32) {
    let up = Vec3::Y * height;
    for i in 0..4 {
        let (a, b) = (base[i], base[(i + 1) % 4]);
        m.quad(a, b, b + up, a + up, material);
    }
    m.quad(
        base[0] + up,
        base[1] + up,
        base[2] + up,
        base[3] + up,
        material,
    );
}
