//! SceneData blocks: the scene cut into pieces that each own their triangles, materials and
//! BVH, and the small replicated top level that orders the blocks along a ray.

mod block;
mod intersection;
mod partition;
pub mod store;
mod surfaces;
mod top_level;

pub use block::SceneBlock;
pub use intersection::IntersectionTriangles;
pub use partition::Subdivision;
pub use store::{BlockStore, StoreReport};
pub use surfaces::{Surface, SurfaceTable};
pub use top_level::{BlockPlace, TopLevel};

use crate::error::SceneError;
use crate::scene::Scene;

/// Identifies a SceneData block: its index in its [`BlockSet`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct BlockId(pub u32);

impl BlockId {
    /// Returns the id as an index into the block list.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

impl std::fmt::Display for BlockId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "b{}", self.0)
    }
}

/// A scene subdivided into SceneData blocks, with the top level over their bounds.
#[derive(Debug)]
pub struct BlockSet {
    /// The blocks; `blocks[i].id == BlockId(i)`.
    pub blocks: Vec<SceneBlock>,
    /// The replicated top level.
    pub top_level: TopLevel,
    /// The replicated shading data of every block's triangles.
    pub surfaces: SurfaceTable,
}

impl BlockSet {
    /// Subdivides `scene` into (at most, for the grid) `count` blocks and builds each block's BVH.
    pub fn build(
        scene: &Scene,
        count: usize,
        subdivision: Subdivision,
    ) -> Result<Self, SceneError> {
        if count == 0 {
            return Err(SceneError::Parameter {
                name: "blocks".into(),
                message: "must be at least 1".into(),
            });
        }
        let groups = subdivision.partition(scene, count);
        let blocks: Vec<SceneBlock> = groups
            .iter()
            .enumerate()
            .map(|(i, indices)| SceneBlock::build(BlockId(i as u32), scene, indices))
            .collect();
        let top_level = TopLevel::new(blocks.iter().map(|b| b.bounds).collect());
        let surfaces = SurfaceTable::new(&blocks);
        Ok(Self {
            blocks,
            top_level,
            surfaces,
        })
    }

    /// Returns the block with the given id.
    pub fn block(&self, id: BlockId) -> &SceneBlock {
        &self.blocks[id.index()]
    }

    /// Returns the sum of the blocks' byte sizes.
    pub fn total_bytes(&self) -> u64 {
        self.blocks.iter().map(SceneBlock::byte_size).sum()
    }
}
