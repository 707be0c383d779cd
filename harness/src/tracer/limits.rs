//! The bounds every render keeps to (a run refuses a request past them), on which the work
//! items' packing relies.

/// The most radiance rays a path may have, the camera ray included.
pub const MAX_DEPTH: u32 = 64;

/// The most samples per pixel a render may have.
pub const MAX_SPP: u32 = 1_000_000;

/// The most pixels an image may have on a side.
pub const MAX_SIDE: u32 = 16_384;
