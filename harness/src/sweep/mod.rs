//! `harness sweep`: an experiment's grid of runs, in parallel, as one tidy CSV row per run and
//! the experiment's plots.
//!
//! Scenes are loaded and cut into blocks once; simulated runs share a pool of worker threads
//! (each run's jobs use the same pool), live runs follow one at a time, and rows come out in
//! the grid's order whatever the number of workers. A run that fails (a policy that stalls, a platform that cannot hold a block) is a
//! row with its `status`, not the end of the sweep: stability experiments look for those.
//!
//! A sweep may also run in parts on many machines ([`shard`]), joined afterwards into the
//! files one unsharded sweep writes ([`merge`]).

pub mod cell;
pub mod check;
pub mod columns;
pub mod detail;
pub mod fit;
pub mod grid;
pub mod map;
pub mod merge;
pub mod part;
pub(crate) mod plots;
pub mod record;
pub mod shard;
pub mod similarity;
pub mod tables;
pub mod truth;
pub mod weights;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::Vec3;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use scenes::catalog::{SceneOptions, load_scene};
use scenes::{BlockSet, Scene};

use crate::error::HarnessError;
use crate::faults::FaultSchedule;
use crate::mode::Mode;
use crate::output::write_atomically;
use crate::run::{RunRequest, check_request, run_with_blocks};
use crate::schema::{Experiment, TableKind};
use detail::DetailRow;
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
    /// The detail tables' rows by table name, in the grid's order.
    pub tables: BTreeMap<String, Vec<DetailRow>>,
    /// The points of the experiment's map (none without one).
    pub points: Vec<map::Point>,
    /// The files written: the CSVs, then the plots.
    pub files: Vec<PathBuf>,
}

/// A scene ready to run: loaded, cut into blocks, how long the cut took, and its reference
/// images by depth when the experiment has a reference.
struct Prepared {
    scene: Scene,
    blocks: BlockSet,
    build_wall_s: f64,
    references: BTreeMap<u32, Vec<Vec3>>,
}

/// What one run gave: its row and its rows of each detail table (in [`TableKind::of`]'s order).
struct Ran {
    record: RunRecord,
    details: Vec<Vec<DetailRow>>,
}

/// Runs the experiment and writes `out/<name>.csv` and its plots.
pub fn run_experiment(
    experiment: &Experiment,
    out: &Path,
    options: SweepOptions,
) -> Result<SweepOutcome, HarnessError> {
    let specs = grid::runs(experiment)?;
    create_out(out)?;
    let ran = run_specs(experiment, &specs, options)?;
    write_outcome(experiment, ran, out)
}

/// Creates the output directory.
fn create_out(out: &Path) -> Result<(), HarnessError> {
    std::fs::create_dir_all(out).map_err(|e| HarnessError::Output {
        path: out.to_owned(),
        message: e.to_string(),
    })
}

/// Runs the specs (the simulated ones in parallel, then the live ones one at a time); returns
/// what each gave, in their order.
fn run_specs(
    experiment: &Experiment,
    specs: &[RunSpec],
    options: SweepOptions,
) -> Result<Vec<Ran>, HarnessError> {
    crate::pool::in_pool(options.threads, || -> Result<_, HarnessError> {
        let prepared = prepare(experiment, specs)?;
        check_requests(experiment, &prepared, specs)?;
        let bar = progress_bar(&experiment.name, specs.len(), options.progress);
        let run = |spec: &RunSpec| {
            let ran = run_one(experiment, &prepared[&spec.scene], spec);
            bar.inc(1);
            ran
        };
        // Simulated runs share the machine; live runs measure it, so they go one at a time
        // once the simulated ones are done.
        let mut ran: Vec<Option<Ran>> = specs
            .par_iter()
            .map(|spec| (spec.mode == Mode::Simulate).then(|| run(spec)))
            .collect();
        for (slot, spec) in ran.iter_mut().zip(specs) {
            if slot.is_none() {
                *slot = Some(run(spec));
            }
        }
        bar.finish_and_clear();
        Ok(ran
            .into_iter()
            .map(|r| r.expect("every run ran"))
            .collect::<Vec<Ran>>())
    })?
}

