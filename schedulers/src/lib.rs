//! Scheduling for out-of-core ray batching: what a scheduler sees of the path tracer's work.
//!
//! A scheduler knows nothing of geometry: it sees jobs by kind, block ids, byte sizes and ray
//! counts. This crate grows the device graph, the timing model and the policies; for now it
//! names the kinds of job the path tracer creates.
#![warn(missing_docs)]

/// The kinds of E-job (execution job) the path tracer creates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum JobKind {
    /// RayIntersect: closest-hit intersection of a block's radiance ray queue.
    RayIntersect,
    /// ShadowRayIntersect: any-hit test of a block's shadow ray queue.
    ShadowRayIntersect,
}
