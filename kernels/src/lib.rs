//! Ray/block intersection kernels.
//!
//! Every backend implements [`IntersectKernel`]: closest hit and any hit for a batch of rays
//! against one SceneData block. Backends differ only in traversal; what happens after a hit or
//! a miss is the path tracer's business. Each ray's work is counted (BVH nodes visited,
//! triangles tested) and returned with its hit, so that a simulator can turn work into time.
#![warn(missing_docs)]

pub mod compare;
pub mod cpu;
mod ray;
pub mod sample_rays;
pub mod wgpu;

pub use cpu::CpuKernel;
pub use ray::{KernelHit, KernelRay, NO_HIT, WorkCounters};
pub use wgpu::WgpuKernel;

use scenes::SceneBlock;

/// Errors a kernel can report (a lost device, a failed upload).
#[derive(Debug, thiserror::Error)]
pub enum KernelError {
    /// The backend failed; the message says how.
    #[error("{kernel} kernel: {message}")]
    Backend {
        /// The kernel's name.
        kernel: String,
        /// What failed.
        message: String,
    },
}

/// Intersects batches of rays with one block.
///
/// Contract, for both methods: `hits.len() == rays.len()`; `hits[i]` answers `rays[i]` and
/// carries its work counters. Only hits with `t` in `[ray.tmin, ray.tmax]` count; a ray whose
/// `tmax` is its best hit so far finds only strictly closer ones.
pub trait IntersectKernel: Send + Sync {
    /// Returns the kernel's name (`cpu`, `wgpu`), the label its timings are keyed by.
    fn name(&self) -> &str;

    /// Returns true when the kernel answers small batches as efficiently as large ones (it
    /// traces on the caller's CPU threads), so that a caller may split its rays into batches
    /// of its own tasks. False for a kernel that wants whole batches (a GPU's). The answers
    /// never depend on how rays are batched.
    fn small_batches(&self) -> bool {
        false
    }

    /// Finds each ray's closest hit in `block`: `triangle` is the block-local index of the
    /// triangle hit (or [`NO_HIT`]) and `t` its distance.
    fn closest_hit(
        &self,
        block: &SceneBlock,
        rays: &[KernelRay],
        hits: &mut [KernelHit],
    ) -> Result<(), KernelError>;

    /// Finds for each ray whether anything in `block` blocks it within `[tmin, tmax]`:
    /// `triangle` is some occluder (or [`NO_HIT`]).
    fn any_hit(
        &self,
        block: &SceneBlock,
        rays: &[KernelRay],
        hits: &mut [KernelHit],
    ) -> Result<(), KernelError>;
}
