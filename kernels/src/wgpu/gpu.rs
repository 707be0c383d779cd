//! The wgpu device of the kernel: adapter, queue, the traversal pipelines and the helpers that
//! wait on the device and turn its failures into [`KernelError`]s.

use std::fmt::Display;
use std::sync::mpsc;

use ::wgpu::util::DeviceExt;
use ::wgpu::{
    AdapterInfo, BindGroup, BindGroupLayout, Buffer, BufferUsages, ComputePipeline, Device,
    ErrorFilter, Features, MapMode, PollType, Queue,
};

use crate::{KernelError, KernelRay};

/// Threads per workgroup; traverse.wgsl's `WORKGROUP_SIZE` must match.
pub(crate) const WORKGROUP_SIZE: u32 = 64;

/// The most rays one dispatch takes (128 MiB of rays, 64 MiB of hits), so that a huge batch is
/// chunked rather than held in GPU memory whole.
const MAX_RAYS_PER_DISPATCH: usize = 1 << 22;

/// Returns a wgpu kernel error with `message`.
pub(crate) fn error(message: impl Display) -> KernelError {
    KernelError::Backend {
        kernel: "wgpu".into(),
        message: message.to_string(),
    }
}

/// The device, its queue and the two traversal pipelines (closest hit and any hit).
pub(crate) struct Gpu {
    /// The logical device.
    pub(crate) device: Device,
    /// Its queue.
    pub(crate) queue: Queue,
    /// What the adapter says about itself.
    pub(crate) info: AdapterInfo,
    /// Whether compute passes can write timestamps.
    pub(crate) timestamps: bool,
    /// The largest storage binding the device accepts, in bytes.
    pub(crate) max_binding_bytes: u64,
    /// Rays per dispatch: what the binding limits and [`MAX_RAYS_PER_DISPATCH`] allow.
    pub(crate) max_rays_per_dispatch: usize,
    /// Workgroups per dispatch dimension.
    pub(crate) max_workgroups_per_dimension: u32,
    layout: BindGroupLayout,
    closest: ComputePipeline,
    any: ComputePipeline,
}

