//! One batch of rays through the GPU: the reusable ray, hit and staging buffers, the upload, the
//! dispatch and the readback.

use ::wgpu::{Buffer, BufferUsages, MapMode, QuerySet, WriteOnly};
use bytemuck::{Pod, Zeroable};
use rayon::prelude::*;

use super::gpu::{Gpu, WORKGROUP_SIZE, error};
use super::resident::ResidentBlock;
use crate::{KernelError, KernelHit, KernelRay};

/// Bytes one rayon task copies to or from mapped memory: large enough that scheduling costs
/// vanish beside the copy.
const COPY_CHUNK: usize = 1 << 20;

/// Bytes of the two resolved timestamps that follow the hits in the readback buffer.
const TIMESTAMP_BYTES: u64 = 2 * size_of::<u64>() as u64;

/// One dispatch's parameters. 16 bytes, `repr(C)`, laid out as traverse.wgsl's
/// `struct Params { ray_count: u32, threads_per_row: u32, infinity: f32, pad: u32 }`.
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
#[repr(C)]
struct DispatchParams {
    /// Rays in the dispatch.
    ray_count: u32,
    /// Threads in one row of the two-dimensional dispatch grid.
    threads_per_row: u32,
    /// Positive infinity, the `t` of a miss (WGSL has no infinite literal).
    infinity: f32,
    /// Pads the struct to 16 bytes.
    pad: u32,
}
const _: () = assert!(size_of::<DispatchParams>() == 16);

/// Ray and hit buffers sized for `capacity` rays, with their staging buffers.
struct Buffers {
    capacity: usize,
    /// Rays on the GPU.
    rays: Buffer,
    /// Hits on the GPU.
    hits: Buffer,
    /// Host-visible rays, copied into `rays`.
    upload: Buffer,
    /// Host-visible hits (and the pass's timestamps after them), copied from `hits`.
    readback: Buffer,
}

impl Buffers {
    /// Creates buffers for `capacity` rays.
    fn new(gpu: &Gpu, capacity: usize) -> Result<Self, KernelError> {
        let ray_bytes = (capacity * size_of::<KernelRay>()) as u64;
        let hit_bytes = (capacity * size_of::<KernelHit>()) as u64;
        Ok(Self {
            capacity,
            rays: gpu.buffer(
                "rays",
                ray_bytes,
                BufferUsages::STORAGE | BufferUsages::COPY_DST,
            )?,
            hits: gpu.buffer(
                "hits",
                hit_bytes,
                BufferUsages::STORAGE | BufferUsages::COPY_SRC,
            )?,
            upload: gpu.buffer(
                "ray upload",
                ray_bytes,
                BufferUsages::MAP_WRITE | BufferUsages::COPY_SRC,
            )?,
            readback: gpu.buffer(
                "hit readback",
                hit_bytes + TIMESTAMP_BYTES,
                BufferUsages::MAP_READ | BufferUsages::COPY_DST,
            )?,
        })
    }
}

/// The timestamp queries that time each dispatch on the GPU.
struct Timer {
    queries: QuerySet,
    /// Where the queries resolve before their copy into the readback buffer.
    resolved: Buffer,
    /// Nanoseconds per timestamp tick.
    period_ns: f64,
}

