//! A pinhole camera.

use glam::Vec3;

use obvhs::aabb::Aabb;

/// A pinhole camera looking from `eye` toward `look_at`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Position of the pinhole.
    pub eye: Vec3,
    /// A point the camera looks at.
    pub look_at: Vec3,
    /// The up direction (need not be orthogonal to the view direction).
    pub up: Vec3,
    /// Vertical field of view in degrees.
    pub vfov_deg: f32,
}

/// A camera prepared for one image size: a basis and the image plane's half extents.
#[derive(Clone, Copy, Debug)]
pub struct CameraFrame {
    eye: Vec3,
    forward: Vec3,
    right: Vec3,
    up: Vec3,
    half_width: f32,
    half_height: f32,
    width: f32,
    height: f32,
}

impl Camera {
    /// Returns a camera that frames `bounds` from the front (+z side), slightly above.
    pub fn framing(bounds: &Aabb) -> Self {
        let center = Vec3::from(bounds.center());
        let extent = Vec3::from(bounds.diagonal()).length().max(1e-3);
        let vfov_deg: f32 = 45.0;
        let distance = 0.5 * extent / (0.5 * vfov_deg.to_radians()).tan();
        let direction = Vec3::new(0.3, 0.25, 1.0).normalize();
        Self {
            eye: center + direction * distance,
            look_at: center,
            up: Vec3::Y,
            vfov_deg,
        }
    }

    /// Returns this camera prepared for an image of `width` x `height` pixels.
    pub fn frame(&self, width: u32, height: u32) -> CameraFrame {
        let forward = (self.look_at - self.eye).normalize();
        let right = forward.cross(self.up).normalize();
        let up = right.cross(forward);
        let half_height = (0.5 * self.vfov_deg.to_radians()).tan();
        let half_width = half_height * width as f32 / height as f32;
        CameraFrame {
            eye: self.eye,
            forward,
            right,
            up,
            half_width,
            half_height,
            width: width as f32,
            height: height as f32,
        }
    }
}

impl CameraFrame {
    /// Returns the origin and unit direction of the ray through image position (`x`, `y`) in
    /// pixels, measured from the top-left corner (sub-pixel positions allowed).
    pub fn ray(&self, x: f32, y: f32) -> (Vec3, Vec3) {
        let sx = (2.0 * x / self.width - 1.0) * self.half_width;
        let sy = (1.0 - 2.0 * y / self.height) * self.half_height;
        let direction = (self.forward + sx * self.right + sy * self.up).normalize();
        (self.eye, direction)
    }
}
