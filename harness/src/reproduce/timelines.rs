//! Timelines: one run of each policy (the kitchen on the workstation with every GPU, GPU
//! memory the platform's sixteenth of the scene) drawn as a Gantt chart of devices and
//! channels over simulated time, so a reader sees where each policy stalls.

use std::path::{Path, PathBuf};

use scenes::catalog::{SceneOptions, load_scene};
use scenes::{BlockSet, Subdivision};
use schedulers::platform::Overrides;
use schedulers::registry::POLICIES;

use crate::error::HarnessError;
use crate::plot::{Gantt, write_gantt};
use crate::run::{RunRequest, in_pool, run_with_blocks};
use crate::sweep::SweepOptions;
use crate::tracer::shading::RenderSettings;

/// The frame of the timelines.
const SETTINGS: RenderSettings = RenderSettings {
    width: 64,
    height: 64,
    spp: 1,
    max_depth: 5,
    seed: 1,
};

/// Blocks of the timelines' kitchen.
const BLOCKS: usize = 64;

/// Writes `out/timelines/<policy>.svg` and `.png` for every policy; returns the files,
/// relative to `out`.
pub fn draw(out: &Path, options: SweepOptions) -> Result<Vec<PathBuf>, HarnessError> {
    let scene = load_scene("kitchen", &SceneOptions::default())?;
    let blocks = BlockSet::build(&scene, BLOCKS, Subdivision::KdTree)?;
    let dir = out.join("timelines");
    std::fs::create_dir_all(&dir).map_err(|e| HarnessError::Output {
        path: dir.clone(),
        message: e.to_string(),
    })?;
    let mut files = Vec::new();
    for policy in POLICIES {
        let request = RunRequest {
            settings: SETTINGS,
            blocks: BLOCKS,
            subdivision: Subdivision::KdTree,
            platform: "workstation".into(),
            composition: Some("2cpu+4gpu".into()),
            scheduler: policy.name.into(),
            overrides: Overrides::default(),
            noise: 0.0,
            threads: options.threads,
            kernel: Default::default(),
            record_spans: true,
            pages: false,
        };
        let run = in_pool(options.threads, || {
            run_with_blocks(&scene, &blocks, &request, 0.0)
        })??;
        let gantt = Gantt::from_spans(
            format!(
                "{} on the workstation (2cpu+4gpu), kitchen {}x{}, {} spp: frame {:.4} s",
                policy.name,
                SETTINGS.width,
                SETTINGS.height,
                SETTINGS.spp,
                run.summary.frame_time_s
            ),
            run.run.tracks.clone(),
            &run.run.spans,
        );
        for file in write_gantt(&gantt, &dir.join(policy.name))? {
            files.push(file.strip_prefix(out).unwrap_or(&file).to_owned());
        }
    }
    Ok(files)
}
