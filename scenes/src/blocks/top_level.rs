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

/// The bounds of every block, and a small BVH over them that gives a ray its block list.
#[derive(Clone, Debug)]
pub struct TopLevel {
    bounds: Vec<Aabb>,
    nodes: Vec<Node>,
    /// Block indices in leaf order.
    order: Vec<u32>,
}

/// A node of the top-level BVH: a leaf holds `count` blocks from `first` in `order`; an inner
/// node (`count == 0`) has its children at `first` and `first + 1`.
#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    first: u32,
    count: u32,
}

/// Blocks per top-level leaf.
const LEAF_SIZE: usize = 2;

impl TopLevel {
    /// Builds the top level over the block bounds (`bounds[i]` is block `i`'s).
    pub fn new(bounds: Vec<Aabb>) -> Self {
        let mut order: Vec<u32> = (0..bounds.len() as u32).collect();
        let mut nodes = vec![Node {
            bounds: Aabb::empty(),
            first: 0,
            count: 0,
        }];
        build(&bounds, &mut order, 0, bounds.len(), 0, &mut nodes);
        Self {
            bounds,
            nodes,
            order,
        }
    }

    /// Returns the bytes of the top level (it is replicated on every memory).
    pub fn byte_size(&self) -> u64 {
        (self.bounds.len() * size_of::<Aabb>()
            + self.nodes.len() * size_of::<Node>()
            + self.order.len() * 4) as u64
    }

    /// Returns the ray's block list: every block it meets within `[0, tmax]`, ordered by
    /// entry distance, ties by block id.
    pub fn blocks_along(&self, origin: Vec3A, direction: Vec3A, tmax: f32) -> Vec<BlockPlace> {
        let mut places = Vec::new();
        self.blocks_along_into(origin, direction, tmax, &mut places);
        places
    }

    /// Writes the ray's block list into `places` (cleared first), so that a caller can reuse
    /// one buffer for many rays.
    pub fn blocks_along_into(
        &self,
        origin: Vec3A,
        direction: Vec3A,
        tmax: f32,
        places: &mut Vec<BlockPlace>,
    ) {
        places.clear();
        if self.bounds.is_empty() {
            return;
        }
        let inv = Vec3A::new(
            safe_inverse(direction.x),
            safe_inverse(direction.y),
            safe_inverse(direction.z),
        );
        let mut stack = [0u32; 64];
        let mut depth = 1;
        while depth > 0 {
            depth -= 1;
            let node = &self.nodes[stack[depth] as usize];
            if interval(&node.bounds, origin, inv, tmax).is_none() {
                continue;
            }
            if node.count == 0 {
                stack[depth] = node.first;
                stack[depth + 1] = node.first + 1;
                depth += 2;
                continue;
            }
            for &block in &self.order[node.first as usize..(node.first + node.count) as usize] {
                if let Some((entry, _)) = interval(&self.bounds[block as usize], origin, inv, tmax)
                {
                    places.push(BlockPlace {
                        entry,
                        block: BlockId(block),
                    });
                }
            }
        }
        places.sort_unstable_by(|a, b| {
            (a.entry, a.block.0)
                .partial_cmp(&(b.entry, b.block.0))
                .expect("entries are not NaN")
        });
    }
}

/// Builds the subtree of `order[start..end]` into `nodes[index]`: median split of the box
/// centres along their widest axis.
fn build(
    bounds: &[Aabb],
    order: &mut [u32],
    start: usize,
    end: usize,
    index: usize,
    nodes: &mut Vec<Node>,
) {
    let mut node_bounds = Aabb::empty();
    let mut centres = Aabb::empty();
    for &b in &order[start..end] {
        node_bounds = node_bounds.union(&bounds[b as usize]);
        centres.extend(bounds[b as usize].center());
    }
    if end - start <= LEAF_SIZE {
        nodes[index] = Node {
            bounds: node_bounds,
            first: start as u32,
            count: (end - start) as u32,
        };
        return;
    }
    let axis = centres.largest_axis();
    let middle = (start + end) / 2;
    order[start..end].select_nth_unstable_by(middle - start, |a, b| {
        let key = |i: &u32| (bounds[*i as usize].center()[axis], *i);
        key(a).partial_cmp(&key(b)).expect("finite bounds")
    });
    let first = nodes.len();
    nodes.push(Node {
        bounds: Aabb::empty(),
        first: 0,
        count: 0,
    });
    nodes.push(Node {
        bounds: Aabb::empty(),
        first: 0,
        count: 0,
    });
    nodes[index] = Node {
        bounds: node_bounds,
        first: first as u32,
        count: 0,
    };
    build(bounds, order, start, middle, first, nodes);
    build(bounds, order, middle, end, first + 1, nodes);
}

/// Returns the interval `[near, far]` of the ray inside `bounds`, clipped to `[0, tmax]`
/// (`near` is 0 when it starts inside), if it is not empty.
fn interval(bounds: &Aabb, origin: Vec3A, inv_direction: Vec3A, tmax: f32) -> Option<(f32, f32)> {
    let t1 = (bounds.min - origin) * inv_direction;
    let t2 = (bounds.max - origin) * inv_direction;
    // The safe inverse keeps every product finite, so no NaN reaches min and max.
    let near = t1.min(t2).max_element().max(0.0);
    let far = t1.max(t2).min_element().min(tmax);
    (near <= far).then_some((near, far))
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
        let order: Vec<(u32, f32)> = top
            .blocks_along(o, d, f32::INFINITY)
            .iter()
            .map(|p| (p.block.0, p.entry))
            .collect();
        assert_eq!(order, vec![(1, 2.0), (0, 4.0), (2, 4.0)]);
        assert!(top.blocks_along(o, d, 1.5).is_empty());
    }

    #[test]
    fn the_bvh_gives_the_order_of_a_full_scan() {
        // A 5 x 5 x 3 lattice of overlapping boxes, and rays from a spread of origins.
        let mut boxes = Vec::new();
        for i in 0..75 {
            let c = Vec3A::new((i % 5) as f32, ((i / 5) % 5) as f32, (i / 25) as f32) * 0.8;
            boxes.push(Aabb::new(c, c + Vec3A::splat(1.0 + (i % 3) as f32 * 0.2)));
        }
        let top = TopLevel::new(boxes.clone());
        for r in 0..200 {
            let f = r as f32;
            let o = Vec3A::new(
                (f * 0.37).sin() * 6.0,
                (f * 0.71).cos() * 6.0,
                (f * 0.13).sin() * 4.0,
            );
            let d = Vec3A::new((f * 1.3).cos(), (f * 0.9).sin(), (f * 2.1).cos()).normalize();
            let inv = Vec3A::new(safe_inverse(d.x), safe_inverse(d.y), safe_inverse(d.z));
            let mut expected: Vec<(f32, u32)> = boxes
                .iter()
                .enumerate()
                .filter_map(|(i, b)| {
                    interval(b, o, inv, f32::INFINITY).map(|(near, _)| (near, i as u32))
                })
                .collect();
            expected.sort_by(|a, b| a.partial_cmp(b).unwrap());
            let got: Vec<(f32, u32)> = top
                .blocks_along(o, d, f32::INFINITY)
                .iter()
                .map(|p| (p.entry, p.block.0))
                .collect();
            assert_eq!(got, expected, "ray {r}");
        }
    }

    #[test]
    fn a_ray_starting_inside_enters_at_zero() {
        let top = TopLevel::new(vec![unit_box(0.0)]);
        let places = top.blocks_along(Vec3A::splat(0.5), Vec3A::Y, f32::INFINITY);
        assert_eq!(places[0].entry, 0.0);
    }
}
