//! What schedulers schedule: jobs by kind on blocks, and the data they need.
//!
//! In the paper's words an E-job (execution job) computes on a device and a T-job (transfer
//! job) moves one datum, a block or a chunk of rays, over one channel; here a job is an E-job,
//! and its T-jobs are the transfers of its [`Datum`]s that a policy's assignment carries.

/// The kinds of E-job (execution job) the path tracer creates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum JobKind {
    /// RayIntersect: closest-hit intersection of a block's radiance ray queue.
    RayIntersect,
    /// ShadowRayIntersect: any-hit test of a block's shadow ray queue.
    ShadowRayIntersect,
}

impl JobKind {
    /// Both kinds, in a fixed order.
    pub const ALL: [JobKind; 2] = [JobKind::RayIntersect, JobKind::ShadowRayIntersect];

    /// Returns the kind's index in [`JobKind::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Returns the name used in traces and tables.
    pub fn label(self) -> &'static str {
        match self {
            JobKind::RayIntersect => "RayIntersect",
            JobKind::ShadowRayIntersect => "ShadowRayIntersect",
        }
    }
}

/// A SceneData block, by index. Schedulers see only its id and byte size.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct BlockId(pub u32);

/// A job, numbered in creation order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct JobId(pub u64);

/// A chunk of rays produced together on one memory, numbered in creation order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ChunkId(pub u64);

/// A datum a job needs on its device's memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Datum {
    /// A SceneData block.
    Block(BlockId),
    /// A chunk of the job's rays.
    RayChunk(ChunkId),
}
