//! The replicated top level: block bounds, and the order in which a ray meets the blocks.

use glam::{Vec3A, Vec4};
use obvhs::aabb::Aabb;
use obvhs::ray::safe_inverse;

use super::BlockId;
use crate::cpu_features::on_this_cpu;

/// Where a ray stands in its ordered block list: the block it is queued for and the distance
/// at which it enters it. Lists are ordered by entry distance, ties by block id: a place is
/// packed as that one integer key (the entry's bits above the block id), so that a list sorts
/// as plain integers. Entries are not negative (a -0.0 is kept as 0.0, which it equals) nor
/// NaN, so their bits order as they do.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct BlockPlace(u64);

impl BlockPlace {
    /// Returns the place of `block`, entered at distance `entry`.
    #[inline]
    pub fn new(entry: f32, block: BlockId) -> Self {
        Self((u64::from((entry + 0.0).to_bits()) << 32) | u64::from(block.0))
    }

    /// Returns the distance along the ray at which it enters the block (0 when it starts
    /// inside).
    #[inline]
    pub fn entry(self) -> f32 {
        f32::from_bits((self.0 >> 32) as u32)
    }

    /// Returns the block.
    #[inline]
    pub fn block(self) -> BlockId {
        BlockId(self.0 as u32)
    }
}

/// The bounds of every block, and a small four-wide BVH over them that gives a ray its block
/// list.
#[derive(Clone, Debug)]
pub struct TopLevel {
    bounds: Vec<Aabb>,
    /// The BVH; the root is `nodes[0]`.
    nodes: Vec<WideNode>,
    /// With few blocks, every block [`FLAT_LANES`] at a time, in id order (tested without the
    /// BVH).
    groups: Vec<FlatGroup>,
}

/// Most blocks tested one by one, [`FLAT_LANES`] at a time, rather than through the BVH.
const FLAT_BLOCKS: usize = 64;

/// Blocks a group of the flat test holds.
const FLAT_LANES: usize = 8;

// The flat test's lanes fill its buffer of met blocks exactly: a write past the last met one
// stays inside it.
const _: () = assert!(FLAT_BLOCKS.is_multiple_of(FLAT_LANES));

/// Up to [`FLAT_LANES`] blocks' bounds, laid out lane by lane, for the flat test: group `g`'s
/// lane `i` holds block `g * FLAT_LANES + i`.
#[derive(Clone, Copy, Debug)]
struct FlatGroup {
    min: [[f32; FLAT_LANES]; 3],
    max: [[f32; FLAT_LANES]; 3],
    /// Bit `i` set when lane `i` holds a block.
    lanes: u32,
}

impl FlatGroup {
    /// Returns which lanes the ray meets (bit `i` for lane `i`) and the distances at which it
    /// enters them, with [`WideNode::meets`]'s operations in its order, lane by lane, written
    /// so that the compiler tests the lanes at once (eight wide where the CPU has AVX).
    #[inline(always)]
    fn meets(&self, origin: [f32; 3], inverse: [f32; 3], tmax: f32) -> (u32, [f32; FLAT_LANES]) {
        // As SSE's min and max: the second operand unless the first is smaller (larger).
        let min = |a: f32, b: f32| if a < b { a } else { b };
        let max = |a: f32, b: f32| if a > b { a } else { b };
        let mut near = [0.0; FLAT_LANES];
        let mut far = [0.0; FLAT_LANES];
        for lane in 0..FLAT_LANES {
            let t = |axis: usize, bound: &[[f32; FLAT_LANES]; 3]| {
                (bound[axis][lane] - origin[axis]) * inverse[axis]
            };
            let (t1x, t2x) = (t(0, &self.min), t(0, &self.max));
            let (t1y, t2y) = (t(1, &self.min), t(1, &self.max));
            let (t1z, t2z) = (t(2, &self.min), t(2, &self.max));
            near[lane] = max(max(max(min(t1x, t2x), min(t1y, t2y)), min(t1z, t2z)), 0.0);
            far[lane] = min(min(min(max(t1x, t2x), max(t1y, t2y)), max(t1z, t2z)), tmax);
        }
        let mut hit = 0;
        for lane in 0..FLAT_LANES {
            hit |= u32::from(near[lane] <= far[lane]) << lane;
        }
        (hit & self.lanes, near)
    }
}

/// A node of the top-level BVH: up to four children, each a block or another node, with
/// their bounds laid out lane by lane so that one ray meets all four at once.
#[derive(Clone, Copy, Debug)]
struct WideNode {
    min: [Vec4; 3],
    max: [Vec4; 3],
    /// Per lane: a block id with [`BLOCK`] set, or a node index.
    children: [u32; 4],
    /// Bit `i` set when lane `i` holds a child.
    lanes: u32,
}