/// Writes into `out` what the runs of the whole grid, in the grid's order, make: the runs'
/// CSV, the detail tables (those derived from every run computed here), the plots and the
/// map. An unsharded sweep and a merge of a sharded one both write through here.
fn write_outcome(
    experiment: &Experiment,
    ran: Vec<Ran>,
    out: &Path,
) -> Result<SweepOutcome, HarnessError> {
    let kinds = TableKind::of(experiment);
    let mut tables: BTreeMap<String, Vec<DetailRow>> = BTreeMap::new();
    let mut records = Vec::with_capacity(ran.len());
    for run in ran {
        for (kind, rows) in kinds.iter().zip(run.details) {
            tables.entry(kind.name().into()).or_default().extend(rows);
        }
        records.push(run.record);
    }
    for kind in &kinds {
        if let Some(rows) = kind.derived(experiment, &records) {
            tables.insert(kind.name().into(), rows);
        }
    }
    for kind in &kinds {
        tables.entry(kind.name().into()).or_default();
    }
    let mut files = write_csvs(
        out,
        &experiment.name,
        &records,
        kinds.iter().map(|k| (*k, tables[k.name()].as_slice())),
        |stem| format!("{stem}.csv"),
    )?;
    files.extend(plots::draw(experiment, &records, &tables, out)?);
    let points = match &experiment.map {
        Some(spec) => {
            let rows: Vec<&dyn plots::Row> = records.iter().map(|r| r as &dyn plots::Row).collect();
            let (points, written) = map::write(spec, &experiment.name, &rows, out)?;
            files.extend(written);
            points
        }
        None => Vec::new(),
    };
    Ok(SweepOutcome {
        records,
        tables,
        points,
        files,
    })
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
                references: BTreeMap::new(),
            },
        );
    }
    if let Some(spp) = experiment.render.reference_spp {
        for spec in specs {
            let p = prepared.get_mut(&spec.scene).expect("prepared above");
            let depth = spec.settings.max_depth;
            if !p.references.contains_key(&depth) {
                let image = reference_image(&p.scene, spec.settings, spp);
                p.references.insert(depth, image);
            }
        }
    }
    Ok(prepared)
}

/// Seed of the reference images: none of the runs' seeds, so that the reference's noise is
/// not the runs' own.
const REFERENCE_SEED: u64 = 0x005e_ed0f_5eed;

/// Renders the reference a run's image is measured against: in core, `spp` samples, the
/// run's size and depth, its own seed.
fn reference_image(
    scene: &Scene,
    settings: crate::tracer::shading::RenderSettings,
    spp: u32,
) -> Vec<Vec3> {
    let settings = crate::tracer::shading::RenderSettings {
        spp,
        seed: REFERENCE_SEED,
        ..settings
    };
    crate::render::in_core(scene, settings).film.radiance(spp)
}

/// Runs one spec; a failed run is a row with its status (and no detail rows).
fn run_one(experiment: &Experiment, prepared: &Prepared, spec: &RunSpec) -> Ran {
    let request = request(experiment, spec);
    let result = run_with_blocks(
        &prepared.scene,
        &prepared.blocks,
        &request,
        prepared.build_wall_s,
    );
    let reference = prepared
        .references
        .get(&spec.settings.max_depth)
        .map(Vec::as_slice);
    match result {
        Ok(run) => {
            // A similar frame traces fewer samples, or pixels (then it has no reference).
            let reference = reference.filter(|r| run.run.film.measurable_against(r));
            let rmse = reference.map(|r| run.run.film.rmse(run.summary.spp, r));
            let record = RunRecord::new(&experiment.name, spec, Ok(&run.summary), rmse);
            let details = TableKind::of(experiment)
                .into_iter()
                .map(|kind| kind.rows(&record, &run, reference))
                .collect();
            Ran { record, details }
        }
        Err(e) => Ran {
            record: RunRecord::new(&experiment.name, spec, Err(e.to_string()), None),
            details: TableKind::of(experiment)
                .iter()
                .map(|_| Vec::new())
                .collect(),
        },
    }
}

/// Returns the request of one spec.
fn request(experiment: &Experiment, spec: &RunSpec) -> RunRequest {
    RunRequest {
        subdivision: experiment.subdivision().expect("checked when parsed"),
        composition: Some(spec.composition.clone()),
        overrides: spec.overrides(),
        knobs: spec.knobs.clone(),
        noise: spec.noise,
        pages: spec.pages,
        progressive: spec.progressive,
        mode: spec.mode,
        faults: spec.faults.as_deref().map(|text| {
            FaultSchedule::parse(text).expect("schedules are checked when the experiment is")
        }),
        ..RunRequest::new(spec.settings, spec.blocks, &spec.platform, &spec.scheduler)
    }
}

