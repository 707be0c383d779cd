//! `harness sweep`: an experiment's grid of runs, in parallel, as one tidy CSV row per run and
//! the experiment's plots.
//!
//! Scenes are loaded and cut into blocks once; runs share a pool of worker threads (each run's
//! jobs use the same pool), and rows come out in the grid's order whatever the number of
//! workers. A run that fails (a policy that stalls, a platform that cannot hold a block) is a
//! row with its `status`, not the end of the sweep: stability experiments look for those.

pub mod experiment;
pub mod grid;
pub(crate) mod plots;
pub mod record;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use scenes::catalog::{SceneOptions, load_scene};
use scenes::{BlockSet, Scene};

use crate::error::HarnessError;
use crate::output::write_atomically;
use crate::run::{RunRequest, run_with_blocks};
use experiment::Experiment;
use grid::RunSpec;
use record::RunRecord;

/// How to run a sweep.
#[derive(Clone, Copy, Debug)]
pub struct SweepOptions {
    /// Worker threads (all cores when `None`).
    pub threads: Option<usize>,
    /// Whether to draw a progress bar on stderr.
    pub progress: bool,
}

/// What a sweep produced.
#[derive(Debug)]
pub struct SweepOutcome {
    /// One row per run, in the grid's order.
    pub records: Vec<RunRecord>,
    /// The files written: the CSV, then the plots.
    pub files: Vec<PathBuf>,
}

/// A scene ready to run: loaded, cut into blocks, and how long the cut took.
struct Prepared {
    scene: Scene,
    blocks: BlockSet,
    build_wall_s: f64,
}

/// Runs the experiment and writes `out/<name>.csv` and its plots.
pub fn run_experiment(
    experiment: &Experiment,
    out: &Path,
    options: SweepOptions,
) -> Result<SweepOutcome, HarnessError> {
    let specs = grid::runs(experiment)?;
    std::fs::create_dir_all(out).map_err(|e| HarnessError::Output {
        path: out.to_owned(),
        message: e.to_string(),
    })?;
    let records = crate::run::in_pool(options.threads, || -> Result<_, HarnessError> {
        let prepared = prepare(experiment, &specs)?;
        let bar = progress_bar(&experiment.name, specs.len(), options.progress);
        let records: Vec<RunRecord> = specs
            .par_iter()
            .map(|spec| {
                let record = run_one(experiment, &prepared[&spec.scene], spec);
                bar.inc(1);
                record
            })
            .collect();
        bar.finish_and_clear();
        Ok(records)
    })??;
    let csv_path = out.join(format!("{}.csv", experiment.name));
    write_csv(&csv_path, &records)?;
    let mut files = vec![csv_path];
    files.extend(plots::draw(experiment, &records, out)?);
    Ok(SweepOutcome { records, files })
}

/// Loads each scene of the grid once and cuts it into the experiment's blocks.
fn prepare(
    experiment: &Experiment,
    specs: &[RunSpec],
) -> Result<BTreeMap<String, Prepared>, HarnessError> {
    let options = SceneOptions {
        triangles: experiment.render.triangles,
        scene_seed: experiment.render.scene_seed,
        kitchen: None,
    };
    let subdivision = experiment.subdivision().expect("checked when parsed");
    let mut prepared = BTreeMap::new();
    for spec in specs {
        if prepared.contains_key(&spec.scene) {
            continue;
        }
        let scene = load_scene(&spec.scene, &options)?;
        let start = Instant::now();
        let blocks = BlockSet::build(&scene, experiment.render.blocks, subdivision)?;
        let build_wall_s = start.elapsed().as_secs_f64();
        prepared.insert(
            spec.scene.clone(),
            Prepared {
                scene,
                blocks,
                build_wall_s,
            },
        );
    }
    Ok(prepared)
}

/// Runs one spec; a failed run is a row with its status.
fn run_one(experiment: &Experiment, prepared: &Prepared, spec: &RunSpec) -> RunRecord {
    let request = RunRequest {
        settings: spec.settings,
        blocks: spec.blocks,
        subdivision: experiment.subdivision().expect("checked when parsed"),
        platform: spec.platform.clone(),
        composition: Some(spec.composition.clone()),
        scheduler: spec.scheduler.clone(),
        overrides: spec.overrides(),
        noise: spec.noise,
        threads: None,
        kernel: Default::default(),
        record_spans: false,
        pages: spec.pages,
    };
    let result = run_with_blocks(
        &prepared.scene,
        &prepared.blocks,
        &request,
        prepared.build_wall_s,
    );
    match result {
        Ok(run) => RunRecord::new(&experiment.name, spec, Ok(&run.summary)),
        Err(e) => RunRecord::new(&experiment.name, spec, Err(e.to_string())),
    }
}

/// Returns the progress bar of a sweep (hidden when not wanted or not on a terminal).
fn progress_bar(name: &str, runs: usize, shown: bool) -> ProgressBar {
    if !shown {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(runs as u64);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:40}] {pos}/{len} runs, {elapsed} (eta {eta})")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(name.to_owned());
    bar
}

/// Writes the rows as CSV, replacing the file only once it is whole.
fn write_csv(path: &Path, records: &[RunRecord]) -> Result<(), HarnessError> {
    let fail = |message: String| HarnessError::Output {
        path: path.to_owned(),
        message,
    };
    let mut writer = csv::Writer::from_writer(Vec::new());
    for record in records {
        writer.serialize(record).map_err(|e| fail(e.to_string()))?;
    }
    let bytes = writer.into_inner().map_err(|e| fail(e.to_string()))?;
    write_atomically(path, &bytes)
}
