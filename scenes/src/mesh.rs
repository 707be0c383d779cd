//! A small builder for scenes made in code: materials, triangles, quads and boxes.

use glam::{Vec3, Vec3A};
use obvhs::triangle::Triangle;

use crate::camera::Camera;
use crate::scene::{Environment, Material, Scene};

/// Accumulates materials and triangles, then becomes a [`Scene`].
#[derive(Default, Debug)]
pub struct MeshBuilder {
    triangles: Vec<Triangle>,
    material_ids: Vec<u32>,
    materials: Vec<Material>,
}

impl MeshBuilder {
    /// Returns an empty builder.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a material and returns its id.
    pub fn material(&mut self, material: Material) -> u32 {
        self.materials.push(material);
        (self.materials.len() - 1) as u32
    }

    /// Returns the number of triangles added so far.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Adds one triangle.
    pub fn triangle(&mut self, v0: Vec3, v1: Vec3, v2: Vec3, material: u32) {
        self.triangles.push(Triangle {
            v0: Vec3A::from(v0),
            v1: Vec3A::from(v1),
            v2: Vec3A::from(v2),
        });
        self.material_ids.push(material);
    }

    /// Adds the quad `a b c d` (in order around its boundary) as two triangles.
    pub fn quad(&mut self, a: Vec3, b: Vec3, c: Vec3, d: Vec3, material: u32) {
        self.triangle(a, b, c, material);
        self.triangle(a, c, d, material);
    }

    /// Adds the six faces of the axis-aligned box from `min` to `max`.
    pub fn cuboid(&mut self, min: Vec3, max: Vec3, material: u32) {
        let p = |x: bool, y: bool, z: bool| {
            Vec3::new(
                if x { max.x } else { min.x },
                if y { max.y } else { min.y },
                if z { max.z } else { min.z },
            )
        };
        let (f, t) = (false, true);
        self.quad(p(f, f, f), p(f, t, f), p(t, t, f), p(t, f, f), material); // -z
        self.quad(p(f, f, t), p(t, f, t), p(t, t, t), p(f, t, t), material); // +z
        self.quad(p(f, f, f), p(f, f, t), p(f, t, t), p(f, t, f), material); // -x
        self.quad(p(t, f, f), p(t, t, f), p(t, t, t), p(t, f, t), material); // +x
        self.quad(p(f, f, f), p(t, f, f), p(t, f, t), p(f, f, t), material); // -y
        self.quad(p(f, t, f), p(f, t, t), p(t, t, t), p(t, t, f), material); // +y
    }

    /// Finishes the scene.
    pub fn build(self, name: &str, environment: Environment, camera: Camera) -> Scene {
        Scene {
            name: name.to_owned(),
            triangles: self.triangles,
            material_ids: self.material_ids,
            materials: self.materials,
            environment,
            camera,
        }
    }
}
