//! The timing model schedulers plan with: `TExec(d, j) = TSetup(d) + n_rays * c(d, kind, block)`
//! and `TTrans(u -> v, w) = latency + bytes(w) / bandwidth`. Per-ray costs start from a prior
//! (a typical ray's work at the device model's costs) and are refined online from finished
//! jobs, per device, job kind and block. The truth (the engine's) depends on the real rays, so
//! this linear model is wrong in the ways the paper describes.

use crate::dcg::{ChannelId, Dcg, DeviceId};
use crate::job::{BlockId, JobKind};
use crate::platform::catalog::KernelCost;

/// Work of a typical ray before any job has finished: (BVH nodes, triangles) per kind. The
/// kitchen's camera rays average about this many against a whole-scene BVH.
const PRIOR_WORK: [(f64, f64); 2] = [(40.0, 12.0), (25.0, 8.0)];

/// Observed seconds (beyond setup) and rays, and their quotient (kept: every decision reads
/// it, far more often than jobs finish).
#[derive(Clone, Copy, Debug, Default)]
struct Observed {
    seconds: f64,
    rays: u64,
    per_ray: f64,
}

/// What schedulers believe about durations.
#[derive(Clone, Debug)]
pub struct TimingModel {
    setup: Vec<f64>,
    prior_per_ray: Vec<[f64; 2]>,
    /// Indexed by `(device * 2 + kind) * blocks + block`.
    observed: Vec<Observed>,
    /// Indexed by `device * 2 + kind`: every block together.
    observed_any_block: Vec<Observed>,
    blocks: usize,
}

impl TimingModel {
    /// Returns the prior model of devices with these costs, for `blocks` blocks.
    pub fn new(costs: &[KernelCost], blocks: usize) -> Self {
        let prior_per_ray = costs
            .iter()
            .map(|c| {
                PRIOR_WORK.map(|(nodes, triangles)| {
                    c.per_ray_s + nodes * c.per_node_s + triangles * c.per_triangle_s
                })
            })
            .collect();
        Self {
            setup: costs.iter().map(|c| c.setup_s).collect(),
            prior_per_ray,
            observed: vec![Observed::default(); costs.len() * 2 * blocks],
            observed_any_block: vec![Observed::default(); costs.len() * 2],
            blocks,
        }
    }

    /// Returns TSetup(d): the fixed cost of one job on a device.
    pub fn setup(&self, device: DeviceId) -> f64 {
        self.setup[device.0 as usize]
    }

    /// Returns the believed seconds per ray of a kind of job on a block.
    pub fn per_ray(&self, device: DeviceId, kind: JobKind, block: BlockId) -> f64 {
        let slot = device.0 as usize * 2 + kind.index();
        let per_block = self.observed[slot * self.blocks + block.0 as usize];
        let any = self.observed_any_block[slot];
        if per_block.rays > 0 {
            per_block.per_ray
        } else if any.rays > 0 {
            any.per_ray
        } else {
            self.prior_per_ray[device.0 as usize][kind.index()]
        }
    }

    /// Returns TExec(d, j) in seconds.
    pub fn exec(&self, device: DeviceId, kind: JobKind, block: BlockId, rays: u64) -> f64 {
        self.setup(device) + rays as f64 * self.per_ray(device, kind, block)
    }

    /// Returns TTrans(channel, bytes) in seconds.
    pub fn transfer(&self, dcg: &Dcg, channel: ChannelId, bytes: u64) -> f64 {
        dcg.channel(channel).transfer_time(bytes)
    }

    /// Refines the model with a finished job's measured duration.
    pub fn observe(
        &mut self,
        device: DeviceId,
        kind: JobKind,
        block: BlockId,
        rays: u64,
        seconds: f64,
    ) {
        if rays == 0 {
            return;
        }
        let beyond_setup = (seconds - self.setup(device)).max(0.0);
        let slot = device.0 as usize * 2 + kind.index();
        for o in [
            &mut self.observed[slot * self.blocks + block.0 as usize],
            &mut self.observed_any_block[slot],
        ] {
            o.seconds += beyond_setup;
            o.rays += rays;
            o.per_ray = o.seconds / o.rays as f64;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn observations_replace_the_prior_per_block() {
        let cost = KernelCost {
            setup_s: 1e-3,
            per_ray_s: 1e-6,
            per_node_s: 1e-8,
            per_triangle_s: 1e-8,
        };
        let mut model = TimingModel::new(&[cost], 3);
        let (d, k) = (DeviceId(0), JobKind::RayIntersect);
        let prior = model.exec(d, k, BlockId(1), 1000);
        assert!((prior - (1e-3 + 1000.0 * (1e-6 + 52.0 * 1e-8))).abs() < 1e-12);
        model.observe(d, k, BlockId(1), 1000, 1e-3 + 5e-3);
        assert!((model.exec(d, k, BlockId(1), 2000) - (1e-3 + 10e-3)).abs() < 1e-12);
        // Another block learns from the device's average until it has its own.
        assert!((model.per_ray(d, k, BlockId(2)) - 5e-6).abs() < 1e-15);
    }
}
