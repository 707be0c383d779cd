//! The regime a run is in: the ratios that decide a scheduler's fate whatever the absolute
//! size (block fetch time over job time, ray bytes over block bytes, setup over job time,
//! memory over scene, rays per job, compute over data movement, reads per block, the working
//! set over memory), measured on every run and written in its summary. A similar frame
//! reports the ratios of the frame it stands for.

use std::collections::{BTreeMap, BTreeSet};

use engine::{JobSample, Metrics};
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
    /// Mean rays per E-job (each traced ray counted as the ray weight; a similar frame's
    /// times L, the large frame's).
    pub rays_per_job: f64,
    /// The devices' summed busy time over the busiest medium's busy time: above 1, the
    /// frame computes more than its busiest channel moves; `None` when nothing moved.
    #[serde(default)]
    pub compute_over_data: Option<f64>,
    /// The share of the frame during which some device computes.
    #[serde(default)]
    pub computing_share: f64,
    /// How many times the average block is read off a disk: bytes read off disks over the
    /// scene's bytes.
    #[serde(default)]
    pub reads_per_block: f64,
    /// Rays shot per block read off a disk (a similar frame's: the large frame's); `None`
    /// without reads.
    #[serde(default)]
    pub rays_per_block_read: Option<f64>,
    /// Per memory kind (`main`, `gpu`): the distinct blocks a pass's jobs touch (the mean
    /// over passes; the frame when passes are not progressive) over the blocks the mean
    /// memory of that kind holds.
    #[serde(default)]
    pub working_set_over_memory: BTreeMap<String, f64>,
}

/// What a run's ratios are measured from.
pub struct RegimeInput<'a> {
    /// The platform composition as run.
    pub instance: &'a PlatformInstance,
    /// The bytes each block occupies and moves.
    pub block_bytes: &'a [u64],
    /// What the run counted.
    pub metrics: &'a Metrics,
    /// The frame time in seconds.
    pub frame_time_s: f64,
    /// Rays shot (each traced ray counted as the ray weight).
    pub rays: u64,
    /// With progressive passes, when each pass ended; empty otherwise.
    pub pass_end_s: &'a [f64],
    /// The rays each traced ray's count stands for beyond the weight: a similar frame's L.
    pub similar: u64,
}

/// The memory kinds whose capacities the ratios read.
const MEMORY_KINDS: [(MemoryKind, &str); 2] =
    [(MemoryKind::Main, "main"), (MemoryKind::Gpu, "gpu")];

/// Returns the regime of a run.
pub fn measure(input: &RegimeInput) -> Regime {
    let RegimeInput {
        instance,
        block_bytes,
        metrics,
        ..
    } = *input;
    let jobs = &metrics.job_samples;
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
    let memory_over_scene = mean_capacities(instance)
        .into_iter()
        .filter(|_| scene > 0)
        .map(|(name, capacity)| (name, capacity / scene as f64))
        .collect();
    let bytes_moved: u64 = metrics.bytes_moved.values().sum();
    let block_bytes_moved = metrics.block_bytes_moved;
    let disk_bytes = metrics
        .bytes_moved
        .get(&ChannelKind::Disk)
        .copied()
        .unwrap_or(0);
    let busiest_medium = metrics.medium_busy_s.iter().copied().fold(0.0, f64::max);
    let large = input.similar as f64;
    Regime {
        fetch_over_job,
        ray_over_block_bytes: (block_bytes_moved > 0).then(|| {
            bytes_moved.saturating_sub(block_bytes_moved) as f64 / block_bytes_moved as f64
        }),
        setup_over_job: if job_s > 0.0 { setup_s / job_s } else { 0.0 },
        memory_over_scene,
        rays_per_job: jobs.iter().map(|j| j.rays).sum::<u64>() as f64 / jobs.len().max(1) as f64
            * large,
        compute_over_data: (busiest_medium > 0.0).then(|| job_s / busiest_medium),
        computing_share: computing_s(jobs) / input.frame_time_s.max(1e-12),
        reads_per_block: if scene > 0 {
            disk_bytes as f64 / scene as f64
        } else {
            0.0
        },
        rays_per_block_read: (metrics.block_reads > 0)
            .then(|| input.rays as f64 * large / metrics.block_reads as f64),
        working_set_over_memory: working_set_over_memory(input, mean_block),
    }
}

/// Returns the mean capacity in bytes of each memory kind the platform has.
fn mean_capacities(instance: &PlatformInstance) -> Vec<(String, f64)> {
    MEMORY_KINDS
        .iter()
        .filter_map(|&(kind, name)| {
            let caps: Vec<u64> = instance
                .dcg
                .memories
                .iter()
                .filter(|m| m.kind == kind)
                .map(|m| m.capacity)
                .collect();
            (!caps.is_empty()).then(|| {
                (
                    name.to_owned(),
                    caps.iter().sum::<u64>() as f64 / caps.len() as f64,
                )
            })
        })
        .collect()
}

/// Returns the seconds during which at least one job ran: the union of the jobs' spans.
fn computing_s(jobs: &[JobSample]) -> f64 {
    let mut spans: Vec<(f64, f64)> = jobs
        .iter()
        .map(|j| (j.start_s, j.start_s + j.seconds))
        .collect();
    spans.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (mut total, mut open): (f64, Option<(f64, f64)>) = (0.0, None);
    for (start, end) in spans {
        open = match open {
            Some((s, e)) if start <= e => Some((s, e.max(end))),
            Some((s, e)) => {
                total += e - s;
                Some((start, end))
            }
            None => Some((start, end)),
        };
    }
    total + open.map_or(0.0, |(s, e)| e - s)
}

/// Returns, per memory kind, the distinct blocks a pass touches (mean over the passes) over
/// the blocks the kind's mean memory holds.
fn working_set_over_memory(input: &RegimeInput, mean_block: u64) -> BTreeMap<String, f64> {
    let jobs = &input.metrics.job_samples;
    let ends: Vec<f64> = if input.pass_end_s.is_empty() {
        vec![f64::INFINITY]
    } else {
        input.pass_end_s.to_vec()
    };
    let mut touched: Vec<BTreeSet<u32>> = vec![BTreeSet::new(); ends.len()];
    for job in jobs {
        // A job belongs to the pass during which it started.
        let pass = ends
            .partition_point(|&end| end <= job.start_s)
            .min(ends.len() - 1);
        touched[pass].insert(job.block.0);
    }
    let working_set =
        touched.iter().map(BTreeSet::len).sum::<usize>() as f64 / touched.len() as f64;
    mean_capacities(input.instance)
        .into_iter()
        .filter(|&(_, capacity)| capacity > 0.0 && mean_block > 0)
        .map(|(name, capacity)| (name, working_set / (capacity / mean_block as f64)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use schedulers::{BlockId, JobKind};

    fn job(start_s: f64, seconds: f64, block: u32) -> JobSample {
        JobSample {
            device: 0,
            kind: JobKind::RayIntersect,
            block: BlockId(block),
            rays: 10,
            start_s,
            seconds,
            predicted_seconds: seconds,
            nodes: 0,
            triangles: 0,
        }
    }

    #[test]
    fn the_computing_time_is_the_union_of_the_jobs_spans() {
        let jobs = [
            job(0.0, 1.0, 0),
            job(0.5, 1.0, 1),
            job(3.0, 0.5, 0),
            job(3.1, 0.1, 2),
        ];
        assert!((computing_s(&jobs) - 2.0).abs() < 1e-12);
        assert_eq!(computing_s(&[]), 0.0);
    }
}
