//! The runs of an experiment: every combination of the grid's values, in a fixed order.

use schedulers::platform::{Capacity, Overrides, Platform};
use schedulers::registry::POLICIES;

use crate::error::HarnessError;
use crate::mode::Mode;
use crate::scale::similar::Cut;
use crate::scale::{Knobs, NO_PRESET, paper_frame};
use crate::schema::grid::every_composition;
use crate::schema::{Experiment, Grid};
use crate::tracer::shading::RenderSettings;

/// One run of a sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct RunSpec {
    /// Scene.
    pub scene: String,
    /// Platform.
    pub platform: String,
    /// Composition.
    pub composition: String,
    /// Scheduler.
    pub scheduler: String,
    /// Image, samples, depth and seed.
    pub settings: RenderSettings,
    /// SceneData blocks.
    pub blocks: usize,
    /// GPU memories in blocks, if overridden.
    pub gpu_memory_blocks: Option<f64>,
    /// Main memories in blocks, if overridden.
    pub main_memory_blocks: Option<f64>,
    /// LAN bandwidth in MB/s, if overridden.
    pub lan_mb_s: Option<f64>,
    /// Noise on job durations.
    pub noise: f64,
    /// The fault schedule, if any.
    pub faults: Option<String>,
    /// Fixed-size pages.
    pub pages: bool,
    /// Progressive passes of one sample each.
    pub progressive: bool,
    /// Simulated or live.
    pub mode: Mode,
    /// The scale knobs.
    pub knobs: Knobs,
    /// The paper's frame this run renders in place of the experiment's (`None`: the
    /// experiment's).
    pub paper_frame: Option<String>,
}

impl RunSpec {
    /// Returns the platform overrides of the run.
    pub fn overrides(&self) -> Overrides {
        Overrides {
            gpu_memory: self.gpu_memory_blocks.map(Capacity::blocks),
            main_memory: self.main_memory_blocks.map(Capacity::blocks),
            lan_bandwidth_mb_s: self.lan_mb_s,
            ..Overrides::default()
        }
    }
}

/// Returns the values of an optional parameter: the platform's own (`None`) when none is given.
fn or_platform<T: Clone>(values: &[T]) -> Vec<Option<T>> {
    if values.is_empty() {
        vec![None]
    } else {
        values.iter().cloned().map(Some).collect()
    }
}

/// Returns each run once for every value `values` gives it, set by `set` (the new parameter
/// varies fastest).
fn expand<T>(
    runs: Vec<RunSpec>,
    values: impl Fn(&RunSpec) -> Result<Vec<T>, HarnessError>,
    set: impl Fn(&mut RunSpec, T),
) -> Result<Vec<RunSpec>, HarnessError> {
    let mut out = Vec::new();
    for run in runs {
        for value in values(&run)? {
            let mut next = run.clone();
            set(&mut next, value);
            out.push(next);
        }
    }
    Ok(out)
}

/// Returns every run of the experiment, grid after grid.
pub fn runs(experiment: &Experiment) -> Result<Vec<RunSpec>, HarnessError> {
    let mut runs = Vec::new();
    for grid in &experiment.grids {
        runs.extend(grid_runs(experiment, grid)?);
    }
    Ok(runs)
}

