//! Timelines: one run of each policy on the [`Showcase`] drawn as a Gantt chart of devices
//! and channels over simulated time, so a reader sees where each policy stalls.

use std::path::{Path, PathBuf};

use schedulers::registry::POLICIES;

use super::Showcase;
use crate::error::HarnessError;
use crate::plot::{Gantt, GanttSpan, write_gantt};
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

/// Writes `out/timelines/<policy>.svg` and `.png` for every policy; returns the files,
/// relative to `out`.
pub fn draw(
    showcase: &Showcase,
    out: &Path,
    options: SweepOptions,
) -> Result<Vec<PathBuf>, HarnessError> {
    let dir = out.join("timelines");
    std::fs::create_dir_all(&dir).map_err(|e| HarnessError::Output {
        path: dir.clone(),
        message: e.to_string(),
    })?;
    let mut files = Vec::new();
    for policy in POLICIES {
        let run = showcase.run(SETTINGS, policy.name, true, options)?;
        let spans = run.run.spans.iter().map(|s| GanttSpan {
            track: s.track.clone(),
            category: s.category.clone(),
            start_s: s.start_s,
            end_s: s.end_s,
        });
        let gantt = Gantt {
            title: format!(
                "{} on the workstation (2cpu+4gpu), kitchen {}x{}, {} spp: frame {:.4} s",
                policy.name,
                SETTINGS.width,
                SETTINGS.height,
                SETTINGS.spp,
                run.summary.frame_time_s
            ),
            x_label: "simulated time (s)".into(),
            tracks: run.run.tracks.clone(),
            spans: spans.collect(),
        };
        for file in write_gantt(&gantt, &dir.join(policy.name))? {
            files.push(file.strip_prefix(out).unwrap_or(&file).to_owned());
        }
    }
    Ok(files)
}