impl Gpu {
    /// Opens the high-performance adapter and builds the pipelines; fails with "no wgpu adapter"
    /// when there is none.
    pub(crate) fn new() -> Result<Self, KernelError> {
        let instance = ::wgpu::Instance::new(
            ::wgpu::InstanceDescriptor::new_without_display_handle_from_env(),
        );
        let options = ::wgpu::RequestAdapterOptions {
            power_preference: ::wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        };
        let adapter = pollster::block_on(instance.request_adapter(&options))
            .map_err(|e| error(format!("no wgpu adapter ({e})")))?;
        let timestamps = adapter.features().contains(Features::TIMESTAMP_QUERY);
        // The adapter's own limits: blocks and ray batches may use all the memory it offers.
        let limits = adapter.limits();
        let descriptor = ::wgpu::DeviceDescriptor {
            label: Some("wgpu kernel"),
            required_features: if timestamps {
                Features::TIMESTAMP_QUERY
            } else {
                Features::empty()
            },
            required_limits: limits.clone(),
            ..Default::default()
        };
        let (device, queue) =
            pollster::block_on(adapter.request_device(&descriptor)).map_err(error)?;
        let max_binding_bytes = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        let binding_rays = usize::try_from(max_binding_bytes / size_of::<KernelRay>() as u64)
            .unwrap_or(usize::MAX);
        let module = device.create_shader_module(::wgpu::include_wgsl!("traverse.wgsl"));
        let layout = bind_group_layout(&device);
        let pipeline_layout = device.create_pipeline_layout(&::wgpu::PipelineLayoutDescriptor {
            label: Some("traverse"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |any_hit: bool| {
            device.create_compute_pipeline(&::wgpu::ComputePipelineDescriptor {
                label: Some(if any_hit { "any hit" } else { "closest hit" }),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some("main"),
                compilation_options: ::wgpu::PipelineCompilationOptions {
                    constants: &[("ANY_HIT", f64::from(u8::from(any_hit)))],
                    // Every stack entry is written before it is read.
                    zero_initialize_workgroup_memory: false,
                },
                cache: None,
            })
        };
        Ok(Self {
            closest: pipeline(false),
            any: pipeline(true),
            layout,
            info: adapter.get_info(),
            timestamps,
            max_binding_bytes,
            max_rays_per_dispatch: binding_rays.min(MAX_RAYS_PER_DISPATCH),
            max_workgroups_per_dimension: limits.max_compute_workgroups_per_dimension,
            device,
            queue,
        })
    }

    /// Returns the closest-hit or the any-hit pipeline.
    pub(crate) fn pipeline(&self, any_hit: bool) -> &ComputePipeline {
        if any_hit { &self.any } else { &self.closest }
    }

    /// Binds a block's nodes and triangles with a batch's rays, hits and parameters, in
    /// traverse.wgsl's binding order.
    pub(crate) fn bind_group(&self, buffers: [&Buffer; 5]) -> BindGroup {
        let entries: Vec<::wgpu::BindGroupEntry> = buffers
            .iter()
            .enumerate()
            .map(|(binding, buffer)| ::wgpu::BindGroupEntry {
                binding: binding as u32,
                resource: buffer.as_entire_binding(),
            })
            .collect();
        self.device.create_bind_group(&::wgpu::BindGroupDescriptor {
            label: Some("traverse"),
            layout: &self.layout,
            entries: &entries,
        })
    }

    /// Creates a storage buffer holding `contents`, reporting an out-of-memory device as an error.
    pub(crate) fn storage_buffer(
        &self,
        label: &str,
        contents: &[u8],
    ) -> Result<Buffer, KernelError> {
        // wgpu refuses zero-sized bindings; one zeroed element stands in for an empty array.
        let contents = if contents.is_empty() {
            &[0u8; 16][..]
        } else {
            contents
        };
        self.out_of_memory(label, || {
            self.device
                .create_buffer_init(&::wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents,
                    usage: BufferUsages::STORAGE,
                })
        })
    }

    /// Creates an uninitialised buffer, reporting an out-of-memory device as an error.
    pub(crate) fn buffer(
        &self,
        label: &str,
        size: u64,
        usage: BufferUsages,
    ) -> Result<Buffer, KernelError> {
        self.out_of_memory(label, || {
            self.device.create_buffer(&::wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage,
                mapped_at_creation: false,
            })
        })
    }

    /// Runs `create` inside an out-of-memory error scope and returns its result or the error.
    fn out_of_memory<T>(&self, what: &str, create: impl FnOnce() -> T) -> Result<T, KernelError> {
        let scope = self.device.push_error_scope(ErrorFilter::OutOfMemory);
        let created = create();
        match pollster::block_on(scope.pop()) {
            None => Ok(created),
            Some(e) => Err(error(format!("{what}: {e}"))),
        }
    }

    /// Submits the copies that buffer creation left pending and waits until the device has
    /// done all its work.
    pub(crate) fn finish(&self) -> Result<(), KernelError> {
        self.queue.submit(std::iter::empty());
        self.device
            .poll(PollType::wait_indefinitely())
            .map(drop)
            .map_err(error)
    }

    /// Maps the first `bytes` of `buffer` and waits until the mapping (and all work submitted
    /// before it) is done.
    pub(crate) fn map(
        &self,
        buffer: &Buffer,
        mode: MapMode,
        bytes: u64,
    ) -> Result<(), KernelError> {
        let (sender, receiver) = mpsc::channel();
        buffer.map_async(mode, 0..bytes, move |result| {
            // The receiver waits below, so the send cannot fail.
            sender.send(result).ok();
        });
        self.device
            .poll(PollType::wait_indefinitely())
            .map_err(error)?;
        receiver.recv().map_err(error)?.map_err(error)
    }
}

/// Returns the layout of traverse.wgsl's group 0: nodes, triangles and rays (read-only storage),
/// hits (read-write storage), parameters (uniform).
fn bind_group_layout(device: &Device) -> BindGroupLayout {
    let storage = |read_only| ::wgpu::BufferBindingType::Storage { read_only };
    let types = [
        storage(true),
        storage(true),
        storage(true),
        storage(false),
        ::wgpu::BufferBindingType::Uniform,
    ];
    let entries: Vec<::wgpu::BindGroupLayoutEntry> = types
        .into_iter()
        .enumerate()
        .map(|(binding, ty)| ::wgpu::BindGroupLayoutEntry {
            binding: binding as u32,
            visibility: ::wgpu::ShaderStages::COMPUTE,
            ty: ::wgpu::BindingType::Buffer {
                ty,
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        })
        .collect();
    device.create_bind_group_layout(&::wgpu::BindGroupLayoutDescriptor {
        label: Some("traverse"),
        entries: &entries,
    })
}
