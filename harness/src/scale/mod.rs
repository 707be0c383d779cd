//! The scale knobs of a run: what lets a frame traced here stand where the paper stood.
//!
//! What decides a scheduler's fate is a few ratios (block fetch time over job time, ray bytes
//! over block bytes, setup over job time, memory over scene, rays per job; [`crate::regime`]
//! measures them), not the absolute size. The knobs move those ratios:
//! - exact ones change the model, not its statistics: a block-byte scale (blocks occupy and
//!   move `block_scale` times their bytes: the same geometry, heavier), a per-job setup scale,
//!   memories in absolute gigabytes, the platform's disks (from `platforms/disks.toml`) and
//!   where the blocks live (every node's disk, or spread over the nodes' disks);
//! - the ray weight is approximate: each traced ray stands for `ray_weight` rays in work,
//!   bytes, the ray counts policies and the timing model see, and throughput. The weighted
//!   rays move in lockstep, so it understates how rays scatter over blocks; the
//!   `scale-model` experiment measures what that costs against the truth with that many
//!   times the samples.
//!
//! - a similar frame ([`similar`]) stands for a frame L times larger in paths: the run traces
//!   1/L of the frame's paths with every fixed cost divided by L, which is the large frame's
//!   schedule in time units of 1/L (throughput the large frame's); the `similarity`
//!   experiment measures its error against the truth.
//!
//! A preset ([`presets`]) sets the exact knobs from stated assumptions about the paper's
//! setup. Every knob at its neutral value (scales 1, weight 1, the platform's own memories,
//! disks and placement, no preset) leaves a run as it was.

pub mod paper_frame;
pub mod presets;
pub mod similar;

use schedulers::dcg::Placement;
use schedulers::limits;
use schedulers::platform::{Capacity, Overrides, SceneSize, disks};
use serde::{Deserialize, Serialize};

use crate::error::HarnessError;

/// A grid's name for a run without a preset, beside runs with one (`regimes = ["none", ...]`).
pub const NO_PRESET: &str = "none";

/// The largest ray weight a shipped experiment may use (`scale-model`, which measures the
/// weight, aside): the largest W up to which every frame-time error of `scale-model` stayed
/// within [`RAY_WEIGHT_TOLERANCE`] of its truth (W and every smaller weight), for every
/// policy, scene and platform, at the most demanding of the sizes measured.
///
/// Measured with `harness sweep scale-model` (32x32, 1 spp, 64 blocks: the quick size) and
/// the same file at 64x64 and 128x128 (the full size): the largest frame-time error over the
/// six policies and the kitchen and the atrium, on the workstation (`2cpu+4gpu`) and
/// cluster8h (`8node`):
///
/// | W  | 32x32 ws | 32x32 cl | 64x64 ws | 64x64 cl | 128x128 ws | 128x128 cl |
/// |----|----------|----------|----------|----------|------------|------------|
/// | 2  | 40.3%    | 44.5%    | 39.9%    | 44.5%    | 26.1%      | 40.3%      |
/// | 4  | 54.8%    | 58.9%    | 41.1%    | 65.2%    | 35.2%      | 62.0%      |
/// | 8  | 59.0%    | 76.0%    | 54.5%    | 78.0%    | 46.5%      | 59.8%      |
/// | 16 | 70.2%    | 80.6%    | 53.5%    | 80.1%    | 48.6%      | 77.0%      |
/// | 32 | 72.4%    | 84.6%    | 67.6%    | 85.3%    | 58.0%      | 84.1%      |
///
/// No W above 1 is within 10% at any of these sizes (at W = 2 the median error is 25%, 19%
/// and 15%): the weighted runs are faster than their truths, because these out-of-core
/// frames are bound by block reads, and W times the rays scatter over more blocks at each
/// bounce than one ray counted W times. So the bound is 1: no shipped experiment weighs rays.
/// `harness reproduce` warns in `REPORT.md` when its run of `scale-model` measures less.
pub const RAY_WEIGHT_BOUND: u64 = 1;

