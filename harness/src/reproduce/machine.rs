//! This machine measured (`harness calibrate` inside `reproduce`): the paper's Fig. 2 on real
//! devices, every timed job's wall time against its rays with each device's and kind's
//! least-squares line, and the platform file of the measured machine.

use std::path::{Path, PathBuf};

use scenes::Subdivision;
use scenes::catalog::{SceneOptions, load_scene};

use crate::calibrate::{CalibrateRequest, Calibration, calibrate, write_jobs};
use crate::error::HarnessError;
use crate::output::write_atomically;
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
    for file in write_jobs(&calibration, &out.join("machine-jobs.csv"))? {
        files.push(file.strip_prefix(out).unwrap_or(&file).to_owned());
    }
    Ok(Machine { calibration, files })
}
