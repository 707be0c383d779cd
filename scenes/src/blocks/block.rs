//! One SceneData block: its triangles in BVH order, their materials and the block's own BVH.

use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use glam::Vec3A;
use obvhs::BvhBuildParams;
use obvhs::aabb::Aabb;
use obvhs::cwbvh::CwBvh;
use obvhs::cwbvh::builder::build_cwbvh_from_tris;
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::triangle::Triangle;

use super::{BlockId, IntersectionTriangles};
use crate::scene::Scene;

/// A SceneData block. Triangles are stored in the order of the BVH's leaves, so a leaf's
/// primitive index is the triangle's index here.
#[derive(Clone, Debug)]
pub struct SceneBlock {
    /// The block's id within its block set.
    pub id: BlockId,
    /// An id unique among every block built by this process, for caches of uploaded blocks.
    pub uid: u64,
    /// Bounds of the block's triangles, padded by a relative epsilon so that a hit on the block's
    /// boundary is never outside it.
    pub bounds: Aabb,
    /// Triangles in BVH leaf order.
    pub triangles: Vec<Triangle>,
    /// The same triangles precomputed for the CPU kernel (not counted in
    /// [`SceneBlock::byte_size`]: derived data, rebuilt when a block is read from its file).
    pub intersection: IntersectionTriangles,
    /// Scene material id of each triangle.
    pub material_ids: Vec<u32>,
    /// Scene triangle index of each triangle.
    pub scene_triangles: Vec<u32>,
    /// The block's compressed wide BVH (its primitive index table is folded into the order above).
    pub bvh: CwBvh,
}

/// The next [`SceneBlock::uid`].
static NEXT_UID: AtomicU64 = AtomicU64::new(0);

/// Relative padding of block bounds.
const BOUNDS_PADDING: f32 = 1e-5;

impl SceneBlock {
    /// Builds a block from the scene triangles at `indices`.
    pub fn build(id: BlockId, scene: &Scene, indices: &[u32]) -> Self {
        let source: Vec<Triangle> = indices
            .iter()
            .map(|&i| scene.triangles[i as usize])
            .collect();
        let mut bvh = build_cwbvh_from_tris(
            &source,
            BvhBuildParams::medium_build(),
            &mut Duration::default(),
        );
        let order = std::mem::take(&mut bvh.primitive_indices);
        let triangles: Vec<Triangle> = order.iter().map(|&k| source[k as usize]).collect();
        let scene_triangles: Vec<u32> = order.iter().map(|&k| indices[k as usize]).collect();
        let material_ids = scene_triangles
            .iter()
            .map(|&i| scene.material_ids[i as usize])
            .collect();
        let mut bounds = Aabb::empty();
        for t in &source {
            bounds = bounds.union(&t.aabb());
        }
        // Relative to the block's size, and never below a few float steps at its coordinates.
        let magnitude = bounds.min.abs().max(bounds.max.abs()).max_element();
        let pad = Vec3A::splat(
            (BOUNDS_PADDING * bounds.diagonal().max_element()).max(8.0 * f32::EPSILON * magnitude),
        );
        bounds = Aabb::new(bounds.min - pad, bounds.max + pad);
        let uid = NEXT_UID.fetch_add(1, Ordering::Relaxed);
        Self {
            id,
            uid,
            bounds,
            intersection: IntersectionTriangles::new(&triangles),
            triangles,
            material_ids,
            scene_triangles,
            bvh,
        }
    }

    /// Returns the bytes this block occupies: what a transfer moves and what a memory's capacity
    /// counts (triangles, material and scene ids, BVH nodes).
    pub fn byte_size(&self) -> u64 {
        let per_triangle = size_of::<Triangle>() + 2 * size_of::<u32>();
        (self.triangles.len() * per_triangle + self.bvh.nodes.len() * size_of::<CwBvhNode>()) as u64
    }

    /// Returns the unit geometric normal of the block's triangle `index`.
    pub fn normal(&self, index: u32) -> Vec3A {
        self.triangles[index as usize].compute_normal()
    }
}