/// The frame-time error against the truth that [`RAY_WEIGHT_BOUND`] keeps within.
pub const RAY_WEIGHT_TOLERANCE: f64 = 0.10;

/// The scale knobs of a run, as given (a preset not yet applied).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Knobs {
    /// Blocks occupy and move this many times their bytes.
    pub block_scale: f64,
    /// Every device's per-job setup is this many times the model's.
    pub setup_scale: f64,
    /// Each traced ray stands for this many rays (approximate).
    pub ray_weight: u64,
    /// Every main memory in gigabytes (the platform's own when `None`).
    pub main_memory_gb: Option<f64>,
    /// Every GPU memory in gigabytes (the platform's own when `None`).
    pub gpu_memory_gb: Option<f64>,
    /// The scene bytes, in GB, that the platform's memory shares (`scene_fraction`) are
    /// sized for (the run's own scene when `None`): memories in absolute bytes, as a share
    /// of the scene the platform file was written for.
    pub memory_scene_gb: Option<f64>,
    /// A disk of `platforms/disks.toml` on every node (the platform's own when `None`).
    pub disk: Option<String>,
    /// Where the blocks live: `every-disk` or `spread` (every disk when `None`).
    pub placement: Option<String>,
    /// A preset of [`presets`] that sets the exact knobs (none when `None`).
    pub regime: Option<String>,
    /// The run stands for this frame cut L-fold ([`similar`]): 1 runs the frame itself.
    #[serde(default = "one")]
    pub similar: u64,
}

/// The neutral L of a similar frame, for summaries written before it existed.
fn one() -> u64 {
    1
}

impl Default for Knobs {
    fn default() -> Self {
        Self {
            block_scale: 1.0,
            setup_scale: 1.0,
            ray_weight: 1,
            main_memory_gb: None,
            gpu_memory_gb: None,
            memory_scene_gb: None,
            disk: None,
            placement: None,
            regime: None,
            similar: 1,
        }
    }
}

/// A knob's value is out of range: the error names it.
fn bad(name: &str, message: &str) -> HarnessError {
    HarnessError::Argument {
        name: name.into(),
        message: message.into(),
    }
}

impl Knobs {
    /// Checks every knob on its own: positive finite scales and memories within
    /// [`limits`], a weight of at
    /// least 1, a known disk, placement and preset. The error names the knob.
    pub fn check(&self) -> Result<(), HarnessError> {
        let scale = "the largest scale (a nanosecond's step so scaled is the longest step a run \
                     models)";
        let memory = "the most gigabytes a memory counts (2^64 bytes)";
        for (name, value, limit, what) in [
            (
                "block-scale",
                Some(self.block_scale),
                limits::MAX_SCALE,
                scale,
            ),
            (
                "setup-scale",
                Some(self.setup_scale),
                limits::MAX_SCALE,
                scale,
            ),
            (
                "main-memory-gb",
                self.main_memory_gb,
                limits::MAX_GB,
                memory,
            ),
            ("gpu-memory-gb", self.gpu_memory_gb, limits::MAX_GB, memory),
            (
                "memory-scene-gb",
                self.memory_scene_gb,
                limits::MAX_GB,
                memory,
            ),
        ] {
            if let Some(why) = value.and_then(|v| limits::positive_within(v, limit, what)) {
                return Err(bad(name, &why));
            }
        }
        if self.ray_weight == 0 {
            return Err(bad("ray-weight", "must be at least 1"));
        }
        if !(1..=similar::SIMILAR_MAX).contains(&self.similar) {
            return Err(bad(
                "similar",
                &format!("must be a whole number from 1 to {}", similar::SIMILAR_MAX),
            ));
        }
        if let Some(disk) = &self.disk {
            disks::figures(disk).map_err(|e| bad("disk", &e.to_string()))?;
        }
        self.placement()?;
        if let Some(name) = &self.regime
            && presets::get(name).is_none()
        {
            return Err(bad(
                "regime",
                &format!(
                    "unknown preset `{name}` (known: {})",
                    presets::names().join(", ")
                ),
            ));
        }
        Ok(())
    }

