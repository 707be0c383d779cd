//! An experiment's `[[grid]]`: the values each parameter takes (a run for every combination),
//! and the checks of what a grid says on its own.

use std::path::Path;

use schedulers::platform::Platform;
use serde::Deserialize;

use super::refusal::bad;
use crate::error::HarnessError;
use crate::mode::Mode;
use crate::scale::{Knobs, NO_PRESET, paper_frame};

/// The values each parameter takes; a run for every combination.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Scene names (or files).
    pub scenes: Vec<String>,
    /// Platform names (or files).
    pub platforms: Vec<String>,
    /// Composition names; `"*"` stands for every composition of each platform, and so does
    /// `"all"` on a platform that has no composition of that name ([`every_composition`]).
    #[serde(default = "all")]
    pub compositions: Vec<String>,
    /// Scheduler names, or `["all"]` for every registered policy.
    #[serde(default = "all")]
    pub schedulers: Vec<String>,
    /// Maximum path lengths.
    pub depths: Vec<u32>,
    /// Seeds (the image's and the noise's).
    pub seeds: Vec<u64>,
    /// GPU memories in blocks; empty for the platform's own.
    #[serde(default)]
    pub gpu_memory_blocks: Vec<f64>,
    /// Main memories in blocks; empty for the platform's own.
    #[serde(default)]
    pub main_memory_blocks: Vec<f64>,
    /// LAN bandwidths in MB/s; empty for the platform's own.
    #[serde(default)]
    pub lan_mb_s: Vec<f64>,
    /// Relative standard deviations of the noise on job durations.
    #[serde(default = "no_noise")]
    pub noise: Vec<f64>,
    /// Fault schedules (as `harness run --faults` takes them); empty for none.
    #[serde(default)]
    pub faults: Vec<String>,
    /// Fixed-size pages (every block counted at the largest block's bytes), or exact sizes.
    #[serde(default = "exact_sizes")]
    pub pages: Vec<bool>,
    /// Progressive passes of one sample each (the `passes` table records them), or every
    /// sample's rays at once.
    #[serde(default = "exact_sizes")]
    pub progressive: Vec<bool>,
    /// Engine modes: `simulate`, `live` (run one at a time, after the simulated runs, with
    /// nothing else on the machine).
    #[serde(default = "simulated")]
    pub modes: Vec<Mode>,
    /// Each run renders the frame's samples times this (the truth a ray weight is measured
    /// against renders the weight times the samples).
    #[serde(default = "unit")]
    pub spp_scale: Vec<u32>,
    /// Block-byte scales (exact knobs: blocks occupy and move that many times their bytes).
    #[serde(default = "unit_scale")]
    pub block_scale: Vec<f64>,
    /// Per-job setup scales (exact).
    #[serde(default = "unit_scale")]
    pub setup_scale: Vec<f64>,
    /// Ray weights (approximate: each traced ray stands for that many).
    #[serde(default = "unit_weight")]
    pub ray_weight: Vec<u64>,
    /// Main memories in GB; empty for the platform's own.
    #[serde(default)]
    pub main_memory_gb: Vec<f64>,
    /// GPU memories in GB; empty for the platform's own.
    #[serde(default)]
    pub gpu_memory_gb: Vec<f64>,
    /// The scene bytes in GB the platform's memory shares are sized for; empty for the
    /// run's own scene.
    #[serde(default)]
    pub memory_scene_gb: Vec<f64>,
    /// Disks of `platforms/disks.toml` on every node; empty for the platform's own.
    #[serde(default)]
    pub disks: Vec<String>,
    /// Where the blocks live: `every-disk`, `spread`; empty for every disk.
    #[serde(default)]
    pub placements: Vec<String>,
    /// Presets of the paper's regime (`none`: a run without one); empty for none.
    #[serde(default)]
    pub regimes: Vec<String>,
    /// Similar frames: each run stands for the frame with 1/L of its paths traced (1: the
    /// frame itself).
    #[serde(default = "unit_weight")]
    pub similar: Vec<u64>,
    /// The paper's frame as assumed (`low`, `nominal`, `high`: [`paper_frame::FRAMES`]) in
    /// place of the experiment's; empty for the experiment's frame. Needs a preset.
    #[serde(default)]
    pub paper_frames: Vec<String>,
}

/// `[1]`: no scaling of the samples.
fn unit() -> Vec<u32> {
    vec![1]
}

/// `[1.0]`: a neutral scale.
fn unit_scale() -> Vec<f64> {
    vec![1.0]
}

/// `[1]`: every ray is itself.
fn unit_weight() -> Vec<u64> {
    vec![1]
}

