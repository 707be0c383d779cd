//! The emissive triangles of a scene, prepared for next-event estimation.

use glam::Vec3;

use crate::scene::Scene;

/// One emissive triangle.
#[derive(Clone, Copy, Debug)]
struct EmissiveTriangle {
    v0: Vec3,
    e1: Vec3,
    e2: Vec3,
    normal: Vec3,
    emission: Vec3,
    area: f32,
}

/// A point sampled on an emitter.
#[derive(Clone, Copy, Debug)]
pub struct LightSample {
    /// The point on the emitter.
    pub point: Vec3,
    /// The emitter's unit geometric normal (emission is two-sided).
    pub normal: Vec3,
    /// Emitted radiance.
    pub emission: Vec3,
    /// Density of having sampled this point, per unit area.
    pub pdf_area: f32,
}

/// Every emissive triangle with a distribution proportional to its power (area times mean
/// emitted radiance). Small and replicated beside the top level, like the materials.
#[derive(Clone, Debug, Default)]
pub struct LightSet {
    triangles: Vec<EmissiveTriangle>,
    /// Cumulative power, normalised so that the last entry is 1.
    cdf: Vec<f32>,
}

impl LightSet {
    /// Collects the emissive triangles of a scene.
    pub fn new(scene: &Scene) -> Self {
        let mut triangles = Vec::new();
        for (t, &m) in scene.triangles.iter().zip(&scene.material_ids) {
            let emission = scene.materials[m as usize].emission;
            let (v0, e1, e2) = (
                Vec3::from(t.v0),
                Vec3::from(t.v1 - t.v0),
                Vec3::from(t.v2 - t.v0),
            );
            let cross = e1.cross(e2);
            let area = 0.5 * cross.length();
            if emission.max_element() > 0.0 && area > 0.0 {
                triangles.push(EmissiveTriangle {
                    v0,
                    e1,
                    e2,
                    normal: cross.normalize(),
                    emission,
                    area,
                });
            }
        }
        let mut cdf = Vec::with_capacity(triangles.len());
        let mut total = 0.0f64;
        for t in &triangles {
            total += f64::from(t.area) * f64::from(t.emission.element_sum() / 3.0);
            cdf.push(total);
        }
        let cdf = cdf.into_iter().map(|c| (c / total) as f32).collect();
        Self { triangles, cdf }
    }

    /// Returns true when the scene has no emissive triangle.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// Returns the number of emissive triangles.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// Samples a point on an emitter from three uniform numbers in `[0, 1)`; `None` when there
    /// is no emitter.
    pub fn sample(&self, u_select: f32, u: f32, v: f32) -> Option<LightSample> {
        let last = self.triangles.len().checked_sub(1)?;
        let index = self.cdf.partition_point(|&c| c <= u_select).min(last);
        let previous = if index == 0 { 0.0 } else { self.cdf[index - 1] };
        let probability = self.cdf[index] - previous;
        let t = &self.triangles[index];
        let (b1, b2) = if u + v > 1.0 {
            (1.0 - u, 1.0 - v)
        } else {
            (u, v)
        };
        Some(LightSample {
            point: t.v0 + b1 * t.e1 + b2 * t.e2,
            normal: t.normal,
            emission: t.emission,
            pdf_area: probability / t.area,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cornell::cornell;

    #[test]
    fn samples_stay_on_the_cornell_light() {
        let lights = LightSet::new(&cornell());
        assert_eq!(lights.len(), 2);
        for i in 0..64 {
            let u = |k: u32| ((i * 7 + k * 13) % 64) as f32 / 64.0;
            let s = lights.sample(u(0), u(1), u(2)).unwrap();
            assert!((s.point.y - 0.5478).abs() < 1e-5);
            assert!(s.point.x >= 0.213 - 1e-6 && s.point.x <= 0.343 + 1e-6);
            // Both triangles have half the light's area, each chosen with probability 1/2.
            assert!((s.pdf_area - 1.0 / (0.130 * 0.105)).abs() < 1.0);
        }
    }
}
