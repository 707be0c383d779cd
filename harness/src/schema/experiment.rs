//! Experiment files: a grid of runs (scene x platform x composition x scheduler x depth x seed
//! x platform parameters) over one frame, and the plots drawn from its rows.
//!
//! Reading a file checks what it says on its own: an unknown key, scene, platform,
//! composition, scheduler or plot kind is refused with the file, the field and the known
//! names. What needs the expanded grid or the runs' columns (the tables and columns plots and
//! claims name, the values their filters pick) is checked by `sweep::check`.

use std::path::Path;

use scenes::Subdivision;
use serde::Deserialize;

use super::claims::ReportSpec;
use super::grid::{Grid, check_grid};
use super::map::MapSpec;
use super::plot::{PlotSpec, check_plot};
use crate::error::HarnessError;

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
    pub report: ReportSpec,
    /// A winner map of the runs: its points table and heat maps (none when absent).
    #[serde(default)]
    pub map: Option<MapSpec>,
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

pub(crate) use super::refusal::bad;
