//! Experiment files: a grid of runs (scene x platform x composition x scheduler x depth x seed
//! x platform parameters) over one frame, and the plots drawn from its rows.
//!
//! Reading a file checks what it says on its own: an unknown key, scene, platform,
//! composition, scheduler or plot kind is refused with the file, the field and the known
//! names. What needs the expanded grid (the tables and columns plots name, the values their
//! filters pick) is checked by [`super::check`].

use std::path::Path;

use scenes::Subdivision;
use schedulers::platform::Platform;
use serde::Deserialize;

use crate::error::HarnessError;
use crate::mode::Mode;
use crate::scale::{Knobs, NO_PRESET, paper_frame};

/// The experiments shipped with the harness, with their files.
pub const SHIPPED: [(&str, &str); 15] = [
    (
        "fig1-workstation",
        include_str!("../../experiments/fig1-workstation.toml"),
    ),
    (
        "cluster-scaling",
        include_str!("../../experiments/cluster-scaling.toml"),
    ),
    ("bounces", include_str!("../../experiments/bounces.toml")),
    (
        "prediction",
        include_str!("../../experiments/prediction.toml"),
    ),
    (
        "stability",
        include_str!("../../experiments/stability.toml"),
    ),
    (
        "latency-hiding",
        include_str!("../../experiments/latency-hiding.toml"),
    ),
    ("ablation", include_str!("../../experiments/ablation.toml")),
    (
        "efficiency",
        include_str!("../../experiments/efficiency.toml"),
    ),
    (
        "calibration",
        include_str!("../../experiments/calibration.toml"),
    ),
    (
        "speed-accuracy",
        include_str!("../../experiments/speed-accuracy.toml"),
    ),
    (
        "sim-vs-live",
        include_str!("../../experiments/sim-vs-live.toml"),
    ),
    (
        "scale-model",
        include_str!("../../experiments/scale-model.toml"),
    ),
    (
        "similarity",
        include_str!("../../experiments/similarity.toml"),
    ),
    (
        "regime-map",
        include_str!("../../experiments/regime-map.toml"),
    ),
    ("faults", include_str!("../../experiments/faults.toml")),
];

/// An experiment file.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Experiment {
    /// Its name (set from the shipped name or the file stem, not read from the file).
    #[serde(skip)]
    pub name: String,
    /// One line saying what it shows.
    pub description: String,
    /// The frame every run renders.
    pub render: Frame,
    /// The grids: a run for every combination of each grid's values, grid after grid.
    #[serde(rename = "grid")]
    pub grids: Vec<Grid>,
    /// Detail tables written beside the runs (`jobs`, `passes`, `bounces`), each as
    /// `<name>-<table>.csv`.
    #[serde(default)]
    pub tables: Vec<String>,
    /// Plots drawn from the rows.
    #[serde(default, rename = "plot")]
    pub plots: Vec<PlotSpec>,
    /// The full size (`harness reproduce` without `--quick`): replaces the frame's fields and
    /// every grid's seeds that it names.
    #[serde(default)]
    pub full: FullSize,
    /// Runs on this machine as measured: `harness reproduce` puts the platform file its
    /// calibration step wrote in place of `local` (a plain sweep keeps the catalog's `local`).
    #[serde(default)]
    pub calibrated: bool,
    /// What `REPORT.md` says beside the plots: the paper's claims and our figures.
    #[serde(default)]
    pub report: crate::reproduce::claims::ReportSpec,
    /// A winner map of the runs: its points table and heat maps (none when absent).
    #[serde(default)]
    pub map: Option<super::map::MapSpec>,
}

/// What the full size of an experiment changes.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FullSize {
    /// Image width in pixels.
    pub width: Option<u32>,
    /// Image height in pixels.
    pub height: Option<u32>,
    /// Samples per pixel.
    pub spp: Option<u32>,
    /// Seeds of every grid.
    pub seeds: Option<Vec<u64>>,
    /// The paper frames of every grid that has some.
    pub paper_frames: Option<Vec<String>>,
}

/// The frame of every run.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Frame {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// SceneData blocks.
    pub blocks: usize,
    /// How the scene is cut: `kdtree` or `grid`.
    #[serde(default = "default_subdivision")]
    pub subdivision: String,
    /// Triangles of the procedural scenes (their default when absent).
    #[serde(default)]
    pub triangles: Option<usize>,
    /// Layout seed of the procedural scenes.
    #[serde(default = "first_seed")]
    pub scene_seed: u64,
    /// Samples per pixel of a reference image (in core, its own seed) that each run's image
    /// and each progressive pass is measured against (RMSE); none when absent.
    #[serde(default)]
    pub reference_spp: Option<u32>,
}

fn first_seed() -> u64 {
    1
}

fn default_subdivision() -> String {
    "kdtree".into()
}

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

