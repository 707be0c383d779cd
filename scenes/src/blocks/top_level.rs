//! The replicated top level: block bounds, and the order in which a ray meets the blocks.

use glam::Vec3A;
use obvhs::aabb::Aabb;
use obvhs::ray::safe_inverse;

use super::BlockId;

/// Where a ray stands in its ordered block list: the block it is queued for and the distance
/// at which it enters it. Lists are ordered by entry distance, ties by block id.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BlockPlace {
    /// Distance along the ray at which it enters the block (0 when it starts inside).
    pub entry: f32,
    /// The block.
    pub block: BlockId,
}

impl BlockPlace {
    /// Returns true when `self` comes strictly before `other` in a ray's block list.
    fn precedes(&self, other: &BlockPlace) -> bool {
        (self.entry, self.block.0) < (other.entry, other.block.0)
    }
}

/// The bounds of every block. A ray's block list is recomputed from them on demand, never
/// stored, so that a ray carries only its place in the list.
#[derive(Clone, Debug)]
pub struct TopLevel {
    bounds: Vec<Aabb>,
}

impl TopLevel {
    /// Builds the top level over the block bounds (`bounds[i]` is block `i`'s).
    pub fn new(bounds: Vec<Aabb>) -> Self {
        Self { bounds }
    }

    /// Returns the bytes of the top level (it is replicated on every memory).
    pub fn byte_size(&self) -> u64 {
        (self.bounds.len() * size_of::<Aabb>()) as u64
    }

    /// Returns the first block the ray meets within `[0, tmax]`.
    pub fn first(&self, origin: Vec3A, direction: Vec3A, tmax: f32) -> Option<BlockPlace> {
        self.after(origin, direction, None, tmax)
    }

    /// Returns the block after `place` in the ray's list, among blocks entered within `tmax`.
    pub fn next(
        &self,
        origin: Vec3A,
        direction: Vec3A,
        place: BlockPlace,
        tmax: f32,
    ) -> Option<BlockPlace> {
        self.after(origin, direction, Some(place), tmax)
    }

    /// Returns the earliest block whose place comes after `after` (all blocks when `None`).
    fn after(
        &self,
        origin: Vec3A,
        direction: Vec3A,
        after: Option<BlockPlace>,
        tmax: f32,
    ) -> Option<BlockPlace> {
        let inv = Vec3A::new(
            safe_inverse(direction.x),
            safe_inverse(direction.y),
            safe_inverse(direction.z),
        );
        let mut best: Option<BlockPlace> = None;
        for (i, bounds) in self.bounds.iter().enumerate() {
            let Some(entry) = entry_distance(bounds, origin, inv, tmax) else {
                continue;
            };
            let place = BlockPlace {
                entry,
                block: BlockId(i as u32),
            };
            if after.is_some_and(|a| !a.precedes(&place)) {
                continue;
            }
            if best.is_none_or(|b| place.precedes(&b)) {
                best = Some(place);
            }
        }
        best
    }
}

/// Returns the distance at which the ray enters `bounds` (0 when it starts inside), if it does
/// so within `[0, tmax]`.
fn entry_distance(bounds: &Aabb, origin: Vec3A, inv_direction: Vec3A, tmax: f32) -> Option<f32> {
    let t1 = (bounds.min - origin) * inv_direction;
    let t2 = (bounds.max - origin) * inv_direction;
    // The safe inverse keeps every product finite, so no NaN reaches min and max.
    let near = t1.min(t2).max_element().max(0.0);
    let far = t1.max(t2).min_element().min(tmax);
    (near <= far).then_some(near)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box(x: f32) -> Aabb {
        Aabb::new(Vec3A::new(x, 0.0, 0.0), Vec3A::new(x + 1.0, 1.0, 1.0))
    }

    #[test]
    fn orders_blocks_by_entry_then_id() {
        // Blocks 0 and 2 overlap exactly; block 1 lies between them and the ray's start.
        let top = TopLevel::new(vec![
            unit_box(4.0),
            unit_box(2.0),
            unit_box(4.0),
            unit_box(-3.0),
        ]);
        let (o, d) = (Vec3A::new(0.0, 0.5, 0.5), Vec3A::X);
        let mut order = Vec::new();
        let mut place = top.first(o, d, f32::INFINITY);
        while let Some(p) = place {
            order.push((p.block.0, p.entry));
            place = top.next(o, d, p, f32::INFINITY);
        }
        assert_eq!(order, vec![(1, 2.0), (0, 4.0), (2, 4.0)]);
        assert_eq!(top.first(o, d, 1.5), None);
    }

    #[test]
    fn a_ray_starting_inside_enters_at_zero() {
        let top = TopLevel::new(vec![unit_box(0.0)]);
        let place = top
            .first(Vec3A::splat(0.5), Vec3A::Y, f32::INFINITY)
            .unwrap();
        assert_eq!(place.entry, 0.0);
    }
}