impl WideNode {
    /// Returns which lanes the ray meets (bit `i` for lane `i`) and the distances at which it
    /// enters them: the intervals `interval` gives one box at a time.
    #[inline]
    fn meets(&self, ray: &Lanes) -> (u32, [f32; 4]) {
        let (o, i) = (&ray.origin, &ray.inverse);
        let t1x = (self.min[0] - o[0]) * i[0];
        let t2x = (self.max[0] - o[0]) * i[0];
        let t1y = (self.min[1] - o[1]) * i[1];
        let t2y = (self.max[1] - o[1]) * i[1];
        let t1z = (self.min[2] - o[2]) * i[2];
        let t2z = (self.max[2] - o[2]) * i[2];
        let near = t1x
            .min(t2x)
            .max(t1y.min(t2y))
            .max(t1z.min(t2z))
            .max(Vec4::ZERO);
        let far = t1x
            .max(t2x)
            .min(t1y.max(t2y))
            .min(t1z.max(t2z))
            .min(ray.tmax);
        (near.cmple(far).bitmask() & self.lanes, near.to_array())
    }
}

/// A ray in every lane.
struct Lanes {
    origin: [Vec4; 3],
    inverse: [Vec4; 3],
    tmax: Vec4,
}

impl Lanes {
    fn new(origin: Vec3A, direction: Vec3A, tmax: f32) -> Self {
        let inv = inverse(direction);
        Self {
            origin: [origin.x, origin.y, origin.z].map(Vec4::splat),
            inverse: [inv.x, inv.y, inv.z].map(Vec4::splat),
            tmax: Vec4::splat(tmax),
        }
    }
}

/// Marks a wide node's child as a block.
const BLOCK: u32 = 1 << 31;

/// Blocks per leaf of the binary BVH the wide one is collapsed from.
const LEAF_SIZE: usize = 2;

/// A node of the binary BVH built first: a leaf holds `count` blocks from `first` in
/// `order`; an inner node (`count == 0`) has its children at `first` and `first + 1`.
#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    first: u32,
    count: u32,
}

impl TopLevel {
    /// Builds the top level over the block bounds (`bounds[i]` is block `i`'s).
    pub fn new(bounds: Vec<Aabb>) -> Self {
        assert!(bounds.len() < BLOCK as usize, "block ids fit in 31 bits");
        let mut order: Vec<u32> = (0..bounds.len() as u32).collect();
        let mut binary = vec![Node {
            bounds: Aabb::empty(),
            first: 0,
            count: 0,
        }];
        build(&bounds, &mut order, 0, bounds.len(), 0, &mut binary);
        let mut nodes = Vec::new();
        if !bounds.is_empty() {
            collapse(&bounds, &binary, &order, 0, &mut nodes);
        }
        let groups = if bounds.len() <= FLAT_BLOCKS {
            bounds
                .chunks(FLAT_LANES)
                .map(|chunk| {
                    let mut group = FlatGroup {
                        min: [[0.0; FLAT_LANES]; 3],
                        max: [[0.0; FLAT_LANES]; 3],
                        lanes: 0,
                    };
                    for (lane, b) in chunk.iter().enumerate() {
                        for axis in 0..3 {
                            group.min[axis][lane] = b.min[axis];
                            group.max[axis][lane] = b.max[axis];
                        }
                        group.lanes |= 1 << lane;
                    }
                    group
                })
                .collect()
        } else {
            Vec::new()
        };
        Self {
            bounds,
            nodes,
            groups,
        }
    }

    /// Returns the ray's block list: every block it meets within `[0, tmax]`, ordered by
    /// entry distance, ties by block id.
    pub fn blocks_along(&self, origin: Vec3A, direction: Vec3A, tmax: f32) -> Vec<BlockPlace> {
        let mut places = Vec::new();
        self.blocks_along_into(origin, direction, tmax, usize::MAX, &mut places);
        places
    }

    /// Writes the ray's block list into `places` (cleared first), so that a caller can reuse
    /// one buffer for many rays: every block the ray meets within `[0, tmax]`, its first
    /// `first` places in order (by entry distance, ties by block id), the others after them in
    /// no particular order. A ray meets many blocks where their bounds overlap (a kitchen
    /// ray about 13 of its 64, some of them tens) and most rays use few of them: ordering only
    /// those costs a selection, not a sort.
    pub fn blocks_along_into(
        &self,
        origin: Vec3A,
        direction: Vec3A,
        tmax: f32,
        first: usize,
        places: &mut Vec<BlockPlace>,
    ) {
        self.gather(origin, direction, tmax, places);
        order_first(places, first);
    }