    /// Returns true when every knob is neutral: the run is as it was without them.
    pub fn neutral(&self) -> bool {
        *self == Self::default()
    }

    /// Returns the knobs a preset's values replace (the knobs themselves without a preset),
    /// for a scene of `scene_bytes` (as its blocks are stored).
    pub fn resolved(&self, scene_bytes: u64) -> Result<Knobs, HarnessError> {
        self.check()?;
        match self.regime.as_deref().and_then(presets::get) {
            Some(preset) => preset.apply(self, scene_bytes),
            None => Ok(self.clone()),
        }
    }

    /// Returns the placement the knob names.
    pub fn placement(&self) -> Result<Option<Placement>, HarnessError> {
        self.placement
            .as_deref()
            .map(|p| {
                Placement::parse(p)
                    .ok_or_else(|| bad("placement", &format!("`{p}`: give every-disk or spread")))
            })
            .transpose()
    }

    /// Returns `base` with what the knobs change of the platform: memories in gigabytes (in
    /// place of the base's own for that memory), the disk and the placement.
    pub fn overrides(&self, base: &Overrides) -> Result<Overrides, HarnessError> {
        let gb = |gb: f64| Capacity {
            gb: Some(gb),
            ..Capacity::default()
        };
        Ok(Overrides {
            gpu_memory: self.gpu_memory_gb.map(gb).or(base.gpu_memory),
            main_memory: self.main_memory_gb.map(gb).or(base.main_memory),
            disk: self
                .disk
                .as_deref()
                .map(disks::figures)
                .transpose()?
                .or(base.disk),
            placement: self.placement()?.or(base.placement),
            memory_scene_bytes: self
                .memory_scene_gb
                .map(|gb| (gb * 1e9) as u64)
                .or(base.memory_scene_bytes),
            ..*base
        })
    }

    /// Returns each block's bytes scaled by `block_scale` (rounded; at least one byte).
    pub fn scaled_bytes(&self, bytes: Vec<u64>) -> Vec<u64> {
        bytes
            .into_iter()
            .map(|b| ((b as f64 * self.block_scale).round() as u64).max(1))
            .collect()
    }
}

/// Returns the scene size of blocks of these bytes.
pub fn scene_size(bytes: &[u64]) -> SceneSize {
    SceneSize {
        total_bytes: bytes.iter().sum(),
        largest_block: bytes.iter().copied().max().unwrap_or(0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema::experiment::{Experiment, SHIPPED};

    /// The experiment that measures the ray weight, beyond the bound.
    const MEASURES_THE_WEIGHT: &str = "scale-model";

    /// Returns the ray weights of every grid of a shipped experiment.
    fn weights(name: &str, text: &str) -> Vec<u64> {
        let experiment = Experiment::parse(name, text).unwrap();
        experiment
            .grids
            .iter()
            .flat_map(|g| g.ray_weight.iter().copied())
            .collect()
    }

    #[test]
    fn shipped_experiments_weigh_rays_within_the_measured_bound() {
        for (name, text) in SHIPPED.iter().filter(|(n, _)| *n != MEASURES_THE_WEIGHT) {
            let heavier: Vec<u64> = weights(name, text)
                .into_iter()
                .filter(|&w| w > RAY_WEIGHT_BOUND)
                .collect();
            assert!(
                heavier.is_empty(),
                "{name} weighs rays by {heavier:?}, beyond RAY_WEIGHT_BOUND = {RAY_WEIGHT_BOUND}"
            );
        }
        let (_, text) = SHIPPED
            .iter()
            .find(|(n, _)| *n == MEASURES_THE_WEIGHT)
            .expect("shipped");
        let measured = weights(MEASURES_THE_WEIGHT, text);
        assert!(
            measured.iter().any(|&w| w > RAY_WEIGHT_BOUND),
            "{MEASURES_THE_WEIGHT} measures weights beyond the bound: {measured:?}"
        );
    }
}
