//! The columns of the runs' CSV, each declared once: [`PARAMETERS`] (what ran) and
//! [`MEASURES`] (what it measured), every column with its unit in its name, a line saying what
//! it holds and how to read it off the run.

use std::collections::BTreeMap;

use super::cell::Cell;
use super::record::RunRecord;
use crate::run::RunSummary;

/// A column of the runs' CSV.
pub struct Column {
    /// Its name, with its unit.
    pub name: &'static str,
    /// What it holds.
    pub doc: &'static str,
    /// How to read it off a run.
    pub read: Read,
}

/// Where a column's value comes from.
pub enum Read {
    /// The record itself: what ran, whether it succeeded.
    Record(fn(&RunRecord) -> Cell),
    /// The run's summary; empty when the run failed.
    Summary(fn(&RunSummary) -> Cell),
}

impl Column {
    /// Returns the column's value in a record.
    pub fn cell(&self, record: &RunRecord) -> Cell {
        match self.read {
            Read::Record(read) => read(record),
            Read::Summary(read) => record.summary.as_ref().map_or(Cell::Empty, read),
        }
    }
}

/// The columns that say what ran, in the CSV's order; detail tables repeat them.
pub static PARAMETERS: [Column; 30] = [
    Column {
        name: "experiment",
        doc: "The experiment's name.",
        read: Read::Record(|r| r.experiment.as_str().into()),
    },
    Column {
        name: "scene",
        doc: "Scene.",
        read: Read::Record(|r| r.scene.as_str().into()),
    },
    Column {
        name: "platform",
        doc: "Platform.",
        read: Read::Record(|r| r.platform.as_str().into()),
    },
    Column {
        name: "composition",
        doc: "Composition.",
        read: Read::Record(|r| r.composition.as_str().into()),
    },
    Column {
        name: "scheduler",
        doc: "Scheduler.",
        read: Read::Record(|r| r.scheduler.as_str().into()),
    },
    Column {
        name: "depth",
        doc: "Maximum path length.",
        read: Read::Record(|r| r.settings.max_depth.into()),
    },
    Column {
        name: "seed",
        doc: "Seed.",
        read: Read::Record(|r| r.settings.seed.into()),
    },
    Column {
        name: "width_px",
        doc: "Image width, pixels.",
        read: Read::Record(|r| r.settings.width.into()),
    },
    Column {
        name: "height_px",
        doc: "Image height, pixels.",
        read: Read::Record(|r| r.settings.height.into()),
    },
    Column {
        name: "spp",
        doc: "Samples per pixel.",
        read: Read::Record(|r| r.settings.spp.into()),
    },
    Column {
        name: "blocks",
        doc: "SceneData blocks.",
        read: Read::Record(|r| r.blocks.into()),
    },
    Column {
        name: "gpu_memory_blocks",
        doc: "GPU memories in blocks (empty: the platform's own).",
        read: Read::Record(|r| r.gpu_memory_blocks.into()),
    },
    Column {
        name: "main_memory_blocks",
        doc: "Main memories in blocks (empty: the platform's own).",
        read: Read::Record(|r| r.main_memory_blocks.into()),
    },
    Column {
        name: "lan_mb_s",
        doc: "LAN bandwidth, MB/s (empty: the platform's own).",
        read: Read::Record(|r| r.lan_mb_s.into()),
    },
    Column {
        name: "noise",
        doc: "Relative standard deviation of the noise on job durations.",
        read: Read::Record(|r| r.noise.into()),
    },
    Column {
        name: "faults",
        doc: "The fault schedule, as `harness run --faults` takes it (empty: none).",
        read: Read::Record(|r| r.faults.as_deref().unwrap_or("").into()),
    },
    Column {
        name: "pages",
        doc: "Fixed-size pages (every block counted at the largest block's bytes).",
        read: Read::Record(|r| r.pages.into()),
    },
    Column {
        name: "progressive",
        doc: "Progressive passes of one sample each.",
        read: Read::Record(|r| r.progressive.into()),
    },
    Column {
        name: "block_scale",
        doc: "Block-byte scale as given (exact knob: blocks occupy and move that many times their bytes).",
        read: Read::Record(|r| r.knobs.block_scale.into()),
    },
    Column {
        name: "setup_scale",
        doc: "Per-job setup scale as given (exact knob).",
        read: Read::Record(|r| r.knobs.setup_scale.into()),
    },
    Column {
        name: "ray_weight",
        doc: "Rays each traced ray stands for (approximate knob; 1: none).",
        read: Read::Record(|r| r.knobs.ray_weight.into()),
    },
    Column {
        name: "main_memory_gb",
        doc: "Main memories in GB (empty: the platform's own).",
        read: Read::Record(|r| r.knobs.main_memory_gb.into()),
    },
    Column {
        name: "gpu_memory_gb",
        doc: "GPU memories in GB (empty: the platform's own).",
        read: Read::Record(|r| r.knobs.gpu_memory_gb.into()),
    },
    Column {
        name: "memory_scene_gb",
        doc: "Scene GB the platform's memory shares are sized for (empty: the run's scene).",
        read: Read::Record(|r| r.knobs.memory_scene_gb.into()),
    },
    Column {
        name: "disk",
        doc: "Disk of every node as given (empty: the platform's own).",
        read: Read::Record(|r| r.knobs.disk.as_deref().into()),
    },
    Column {
        name: "placement",
        doc: "Where the blocks live as given (empty: every disk).",
        read: Read::Record(|r| r.knobs.placement.as_deref().into()),
    },
    Column {
        name: "regime",
        doc: "Preset of the paper's regime (empty: none).",
        read: Read::Record(|r| r.knobs.regime.as_deref().into()),
    },
    Column {
        name: "similar",
        doc: "L of a similar frame: the run traced 1/L of the frame's paths with every fixed cost divided by L (1: the frame itself). The run's parameters are the frame it stands for.",
        read: Read::Record(|r| r.knobs.similar.into()),
    },
    Column {
        name: "paper_frame",
        doc: "The paper's frame as assumed (`low`, `nominal`, `high`) that the run renders in place of the experiment's (empty: the experiment's).",
        read: Read::Record(|r| r.paper_frame.as_deref().into()),
    },
    Column {
        name: "mode",
        doc: "`simulate`, or `live` on this machine's devices.",
        read: Read::Record(|r| r.mode.into()),
    },
];

