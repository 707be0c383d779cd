//! The wgpu kernel: obvhs's compressed wide BVH traversed by a WGSL compute shader
//! (`traverse.wgsl`), one thread per ray, with each block's geometry resident in GPU memory.
//!
//! A block's nodes and triangles go up once and stay until [`WgpuKernel::evict`]; rays go up
//! and hits come back a whole batch at a time, through staging buffers reused across calls.
//! Traversal follows obvhs's `traverse!` step for step, so hits and work counts match the CPU
//! kernel's (`tests/wgpu_agreement.rs` states how closely).

mod batch;
mod gpu;
mod resident;

use std::fmt;
use std::sync::{Mutex, MutexGuard, PoisonError};

use scenes::SceneBlock;

use self::batch::RayBatches;
use self::gpu::{Gpu, error};
use self::resident::{ResidentBlock, ResidentBlocks};
use crate::{IntersectKernel, KernelError, KernelHit, KernelRay};

/// Traverses block BVHs on the high-performance wgpu adapter (a real GPU, or lavapipe where
/// there is none). Calls from several threads take turns on the device.
pub struct WgpuKernel {
    gpu: Gpu,
    blocks: Mutex<ResidentBlocks>,
    batches: Mutex<RayBatches>,
}

impl WgpuKernel {
    /// Opens the high-performance adapter and compiles the traversal pipelines. Fails with a
    /// message that starts "no wgpu adapter" when the machine has none.
    pub fn new() -> Result<Self, KernelError> {
        let gpu = Gpu::new()?;
        let batches = RayBatches::new(&gpu)?;
        Ok(Self {
            gpu,
            blocks: Mutex::default(),
            batches: Mutex::new(batches),
        })
    }

    /// Returns the adapter's name (`llvmpipe (LLVM 15.0.6, 256 bits)`, `NVIDIA H100 80GB HBM3`).
    pub fn adapter_name(&self) -> &str {
        &self.gpu.info.name
    }

    /// Returns what the adapter says about itself: name, backend, device type, driver.
    pub fn adapter_info(&self) -> &::wgpu::AdapterInfo {
        &self.gpu.info
    }

    /// Returns the adapter in one line: name, then backend, device type and driver
    /// (`llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, Cpu, llvmpipe Mesa 22.3.6 (LLVM 15.0.6))`).
    pub fn adapter_description(&self) -> String {
        let info = &self.gpu.info;
        format!(
            "{} ({:?}, {:?}, {})",
            info.name,
            info.backend,
            info.device_type,
            self.driver()
        )
    }

    /// Returns the driver's name and version as the adapter gives them.
    pub fn driver(&self) -> String {
        let info = &self.gpu.info;
        format!("{} {}", info.driver, info.driver_info)
            .trim()
            .to_owned()
    }

    /// Uploads the block's nodes and triangles unless they are resident already.
    pub fn make_resident(&self, block: &SceneBlock) -> Result<(), KernelError> {
        self.resident(block).map(drop)
    }

    /// Uploads `data` into a fresh storage buffer and waits until the device has it: what
    /// moving that many bytes to this GPU costs. Returns the wall seconds; the buffer is
    /// dropped after.
    pub fn timed_upload(&self, data: &[u8]) -> Result<f64, KernelError> {
        let start = std::time::Instant::now();
        let buffer = self.gpu.storage_buffer("link probe", data)?;
        self.gpu.finish()?;
        let seconds = start.elapsed().as_secs_f64();
        drop(buffer);
        Ok(seconds)
    }

    /// Returns the bytes of GPU buffers that resident blocks hold (what GPU memory residency
    /// counts); ray and hit buffers are not included.
    pub fn resident_bytes(&self) -> u64 {
        self.blocks().bytes()
    }

    /// Returns whether the block with process-unique id `uid` has its buffers on the GPU.
    pub fn is_resident(&self, uid: u64) -> bool {
        self.blocks().contains(uid)
    }

    /// Drops the block's GPU buffers (a batch running on it keeps them until it ends); returns
    /// whether the block was resident.
    pub fn evict(&self, uid: u64) -> bool {
        self.blocks().evict(uid)
    }

    /// Returns the GPU time, from timestamp queries, of the dispatches of the last
    /// [`IntersectKernel`] call; `None` when the adapter has no timestamps or before any call.
    pub fn last_gpu_seconds(&self) -> Option<f64> {
        self.batches().ok()?.last_gpu_seconds()
    }

    /// Returns the block's GPU buffers, uploading them first if needed.
    fn resident(&self, block: &SceneBlock) -> Result<ResidentBlock, KernelError> {
        self.blocks().get_or_upload(&self.gpu, block)
    }

    /// Locks the resident blocks. A panic elsewhere cannot leave the map half-changed, so a
    /// poisoned lock is taken as it is.
    fn blocks(&self) -> MutexGuard<'_, ResidentBlocks> {
        self.blocks.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Locks the ray buffers. A thread that panicked while holding them may have left them
    /// mapped, so a poisoned lock is an error.
    fn batches(&self) -> Result<MutexGuard<'_, RayBatches>, KernelError> {
        self.batches
            .lock()
            .map_err(|_| error("a previous call panicked while it held the ray buffers"))
    }

    /// Answers a batch: closest hits, or any hits when `any_hit`.
    fn trace(
        &self,
        block: &SceneBlock,
        rays: &[KernelRay],
        hits: &mut [KernelHit],
        any_hit: bool,
    ) -> Result<(), KernelError> {
        assert_eq!(rays.len(), hits.len(), "one hit slot per ray");
        if rays.is_empty() {
            return Ok(());
        }
        // An empty BVH has no root: the CPU kernel visits nothing, so neither does this one.
        if block.bvh.nodes.is_empty() {
            hits.fill(KernelHit::MISS);
            return Ok(());
        }
        let resident = self.resident(block)?;
        self.batches()?
            .trace(&self.gpu, &resident, rays, hits, any_hit)
    }
}

impl fmt::Debug for WgpuKernel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("WgpuKernel")
            .field("adapter", &self.adapter_name())
            .field("resident_bytes", &self.resident_bytes())
            .finish_non_exhaustive()
    }
}

impl IntersectKernel for WgpuKernel {
    fn name(&self) -> &str {
        "wgpu"
    }

    fn closest_hit(
        &self,
        block: &SceneBlock,
        rays: &[KernelRay],
        hits: &mut [KernelHit],
    ) -> Result<(), KernelError> {
        self.trace(block, rays, hits, false)
    }

    fn any_hit(
        &self,
        block: &SceneBlock,
        rays: &[KernelRay],
        hits: &mut [KernelHit],
    ) -> Result<(), KernelError> {
        self.trace(block, rays, hits, true)
    }
}