/// `["simulate"]`: runs are simulated unless a grid says otherwise.
fn simulated() -> Vec<Mode> {
    vec![Mode::Simulate]
}

/// `[false]`: the default of a switch.
fn exact_sizes() -> Vec<bool> {
    vec![false]
}

/// Returns true when a grid's composition entry stands for every composition of a platform
/// whose compositions are `known`: `"*"` always, `"all"` unless the platform has a
/// composition named `all` (then it names that one).
pub fn every_composition(entry: &str, known: &[String]) -> bool {
    entry == "*" || (entry == "all" && !known.iter().any(|k| k == "all"))
}

fn all() -> Vec<String> {
    vec!["all".into()]
}

fn no_noise() -> Vec<f64> {
    vec![0.0]
}

/// Checks one grid's names and values: the names first, then the values, each error naming
/// its field in the grid.
pub(super) fn check_grid(source: &str, index: usize, grid: &Grid) -> Result<(), HarnessError> {
    let field = |(f, message): (&str, String)| {
        let f = f.replacen("grid.", &format!("grid[{index}]."), 1);
        bad(source, format!("field `{f}`: {message}"))
    };
    check_names(grid).map_err(field)?;
    check_lists(grid).map_err(field)?;
    check_values(grid).map_err(field)
}

/// A bad field of a grid: its name (`grid.<key>`) and what is wrong.
type Bad = (&'static str, String);

/// Checks the scenes, platforms, compositions and schedulers a grid names.
fn check_names(grid: &Grid) -> Result<(), Bad> {
    for scene in &grid.scenes {
        let known = scenes::catalog::SCENES.iter().any(|(n, _)| n == scene);
        if !known && !Path::new(scene).exists() {
            let names: Vec<&str> = scenes::catalog::SCENES.iter().map(|(n, _)| *n).collect();
            return Err((
                "grid.scenes",
                format!(
                    "unknown scene `{scene}`; known scenes: {}",
                    names.join(", ")
                ),
            ));
        }
    }
    for platform in &grid.platforms {
        let loaded = Platform::load(platform).map_err(|e| ("grid.platforms", e.to_string()))?;
        let known = loaded.compositions();
        for composition in &grid.compositions {
            if !every_composition(composition, &known) && !known.contains(composition) {
                return Err((
                    "grid.compositions",
                    format!(
                        "platform `{platform}` has no composition `{composition}`; its compositions: {}",
                        known.join(", ")
                    ),
                ));
            }
        }
    }
    for scheduler in &grid.schedulers {
        if scheduler != "all" {
            schedulers::registry::PolicySpec::parse(scheduler)
                .map_err(|e| ("grid.schedulers", e))?;
        }
    }
    Ok(())
}

/// Checks that every list has a value, the paper frames and their preset, the fault
/// schedules, and what live runs cannot take.
fn check_lists(grid: &Grid) -> Result<(), Bad> {
    let empty = [
        ("grid.scenes", grid.scenes.is_empty()),
        ("grid.platforms", grid.platforms.is_empty()),
        ("grid.compositions", grid.compositions.is_empty()),
        ("grid.schedulers", grid.schedulers.is_empty()),
        ("grid.depths", grid.depths.is_empty()),
        ("grid.seeds", grid.seeds.is_empty()),
        ("grid.noise", grid.noise.is_empty()),
        ("grid.pages", grid.pages.is_empty()),
        ("grid.progressive", grid.progressive.is_empty()),
        ("grid.modes", grid.modes.is_empty()),
        ("grid.spp_scale", grid.spp_scale.is_empty()),
        ("grid.block_scale", grid.block_scale.is_empty()),
        ("grid.setup_scale", grid.setup_scale.is_empty()),
        ("grid.ray_weight", grid.ray_weight.is_empty()),
        ("grid.similar", grid.similar.is_empty()),
    ];
    if let Some((name, _)) = empty.iter().find(|(_, e)| *e) {
        return Err((*name, "needs at least one value".into()));
    }
    for frame in &grid.paper_frames {
        if paper_frame::frame(frame).is_none() {
            return Err((
                "grid.paper_frames",
                format!(
                    "`{frame}` is not one of {}",
                    paper_frame::frame_names().join(", ")
                ),
            ));
        }
    }
    if !grid.paper_frames.is_empty()
        && (grid.regimes.is_empty() || grid.regimes.iter().any(|r| r == NO_PRESET))
    {
        return Err((
            "grid.paper_frames",
            "the paper's frame runs under a preset of the paper's regime: give `regimes` \
             without `none`"
                .into(),
        ));
    }
    for schedule in &grid.faults {
        crate::faults::FaultSchedule::parse(schedule)
            .map_err(|e| ("grid.faults", e.to_string()))?;
    }
    if grid.modes.contains(&Mode::Live) && !grid.faults.is_empty() {
        return Err((
            "grid.faults",
            "faults are injected in simulated runs only".into(),
        ));
    }
    if grid.modes.contains(&Mode::Live) && grid.noise.iter().any(|&n| n != 0.0) {
        return Err((
            "grid.noise",
            "live runs take their durations from the clock: a grid with `live` in its modes \
             has noise 0 only"
                .into(),
        ));
    }
    Ok(())
}

/// Checks the values: memories and LAN positive, noise in range, samples scaled, the knobs.
fn check_values(grid: &Grid) -> Result<(), Bad> {
    let positive = [
        ("grid.gpu_memory_blocks", &grid.gpu_memory_blocks),
        ("grid.main_memory_blocks", &grid.main_memory_blocks),
        ("grid.lan_mb_s", &grid.lan_mb_s),
    ];
    for (name, values) in positive {
        if values.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err((name, "values must be positive".into()));
        }
    }
    if grid
        .noise
        .iter()
        .any(|v| !(v.is_finite() && (0.0..=10.0).contains(v)))
    {
        return Err(("grid.noise", "values must be in [0, 10]".into()));
    }
    if grid.spp_scale.contains(&0) {
        return Err(("grid.spp_scale", "values must be at least 1".into()));
    }
    check_knobs(grid).map_err(|(name, e)| (name, e.to_string()))?;
    if grid.modes.contains(&Mode::Live) && knob_values(grid).any(|k| !k.neutral()) {
        return Err((
            "grid.modes",
            "the scale knobs change the model: a grid with `live` in its modes leaves them \
             neutral"
                .into(),
        ));
    }
    Ok(())
}