    /// Writes into `places` (cleared first) the blocks of the ray's list after `after`, which
    /// must be on it: the rest of the list of [`TopLevel::blocks_along_into`], computed again,
    /// its first `first` places in order.
    pub fn blocks_after_into(
        &self,
        origin: Vec3A,
        direction: Vec3A,
        tmax: f32,
        after: BlockId,
        first: usize,
        places: &mut Vec<BlockPlace>,
    ) {
        self.gather(origin, direction, tmax, places);
        let at = places
            .iter()
            .find(|p| p.block() == after)
            .copied()
            .expect("the block is on the ray's list");
        places.retain(|&p| p > at);
        order_first(places, first);
    }

    /// Writes into `places` (cleared first) every block the ray meets within `[0, tmax]`,
    /// with its entry distance, in no particular order.
    fn gather(&self, origin: Vec3A, direction: Vec3A, tmax: f32, places: &mut Vec<BlockPlace>) {
        places.clear();
        if self.nodes.is_empty() {
            return;
        }
        if !self.groups.is_empty() {
            // Few blocks: testing them all costs less than walking the BVH.
            self.gather_flat(origin, direction, tmax, places);
            return;
        }
        let ray = Lanes::new(origin, direction, tmax);
        let mut stack = [0u32; 64];
        let mut depth = 1;
        while depth > 0 {
            depth -= 1;
            let node = &self.nodes[stack[depth] as usize];
            let (mut hit, near) = node.meets(&ray);
            while hit != 0 {
                let lane = hit.trailing_zeros() as usize;
                hit &= hit - 1;
                let child = node.children[lane];
                if child & BLOCK != 0 {
                    places.push(BlockPlace::new(near[lane], BlockId(child & !BLOCK)));
                } else {
                    stack[depth] = child;
                    depth += 1;
                }
            }
        }
    }

    /// [`TopLevel::gather`] with few blocks: every block tested, [`FLAT_LANES`] at a time,
    /// compiled for this CPU's vector features where it has them ([`on_this_cpu`]: the same
    /// operations on the same numbers, so the same places either way).
    fn gather_flat(
        &self,
        origin: Vec3A,
        direction: Vec3A,
        tmax: f32,
        places: &mut Vec<BlockPlace>,
    ) {
        on_this_cpu(
            #[inline(always)]
            || self.gather_flat_lanes(origin, direction, tmax, places),
        );
    }

    /// Adds to `places` every block the ray meets within `[0, tmax]`, testing every group.
    /// Every lane is written and only a met one kept (the next write goes past it), so that
    /// which lanes a ray meets, different from ray to ray, is no branch to mispredict.
    #[inline(always)]
    fn gather_flat_lanes(
        &self,
        origin: Vec3A,
        direction: Vec3A,
        tmax: f32,
        places: &mut Vec<BlockPlace>,
    ) {
        let inv = inverse(direction);
        let (origin, inverse) = ([origin.x, origin.y, origin.z], [inv.x, inv.y, inv.z]);
        let mut met = [BlockPlace(0); FLAT_BLOCKS];
        let mut n = 0;
        for (g, group) in self.groups.iter().enumerate() {
            let (hit, near) = group.meets(origin, inverse, tmax);
            for (lane, &entry) in near.iter().enumerate() {
                met[n] = BlockPlace::new(entry, BlockId((g * FLAT_LANES + lane) as u32));
                n += (hit >> lane & 1) as usize;
            }
        }
        places.extend_from_slice(&met[..n]);
    }

    /// Returns the distance at which the ray enters `block`, as its block list has it
    /// (the ray must meet the block).
    pub fn entry(&self, block: BlockId, origin: Vec3A, direction: Vec3A) -> f32 {
        let (near, _) = slabs(&self.bounds[block.index()], origin, inverse(direction));
        near
    }
}

/// Puts the `first` smallest places of a list first, in order (all of them when the list is
/// that short), and the rest after them in no particular order.
fn order_first(places: &mut [BlockPlace], first: usize) {
    if places.len() > first {
        places.select_nth_unstable(first);
    }
    let first = first.min(places.len());
    places[..first].sort_unstable();
}

/// Returns the safe inverse of a direction, as every top-level test takes it.
fn inverse(direction: Vec3A) -> Vec3A {
    Vec3A::new(
        safe_inverse(direction.x),
        safe_inverse(direction.y),
        safe_inverse(direction.z),
    )
}

