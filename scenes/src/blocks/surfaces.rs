//! What shading needs of every block's triangles, replicated beside the top level: a ray can
//! finish (and be shaded) in a job on another block than the one it hit, and an out-of-core
//! run must not have to hold the hit block's geometry then.

use glam::Vec3;

use super::{BlockId, SceneBlock};

/// Each triangle's unit geometric normal and scene material, by block and block-local index.
#[derive(Clone, Debug, Default)]
pub struct SurfaceTable {
    /// Per block: its triangles' normals and materials, in the block's triangle order.
    blocks: Vec<Vec<Surface>>,
}

/// One triangle's shading data.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surface {
    /// Unit geometric normal (either side).
    pub normal: Vec3,
    /// Scene material id.
    pub material: u32,
}

impl SurfaceTable {
    /// Collects the table of `blocks`, given in id order.
    pub fn new(blocks: &[SceneBlock]) -> Self {
        let blocks = blocks
            .iter()
            .map(|block| {
                (0..block.triangles.len() as u32)
                    .map(|i| Surface {
                        normal: Vec3::from(block.normal(i)),
                        material: block.material_ids[i as usize],
                    })
                    .collect()
            })
            .collect();
        Self { blocks }
    }

    /// Returns triangle `triangle` of block `block`.
    pub fn get(&self, block: BlockId, triangle: u32) -> Surface {
        self.blocks[block.index()][triangle as usize]
    }
}
