//! The counters a run keeps as it goes, in one struct.

use std::collections::BTreeMap;

use schedulers::dcg::ChannelKind;
use schedulers::{BlockId, JobKind};

use crate::backend::TransferSample;

/// What a run counted as it went.
#[derive(Debug, Default)]
pub struct Metrics {
    /// Bytes moved per channel kind.
    pub bytes_moved: BTreeMap<ChannelKind, u64>,
    /// Bytes of blocks moved, every channel together (the rest of the bytes moved are rays
    /// and framebuffers).
    pub block_bytes_moved: u64,
    /// Blocks read off a disk: block hops over disk channels.
    pub block_reads: u64,
    /// Seconds each medium spent moving, by medium index (as modelled: a live move counts
    /// its modelled time).
    pub medium_busy_s: Vec<f64>,
    /// Blocks evicted.
    pub evictions: u64,
    /// Seconds of the hops of jobs' transfers (blocks and ray chunks), summed.
    pub job_transfer_s: f64,
    /// The part of those seconds during which the device whose job needed the hop was
    /// running another job: transfer time hidden behind computation.
    pub hidden_transfer_s: f64,
    /// E-jobs run.
    pub jobs: u64,
    /// Wall seconds inside the scheduler.
    pub scheduler_wall_s: f64,
    /// Calls of the scheduler.
    pub scheduler_calls: u64,
    /// Wall seconds inside the intersection kernels.
    pub kernel_wall_s: f64,
    /// Wall seconds inside the jobs (kernels plus the shading and routing they feed).
    pub job_wall_s: f64,
    /// Every job run: device index, kind, block, work and duration (for calibration and bounds).
    pub job_samples: Vec<JobSample>,
    /// Live runs: every block hop as measured; empty for simulated runs.
    pub transfer_samples: Vec<TransferSample>,
}

/// One job as it ran.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JobSample {
    /// The device's index.
    pub device: usize,
    /// RayIntersect or ShadowRayIntersect.
    pub kind: JobKind,
    /// The block it ran on.
    pub block: BlockId,
    /// Its rays (each traced ray counted as the ray weight).
    pub rays: u64,
    /// When it started, in seconds (simulated, or measured live).
    pub start_s: f64,
    /// Its duration in seconds (simulated, or measured live).
    pub seconds: f64,
    /// The duration the timing model predicted when the job started, in seconds.
    pub predicted_seconds: f64,
    /// BVH nodes the kernel visited (times the ray weight).
    pub nodes: u64,
    /// Triangles it tested (times the ray weight).
    pub triangles: u64,
}