/// A plot of the rows.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PlotSpec {
    /// File stem under the output directory (`.svg` and `.png` are written).
    pub file: String,
    /// Title.
    pub title: String,
    /// The rows: `runs` (one per run), or a detail table the experiment writes.
    #[serde(default = "runs")]
    pub table: String,
    /// `line` (the mean of each x's rows, with a 95% interval), `bars` (the mean), `curve`
    /// (every row a point, joined in x order: one run per series) or `points` (every row a
    /// point, not joined).
    #[serde(default = "line")]
    pub kind: String,
    /// With `points`: each series' least-squares line, its intercept, slope and R^2 in the
    /// legend.
    #[serde(default)]
    pub fit: bool,
    /// The column on the x axis.
    pub x: String,
    /// The column on the y axis (its mean over seeds, with a 95% interval).
    pub y: String,
    /// A factor the y values are multiplied by (e.g. 1e-6 for millions).
    #[serde(default = "one")]
    pub scale: f64,
    /// The x axis label, with units.
    pub x_label: String,
    /// The y axis label, with units.
    pub y_label: String,
    /// A logarithmic x axis (numeric columns only).
    #[serde(default)]
    pub log_x: bool,
    /// The column whose values make the series.
    #[serde(default = "scheduler")]
    pub series: String,
    /// Only rows whose columns have these values.
    #[serde(default, rename = "where")]
    pub filter: std::collections::BTreeMap<String, String>,
}

fn line() -> String {
    "line".into()
}

fn runs() -> String {
    "runs".into()
}

/// The kinds of plot.
const PLOT_KINDS: [&str; 4] = ["line", "bars", "curve", "points"];

fn one() -> f64 {
    1.0
}

fn scheduler() -> String {
    "scheduler".into()
}

impl Experiment {
    /// Loads a shipped experiment by name, or an experiment file.
    pub fn load(name: &str) -> Result<Self, HarnessError> {
        if let Some((shipped, text)) = SHIPPED.iter().find(|(n, _)| *n == name) {
            return Self::parse(shipped, text);
        }
        let path = Path::new(name);
        if !path.exists() {
            let known: Vec<&str> = SHIPPED.iter().map(|(n, _)| *n).collect();
            return Err(bad(
                name,
                format!(
                    "no such experiment file; shipped experiments: {}",
                    known.join(", ")
                ),
            ));
        }
        let text = std::fs::read_to_string(path).map_err(|e| bad(name, e.to_string()))?;
        let stem = path
            .file_stem()
            .map_or(name.into(), |s| s.to_string_lossy().into_owned());
        let mut experiment = Self::parse(name, &text)?;
        experiment.name = stem;
        Ok(experiment)
    }

    /// Parses and checks an experiment; `source` names it in errors.
    pub fn parse(source: &str, text: &str) -> Result<Self, HarnessError> {
        let mut experiment: Experiment = toml::from_str(text).map_err(|e| {
            let at = e
                .span()
                .map(|s| format!("line {}: ", text[..s.start].matches('\n').count() + 1))
                .unwrap_or_default();
            bad(source, format!("{at}{}", e.message()))
        })?;
        experiment.name = source.into();
        experiment.check(source)?;
        Ok(experiment)
    }

    /// Checks every name and value against what the harness knows.
    fn check(&self, source: &str) -> Result<(), HarnessError> {
        if self.grids.is_empty() {
            return Err(bad(
                source,
                "field `grid`: needs at least one [[grid]]".into(),
            ));
        }
        for (i, grid) in self.grids.iter().enumerate() {
            check_grid(source, i, grid)?;
        }
        let field = |f: &str, message: String| bad(source, format!("field `{f}`: {message}"));
        if self.subdivision().is_none() {
            return Err(field(
                "render.subdivision",
                format!("`{}` is not kdtree or grid", self.render.subdivision),
            ));
        }
        let r = &self.render;
        if r.width == 0
            || r.height == 0
            || r.spp == 0
            || r.blocks == 0
            || r.reference_spp == Some(0)
        {
            return Err(field(
                "render",
                "width, height, spp, blocks and reference_spp must be positive".into(),
            ));
        }
        for (i, plot) in self.plots.iter().enumerate() {
            check_plot(source, i, plot)?;
        }
        if let Some(map) = &self.map {
            map.check()
                .map_err(|(f, message)| field(&format!("map.{f}"), message))?;
        }
        Ok(())
    }

    /// Returns the experiment at its full size.
    pub fn at_full_size(&self) -> Self {
        let mut full = self.clone();
        let f = &self.full;
        full.render.width = f.width.unwrap_or(full.render.width);
        full.render.height = f.height.unwrap_or(full.render.height);
        full.render.spp = f.spp.unwrap_or(full.render.spp);
        if let Some(seeds) = &f.seeds {
            for grid in &mut full.grids {
                grid.seeds = seeds.clone();
            }
        }
        if let Some(frames) = &f.paper_frames {
            for grid in full.grids.iter_mut().filter(|g| !g.paper_frames.is_empty()) {
                grid.paper_frames = frames.clone();
            }
        }
        full
    }

