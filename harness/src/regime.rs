//! The regime a run is in: the ratios that decide a scheduler's fate whatever the absolute
//! size (block fetch time over job time, ray bytes over block bytes, setup over job time,
//! memory over scene, rays per job), measured on every run and written in its summary.

use std::collections::BTreeMap;

use engine::JobSample;
use schedulers::dcg::{ChannelKind, MemoryKind};
use schedulers::platform::PlatformInstance;
use serde::{Deserialize, Serialize};

/// The ratios a run reached.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Regime {
    /// Per channel kind the platform has (`disk`, `host_to_device`, `device_to_host`, `lan`):
    /// the modelled time of one mean block over a channel of that kind (latency plus bytes
    /// over bandwidth, the mean over the kind's channels) over the mean E-job's duration.
    /// Above 1, a fetch that is not hidden costs more than the job it feeds.
    pub fetch_over_job: BTreeMap<String, f64>,
    /// Bytes of rays (and framebuffers) moved over bytes of blocks moved; `None` when no
    /// block moved.
    pub ray_over_block_bytes: Option<f64>,
    /// The per-job setup of the jobs run over their durations, summed: the share of device
    /// time fixed costs take.
    pub setup_over_job: f64,
    /// Per memory kind (`main`, `gpu`): the mean capacity over the scene's bytes.
    pub memory_over_scene: BTreeMap<String, f64>,
    /// Mean rays per E-job (each traced ray counted as the ray weight).
    pub rays_per_job: f64,
}

/// Returns the regime of a run on `instance` with blocks of `block_bytes`, from its jobs and
/// the bytes it moved (all, and of blocks).
pub fn measure(
    instance: &PlatformInstance,
    block_bytes: &[u64],
    jobs: &[JobSample],
    bytes_moved: u64,
    block_bytes_moved: u64,
) -> Regime {
    let dcg = &instance.dcg;
    let scene: u64 = block_bytes.iter().sum();
    let mean_block = scene / block_bytes.len().max(1) as u64;
    let job_s: f64 = jobs.iter().map(|j| j.seconds).sum();
    let mean_job = job_s / jobs.len().max(1) as f64;
    let fetch_over_job = ChannelKind::ALL
        .iter()
        .filter_map(|&kind| {
            let times: Vec<f64> = dcg
                .channels
                .iter()
                .filter(|c| c.kind == kind)
                .map(|c| c.transfer_time(mean_block))
                .collect();
            (!times.is_empty() && mean_job > 0.0).then(|| {
                let mean = times.iter().sum::<f64>() / times.len() as f64;
                (kind.label().to_owned(), mean / mean_job)
            })
        })
        .collect();
    let setup_s: f64 = jobs.iter().map(|j| instance.costs[j.device].setup_s).sum();
    let memory_over_scene = [(MemoryKind::Main, "main"), (MemoryKind::Gpu, "gpu")]
        .iter()
        .filter_map(|&(kind, name)| {
            let caps: Vec<u64> = dcg
                .memories
                .iter()
                .filter(|m| m.kind == kind)
                .map(|m| m.capacity)
                .collect();
            (!caps.is_empty() && scene > 0).then(|| {
                let mean = caps.iter().sum::<u64>() as f64 / caps.len() as f64;
                (name.to_owned(), mean / scene as f64)
            })
        })
        .collect();
    Regime {
        fetch_over_job,
        ray_over_block_bytes: (block_bytes_moved > 0).then(|| {
            bytes_moved.saturating_sub(block_bytes_moved) as f64 / block_bytes_moved as f64
        }),
        setup_over_job: if job_s > 0.0 { setup_s / job_s } else { 0.0 },
        memory_over_scene,
        rays_per_job: jobs.iter().map(|j| j.rays).sum::<u64>() as f64 / jobs.len().max(1) as f64,
    }
}