/// Returns a knob set for each value of each of the grid's knobs, the others neutral.
fn knob_values(grid: &Grid) -> impl Iterator<Item = Knobs> + '_ {
    let one = |set: &dyn Fn(&mut Knobs)| {
        let mut k = Knobs::default();
        set(&mut k);
        k
    };
    let mut all = Vec::new();
    all.extend(
        grid.block_scale
            .iter()
            .map(|&v| one(&|k| k.block_scale = v)),
    );
    all.extend(
        grid.setup_scale
            .iter()
            .map(|&v| one(&|k| k.setup_scale = v)),
    );
    all.extend(grid.ray_weight.iter().map(|&v| one(&|k| k.ray_weight = v)));
    all.extend(grid.similar.iter().map(|&v| one(&|k| k.similar = v)));
    all.extend(
        grid.main_memory_gb
            .iter()
            .map(|&v| one(&|k| k.main_memory_gb = Some(v))),
    );
    all.extend(
        grid.gpu_memory_gb
            .iter()
            .map(|&v| one(&|k| k.gpu_memory_gb = Some(v))),
    );
    all.extend(
        grid.memory_scene_gb
            .iter()
            .map(|&v| one(&|k| k.memory_scene_gb = Some(v))),
    );
    all.extend(
        grid.disks
            .iter()
            .map(|v| one(&|k| k.disk = Some(v.clone()))),
    );
    all.extend(
        grid.placements
            .iter()
            .map(|v| one(&|k| k.placement = Some(v.clone()))),
    );
    all.extend(
        grid.regimes
            .iter()
            .filter(|v| *v != NO_PRESET)
            .map(|v| one(&|k| k.regime = Some(v.clone()))),
    );
    all.into_iter()
}

/// Checks every value of the grid's knobs; a bad one comes back with its field.
fn check_knobs(grid: &Grid) -> Result<(), (&'static str, HarnessError)> {
    let fields = [
        ("block-scale", "grid.block_scale"),
        ("setup-scale", "grid.setup_scale"),
        ("ray-weight", "grid.ray_weight"),
        ("similar", "grid.similar"),
        ("main-memory-gb", "grid.main_memory_gb"),
        ("gpu-memory-gb", "grid.gpu_memory_gb"),
        ("memory-scene-gb", "grid.memory_scene_gb"),
        ("disk", "grid.disks"),
        ("placement", "grid.placements"),
        ("regime", "grid.regimes"),
    ];
    for knobs in knob_values(grid) {
        if let Err(e) = knobs.check() {
            let name = match &e {
                HarnessError::Argument { name, .. } => fields
                    .iter()
                    .find(|(option, _)| option == name)
                    .map_or("grid", |(_, f)| f),
                _ => "grid",
            };
            return Err((name, e));
        }
    }
    Ok(())
}