/// The columns that say what a run gave, in the CSV's order (the figures come after them).
pub static MEASURES: [Column; 66] = [
    Column {
        name: "status",
        doc: "`ok`, or why the run failed.",
        read: Read::Record(|r| r.status.as_str().into()),
    },
    Column {
        name: "frame_time_s",
        doc: "Frame time, seconds (simulated, or measured in live runs).",
        read: Read::Summary(|s| s.frame_time_s.into()),
    },
    Column {
        name: "throughput_rays_per_s",
        doc: "Rays shot per second of frame time.",
        read: Read::Summary(|s| s.throughput_rays_per_s.into()),
    },
    Column {
        name: "similar_frame_time_s",
        doc: "The frame time of the frame the run stands for: frame_time_s times the similar frame's L (frame_time_s itself when L is 1).",
        read: Read::Summary(|s| {
            s.similar
                .as_ref()
                .map_or(s.frame_time_s, |f| f.frame_time_s)
                .into()
        }),
    },
    Column {
        name: "steady_rays_per_s",
        doc: "With progressive passes: rays per second over the passes after the first, memories warm (empty with fewer than two passes).",
        read: Read::Summary(|s| s.steady_rays_per_s.into()),
    },
    Column {
        name: "rays",
        doc: "Rays shot (radiance and shadow).",
        read: Read::Summary(|s| s.rays.into()),
    },
    Column {
        name: "ray_block_intersections",
        doc: "Ray-block intersection tests.",
        read: Read::Summary(|s| s.ray_block_intersections.into()),
    },
    Column {
        name: "moved_bytes",
        doc: "Bytes moved over every channel.",
        read: Read::Summary(|s| s.bytes_moved.into()),
    },
    Column {
        name: "disk_bytes",
        doc: "Bytes read from disks.",
        read: Read::Summary(|s| moved(s, "disk")),
    },
    Column {
        name: "host_to_device_bytes",
        doc: "Bytes moved from main memories to GPUs.",
        read: Read::Summary(|s| moved(s, "host_to_device")),
    },
    Column {
        name: "device_to_host_bytes",
        doc: "Bytes moved from GPUs to main memories.",
        read: Read::Summary(|s| moved(s, "device_to_host")),
    },
    Column {
        name: "lan_bytes",
        doc: "Bytes moved over the LAN.",
        read: Read::Summary(|s| moved(s, "lan")),
    },
    Column {
        name: "fetch_stall_s",
        doc: "Simulated seconds devices' next jobs waited for data, summed over devices.",
        read: Read::Summary(|s| s.fetch_stall_s.into()),
    },
    Column {
        name: "mean_utilisation",
        doc: "Mean share of the frame the devices spent running jobs (0 to 1).",
        read: Read::Summary(|s| {
            (s.utilisation.values().sum::<f64>() / s.utilisation.len().max(1) as f64).into()
        }),
    },
    Column {
        name: "evictions",
        doc: "Blocks evicted.",
        read: Read::Summary(|s| s.evictions.into()),
    },
    Column {
        name: "main_memory_budget_bytes",
        doc: "The main memory's budget: its capacity in bytes of blocks (the first node's).",
        read: Read::Summary(|s| main_memory(&s.budget_bytes)),
    },
    Column {
        name: "main_memory_peak_bytes",
        doc: "Most bytes of blocks the main memory held, as the residency counts them (the \
              first node's).",
        read: Read::Summary(|s| main_memory(&s.peak_resident_bytes)),
    },
    Column {
        name: "measured_main_peak_bytes",
        doc: "Live runs: most bytes of blocks the main-memory cache really held.",
        read: Read::Summary(|s| s.measured_peak_bytes.get("main").copied().into()),
    },
    Column {
        name: "measured_gpu_peak_bytes",
        doc: "Live runs: most bytes of block buffers the adapter really held.",
        read: Read::Summary(|s| s.measured_peak_bytes.get("gpu").copied().into()),
    },
    Column {
        name: "jobs",
        doc: "E-jobs run.",
        read: Read::Summary(|s| s.jobs.into()),
    },
    Column {
        name: "wasted_prefetch_bytes",
        doc: "Bytes of prefetches no job used.",
        read: Read::Summary(|s| s.wasted_prefetch_bytes.into()),
    },
    Column {
        name: "prefetches_issued",
        doc: "Prefetches the engine took on.",
        read: Read::Summary(|s| s.prefetches.issued.into()),
    },
    Column {
        name: "prefetches_arrived",
        doc: "Prefetches that brought their block to the device's memory.",
        read: Read::Summary(|s| s.prefetches.arrived.into()),
    },
    Column {
        name: "prefetches_used",
        doc: "Prefetches that arrived and whose block a job then used there.",
        read: Read::Summary(|s| s.prefetches.used.into()),
    },
    Column {
        name: "prefetches_evicted_unused",
        doc: "Prefetches that arrived and whose block was evicted before any job used it.",
        read: Read::Summary(|s| s.prefetches.evicted_unused.into()),
    },
    Column {
        name: "prefetches_unused_at_end",
        doc: "Prefetches that arrived and whose block no job had used when the frame ended.",
        read: Read::Summary(|s| s.prefetches.unused_at_end.into()),
    },
    Column {
        name: "prefetches_never_started",
        doc: "Prefetches dropped before they moved a byte.",
        read: Read::Summary(|s| s.prefetches.never_started.into()),
    },
    Column {
        name: "prefetches_dropped",
        doc: "Prefetches dropped after moving some bytes.",
        read: Read::Summary(|s| s.prefetches.dropped.into()),
    },
    Column {
        name: "job_transfer_s",
        doc: "Simulated seconds of jobs' transfer hops, summed.",
        read: Read::Summary(|s| s.job_transfer_s.into()),
    },
    Column {
        name: "hidden_transfer_share",
        doc: "Share of the jobs' transfer time hidden behind computation (0 to 1).",
        read: Read::Summary(|s| s.hidden_transfer_share.into()),
    },
    Column {
        name: "lower_bound_s",
        doc: "Lower bound on the frame time (compute or I/O), seconds.",
        read: Read::Summary(|s| s.lower_bound_s.into()),
    },
    Column {
        name: "fault_at",
        doc: "Runs with faults: the first fault's time as a share of the fault-free frame (0 to 1), as written.",
        read: Read::Summary(|s| s.faults.as_ref().and_then(|f| f.first_at_share).into()),
    },
    Column {
        name: "fault_overhead",
        doc: "Runs with faults: frame time over the fault-free frame's, minus one.",
        read: Read::Summary(|s| s.faults.as_ref().and_then(|f| f.overhead).into()),
    },
    Column {
        name: "fault_retained",
        doc: "Runs with faults: the fault-free frame time over this one's (1: the faults cost nothing).",
        read: Read::Summary(|s| {
            s.faults
                .as_ref()
                .and_then(|f| Some(f.fault_free_frame_s? / s.frame_time_s.max(1e-12)))
                .into()
        }),
    },
    Column {
        name: "fault_faster",
        doc: "Runs with faults: 1 when the frame was faster than the fault-free one, else 0.",
        read: Read::Summary(|s| {
            s.faults
                .as_ref()
                .and_then(|f| f.overhead)
                .map(|o| f64::from(u8::from(o < 0.0)))
                .into()
        }),
    },
    Column {
        name: "rays_lost",
        doc: "Runs with faults: rays lost in lost memories or with a lost device's running job.",
        read: Read::Summary(|s| {
            s.faults
                .as_ref()
                .map(|f| f.recovery.radiance_lost + f.recovery.shadow_lost)
                .into()
        }),
    },
    Column {
        name: "rays_retraced",
        doc: "Runs with faults: rays created by the paths traced again.",
        read: Read::Summary(|s| s.faults.as_ref().map(|f| f.rays_retraced).into()),
    },
    Column {
        name: "efficiency",
        doc: "Lower bound over frame time (0 to 1).",
        read: Read::Summary(|s| s.efficiency.into()),
    },
    Column {
        name: "data_bound_s",
        doc: "Lower bound on the frame time that also counts data movement (a linear program), seconds.",
        read: Read::Summary(|s| s.data_bound_s.into()),
    },
    Column {
        name: "data_efficiency",
        doc: "Data bound over frame time (0 to 1).",
        read: Read::Summary(|s| s.data_efficiency.into()),
    },
    Column {
        name: "applied_block_scale",
        doc: "Block-byte scale applied (a preset's, or as given).",
        read: Read::Summary(|s| s.knobs.block_scale.into()),
    },
    Column {
        name: "applied_disk",
        doc: "Disk applied (a preset's, or as given; empty: the platform's own).",
        read: Read::Summary(|s| s.knobs.disk.as_deref().into()),
    },
    Column {
        name: "scene_bytes",
        doc: "Sum of the blocks' bytes as stored (padded with pages, times the block-byte scale).",
        read: Read::Summary(|s| s.scene_bytes.into()),
    },
    Column {
        name: "regime_disk_fetch_over_job",
        doc: "One mean block's disk read over the mean job's duration.",
        read: Read::Summary(|s| s.regime.fetch_over_job.get("disk").copied().into()),
    },
    Column {
        name: "regime_upload_fetch_over_job",
        doc: "One mean block's upload to a GPU over the mean job's duration (empty: no GPU).",
        read: Read::Summary(|s| {
            s.regime
                .fetch_over_job
                .get("host_to_device")
                .copied()
                .into()
        }),
    },
    Column {
        name: "regime_lan_fetch_over_job",
        doc: "One mean block over the LAN over the mean job's duration (empty: one node).",
        read: Read::Summary(|s| s.regime.fetch_over_job.get("lan").copied().into()),
    },
    Column {
        name: "regime_ray_over_block_bytes",
        doc: "Bytes of rays (and framebuffers) moved over bytes of blocks moved.",
        read: Read::Summary(|s| s.regime.ray_over_block_bytes.into()),
    },
    Column {
        name: "regime_setup_over_job",
        doc: "Per-job setup over job time, summed over the jobs run (0 to 1).",
        read: Read::Summary(|s| s.regime.setup_over_job.into()),
    },
    Column {
        name: "regime_main_over_scene",
        doc: "Mean main memory over the scene's bytes.",
        read: Read::Summary(|s| s.regime.memory_over_scene.get("main").copied().into()),
    },
    Column {
        name: "regime_gpu_over_scene",
        doc: "Mean GPU memory over the scene's bytes (empty: no GPU).",
        read: Read::Summary(|s| s.regime.memory_over_scene.get("gpu").copied().into()),
    },
    Column {
        name: "regime_rays_per_job",
        doc: "Mean rays per E-job (each traced ray counted as the ray weight; a similar frame's, the large frame's).",
        read: Read::Summary(|s| s.regime.rays_per_job.into()),
    },
    Column {
        name: "regime_compute_over_data",
        doc: "The devices' summed busy time over the busiest medium's busy time (empty: nothing moved).",
        read: Read::Summary(|s| s.regime.compute_over_data.into()),
    },
    Column {
        name: "regime_computing_share",
        doc: "Share of the frame during which some device computes.",
        read: Read::Summary(|s| s.regime.computing_share.into()),
    },
    Column {
        name: "regime_reads_per_block",
        doc: "Times the average block is read off a disk (disk bytes over the scene's bytes).",
        read: Read::Summary(|s| s.regime.reads_per_block.into()),
    },
    Column {
        name: "regime_rays_per_block_read",
        doc: "Rays shot per block read off a disk (empty: no read).",
        read: Read::Summary(|s| s.regime.rays_per_block_read.into()),
    },
    Column {
        name: "regime_main_working_set_over_memory",
        doc: "Distinct blocks a pass touches over the blocks a main memory holds.",
        read: Read::Summary(|s| s.regime.working_set_over_memory.get("main").copied().into()),
    },
    Column {
        name: "regime_gpu_working_set_over_memory",
        doc: "Distinct blocks a pass touches over the blocks a GPU memory holds (empty: no GPU).",
        read: Read::Summary(|s| s.regime.working_set_over_memory.get("gpu").copied().into()),
    },
    Column {
        name: "timing_model_error",
        doc: "The timing model's mean relative error over the run's jobs (0 to 1 and beyond).",
        read: Read::Summary(|s| s.timing_model_error.into()),
    },
    Column {
        name: "rmse",
        doc: "RMSE of the image against the experiment's reference (empty without one).",
        read: Read::Record(|r| r.rmse.into()),
    },
    Column {
        name: "image_hash",
        doc: "SHA-256 of the image (the same for every scheduler and platform).",
        read: Read::Summary(|s| s.image_hash.as_str().into()),
    },
    Column {
        name: "job_wall_s",
        doc: "Wall seconds inside jobs: kernels plus the shading and routing they feed.",
        read: Read::Summary(|s| s.job_wall_s.into()),
    },
    Column {
        name: "kernel_wall_s",
        doc: "Wall seconds inside the intersection kernels.",
        read: Read::Summary(|s| s.kernel_wall_s.into()),
    },
    Column {
        name: "peak_rss_bytes",
        doc: "Peak resident bytes of the process during the run, measured on this machine \
              (empty when runs shared the process, as a sweep's simulated runs do).",
        read: Read::Summary(|s| s.cost.peak_rss_bytes.into()),
    },
    Column {
        name: "wall_s",
        doc: "Wall seconds of the run.",
        read: Read::Summary(|s| s.wall_s.into()),
    },
    Column {
        name: "scheduler_wall_s",
        doc: "Wall seconds inside the scheduler.",
        read: Read::Summary(|s| s.scheduler_wall_s.into()),
    },
    Column {
        name: "scheduler_calls",
        doc: "Calls of the scheduler.",
        read: Read::Summary(|s| s.scheduler_calls.into()),
    },
];

/// Returns the bytes a run moved over channels of one kind.
fn moved(summary: &RunSummary, kind: &str) -> Cell {
    summary
        .bytes_moved_by_kind
        .get(kind)
        .copied()
        .unwrap_or(0)
        .into()
}

/// Returns the first main memory's figure of a per-memory map (memories are named
/// `<node>/main`, in node order).
fn main_memory(by_memory: &BTreeMap<String, u64>) -> Cell {
    by_memory
        .iter()
        .find(|(name, _)| name.ends_with("/main"))
        .map(|(_, &bytes)| bytes)
        .into()
}