/// Checks every run's request before the first runs, as `harness run` checks its own
/// ([`check_request`]): the first that would be refused refuses the experiment, naming the
/// run and why.
fn check_requests(
    experiment: &Experiment,
    prepared: &BTreeMap<String, Prepared>,
    specs: &[RunSpec],
) -> Result<(), HarnessError> {
    for (i, spec) in specs.iter().enumerate() {
        let request = request(experiment, spec);
        check_request(&prepared[&spec.scene].blocks, &request).map_err(|e| {
            HarnessError::Experiment {
                experiment: experiment.name.clone(),
                message: format!(
                    "run {} of the grid ({} on {}/{} with {}, depth {}, seed {}{}) would be \
                     refused: {e}",
                    i + 1,
                    spec.scene,
                    spec.platform,
                    spec.composition,
                    spec.scheduler,
                    spec.settings.max_depth,
                    spec.settings.seed,
                    spec.faults
                        .as_deref()
                        .map_or(String::new(), |f| format!(", faults `{f}`"))
                ),
            }
        })?;
    }
    Ok(())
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

/// Writes the rows as CSV under their [`record::header`], replacing the file only once it is
/// whole.
/// Writes the runs' CSV (`<name>.csv`) and each detail table given (`<name>-<kind>.csv`) into
/// `out`, each file named by `file` from its stem; returns their paths.
fn write_csvs<'r>(
    out: &Path,
    name: &str,
    records: &[RunRecord],
    tables: impl IntoIterator<Item = (TableKind, &'r [DetailRow])>,
    file: impl Fn(&str) -> String,
) -> Result<Vec<PathBuf>, HarnessError> {
    let csv_path = out.join(file(name));
    write_csv(&csv_path, records)?;
    let mut files = vec![csv_path];
    for (kind, rows) in tables {
        let path = out.join(file(&format!("{name}-{}", kind.name())));
        write_table(&path, kind, rows)?;
        files.push(path);
    }
    Ok(files)
}

fn write_csv(path: &Path, records: &[RunRecord]) -> Result<(), HarnessError> {
    let header = record::header(records);
    write_rows(path, |writer| {
        writer.write_record(&header)?;
        records
            .iter()
            .try_for_each(|r| writer.write_record(r.row(&header)))
    })
}

/// Writes a detail table as CSV (its header even when it has no rows).
fn write_table(path: &Path, kind: TableKind, rows: &[DetailRow]) -> Result<(), HarnessError> {
    write_rows(path, |writer| {
        writer.write_record(kind.columns())?;
        rows.iter().try_for_each(|r| writer.write_record(r.cells()))
    })
}

/// Writes what `fill` writes to a CSV writer to `path`, replacing the file only once whole.
pub(crate) fn write_rows(
    path: &Path,
    fill: impl FnOnce(&mut csv::Writer<Vec<u8>>) -> csv::Result<()>,
) -> Result<(), HarnessError> {
    let fail = |message: String| HarnessError::Output {
        path: path.to_owned(),
        message,
    };
    let mut writer = csv::Writer::from_writer(Vec::new());
    fill(&mut writer).map_err(|e| fail(e.to_string()))?;
    let bytes = writer.into_inner().map_err(|e| fail(e.to_string()))?;
    write_atomically(path, &bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A figure no code names, as a policy of its own would report it: the CSV gains its
    /// column and a plot of it draws.
    #[test]
    fn a_figure_no_code_names_is_a_column_and_plots() {
        let experiment = Experiment::parse(
            "figure",
            r#"
description = "a figure of its own"
[render]
width = 4
height = 4
spp = 1
blocks = 2
[[grid]]
scenes = ["cornell"]
platforms = ["serial"]
schedulers = ["work-queue"]
depths = [2]
seeds = [1, 2]
[[plot]]
file = "own-figure"
title = "A figure of its own"
x = "seed"
x_label = "seed"
y = "figure.own_share"
y_label = "share"
"#,
        )
        .unwrap();
        let scene = load_scene("cornell", &SceneOptions::default()).unwrap();
        let records: Vec<RunRecord> = grid::runs(&experiment)
            .unwrap()
            .iter()
            .map(|spec| {
                let request = RunRequest::new(spec.settings, spec.blocks, "serial", "work-queue");
                let mut summary = crate::run::run_scene(&scene, &request).unwrap().summary;
                let share = spec.settings.seed as f64 / 4.0;
                summary.figures.insert("own_share".into(), share);
                RunRecord::new(&experiment.name, spec, Ok(&summary), None)
            })
            .collect();
        let dir = tempfile::tempdir().unwrap();
        let csv = dir.path().join("figure.csv");
        write_csv(&csv, &records).unwrap();
        let text = std::fs::read_to_string(&csv).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert!(
            lines[0].ends_with(",scheduler_calls,figure.own_share"),
            "{}",
            lines[0]
        );
        assert!(
            lines[1].ends_with(",0.25") && lines[2].ends_with(",0.5"),
            "{text}"
        );
        assert_eq!(records[1].number("figure.own_share"), Some(0.5));
        let files = plots::draw(&experiment, &records, &BTreeMap::new(), dir.path()).unwrap();
        assert_eq!(files.len(), 2, "the SVG and the PNG");
        assert!(files.iter().all(|f| f.metadata().unwrap().len() > 0));
    }
}
