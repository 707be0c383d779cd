//! The rays of the path tracer as work items, and the per-block queues that hold them.

use std::sync::Arc;

use glam::{Vec3, Vec3A};
use scenes::BlockId;
use scenes::blocks::BlockPlace;

/// One segment of a path, before it is traced.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PathRay {
    /// Ray origin.
    pub origin: Vec3A,
    /// Unit direction.
    pub direction: Vec3A,
    /// Product of the path's reflectances and sampling weights so far.
    pub throughput: Vec3,
    /// Pixel index, row-major.
    pub pixel: u32,
    /// Sample index within the pixel.
    pub sample: u32,
    /// Segment index: 0 for camera rays.
    pub depth: u32,
}

/// A shadow ray toward a light, carrying the radiance it adds if nothing blocks it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowRay {
    /// Ray origin (offset from the surface).
    pub origin: Vec3A,
    /// Unit direction toward the light.
    pub direction: Vec3A,
    /// Distance to just short of the light (infinite for the sun).
    pub tmax: f32,
    /// Radiance added to the pixel when the ray is unoccluded.
    pub contribution: Vec3,
    /// Pixel index, row-major.
    pub pixel: u32,
    /// Depth of the vertex that sent it.
    pub depth: u32,
}

/// The closest surface found so far for a radiance ray, with what shading needs from the block
/// it lies in (so that shading can happen wherever the ray finishes).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceHit {
    /// Distance along the ray.
    pub t: f32,
    /// The block holding the triangle.
    pub block: BlockId,
    /// Block-local triangle index.
    pub triangle: u32,
    /// Unit geometric normal of the triangle (either side).
    pub normal: Vec3,
    /// Scene material id.
    pub material: u32,
}

/// A ray's blocks in the order it meets them (computed once, when the ray is created, from
/// the replicated top level), and its place among them: the block it waits for.
#[derive(Clone, Debug, PartialEq)]
pub struct BlockList {
    places: Arc<[BlockPlace]>,
    position: u32,
    /// The block at `position`, kept inline: queues read it for every ray, and the shared
    /// list is elsewhere in memory.
    block: BlockId,
}

impl BlockList {
    /// Returns the list placed at its first block, or `None` when it is empty.
    pub fn new(places: &[BlockPlace]) -> Option<Self> {
        let first = places.first()?;
        Some(Self {
            block: first.block,
            places: places.into(),
            position: 0,
        })
    }

    /// Returns the block the ray waits for.
    pub fn block(&self) -> BlockId {
        self.block
    }

    /// Returns the list placed at the next block, if the ray enters it within `tmax`.
    pub fn next(&self, tmax: f32) -> Option<Self> {
        let position = self.position + 1;
        let next = self.places.get(position as usize)?;
        (next.entry <= tmax).then(|| Self {
            places: Arc::clone(&self.places),
            position,
            block: next.block,
        })
    }
}

/// A radiance ray waiting in the queue of the block at its place.
#[derive(Clone, Debug, PartialEq)]
pub struct RayWorkItem {
    /// The path segment.
    pub ray: PathRay,
    /// The closest hit so far.
    pub hit: Option<SurfaceHit>,
    /// Its block list and place.
    pub blocks: BlockList,
}

/// A shadow ray waiting in the queue of the block at its place.
#[derive(Clone, Debug, PartialEq)]
pub struct ShadowWorkItem {
    /// The shadow ray.
    pub ray: ShadowRay,
    /// Its block list and place.
    pub blocks: BlockList,
}

/// Work items waiting for one block.
#[derive(Clone, Debug)]
pub struct WorkQueue<T> {
    items: Vec<T>,
}

impl<T> Default for WorkQueue<T> {
    fn default() -> Self {
        Self { items: Vec::new() }
    }
}

/// Radiance rays waiting for one block.
pub type RayQueue = WorkQueue<RayWorkItem>;
/// Shadow rays waiting for one block.
pub type ShadowQueue = WorkQueue<ShadowWorkItem>;

impl<T> WorkQueue<T> {
    /// Returns the number of waiting items.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Returns true when nothing waits.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Adds an item.
    pub fn push(&mut self, item: T) {
        self.items.push(item);
    }

    /// Removes and returns every waiting item, oldest first.
    pub fn take(&mut self) -> Vec<T> {
        std::mem::take(&mut self.items)
    }
}
