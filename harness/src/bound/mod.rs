//! Lower bounds on a frame's time that no schedule of the frame's work can beat.
//!
//! Every bound takes the work as the frame's jobs counted it (rays, BVH nodes and triangles,
//! per block) at each device's true kernel cost with the setup left out, and the channels'
//! figures as the engine applies them. With noise on job durations (a job may then run faster
//! than its cost) they bound the noise-free frame, and live runs are measured against the model.
//!
//! - The compute bound ([`BoundInput::compute_bound`]): the work spread over every device at
//!   its speed.
//! - The I/O bound ([`BoundInput::io_bound`]): every used block read once, over all disks at
//!   once.
//! - The data bound ([`BoundInput::data_bound`], in [`lp`]): a linear program over which share
//!   of each block's work each device does, that also charges the bytes each share needs on
//!   the disks, the links to the GPUs and the LAN.

#[cfg(test)]
mod degenerate;
pub mod lp;

use engine::JobSample;
use schedulers::dcg::{ChannelKind, MemoryId};
use schedulers::platform::PlatformInstance;
use schedulers::platform::catalog::KernelCost;

/// The work a frame's jobs did on one block, as the kernels counted it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BlockWork {
    /// Jobs run on the block.
    pub jobs: u64,
    /// Rays the jobs traced.
    pub rays: u64,
    /// BVH nodes the kernels visited.
    pub nodes: u64,
    /// Triangles the kernels tested.
    pub triangles: u64,
}

impl BlockWork {
    /// Returns the work of each of `blocks` blocks, summed over the jobs run on it.
    pub fn per_block(samples: &[JobSample], blocks: usize) -> Vec<Self> {
        let mut work = vec![Self::default(); blocks];
        for s in samples {
            work[s.block.0 as usize] += Self {
                jobs: 1,
                rays: s.rays,
                nodes: s.nodes,
                triangles: s.triangles,
            };
        }
        work
    }

    /// Returns true when a job ran on the block.
    pub fn used(&self) -> bool {
        self.jobs > 0
    }

    /// Returns the seconds a device of kernel cost `cost` takes for this work, setup left
    /// out (the jobs' work counts each traced ray as the run's ray weight).
    pub fn seconds(&self, cost: &KernelCost) -> f64 {
        self.rays as f64 * cost.per_ray_s
            + self.nodes as f64 * cost.per_node_s
            + self.triangles as f64 * cost.per_triangle_s
    }
}

impl std::ops::AddAssign for BlockWork {
    fn add_assign(&mut self, other: Self) {
        self.jobs += other.jobs;
        self.rays += other.rays;
        self.nodes += other.nodes;
        self.triangles += other.triangles;
    }
}

/// What a frame's bounds are computed from: the platform it ran on, what its jobs did on
/// each block, and where the blocks were when it started.
#[derive(Clone, Copy, Debug)]
pub struct BoundInput<'a> {
    /// The platform composition, with each device's true kernel cost.
    pub instance: &'a PlatformInstance,
    /// Each block's work, by block id ([`BlockWork::per_block`]).
    pub work: &'a [BlockWork],
    /// Each block's bytes as the engine moves them, by block id.
    pub block_bytes: &'a [u64],
    /// Each block's homes, by block id: the memories (disks) holding it when the frame starts.
    pub homes: &'a [Vec<MemoryId>],
}

/// A frame's lower bounds.
#[derive(Clone, Debug, PartialEq)]
pub struct Bounds {
    /// The larger of the compute bound and the I/O bound.
    pub lower_bound_s: f64,
    /// The data bound, never below `lower_bound_s` (which it implies, up to the solver's
    /// tolerance), or why its program could not be solved.
    pub data_bound_s: Result<f64, String>,
}

impl BoundInput<'_> {
    /// Returns the frame's bounds. They never fail the frame: a data bound that cannot be
    /// computed is absent, with its reason.
    pub fn bounds(&self) -> Bounds {
        let lower_bound_s = self.compute_bound().max(self.io_bound());
        Bounds {
            lower_bound_s,
            data_bound_s: self.data_bound().map(|bound| bound.max(lower_bound_s)),
        }
    }

    /// Returns the compute bound: the kernels' work (setup left out) divided among the
    /// devices in proportion to their speeds, so that all finish at once:
    /// `1 / sum_d (1 / T_d)` where `T_d` is the time device `d` alone would take. (Every
    /// device model's costs are one FLOP count at its own rate, so no device is relatively
    /// faster at one kind of work: no other division finishes sooner.)
    pub fn compute_bound(&self) -> f64 {
        let mut total = BlockWork::default();
        for w in self.work {
            total += *w;
        }
        let rate: f64 = self
            .instance
            .costs
            .iter()
            .map(|c| {
                let alone = total.seconds(c);
                if alone > 0.0 { 1.0 / alone } else { 0.0 }
            })
            .sum();
        if rate > 0.0 { 1.0 / rate } else { 0.0 }
    }

    /// Returns the I/O bound: the used blocks' bytes read once, over every disk at its
    /// bandwidth at once, after one disk latency.
    pub fn io_bound(&self) -> f64 {
        let used_bytes: u64 = self
            .work
            .iter()
            .zip(self.block_bytes)
            .filter(|(w, _)| w.used())
            .map(|(_, bytes)| bytes)
            .sum();
        let dcg = &self.instance.dcg;
        let disk_channels: Vec<_> = dcg
            .channels
            .iter()
            .filter(|c| c.kind == ChannelKind::Disk)
            .collect();
        // Channels that share a medium (a disk read by several memories) share its bandwidth.
        let mut per_medium = std::collections::BTreeMap::<u32, f64>::new();
        for c in &disk_channels {
            let slot = per_medium.entry(c.medium.0).or_default();
            *slot = slot.max(c.bandwidth);
        }
        let bandwidth: f64 = per_medium.values().sum();
        let latency = disk_channels
            .iter()
            .map(|c| c.latency)
            .fold(f64::INFINITY, f64::min);
        if bandwidth > 0.0 {
            latency + used_bytes as f64 / bandwidth
        } else {
            0.0
        }
    }
}
