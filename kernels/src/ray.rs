//! The rays a kernel takes and the hits it gives back; both are shared with GPU code.

use bytemuck::{Pod, Zeroable};
use glam::Vec3A;

/// `KernelHit::triangle` of a ray that hit nothing.
pub const NO_HIT: u32 = u32::MAX;

/// A ray as kernels take it. 32 bytes, `repr(C)`, laid out as WGSL's
/// `struct { origin: vec3<f32>, tmin: f32, direction: vec3<f32>, tmax: f32 }`.
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
#[repr(C)]
pub struct KernelRay {
    /// Ray origin.
    pub origin: [f32; 3],
    /// Smallest distance that counts as a hit.
    pub tmin: f32,
    /// Ray direction (unit length by convention, not required).
    pub direction: [f32; 3],
    /// Largest distance that counts as a hit.
    pub tmax: f32,
}
const _: () = assert!(size_of::<KernelRay>() == 32);

impl KernelRay {
    /// Returns a ray from `origin` along `direction` over `[0, tmax]`.
    pub fn new(origin: Vec3A, direction: Vec3A, tmax: f32) -> Self {
        Self {
            origin: origin.into(),
            tmin: 0.0,
            direction: direction.into(),
            tmax,
        }
    }
}

/// A kernel's answer for one ray. 16 bytes, `repr(C)`, laid out as WGSL's
/// `struct { t: f32, triangle: u32, nodes: u32, triangles: u32 }`.
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
#[repr(C)]
pub struct KernelHit {
    /// Distance of the hit (infinite when none).
    pub t: f32,
    /// Block-local triangle index, or [`NO_HIT`].
    pub triangle: u32,
    /// BVH nodes whose children's boxes were tested.
    pub nodes: u32,
    /// Triangles tested.
    pub triangles: u32,
}
const _: () = assert!(size_of::<KernelHit>() == 16);

impl KernelHit {
    /// A miss that did no work: what hit buffers start as.
    pub const MISS: Self = Self {
        t: f32::INFINITY,
        triangle: NO_HIT,
        nodes: 0,
        triangles: 0,
    };

    /// Returns true when the ray hit something.
    pub fn is_hit(&self) -> bool {
        self.triangle != NO_HIT
    }
}

/// Work summed over many rays.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct WorkCounters {
    /// Rays traced.
    pub rays: u64,
    /// BVH nodes visited.
    pub nodes: u64,
    /// Triangles tested.
    pub triangles: u64,
}

impl WorkCounters {
    /// Returns the work of a batch of hits.
    pub fn of(hits: &[KernelHit]) -> Self {
        let mut c = Self {
            rays: hits.len() as u64,
            ..Self::default()
        };
        for h in hits {
            c.nodes += u64::from(h.nodes);
            c.triangles += u64::from(h.triangles);
        }
        c
    }

    /// Adds another count to this one.
    pub fn add(&mut self, other: &Self) {
        self.rays += other.rays;
        self.nodes += other.nodes;
        self.triangles += other.triangles;
    }
}
