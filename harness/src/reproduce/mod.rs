//! `harness reproduce`: every shipped experiment on its embedded scenes and platforms, a
//! timeline of one run of each policy, and `REPORT.md`, which shows the plots and sets the
//! paper's figures beside ours.

mod comparisons;
mod cost;
mod machine;
mod report;
mod timelines;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use scenes::catalog::{SceneOptions, load_scene};
use scenes::{BlockSet, Scene, Subdivision};

use crate::error::HarnessError;
use crate::output::write_atomically;
use crate::pool::in_pool;
use crate::run::{RunRequest, RunResult, run_with_blocks};
use crate::schema::experiment::{Experiment, SHIPPED};
use crate::sweep::detail::DetailRow;
use crate::sweep::map::Point;
use crate::sweep::record::RunRecord;
use crate::sweep::{SweepOptions, check, run_experiment};
use crate::tracer::shading::RenderSettings;

/// One experiment's outcome.
pub struct Finished {
    /// The experiment, at the size it ran.
    pub experiment: Experiment,
    /// Its rows.
    pub records: Vec<RunRecord>,
    /// Its detail tables' rows, by table name.
    pub tables: BTreeMap<String, Vec<DetailRow>>,
    /// The points of its map (none without one).
    pub points: Vec<Point>,
    /// Its files, relative to the output directory.
    pub files: Vec<PathBuf>,
    /// Wall seconds it took.
    pub wall_s: f64,
}

/// Runs everything and writes `out/`: each experiment's CSV and plots, `timelines/`, and
/// `REPORT.md`. Returns the files written.
pub fn reproduce(
    out: &Path,
    quick: bool,
    options: SweepOptions,
) -> Result<Vec<PathBuf>, HarnessError> {
    // This machine is measured just before the first experiment that runs on it (this
    // machine's speed drifts from minute to minute), or at the end if none does.
    let mut machine = None;
    let measured = out.join(machine::PLATFORM);
    let mut finished = Vec::new();
    for (name, _) in SHIPPED {
        let shipped = check::load(name)?;
        let experiment = if quick {
            shipped
        } else {
            shipped.at_full_size()
        };
        if experiment.calibrated && machine.is_none() {
            machine = Some(machine::measure(out)?);
        }
        let experiment = experiment.on_measured_machine(&measured.to_string_lossy());
        let start = Instant::now();
        let outcome = run_experiment(&experiment, out, options)?;
        finished.push(Finished {
            files: outcome
                .files
                .iter()
                .map(|f| f.strip_prefix(out).unwrap_or(f).to_owned())
                .collect(),
            records: outcome.records,
            tables: outcome.tables,
            points: outcome.points,
            wall_s: start.elapsed().as_secs_f64(),
            experiment,
        });
    }
    let start = Instant::now();
    let showcase = Showcase::new()?;
    let mut timeline_files = timelines::draw(&showcase, out, options)?;
    let timelines_wall_s = start.elapsed().as_secs_f64();
    let machine = match machine {
        Some(m) => m,
        None => machine::measure(out)?,
    };
    let report = report::write(
        &finished,
        &timeline_files,
        &machine,
        timelines_wall_s,
        quick,
    )?;
    timeline_files.extend(machine.files.iter().cloned());
    let path = out.join("REPORT.md");
    write_atomically(&path, report.as_bytes())?;
    let mut files: Vec<PathBuf> = finished
        .iter()
        .flat_map(|f| f.files.iter().map(|p| out.join(p)))
        .collect();
    files.extend(timeline_files.iter().map(|p| out.join(p)));
    files.push(path);
    Ok(files)
}

/// The scene the timelines run: the kitchen in 64 blocks, on the
/// workstation with every GPU (GPU memories the platform's sixteenth of the scene).
pub struct Showcase {
    scene: Scene,
    blocks: BlockSet,
}

impl Showcase {
    /// Blocks of the kitchen.
    pub const BLOCKS: usize = 64;

    /// Loads the kitchen and cuts it.
    fn new() -> Result<Self, HarnessError> {
        let scene = load_scene("kitchen", &SceneOptions::default())?;
        let blocks = BlockSet::build(&scene, Self::BLOCKS, Subdivision::KdTree)?;
        Ok(Self { scene, blocks })
    }

    /// Runs one frame with a policy.
    fn run(
        &self,
        settings: RenderSettings,
        scheduler: &str,
        record_spans: bool,
        options: SweepOptions,
    ) -> Result<RunResult, HarnessError> {
        let request = RunRequest {
            composition: Some("2cpu+4gpu".into()),
            threads: options.threads,
            record_spans,
            ..RunRequest::new(settings, Self::BLOCKS, "workstation", scheduler)
        };
        in_pool(options.threads, || {
            run_with_blocks(&self.scene, &self.blocks, &request, 0.0)
        })?
    }
}
