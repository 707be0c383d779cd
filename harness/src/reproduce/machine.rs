//! This machine measured (`harness calibrate` inside `reproduce`): the paper's Fig. 2 on real
//! devices, every timed job's wall time against its rays with each device's and kind's
//! least-squares line, and the platform file of the measured machine.

use std::path::{Path, PathBuf};

use scenes::Subdivision;
use scenes::catalog::{SceneOptions, load_scene};

use crate::calibrate::{CalibrateRequest, Calibration, calibrate};
use crate::error::HarnessError;
use crate::output::write_atomically;
use crate::plot::{Axis, LineChart, write_line_chart};
use crate::sweep::plots::{Scatter, scatter_chart};
use crate::sweep::write_rows;
use crate::tracer::shading::RenderSettings;

/// What the step produced.
pub struct Machine {
    /// The measurements.
    pub calibration: Calibration,
    /// The platform file, the CSV and the plot, relative to the output directory.
    pub files: Vec<PathBuf>,
}

/// The measured machine's platform file, in the output directory.
pub const PLATFORM: &str = "local-calibrated.toml";

/// Calibrates this machine on the kitchen (the adapter too, if there is one) and writes
/// `local-calibrated.toml`, `machine-jobs.csv` and the `machine-jobs` plot into `out`.
pub fn measure(out: &Path) -> Result<Machine, HarnessError> {
    let scene = load_scene("kitchen", &SceneOptions::default())?;
    let request = CalibrateRequest {
        settings: RenderSettings {
            width: 128,
            height: 128,
            spp: 4,
            max_depth: 2,
            seed: 1,
        },
        blocks: 64,
        subdivision: Subdivision::KdTree,
        sizes: vec![256, 512, 1024, 2048, 4096, 8192, 16384],
        queues: 4,
        repeats: 3,
        scratch: out.to_owned(),
        live_frame: Some(crate::mode::default_block_dir()),
    };
    // The adapter is measured where there is one.
    let gpu = kernels::WgpuKernel::new().ok();
    let calibration = calibrate(&scene, &request, gpu.as_ref())?;
    let mut files = Vec::new();
    let platform = Path::new(PLATFORM);
    write_atomically(&out.join(platform), calibration.platform_toml().as_bytes())?;
    files.push(platform.to_owned());
    let mut series = Vec::new();
    for d in &calibration.devices {
        for kind in schedulers::JobKind::ALL {
            let points: Vec<(f64, f64)> = d
                .jobs
                .iter()
                .filter(|j| j.kind == kind)
                .map(|j| (j.rays as f64, j.seconds * 1e3))
                .collect();
            if !points.is_empty() {
                let short = kind.label().trim_end_matches("RayIntersect");
                let short = if short.is_empty() { "Ray" } else { short };
                series.push((format!("{} {short}", d.kind), points));
            }
        }
    }
    let table = Path::new("machine-jobs.csv");
    write_rows(&out.join(table), |w| {
        w.write_record([
            "kind",
            "device",
            "job_kind",
            "block",
            "rays",
            "nodes",
            "triangles",
            "seconds",
        ])?;
        for d in &calibration.devices {
            for j in &d.jobs {
                w.write_record([
                    d.kind.clone(),
                    d.device.clone(),
                    j.kind.label().to_owned(),
                    j.block.to_string(),
                    j.rays.to_string(),
                    j.nodes.to_string(),
                    j.triangles.to_string(),
                    j.seconds.to_string(),
                ])?;
            }
        }
        Ok(())
    })?;
    files.push(table.to_owned());
    let chart = LineChart {
        title: "Real jobs here (kitchen)".into(),
        x_label: "rays in the job (queue size)".into(),
        y_label: "wall time of the job (ms)".into(),
        x: Axis::Numeric { log: false },
        series: Vec::new(),
    };
    let chart = scatter_chart(chart, series, Scatter::Fitted);
    for file in write_line_chart(&chart, &out.join("machine-jobs"))? {
        files.push(file.strip_prefix(out).unwrap_or(&file).to_owned());
    }
    Ok(Machine { calibration, files })
}