/// Collapses the binary subtree at `binary[index]` into wide node `nodes.len()` and its
/// descendants: a node takes the children of its children while they fit in four lanes,
/// larger boxes first. Returns the wide node's index.
fn collapse(
    bounds: &[Aabb],
    binary: &[Node],
    order: &[u32],
    index: usize,
    nodes: &mut Vec<WideNode>,
) -> u32 {
    // A child is a binary node or a block.
    #[derive(Clone, Copy)]
    enum Child {
        Node(usize),
        Block(u32),
    }
    let area = |child: &Child| match *child {
        Child::Node(n) => binary[n].bounds.half_area(),
        Child::Block(_) => 0.0,
    };
    let expansion = |n: usize| -> Vec<Child> {
        let node = binary[n];
        if node.count == 0 {
            vec![
                Child::Node(node.first as usize),
                Child::Node(node.first as usize + 1),
            ]
        } else {
            order[node.first as usize..(node.first + node.count) as usize]
                .iter()
                .map(|&b| Child::Block(b))
                .collect()
        }
    };
    let mut children = expansion(index);
    loop {
        // The largest expandable child whose children fit.
        let candidate = children
            .iter()
            .enumerate()
            .filter_map(|(i, c)| match *c {
                Child::Node(n) if children.len() - 1 + expansion(n).len() <= 4 => Some((i, n)),
                _ => None,
            })
            .max_by(|a, b| {
                area(&Child::Node(a.1))
                    .partial_cmp(&area(&Child::Node(b.1)))
                    .expect("finite bounds")
            });
        let Some((i, n)) = candidate else {
            break;
        };
        children.splice(i..=i, expansion(n));
    }
    let me = nodes.len();
    nodes.push(WideNode {
        min: [Vec4::ZERO; 3],
        max: [Vec4::ZERO; 3],
        children: [0; 4],
        lanes: 0,
    });
    let mut wide = WideNode {
        min: [Vec4::ZERO; 3],
        max: [Vec4::ZERO; 3],
        children: [0; 4],
        lanes: 0,
    };
    let (mut min, mut max) = ([[0.0f32; 4]; 3], [[0.0f32; 4]; 3]);
    for (lane, child) in children.iter().enumerate() {
        let (b, id) = match *child {
            Child::Node(n) => (binary[n].bounds, collapse(bounds, binary, order, n, nodes)),
            Child::Block(block) => (bounds[block as usize], block | BLOCK),
        };
        for axis in 0..3 {
            min[axis][lane] = b.min[axis];
            max[axis][lane] = b.max[axis];
        }
        wide.children[lane] = id;
        wide.lanes |= 1 << lane;
    }
    wide.min = min.map(Vec4::from_array);
    wide.max = max.map(Vec4::from_array);
    nodes[me] = wide;
    me as u32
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

/// Returns the ray's distances `(near, far)` to the slabs of `bounds` (`near` clipped to 0).
fn slabs(bounds: &Aabb, origin: Vec3A, inv_direction: Vec3A) -> (f32, f32) {
    let t1 = (bounds.min - origin) * inv_direction;
    let t2 = (bounds.max - origin) * inv_direction;
    // The safe inverse keeps every product finite, so no NaN reaches min and max.
    (t1.min(t2).max_element().max(0.0), t1.max(t2).min_element())
}

/// Returns the interval `[near, far]` of the ray inside `bounds`, clipped to `[0, tmax]`
/// (`near` is 0 when it starts inside), if it is not empty.
#[cfg(test)]
fn interval(bounds: &Aabb, origin: Vec3A, inv_direction: Vec3A, tmax: f32) -> Option<(f32, f32)> {
    let (near, far) = slabs(bounds, origin, inv_direction);
    let far = far.min(tmax);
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
            .map(|p| (p.block().0, p.entry()))
            .collect();
        assert_eq!(order, vec![(1, 2.0), (0, 4.0), (2, 4.0)]);
        assert!(top.blocks_along(o, d, 1.5).is_empty());
    }

    #[test]
    fn the_bvh_and_the_flat_test_give_the_order_of_a_full_scan() {
        // 75 blocks go through the BVH; 64, 61 (a last group of five), 57 (of one) and 48 are
        // tested eight at a time.
        for count in [75, 64, 61, 57, 48] {
            full_scan(count);
        }
    }

    fn full_scan(count: usize) {
        // A 5 x 5 x 3 lattice of overlapping boxes, and rays from a spread of origins.
        let mut boxes = Vec::new();
        for i in 0..count {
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
            // Every tenth ray along an axis (a zero component), some from a box's face, every
            // third ending short.
            let (o, d) = match r % 10 {
                0 => (Vec3A::new(0.8, 0.5, 0.5), Vec3A::X),
                5 => (o, Vec3A::NEG_Y),
                _ => {
                    let d = Vec3A::new((f * 1.3).cos(), (f * 0.9).sin(), (f * 2.1).cos());
                    (o, d.normalize())
                }
            };
            let tmax = if r % 3 == 0 { 4.5 } else { f32::INFINITY };
            let inv = Vec3A::new(safe_inverse(d.x), safe_inverse(d.y), safe_inverse(d.z));
            let mut expected: Vec<(f32, u32)> = boxes
                .iter()
                .enumerate()
                .filter_map(|(i, b)| interval(b, o, inv, tmax).map(|(near, _)| (near, i as u32)))
                .collect();
            expected.sort_by(|a, b| a.partial_cmp(b).unwrap());
            let got: Vec<(f32, u32)> = top
                .blocks_along(o, d, tmax)
                .iter()
                .map(|p| (p.entry(), p.block().0))
                .collect();
            assert_eq!(got, expected, "ray {r}");
            if count <= FLAT_BLOCKS {
                // The flat test compiled for any x86-64 (or this CPU), as without the features.
                let mut portable = Vec::new();
                top.gather_flat_lanes(o, d, tmax, &mut portable);
                portable.sort_unstable();
                let portable: Vec<(f32, u32)> =
                    portable.iter().map(|p| (p.entry(), p.block().0)).collect();
                assert_eq!(portable, expected, "ray {r}, without AVX");
            }
        }
    }

    #[test]
    fn the_rest_of_a_list_and_entries_are_those_of_the_whole_list() {
        let mut boxes = Vec::new();
        for i in 0..40 {
            let c = Vec3A::new((i % 4) as f32, ((i / 4) % 5) as f32, (i / 20) as f32) * 0.9;
            boxes.push(Aabb::new(c, c + Vec3A::splat(1.1)));
        }
        let top = TopLevel::new(boxes);
        let mut rest = Vec::new();
        for r in 0..50 {
            let f = r as f32;
            let o = Vec3A::new((f * 0.5).sin() * 5.0, (f * 0.3).cos() * 5.0, 0.5);
            let d = Vec3A::new((f * 1.7).cos(), (f * 0.4).sin(), 0.3).normalize();
            let all = top.blocks_along(o, d, 9.0);
            for (k, place) in all.iter().enumerate() {
                assert_eq!(top.entry(place.block(), o, d), place.entry());
                top.blocks_after_into(o, d, 9.0, place.block(), usize::MAX, &mut rest);
                assert_eq!(rest, all[k + 1..]);
                // Ordered up to 3: the first three of the rest, then the others in any order.
                top.blocks_after_into(o, d, 9.0, place.block(), 3, &mut rest);
                let ordered = rest.len().min(3);
                assert_eq!(rest[..ordered], all[k + 1..k + 1 + ordered]);
                let mut others = rest[ordered..].to_vec();
                others.sort_unstable();
                assert_eq!(others, all[k + 1 + ordered..]);
            }
        }
    }

    #[test]
    fn lists_of_any_length_are_ordered_by_entry_then_id_up_to_the_first_asked() {
        // Lists as long as a BVH over many blocks gives (block ids unique up to 211).
        for n in 0..150u32 {
            let mut pairs: Vec<(f32, u32)> = (0..n)
                .map(|i| (((i * 7919) % 13) as f32 * 0.5, (i * 31) % 211))
                .collect();
            if n > 2 {
                pairs[1].0 = -0.0;
            }
            let places: Vec<BlockPlace> = pairs
                .iter()
                .map(|&(e, b)| BlockPlace::new(e, BlockId(b)))
                .collect();
            pairs.sort_by(|a, b| a.partial_cmp(b).unwrap());
            for first in [0, 1, 15, usize::MAX] {
                let mut ordered = places.clone();
                order_first(&mut ordered, first);
                let head = first.min(ordered.len());
                let got: Vec<(f32, u32)> =
                    ordered.iter().map(|p| (p.entry(), p.block().0)).collect();
                assert_eq!(got[..head], pairs[..head], "{n} places, first {first}");
                ordered[head..].sort_unstable();
                assert_eq!(ordered.len(), pairs.len());
                assert!(
                    ordered[head..]
                        .iter()
                        .all(|p| ordered[..head].iter().all(|q| q < p))
                );
            }
        }
    }

    #[test]
    fn a_ray_starting_inside_enters_at_zero() {
        let top = TopLevel::new(vec![unit_box(0.0)]);
        let places = top.blocks_along(Vec3A::splat(0.5), Vec3A::Y, f32::INFINITY);
        assert_eq!(places[0].entry(), 0.0);
    }
}
