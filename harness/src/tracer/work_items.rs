//! The rays of the path tracer as work items.

use glam::{Vec3, Vec3A};
use kernels::{KernelHit, NO_HIT};
use scenes::blocks::{BlockPlace, TopLevel};
use scenes::{BlockId, BlockSet};

use super::limits::{MAX_DEPTH, MAX_SPP};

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
    /// Traced again after a fault: what it adds is kept only where the fault lost it.
    pub replay: bool,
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
    /// Sample index within the pixel (of the path that sent it).
    pub sample: u32,
    /// Depth of the vertex that sent it.
    pub depth: u32,
    /// Sent by a path traced again after a fault.
    pub replay: bool,
}

/// Bits of a packed place's sample index: a run has at most [`MAX_SPP`] samples per pixel.
const SAMPLE_BITS: u32 = 20;

/// Bits of a packed place's depth, above the sample's: a path has at most [`MAX_DEPTH`]
/// segments.
const DEPTH_BITS: u32 = 7;

/// The bit of a packed place that marks a ray traced again after a fault.
const REPLAY_BIT: u32 = 1 << 31;

const _: () = assert!(
    SAMPLE_BITS + DEPTH_BITS < 31 && MAX_SPP <= 1 << SAMPLE_BITS && MAX_DEPTH < 1 << DEPTH_BITS
);

/// A work item's path and place on it in eight bytes: its pixel, and its sample, depth and
/// replay mark (a ray traced again after a fault) packed in one word.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PackedPlace {
    pixel: u32,
    sample_depth_replay: u32,
}

impl PackedPlace {
    fn new(pixel: u32, sample: u32, depth: u32, replay: bool) -> Self {
        debug_assert!(sample < 1 << SAMPLE_BITS && depth < 1 << DEPTH_BITS);
        Self {
            pixel,
            sample_depth_replay: sample
                | depth << SAMPLE_BITS
                | if replay { REPLAY_BIT } else { 0 },
        }
    }

    /// Returns the pixel, sample, depth and replay mark.
    fn get(self) -> (u32, u32, u32, bool) {
        let word = self.sample_depth_replay;
        (
            self.pixel,
            word & ((1 << SAMPLE_BITS) - 1),
            (word >> SAMPLE_BITS) & ((1 << DEPTH_BITS) - 1),
            word & REPLAY_BIT != 0,
        )
    }

    /// Clears the replay mark.
    fn keep(&mut self) {
        self.sample_depth_replay &= !REPLAY_BIT;
    }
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

/// Blocks a work item keeps inline after the one it waits for. A ray that meets more blocks
/// gets the rest of its list from the top level again once these are used up.
const AHEAD: usize = 13;

/// The bit of [`BlockList`]'s length byte that says the list goes on after what it keeps.
const TRUNCATED: u8 = 0x80;

/// The places of a ray's list that [`BlockList::new`] reads, which the top level must give
/// in order: the first block and those kept inline after it.
pub const LISTED: usize = AHEAD + 1;

/// A ray's blocks in the order it meets them (computed from the replicated top level when the
/// ray is created), and its place among them: the block it waits for. The list is kept inline
/// (block ids only, [`LISTED`] in all, the current one included), so that a work item is plain
/// data: moving a ray on to its next queue copies it and touches nothing else. Entry
/// distances are not kept: the top level gives the same one again when it is needed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockList {
    /// The block the ray waits for.
    block: BlockId,
    /// The blocks after it; `ahead[position..len]` are still to come.
    ahead: [u16; AHEAD],
    position: u8,
    /// How many of `ahead` are the ray's, with [`TRUNCATED`] set when its list goes on after
    /// them.
    len: u8,
}

impl BlockList {
    /// Returns the list placed at its first block, or `None` when it is empty. `places` is the
    /// ray's list, in order up to its first [`LISTED`] places at least.
    pub fn new(places: &[BlockPlace]) -> Option<Self> {
        let (first, rest) = places.split_first()?;
        let mut list = Self {
            block: first.block(),
            ahead: [0; AHEAD],
            position: 0,
            len: 0,
        };
        for place in rest {
            match u16::try_from(place.block().0) {
                Ok(id) if usize::from(list.len) < AHEAD => {
                    list.ahead[usize::from(list.len)] = id;
                    list.len += 1;
                }
                _ => {
                    list.len |= TRUNCATED;
                    break;
                }
            }
        }
        Some(list)
    }