    /// Returns the experiment with platform `local` replaced by `platform` (a platform file
    /// of this machine as measured) in every grid, if it is [`Experiment::calibrated`].
    pub fn on_measured_machine(&self, platform: &str) -> Self {
        let mut measured = self.clone();
        if self.calibrated {
            for grid in &mut measured.grids {
                for p in &mut grid.platforms {
                    if p == "local" {
                        *p = platform.to_owned();
                    }
                }
            }
        }
        measured
    }

    /// Returns the experiment on the platform file `path` (one `harness calibrate` wrote) in
    /// place of `local`, as `reproduce` runs it, checked again against that file's
    /// compositions. Refused when the experiment is not [`Experiment::calibrated`].
    pub fn on_platform_file(&self, path: &str) -> Result<Self, HarnessError> {
        if !self.calibrated {
            return Err(bad(
                &self.name,
                "field `calibrated`: not true, so it runs on no measured machine".into(),
            ));
        }
        let measured = self.on_measured_machine(path);
        measured.check(&self.name)?;
        Ok(measured)
    }

    /// Returns the subdivision the file names.
    pub fn subdivision(&self) -> Option<Subdivision> {
        match self.render.subdivision.as_str() {
            "kdtree" => Some(Subdivision::KdTree),
            "grid" => Some(Subdivision::Grid),
            _ => None,
        }
    }
}

/// Checks one grid's names and values.
fn check_grid(source: &str, index: usize, grid: &Grid) -> Result<(), HarnessError> {
    let field = |f: &str, message: String| {
        let f = f.replacen("grid.", &format!("grid[{index}]."), 1);
        bad(source, format!("field `{f}`: {message}"))
    };
    for scene in &grid.scenes {
        let known = scenes::catalog::SCENES.iter().any(|(n, _)| n == scene);
        if !known && !Path::new(scene).exists() {
            let names: Vec<&str> = scenes::catalog::SCENES.iter().map(|(n, _)| *n).collect();
            return Err(field(
                "grid.scenes",
                format!(
                    "unknown scene `{scene}`; known scenes: {}",
                    names.join(", ")
                ),
            ));
        }
    }
    for platform in &grid.platforms {
        let loaded =
            Platform::load(platform).map_err(|e| field("grid.platforms", e.to_string()))?;
        let known = loaded.compositions();
        for composition in &grid.compositions {
            if !every_composition(composition, &known) && !known.contains(composition) {
                return Err(field(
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
            schedulers::registry::build(scheduler).map_err(|e| field("grid.schedulers", e))?;
        }
    }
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
        return Err(field(name, "needs at least one value".into()));
    }
    for frame in &grid.paper_frames {
        if paper_frame::frame(frame).is_none() {
            return Err(field(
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
        return Err(field(
            "grid.paper_frames",
            "the paper's frame runs under a preset of the paper's regime: give `regimes` \
             without `none`"
                .into(),
        ));
    }
    for schedule in &grid.faults {
        crate::faults::FaultSchedule::parse(schedule)
            .map_err(|e| field("grid.faults", e.to_string()))?;
    }
    if grid.modes.contains(&Mode::Live) && !grid.faults.is_empty() {
        return Err(field(
            "grid.faults",
            "faults are injected in simulated runs only".into(),
        ));
    }
    if grid.modes.contains(&Mode::Live) && grid.noise.iter().any(|&n| n != 0.0) {
        return Err(field(
            "grid.noise",
            "live runs take their durations from the clock: a grid with `live` in its modes \
             has noise 0 only"
                .into(),
        ));
    }
    let positive = [
        ("grid.gpu_memory_blocks", &grid.gpu_memory_blocks),
        ("grid.main_memory_blocks", &grid.main_memory_blocks),
        ("grid.lan_mb_s", &grid.lan_mb_s),
    ];
    for (name, values) in positive {
        if values.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
            return Err(field(name, "values must be positive".into()));
        }
    }
    if grid
        .noise
        .iter()
        .any(|v| !(v.is_finite() && (0.0..=10.0).contains(v)))
    {
        return Err(field("grid.noise", "values must be in [0, 10]".into()));
    }
    if grid.spp_scale.contains(&0) {
        return Err(field("grid.spp_scale", "values must be at least 1".into()));
    }
    check_knobs(grid).map_err(|(name, e)| field(name, e.to_string()))?;
    if grid.modes.contains(&Mode::Live) && knob_values(grid).any(|k| !k.neutral()) {
        return Err(field(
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

/// Checks a plot's kind and its fit.
fn check_plot(source: &str, i: usize, plot: &PlotSpec) -> Result<(), HarnessError> {
    let field = |f: &str, message: String| bad(source, format!("field `plot[{i}].{f}`: {message}"));
    if !PLOT_KINDS.contains(&plot.kind.as_str()) {
        return Err(field(
            "kind",
            format!("`{}` is not one of {}", plot.kind, PLOT_KINDS.join(", ")),
        ));
    }
    if plot.fit && plot.kind != "points" {
        return Err(field("fit", "a fit needs kind = \"points\"".into()));
    }
    Ok(())
}

/// Returns the error of a bad experiment file.
pub(super) fn bad(source: &str, message: String) -> HarnessError {
    HarnessError::Experiment {
        experiment: source.into(),
        message,
    }
}
