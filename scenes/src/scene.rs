//! The scene description every other part of the harness consumes.

use glam::Vec3;
use obvhs::aabb::Aabb;
use obvhs::triangle::Triangle;

use crate::camera::Camera;
use crate::error::SceneError;

/// A diffuse material: every material term other than albedo and emission is ignored by design,
/// since the experiments measure scheduling, not appearance.
#[derive(Clone, Debug, PartialEq)]
pub struct Material {
    /// Name from the source (the OBJ's `newmtl`, or a name given in code).
    pub name: String,
    /// Diffuse reflectance per channel, each in `[0, 1]`.
    pub albedo: Vec3,
    /// Emitted radiance per channel (two-sided); zero for non-emitters.
    pub emission: Vec3,
}

impl Material {
    /// Returns a non-emitting diffuse material.
    pub fn diffuse(name: &str, albedo: Vec3) -> Self {
        Self {
            name: name.to_owned(),
            albedo,
            emission: Vec3::ZERO,
        }
    }

    /// Returns an emitting diffuse material.
    pub fn emitter(name: &str, albedo: Vec3, emission: Vec3) -> Self {
        Self {
            name: name.to_owned(),
            albedo,
            emission,
        }
    }

    /// Returns true when the material emits light.
    pub fn is_emissive(&self) -> bool {
        self.emission.max_element() > 0.0
    }
}

/// A directional light, for scenes lit through windows and openings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sun {
    /// Unit vector pointing from the scene toward the sun.
    pub direction: Vec3,
    /// Irradiance on a surface facing the sun, per channel.
    pub irradiance: Vec3,
}

/// What a ray sees when it leaves the scene, and the sun.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Environment {
    /// Radiance of the sky, seen by every ray that leaves the scene.
    pub sky: Vec3,
    /// The optional sun, sampled by next-event estimation only.
    pub sun: Option<Sun>,
}

impl Environment {
    /// Returns a black environment with no sun: all light comes from emissive triangles.
    pub const fn black() -> Self {
        Self {
            sky: Vec3::ZERO,
            sun: None,
        }
    }
}

/// Triangles with a material each, materials, lighting and a camera.
#[derive(Clone, Debug)]
pub struct Scene {
    /// Name used in summaries and CSV rows.
    pub name: String,
    /// The triangles.
    pub triangles: Vec<Triangle>,
    /// Index into `materials` for each triangle.
    pub material_ids: Vec<u32>,
    /// The material table.
    pub materials: Vec<Material>,
    /// Sky and sun.
    pub environment: Environment,
    /// The camera that renders the scene.
    pub camera: Camera,
}

impl Scene {
    /// Replaces the camera with one that frames the scene's bounds.
    pub fn frame_camera(&mut self) {
        self.camera = Camera::framing(&self.bounds());
    }

    /// Checks the scene's invariants: at least one triangle, finite coordinates, one valid
    /// material id per triangle.
    pub fn validate(&self) -> Result<(), SceneError> {
        if self.triangles.is_empty() {
            return Err(SceneError::NoTriangles {
                scene: self.name.clone(),
            });
        }
        if self.material_ids.len() != self.triangles.len() {
            return Err(SceneError::Invalid {
                scene: self.name.clone(),
                message: format!(
                    "{} triangles but {} material ids",
                    self.triangles.len(),
                    self.material_ids.len()
                ),
            });
        }
        if let Some(i) = self
            .triangles
            .iter()
            .position(|t| !(t.v0.is_finite() && t.v1.is_finite() && t.v2.is_finite()))
        {
            return Err(SceneError::Invalid {
                scene: self.name.clone(),
                message: format!("triangle {i} has a non-finite coordinate"),
            });
        }
        let count = self.materials.len() as u32;
        if let Some(i) = self.material_ids.iter().position(|&m| m >= count) {
            return Err(SceneError::Invalid {
                scene: self.name.clone(),
                message: format!(
                    "triangle {i} names material {} of {count}",
                    self.material_ids[i]
                ),
            });
        }
        Ok(())
    }

    /// Returns the bounds of all triangles.
    pub fn bounds(&self) -> Aabb {
        let mut bounds = Aabb::empty();
        for t in &self.triangles {
            bounds = bounds.union(&t.aabb());
        }
        bounds
    }
}