    /// Returns the list of a new ray, `(origin, direction, tmax)`, from the top level, or
    /// `None` when it meets no block; `scratch` is a buffer for the top level's places.
    #[inline]
    pub fn along(
        top: &TopLevel,
        (origin, direction, tmax): (Vec3A, Vec3A, f32),
        scratch: &mut Vec<BlockPlace>,
    ) -> Option<Self> {
        top.blocks_along_into(origin, direction, tmax, LISTED, scratch);
        Self::new(scratch)
    }

    /// Returns the block the ray waits for.
    pub fn block(&self) -> BlockId {
        self.block
    }

    /// Places the list at the next block and returns true if the ray enters it within
    /// `within`; returns false (the list is then of no further use) otherwise. `origin`,
    /// `direction` and `tmax` are the ray's, as its list was made from them; `scratch` is a
    /// buffer for a list that has to be made again.
    #[inline]
    pub fn advance(
        &mut self,
        top: &TopLevel,
        (origin, direction, tmax): (Vec3A, Vec3A, f32),
        within: f32,
        scratch: &mut Vec<BlockPlace>,
    ) -> bool {
        if self.position < self.len & !TRUNCATED {
            self.block = BlockId(u32::from(self.ahead[usize::from(self.position)]));
            self.position += 1;
        } else if self.len & TRUNCATED != 0 {
            top.blocks_after_into(origin, direction, tmax, self.block, LISTED, scratch);
            match Self::new(scratch) {
                Some(rest) => *self = rest,
                None => return false,
            }
        } else {
            return false;
        }
        // Every entry is at most infinity: the test needs no entry then.
        within == f32::INFINITY || top.entry(self.block, origin, direction) <= within
    }
}

/// The closest hit so far of a radiance ray as its work item carries it: the triangle and
/// its distance. The rest of a [`SurfaceHit`] is read from the replicated surface table when the ray is
/// shaded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosestHit {
    /// Distance along the ray (infinite when there is no hit).
    pub t: f32,
    /// The block holding the triangle.
    pub block: BlockId,
    /// Block-local triangle index, or [`NO_HIT`].
    pub triangle: u32,
}

impl ClosestHit {
    /// No hit yet.
    pub const NONE: Self = Self {
        t: f32::INFINITY,
        block: BlockId(0),
        triangle: NO_HIT,
    };

    /// Returns true when there is a hit.
    pub fn is_hit(&self) -> bool {
        self.triangle != NO_HIT
    }

    /// Returns the nearer of this hit and the kernel's answer `found` in `block` (this one on
    /// a tie).
    #[inline]
    pub fn nearer(self, block: BlockId, found: &KernelHit) -> Self {
        if found.is_hit() && (!self.is_hit() || found.t < self.t) {
            Self {
                t: found.t,
                block,
                triangle: found.triangle,
            }
        } else {
            self
        }
    }

    /// Returns the hit with what shading needs of its triangle, if there is one.
    pub fn surface(&self, blocks: &BlockSet) -> Option<SurfaceHit> {
        self.is_hit().then(|| {
            let surface = blocks.surfaces.get(self.block, self.triangle);
            SurfaceHit {
                t: self.t,
                block: self.block,
                triangle: self.triangle,
                normal: surface.normal,
                material: surface.material,
            }
        })
    }
}

/// A radiance ray waiting in the queue of the block at its place. Every visit of a block
/// copies it, so it is packed: vectors as three floats.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayWorkItem {
    ray: PackedPathRay,
    /// The closest hit so far.
    pub hit: ClosestHit,
    /// Its block list and place.
    pub blocks: BlockList,
}

/// A [`PathRay`] without the padding of its aligned vectors.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PackedPathRay {
    origin: Vec3,
    direction: Vec3,
    throughput: Vec3,
    place: PackedPlace,
}

impl RayWorkItem {
    /// Returns the work item of a path segment.
    pub fn new(ray: PathRay, hit: ClosestHit, blocks: BlockList) -> Self {
        Self {
            ray: PackedPathRay {
                origin: ray.origin.into(),
                direction: ray.direction.into(),
                throughput: ray.throughput,
                place: PackedPlace::new(ray.pixel, ray.sample, ray.depth, ray.replay),
            },
            hit,
            blocks,
        }
    }