impl Timer {
    /// Creates a begin and an end query and their resolve buffer.
    fn new(gpu: &Gpu) -> Result<Self, KernelError> {
        Ok(Self {
            queries: gpu.device.create_query_set(&::wgpu::QuerySetDescriptor {
                label: Some("dispatch time"),
                ty: ::wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolved: gpu.buffer(
                "resolved timestamps",
                TIMESTAMP_BYTES,
                BufferUsages::QUERY_RESOLVE | BufferUsages::COPY_SRC,
            )?,
            period_ns: f64::from(gpu.queue.get_timestamp_period()),
        })
    }
}

/// The buffers a batch goes through, reused (and grown when a batch needs more) across calls.
pub(crate) struct RayBatches {
    buffers: Option<Buffers>,
    params: Buffer,
    timer: Option<Timer>,
    last_gpu_seconds: Option<f64>,
}

impl RayBatches {
    /// Creates the parameter buffer and, where the adapter has them, the timestamp queries; ray
    /// buffers come with the first batch.
    pub(crate) fn new(gpu: &Gpu) -> Result<Self, KernelError> {
        let params = gpu.buffer(
            "dispatch params",
            size_of::<DispatchParams>() as u64,
            BufferUsages::UNIFORM | BufferUsages::COPY_DST,
        )?;
        let timer = if gpu.timestamps {
            Some(Timer::new(gpu)?)
        } else {
            None
        };
        Ok(Self {
            buffers: None,
            params,
            timer,
            last_gpu_seconds: None,
        })
    }

    /// Returns the GPU time of the last batch's dispatches, when the adapter has timestamps.
    pub(crate) fn last_gpu_seconds(&self) -> Option<f64> {
        self.last_gpu_seconds
    }

    /// Traces `rays` against a resident block into `hits`: one dispatch, or one per chunk of
    /// [`Gpu::max_rays_per_dispatch`] rays when the batch is larger.
    pub(crate) fn trace(
        &mut self,
        gpu: &Gpu,
        block: &ResidentBlock,
        rays: &[KernelRay],
        hits: &mut [KernelHit],
        any_hit: bool,
    ) -> Result<(), KernelError> {
        let mut gpu_seconds = self.timer.as_ref().map(|_| 0.0);
        let chunk = gpu.max_rays_per_dispatch;
        for (rays, hits) in rays.chunks(chunk).zip(hits.chunks_mut(chunk)) {
            let seconds = self.dispatch(gpu, block, rays, hits, any_hit)?;
            gpu_seconds = gpu_seconds.zip(seconds).map(|(sum, s)| sum + s);
        }
        self.last_gpu_seconds = gpu_seconds;
        Ok(())
    }

    /// Uploads the rays, runs one dispatch, reads the hits back and returns the dispatch's GPU
    /// time when the adapter has timestamps.
    fn dispatch(
        &mut self,
        gpu: &Gpu,
        block: &ResidentBlock,
        rays: &[KernelRay],
        hits: &mut [KernelHit],
        any_hit: bool,
    ) -> Result<Option<f64>, KernelError> {
        let buffers = reserve(&mut self.buffers, gpu, rays.len())?;
        let ray_bytes: &[u8] = bytemuck::cast_slice(rays);
        gpu.map(&buffers.upload, MapMode::Write, ray_bytes.len() as u64)?;
        {
            let mut view = buffers
                .upload
                .get_mapped_range_mut(..ray_bytes.len() as u64)
                .map_err(error)?;
            write_parallel(view.slice(..), ray_bytes);
        }
        buffers.upload.unmap();

        let workgroups = rays.len().div_ceil(WORKGROUP_SIZE as usize) as u32;
        let columns = workgroups.min(gpu.max_workgroups_per_dimension);
        let params = DispatchParams {
            ray_count: rays.len() as u32,
            threads_per_row: columns * WORKGROUP_SIZE,
            infinity: f32::INFINITY,
            pad: 0,
        };
        gpu.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
        let bind_group = gpu.bind_group([
            &block.nodes,
            &block.triangles,
            &buffers.rays,
            &buffers.hits,
            &self.params,
        ]);
        let hit_bytes = size_of_val(hits) as u64;
        let mut encoder = gpu
            .device
            .create_command_encoder(&::wgpu::CommandEncoderDescriptor {
                label: Some("trace"),
            });
        encoder.copy_buffer_to_buffer(&buffers.upload, 0, &buffers.rays, 0, ray_bytes.len() as u64);
        {
            let timestamp_writes =
                self.timer
                    .as_ref()
                    .map(|timer| ::wgpu::ComputePassTimestampWrites {
                        query_set: &timer.queries,
                        beginning_of_pass_write_index: Some(0),
                        end_of_pass_write_index: Some(1),
                    });
            let mut pass = encoder.begin_compute_pass(&::wgpu::ComputePassDescriptor {
                label: Some("traverse"),
                timestamp_writes,
            });
            pass.set_pipeline(gpu.pipeline(any_hit));
            pass.set_bind_group(0, &bind_group, &[]);
            pass.dispatch_workgroups(columns, workgroups.div_ceil(columns), 1);
        }
        encoder.copy_buffer_to_buffer(&buffers.hits, 0, &buffers.readback, 0, hit_bytes);
        let mut read_bytes = hit_bytes;
        if let Some(timer) = &self.timer {
            encoder.resolve_query_set(&timer.queries, 0..2, &timer.resolved, 0);
            encoder.copy_buffer_to_buffer(
                &timer.resolved,
                0,
                &buffers.readback,
                hit_bytes,
                TIMESTAMP_BYTES,
            );
            read_bytes += TIMESTAMP_BYTES;
        }
        gpu.queue.submit([encoder.finish()]);

        gpu.map(&buffers.readback, MapMode::Read, read_bytes)?;
        let seconds = {
            let view = buffers
                .readback
                .get_mapped_range(..read_bytes)
                .map_err(error)?;
            let (hit_view, timestamps) = view.split_at(hit_bytes as usize);
            read_parallel(bytemuck::cast_slice_mut(hits), hit_view);
            self.timer.as_ref().map(|timer| {
                let [start, end]: [u64; 2] = bytemuck::pod_read_unaligned(timestamps);
                end.saturating_sub(start) as f64 * timer.period_ns * 1e-9
            })
        };
        buffers.readback.unmap();
        Ok(seconds)
    }
}

/// Returns buffers for at least `rays` rays, replacing smaller ones. They grow to the next power
/// of two (within the per-dispatch limit), so a growing workload reallocates rarely.
fn reserve<'a>(
    slot: &'a mut Option<Buffers>,
    gpu: &Gpu,
    rays: usize,
) -> Result<&'a Buffers, KernelError> {
    if slot.as_ref().is_none_or(|b| b.capacity < rays) {
        // The old buffers go first, so that old and new never hold GPU memory together.
        *slot = None;
        let capacity = rays.next_power_of_two().min(gpu.max_rays_per_dispatch);
        *slot = Some(Buffers::new(gpu, capacity)?);
    }
    Ok(slot.as_ref().expect("reserved above"))
}

/// Copies `src` into mapped memory on the rayon pool.
fn write_parallel(dst: WriteOnly<'_, [u8]>, src: &[u8]) {
    // Only sized write-only references may cross threads: the slice goes as fixed-size chunks.
    let (chunks, mut rest) = dst.into_chunks::<COPY_CHUNK>();
    let chunks: Vec<WriteOnly<'_, [u8; COPY_CHUNK]>> = chunks.into_iter().collect();
    let (src_chunks, src_rest) = src.split_at(chunks.len() * COPY_CHUNK);
    chunks
        .into_par_iter()
        .zip(src_chunks.par_chunks_exact(COPY_CHUNK))
        .for_each(|(chunk, s)| WriteOnly::<[u8]>::from(chunk).copy_from_slice(s));
    rest.copy_from_slice(src_rest);
}

/// Copies mapped memory into `dst` on the rayon pool.
fn read_parallel(dst: &mut [u8], src: &[u8]) {
    dst.par_chunks_mut(COPY_CHUNK)
        .zip(src.par_chunks(COPY_CHUNK))
        .for_each(|(d, s)| d.copy_from_slice(s));
}
