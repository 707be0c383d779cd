//! Blocks resident on the GPU: each block's BVH nodes and triangles in storage buffers, uploaded
//! once and kept, keyed by the block's process-unique uid, until evicted.

use std::collections::HashMap;

use ::wgpu::Buffer;
use obvhs::cwbvh::node::CwBvhNode;
use obvhs::triangle::Triangle;
use scenes::SceneBlock;

use super::gpu::{Gpu, error};
use crate::KernelError;

// traverse.wgsl reads obvhs's types as they lie in memory: a node as five vec4<u32> (80 bytes),
// a triangle as three vec4<f32> (48 bytes, the fourth lane of each Vec3A unused).
const _: () = assert!(size_of::<CwBvhNode>() == 80);
const _: () = assert!(size_of::<Triangle>() == 48);

/// One block's geometry on the GPU. Cloning shares the buffers, so a block evicted while a
/// batch uses it stays alive until that batch is done.
#[derive(Clone)]
pub(crate) struct ResidentBlock {
    /// The block's `CwBvhNode`s.
    pub(crate) nodes: Buffer,
    /// The block's triangles in BVH leaf order.
    pub(crate) triangles: Buffer,
}

impl ResidentBlock {
    /// Uploads a block's nodes and triangles.
    fn upload(gpu: &Gpu, block: &SceneBlock) -> Result<Self, KernelError> {
        let triangles: &[u8] = bytemuck::cast_slice(&block.triangles);
        let nodes: &[u8] = bytemuck::cast_slice(&block.bvh.nodes);
        if let Some(too_big) = [triangles.len(), nodes.len()]
            .into_iter()
            .find(|&b| b as u64 > gpu.max_binding_bytes)
        {
            return Err(error(format!(
                "block {} needs a {too_big}-byte buffer; the adapter binds at most {} bytes",
                block.id.0, gpu.max_binding_bytes
            )));
        }
        Ok(Self {
            nodes: gpu.storage_buffer("block nodes", nodes)?,
            triangles: gpu.storage_buffer("block triangles", triangles)?,
        })
    }

    /// Returns the bytes of the block's buffers.
    fn bytes(&self) -> u64 {
        self.nodes.size() + self.triangles.size()
    }
}

/// The resident blocks by uid.
#[derive(Default)]
pub(crate) struct ResidentBlocks {
    blocks: HashMap<u64, ResidentBlock>,
}

impl ResidentBlocks {
    /// Returns the block's buffers, uploading them first if the block is not resident.
    pub(crate) fn get_or_upload(
        &mut self,
        gpu: &Gpu,
        block: &SceneBlock,
    ) -> Result<ResidentBlock, KernelError> {
        if let Some(resident) = self.blocks.get(&block.uid) {
            return Ok(resident.clone());
        }
        let resident = ResidentBlock::upload(gpu, block)?;
        self.blocks.insert(block.uid, resident.clone());
        Ok(resident)
    }

    /// Returns the bytes of every resident block's buffers.
    pub(crate) fn bytes(&self) -> u64 {
        self.blocks.values().map(ResidentBlock::bytes).sum()
    }

    /// Returns whether the block is resident.
    pub(crate) fn contains(&self, uid: u64) -> bool {
        self.blocks.contains_key(&uid)
    }

    /// Drops the block's buffers; returns whether it was resident.
    pub(crate) fn evict(&mut self, uid: u64) -> bool {
        self.blocks.remove(&uid).is_some()
    }
}
