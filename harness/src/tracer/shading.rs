//! What happens at a hit and at a miss, written once for every way of running the tracer:
//! emission, one shadow ray for next-event estimation, and the next bounce.

use glam::{Vec3, Vec3A};
use scenes::camera::CameraFrame;
use scenes::{Camera, Environment, LightSet, Material, Scene};

use super::rng::{PathKey, dim};
use super::sampling::cosine_hemisphere;
use super::work_items::{PathRay, ShadowRay, SurfaceHit};

/// Bounce index from which Russian roulette may end a path.
const ROULETTE_FROM_DEPTH: u32 = 3;
/// Shadow rays toward emitters stop this fraction short of the light point.
const SHADOW_SHORTENING: f32 = 1e-3;

/// The render's settings (a run keeps them within [`super::limits`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Maximum radiance rays per path, the camera ray included; every one of them that hits
    /// a surface also sends one shadow ray.
    pub max_depth: u32,
    /// Seed of every random number.
    pub seed: u64,
}

impl RenderSettings {
    /// Returns the frame's paths: one per pixel and sample.
    pub fn paths(&self) -> u64 {
        u64::from(self.width * self.height) * u64::from(self.spp)
    }
}

/// Everything shading reads: the replicated, small part of the scene.
#[derive(Clone, Copy, Debug)]
pub struct ShadingContext<'a> {
    /// The material table.
    pub materials: &'a [Material],
    /// The emissive triangles.
    pub lights: &'a LightSet,
    /// Sky and sun.
    pub environment: Environment,
    /// The camera.
    pub camera: Camera,
    /// The render's settings.
    pub settings: RenderSettings,
}

/// The outcome of shading one hit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shaded {
    /// Radiance emitted toward the camera (camera rays only: later bounces reach emitters
    /// through next-event estimation instead).
    pub emitted: Vec3,
    /// The shadow ray of next-event estimation, if a light can contribute.
    pub shadow: Option<ShadowRay>,
    /// The next path segment, unless the depth limit or Russian roulette ended the path.
    pub bounce: Option<PathRay>,
}

impl<'a> ShadingContext<'a> {
    /// Returns the shading context of a scene whose emitters are `lights`.
    pub fn new(scene: &'a Scene, lights: &'a LightSet, settings: RenderSettings) -> Self {
        Self {
            materials: &scene.materials,
            lights,
            environment: scene.environment,
            camera: scene.camera,
            settings,
        }
    }

    /// Returns the radiance a ray that left the scene carries to its pixel.
    pub fn escape(&self, ray: &PathRay) -> Vec3 {
        ray.throughput * self.environment.sky
    }

    /// Shades the hit of a ray.
    pub fn shade(&self, ray: &PathRay, hit: &SurfaceHit) -> Shaded {
        let material = &self.materials[hit.material as usize];
        let key = PathKey {
            seed: self.settings.seed,
            pixel: ray.pixel,
            sample: ray.sample,
        };
        let point = ray.origin + ray.direction * hit.t;
        let normal = Vec3A::from(hit.normal);
        let facing = if normal.dot(ray.direction) > 0.0 {
            -normal
        } else {
            normal
        };
        let origin = point + facing * surface_offset(point);
        let emitted = if ray.depth == 0 {
            ray.throughput * material.emission
        } else {
            Vec3::ZERO
        };
        let brdf_weight = ray.throughput * material.albedo * std::f32::consts::FRAC_1_PI;
        let shadow = self.sample_light(key, ray, origin, Vec3::from(facing), brdf_weight);
        let bounce = self.bounce(key, ray, origin, Vec3::from(facing), material.albedo);
        Shaded {
            emitted,
            shadow,
            bounce,
        }
    }

