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

/// Observed seconds (beyond setup) and rays.
#[derive(Clone, Copy, Debug, Default)]
struct Observed {
    seconds: f64,
    rays: u64,
}

impl Observed {
    /// Returns the observed seconds per ray.
    fn per_ray(&self) -> f64 {
        self.seconds / self.rays as f64
    }
}

/// What schedulers believe about durations.
#[derive(Clone, Debug)]
pub struct TimingModel {
    setup: Vec<f64>,
    /// Indexed by `(device * 2 + kind) * blocks + block`.
    observed: Vec<Observed>,
    /// Indexed by `device * 2 + kind`: every block together.
    observed_any_block: Vec<Observed>,
    /// What [`TimingModel::per_ray`] answers, indexed as `observed`: the block's own quotient
    /// once it has one, else its device's and kind's over every block, else the prior (kept
    /// as jobs finish: decisions read it far more often).
    believed: Vec<f64>,
    /// Indexed by `device * 2 + kind`: the blocks with no observation yet.
    unobserved: Vec<usize>,
    blocks: usize,
}

impl TimingModel {
    /// Returns the prior model of devices with these costs, for `blocks` blocks.
    pub fn new(costs: &[KernelCost], blocks: usize) -> Self {
        let prior_per_ray: Vec<[f64; 2]> = costs
            .iter()
            .map(|c| {
                PRIOR_WORK.map(|(nodes, triangles)| {
                    c.per_ray_s + nodes * c.per_node_s + triangles * c.per_triangle_s
                })
            })
            .collect();
        let believed = (prior_per_ray.iter())
            .flat_map(|per_kind| per_kind.map(|prior| vec![prior; blocks]))
            .flatten()
            .collect();
        Self {
            setup: costs.iter().map(|c| c.setup_s).collect(),
            observed: vec![Observed::default(); costs.len() * 2 * blocks],
            observed_any_block: vec![Observed::default(); costs.len() * 2],
            believed,
            unobserved: vec![blocks; costs.len() * 2],
            blocks,
        }
    }

    /// Returns TSetup(d): the fixed cost of one job on a device.
    pub fn setup(&self, device: DeviceId) -> f64 {
        self.setup[device.0 as usize]
    }

    /// Returns the believed seconds per ray of a kind of job on a block.
    pub fn per_ray(&self, device: DeviceId, kind: JobKind, block: BlockId) -> f64 {
        self.believed[(device.0 as usize * 2 + kind.index()) * self.blocks + block.0 as usize]
    }

    /// Returns TExec(d, j) in seconds.
    #[inline]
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
        let own = slot * self.blocks + block.0 as usize;
        if self.observed[own].rays == 0 {
            self.unobserved[slot] -= 1;
        }
        for o in [&mut self.observed[own], &mut self.observed_any_block[slot]] {
            o.seconds += beyond_setup;
            o.rays += rays;
        }
        self.believed[own] = self.observed[own].per_ray();
        // The blocks with no observation of their own believe the device's over all.
        if self.unobserved[slot] > 0 {
            let any = self.observed_any_block[slot].per_ray();
            let range = slot * self.blocks..(slot + 1) * self.blocks;
            for (o, believed) in self.observed[range.clone()]
                .iter()
                .zip(&mut self.believed[range])
            {
                if o.rays == 0 {
                    *believed = any;
                }
            }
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

    #[test]
    fn a_blocks_belief_is_its_own_quotient_else_its_devices_else_the_prior() {
        let cost = |setup_s| KernelCost {
            setup_s,
            per_ray_s: 1e-6,
            per_node_s: 1e-8,
            per_triangle_s: 2e-8,
        };
        let (devices, blocks) = (2, 4);
        let mut model = TimingModel::new(&[cost(1e-3), cost(2e-3)], blocks);
        let prior = TimingModel::new(&[cost(1e-3), cost(2e-3)], blocks);
        // The sums written out, by (device, kind, block), and by (device, kind).
        let mut own = vec![(0.0, 0u64); devices * 2 * blocks];
        let mut any = vec![(0.0, 0u64); devices * 2];
        let mut state = 7u64;
        for step in 0..200 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let pick = (state >> 33) as usize;
            let (d, k, b) = (pick % devices, pick / devices % 2, pick / 4 % blocks);
            let kind = [JobKind::RayIntersect, JobKind::ShadowRayIntersect][k];
            let (rays, seconds) = ([0, 1, 2, 100, 301][pick % 5], 1e-3 * (1 + step % 7) as f64);
            let device = DeviceId(d as u32);
            model.observe(device, kind, BlockId(b as u32), rays, seconds);
            if rays > 0 {
                let beyond = (seconds - model.setup(device)).max(0.0);
                for sum in [&mut own[(d * 2 + k) * blocks + b], &mut any[d * 2 + k]] {
                    *sum = (sum.0 + beyond, sum.1 + rays);
                }
            }
            for (d, k, b) in (0..devices)
                .flat_map(|d| (0..2).flat_map(move |k| (0..blocks).map(move |b| (d, k, b))))
            {
                let kind = [JobKind::RayIntersect, JobKind::ShadowRayIntersect][k];
                let (device, block) = (DeviceId(d as u32), BlockId(b as u32));
                let written = match (own[(d * 2 + k) * blocks + b], any[d * 2 + k]) {
                    ((seconds, rays), _) if rays > 0 => seconds / rays as f64,
                    (_, (seconds, rays)) if rays > 0 => seconds / rays as f64,
                    _ => prior.per_ray(device, kind, block),
                };
                let believed = model.per_ray(device, kind, block);
                assert_eq!(
                    believed.to_bits(),
                    written.to_bits(),
                    "step {step}: {d} {k} {b}"
                );
            }
        }
        // Every block was observed on its own by the end.
        assert!(own.iter().all(|&(_, rays)| rays > 0));
    }
}