    /// Returns the ray's pixel, sample, depth and replay mark, read without unpacking it.
    pub fn place(&self) -> (u32, u32, u32, bool) {
        self.ray.place.get()
    }

    /// Clears the replay mark: the ray is one a fault lost, traced again, and what it adds
    /// is kept.
    pub fn keep(&mut self) {
        self.ray.place.keep();
    }

    /// Returns the path segment.
    pub fn ray(&self) -> PathRay {
        let r = &self.ray;
        let (pixel, sample, depth, replay) = r.place.get();
        PathRay {
            origin: r.origin.into(),
            direction: r.direction.into(),
            throughput: r.throughput,
            pixel,
            sample,
            depth,
            replay,
        }
    }

    /// Returns the ray's origin and direction.
    pub fn line(&self) -> (Vec3A, Vec3A) {
        (self.ray.origin.into(), self.ray.direction.into())
    }
}

/// A shadow ray waiting in the queue of the block at its place, packed as a
/// [`RayWorkItem`] is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShadowWorkItem {
    ray: PackedShadowRay,
    /// Its block list and place.
    pub blocks: BlockList,
}

/// A [`ShadowRay`] without the padding of its aligned vectors.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PackedShadowRay {
    origin: Vec3,
    direction: Vec3,
    tmax: f32,
    contribution: Vec3,
    place: PackedPlace,
}

impl ShadowWorkItem {
    /// Returns the work item of a shadow ray.
    pub fn new(ray: ShadowRay, blocks: BlockList) -> Self {
        Self {
            ray: PackedShadowRay {
                origin: ray.origin.into(),
                direction: ray.direction.into(),
                tmax: ray.tmax,
                contribution: ray.contribution,
                place: PackedPlace::new(ray.pixel, ray.sample, ray.depth, ray.replay),
            },
            blocks,
        }
    }

    /// Returns the ray's pixel, sample, depth and replay mark, read without unpacking it.
    pub fn place(&self) -> (u32, u32, u32, bool) {
        self.ray.place.get()
    }

    /// Clears the replay mark, as [`RayWorkItem::keep`] does.
    pub fn keep(&mut self) {
        self.ray.place.keep();
    }

    /// Returns the shadow ray.
    pub fn ray(&self) -> ShadowRay {
        let r = &self.ray;
        let (pixel, sample, depth, replay) = r.place.get();
        ShadowRay {
            origin: r.origin.into(),
            direction: r.direction.into(),
            tmax: r.tmax,
            contribution: r.contribution,
            pixel,
            sample,
            depth,
            replay,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::limits::MAX_SIDE;
    use super::*;

    #[test]
    fn packed_rays_are_the_rays() {
        let ray = PathRay {
            origin: Vec3A::new(1.0, -2.0, 3.5),
            direction: Vec3A::new(0.0, -0.6, 0.8),
            throughput: Vec3::new(0.5, 0.25, 1.0),
            pixel: 7,
            sample: 3,
            depth: 2,
            replay: true,
        };
        let blocks = BlockList::new(&[BlockPlace::new(0.0, BlockId(4))]).unwrap();
        assert_eq!(RayWorkItem::new(ray, ClosestHit::NONE, blocks).ray(), ray);
        let shadow = ShadowRay {
            origin: ray.origin,
            direction: ray.direction,
            tmax: 9.0,
            contribution: ray.throughput,
            pixel: 7,
            sample: 3,
            depth: 2,
            replay: false,
        };
        assert_eq!(ShadowWorkItem::new(shadow, blocks).ray(), shadow);
        // The largest place a run may have: the largest square image, its last sample, the
        // deepest segment, traced again.
        let last = PathRay {
            pixel: MAX_SIDE * MAX_SIDE - 1,
            sample: MAX_SPP - 1,
            depth: MAX_DEPTH - 1,
            ..ray
        };
        let mut item = RayWorkItem::new(last, ClosestHit::NONE, blocks);
        assert_eq!(item.ray(), last);
        item.keep();
        assert_eq!(
            (item.place(), item.ray().replay),
            ((last.pixel, 999_999, 63, false), false)
        );
    }

    #[test]
    fn work_items_stay_small() {
        // Every visit of a block copies a work item: size matters.
        assert_eq!(size_of::<RayWorkItem>(), 88);
        assert_eq!(size_of::<ShadowWorkItem>(), 80);
    }
}