    /// Samples the sun or an emissive triangle and returns the shadow ray toward it.
    fn sample_light(
        &self,
        key: PathKey,
        ray: &PathRay,
        origin: Vec3A,
        normal: Vec3,
        weight: Vec3,
    ) -> Option<ShadowRay> {
        if weight.max_element() <= 0.0 {
            return None;
        }
        let depth = ray.depth;
        let sun = self.environment.sun;
        let (use_sun, choice_probability) = match (sun.is_some(), !self.lights.is_empty()) {
            (true, true) => (key.uniform(depth, dim::LIGHT_PICK) < 0.5, 0.5),
            (true, false) => (true, 1.0),
            (false, true) => (false, 1.0),
            (false, false) => return None,
        };
        let (direction, tmax, radiance) = if use_sun {
            let sun = sun.expect("chosen only when present");
            let cosine = normal.dot(sun.direction);
            if cosine <= 0.0 {
                return None;
            }
            (sun.direction, f32::INFINITY, sun.irradiance * cosine)
        } else {
            let light = self.lights.sample(
                key.uniform(depth, dim::LIGHT_SELECT),
                key.uniform(depth, dim::LIGHT_U),
                key.uniform(depth, dim::LIGHT_V),
            )?;
            let to_light = light.point - Vec3::from(origin);
            let distance_squared = to_light.length_squared();
            let distance = distance_squared.sqrt();
            let direction = to_light / distance;
            let cosine = normal.dot(direction);
            let light_cosine = light.normal.dot(direction).abs();
            if cosine <= 0.0 || light_cosine <= 0.0 || distance_squared <= 0.0 {
                return None;
            }
            let geometry = cosine * light_cosine / (distance_squared * light.pdf_area);
            (
                direction,
                distance * (1.0 - SHADOW_SHORTENING),
                light.emission * geometry,
            )
        };
        let contribution = weight * radiance / choice_probability;
        (contribution.max_element() > 0.0).then_some(ShadowRay {
            origin,
            direction: Vec3A::from(direction),
            tmax,
            contribution,
            pixel: ray.pixel,
            sample: ray.sample,
            depth,
            replay: ray.replay,
        })
    }

    /// Returns the next segment: a cosine-sampled direction, unless the path ends here.
    fn bounce(
        &self,
        key: PathKey,
        ray: &PathRay,
        origin: Vec3A,
        normal: Vec3,
        albedo: Vec3,
    ) -> Option<PathRay> {
        let depth = ray.depth + 1;
        if depth >= self.settings.max_depth {
            return None;
        }
        let mut throughput = ray.throughput * albedo;
        if depth >= ROULETTE_FROM_DEPTH {
            let survival = throughput.max_element().min(1.0);
            if key.uniform(ray.depth, dim::ROULETTE) >= survival {
                return None;
            }
            throughput /= survival;
        }
        if throughput.max_element() <= 0.0 {
            return None;
        }
        let direction = cosine_hemisphere(
            normal,
            key.uniform(ray.depth, dim::BOUNCE_U),
            key.uniform(ray.depth, dim::BOUNCE_V),
        );
        Some(PathRay {
            origin,
            direction: Vec3A::from(direction),
            throughput,
            pixel: ray.pixel,
            sample: ray.sample,
            depth,
            replay: ray.replay,
        })
    }

    /// Returns the camera ray of a pixel's sample.
    pub fn camera_ray(&self, frame: &CameraFrame, pixel: u32, sample: u32) -> PathRay {
        let key = PathKey {
            seed: self.settings.seed,
            pixel,
            sample,
        };
        let x = (pixel % self.settings.width) as f32 + key.uniform(0, dim::PIXEL_X);
        let y = (pixel / self.settings.width) as f32 + key.uniform(0, dim::PIXEL_Y);
        let (origin, direction) = frame.ray(x, y);
        PathRay {
            origin: Vec3A::from(origin),
            direction: Vec3A::from(direction),
            throughput: Vec3::ONE,
            pixel,
            sample,
            depth: 0,
            replay: false,
        }
    }
}

/// Returns how far along the normal a new ray starts, relative to the point's magnitude so
/// that it clears the surface's floating-point error at any scene scale.
fn surface_offset(point: Vec3A) -> f32 {
    1e-4 * (1.0 + point.abs().max_element())
}