/// Returns the runs of one grid, scene by scene, then platform, composition, scheduler,
/// depth, seed, GPU memory, main memory, LAN, noise, faults, pages, progressive passes, mode
/// and paper frame.
fn grid_runs(experiment: &Experiment, grid: &Grid) -> Result<Vec<RunSpec>, HarnessError> {
    let r = &experiment.render;
    let base = RunSpec {
        scene: String::new(),
        platform: String::new(),
        composition: String::new(),
        scheduler: String::new(),
        settings: RenderSettings {
            width: r.width,
            height: r.height,
            spp: r.spp,
            max_depth: 0,
            seed: 0,
        },
        blocks: r.blocks,
        gpu_memory_blocks: None,
        main_memory_blocks: None,
        lan_mb_s: None,
        noise: 0.0,
        faults: None,
        pages: false,
        progressive: false,
        mode: Mode::Simulate,
        knobs: Knobs::default(),
        paper_frame: None,
    };
    let schedulers: Vec<String> = if grid.schedulers.iter().any(|s| s == "all") {
        POLICIES.iter().map(|p| p.name.to_owned()).collect()
    } else {
        grid.schedulers.clone()
    };
    let runs = expand(vec![base], |_| Ok(grid.scenes.clone()), |r, v| r.scene = v)?;
    let runs = expand(runs, |_| Ok(grid.platforms.clone()), |r, v| r.platform = v)?;
    let runs = expand(
        runs,
        |r| {
            let known = Platform::load(&r.platform)?.compositions();
            Ok(
                if grid
                    .compositions
                    .iter()
                    .any(|c| every_composition(c, &known))
                {
                    known
                } else {
                    grid.compositions.clone()
                },
            )
        },
        |r, v| r.composition = v,
    )?;
    let runs = expand(runs, |_| Ok(schedulers.clone()), |r, v| r.scheduler = v)?;
    let runs = expand(
        runs,
        |_| Ok(grid.depths.clone()),
        |r, v| r.settings.max_depth = v,
    )?;
    let runs = expand(runs, |_| Ok(grid.seeds.clone()), |r, v| r.settings.seed = v)?;
    let runs = expand(
        runs,
        |_| Ok(or_platform(&grid.gpu_memory_blocks)),
        |r, v| r.gpu_memory_blocks = v,
    )?;
    let runs = expand(
        runs,
        |_| Ok(or_platform(&grid.main_memory_blocks)),
        |r, v| r.main_memory_blocks = v,
    )?;
    let runs = expand(
        runs,
        |_| Ok(or_platform(&grid.lan_mb_s)),
        |r, v| r.lan_mb_s = v,
    )?;
    let runs = expand(runs, |_| Ok(grid.noise.clone()), |r, v| r.noise = v)?;
    let runs = expand(runs, |_| Ok(or_platform(&grid.faults)), |r, v| r.faults = v)?;
    let runs = expand(runs, |_| Ok(grid.pages.clone()), |r, v| r.pages = v)?;
    let runs = expand(
        runs,
        |_| Ok(grid.progressive.clone()),
        |r, v| r.progressive = v,
    )?;
    let runs = expand(runs, |_| Ok(grid.modes.clone()), |r, v| r.mode = v)?;
    let runs = expand(
        runs,
        |_| Ok(or_platform(&grid.paper_frames)),
        |r, frame| {
            if let Some((width, height, spp)) = frame.as_deref().and_then(paper_frame::frame) {
                r.settings = RenderSettings {
                    width,
                    height,
                    spp,
                    ..r.settings
                };
            }
            r.paper_frame = frame;
        },
    )?;
    knob_runs(experiment, runs, grid)
}

/// Returns each run once for every combination of the grid's samples scale and scale knobs
/// (the last varies fastest).
fn knob_runs(
    experiment: &Experiment,
    runs: Vec<RunSpec>,
    grid: &Grid,
) -> Result<Vec<RunSpec>, HarnessError> {
    let runs = expand(
        runs,
        |_| Ok(grid.spp_scale.clone()),
        |r, v| r.settings.spp *= v,
    )?;
    let runs = expand(
        runs,
        |_| Ok(grid.block_scale.clone()),
        |r, v| r.knobs.block_scale = v,
    )?;
    let runs = expand(
        runs,
        |_| Ok(grid.setup_scale.clone()),
        |r, v| r.knobs.setup_scale = v,
    )?;
    let runs = expand(
        runs,
        |_| Ok(grid.ray_weight.clone()),
        |r, v| r.knobs.ray_weight = v,
    )?;
    let runs = expand(
        runs,
        |_| Ok(grid.similar.clone()),
        |r, v| r.knobs.similar = v,
    )?;
    for run in &runs {
        Cut::of(&run.settings, run.knobs.similar, run.progressive).map_err(|e| {
            HarnessError::Experiment {
                experiment: experiment.name.clone(),
                message: format!("field `grid.similar`: {e}"),
            }
        })?;
    }
    let runs = expand(
        runs,
        |_| Ok(or_platform(&grid.main_memory_gb)),
        |r, v| r.knobs.main_memory_gb = v,
    )?;
    let runs = expand(
        runs,
        |_| Ok(or_platform(&grid.gpu_memory_gb)),
        |r, v| r.knobs.gpu_memory_gb = v,
    )?;
    let runs = expand(
        runs,
        |_| Ok(or_platform(&grid.memory_scene_gb)),
        |r, v| r.knobs.memory_scene_gb = v,
    )?;
    let runs = expand(
        runs,
        |_| Ok(or_platform(&grid.disks)),
        |r, v| r.knobs.disk = v,
    )?;
    let runs = expand(
        runs,
        |_| Ok(or_platform(&grid.placements)),
        |r, v| r.knobs.placement = v,
    )?;
    // `none` in a list of presets is a run without one, beside those with.
    expand(
        runs,
        |_| Ok(or_platform(&grid.regimes)),
        |r, v| r.knobs.regime = v.filter(|name| name != NO_PRESET),
    )
}
