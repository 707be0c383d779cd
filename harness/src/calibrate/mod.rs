//! `harness calibrate`: this machine's devices measured, as a platform file the simulator can
//! run. Real E-jobs of growing size (queues of real rays from a frame of the scene) run on one
//! CPU core and on the wgpu adapter and are timed by the wall clock; file reads that miss the
//! page cache measure the disk, and buffer uploads the link to the adapter.
//!
//! Two fits per device:
//! - the timing model's line, `TExec = TSetup + n * c`, per job kind, with R^2 (the paper's
//!   Fig. 2 on this machine);
//! - the simulator's ground truth, `time = setup + work / rate`, where `work` weighs the
//!   kernel's counted rays, nodes and triangles by the catalog's FLOP per unit
//!   ([`RAY_FLOP`], [`NODE_FLOP`], [`TRIANGLE_FLOP`]). Its setup and rate become the device
//!   model the platform file defines (`gflops` the measured rate, `efficiency` 1).

mod in_frame;
mod jobs;
mod links;
mod table;

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use kernels::{CpuKernel, IntersectKernel, WgpuKernel};
use scenes::{BlockSet, LightSet, Scene, Subdivision};
use schedulers::JobKind;
use schedulers::platform::catalog::{NODE_FLOP, RAY_FLOP, TRIANGLE_FLOP};
use serde::Serialize;

pub use in_frame::InFrame;
pub use jobs::JobTiming;
pub use links::LinkFit;
pub use table::write_jobs;

use crate::error::HarnessError;
use crate::pool::in_pool;
use crate::sweep::fit::{Fit, fit};
use crate::tracer::jobs::JobContext;
use crate::tracer::shading::{RenderSettings, ShadingContext};

/// What to measure.
#[derive(Clone, Debug)]
pub struct CalibrateRequest {
    /// The frame whose camera rays (and their first bounce's shadow rays) fill the queues:
    /// `spp` sample passes of camera rays.
    pub settings: RenderSettings,
    /// SceneData blocks.
    pub blocks: usize,
    /// How the scene is cut.
    pub subdivision: Subdivision,
    /// Job sizes, rays.
    pub sizes: Vec<usize>,
    /// Blocks whose queues are timed (those with the most camera rays).
    pub queues: usize,
    /// Runs of each job, transfer and read (the median job and the fastest transfer kept).
    pub repeats: usize,
    /// Where the disk probe writes its files (removed after).
    pub scratch: PathBuf,
    /// Where the live frame keeps its block files; no live frame when `None`.
    pub live_frame: Option<PathBuf>,
}

/// A fitted line, as reported.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Line {
    /// Intercept: seconds.
    pub setup_s: f64,
    /// Slope: seconds per ray (timing model) or per FLOP of weighted work (ground truth).
    pub slope: f64,
    /// R^2.
    pub r2: f64,
    /// Jobs fitted.
    pub jobs: usize,
}

impl From<Fit> for Line {
    fn from(f: Fit) -> Self {
        Self {
            setup_s: f.intercept,
            slope: f.slope,
            r2: f.r2,
            jobs: f.points,
        }
    }
}

/// One device measured.
#[derive(Clone, Debug, Serialize)]
pub struct DeviceCalibration {
    /// `cpu` or `gpu`.
    pub kind: String,
    /// What ran the jobs (one core; the adapter's name).
    pub device: String,
    /// The device model the platform file defines for it.
    pub model: String,
    /// The timing model's line per job kind (label, line).
    pub per_ray: Vec<(String, Line)>,
    /// Seconds against weighted work, both kinds together.
    pub work: Line,
    /// Every job timed.
    pub jobs: Vec<JobTiming>,
}

impl DeviceCalibration {
    fn new(kind: &str, device: String, model: &str, jobs: Vec<JobTiming>) -> Self {
        let per_ray = JobKind::ALL
            .iter()
            .map(|k| {
                let points: Vec<(f64, f64)> = jobs
                    .iter()
                    .filter(|j| j.kind == *k)
                    .map(|j| (j.rays as f64, j.seconds))
                    .collect();
                (k.label().to_owned(), fit(&points).into())
            })
            .collect();
        let work: Vec<(f64, f64)> = jobs.iter().map(|j| (work_flop(j), j.seconds)).collect();
        Self {
            kind: kind.into(),
            device,
            model: model.into(),
            per_ray,
            work: fit(&work).into(),
            jobs,
        }
    }

    /// The measured sustained rate of weighted work, GFLOPS.
    pub fn gflops(&self) -> f64 {
        1e-9 / self.work.slope
    }
}

/// A job's work weighted as the catalog weighs it, FLOP.
fn work_flop(j: &JobTiming) -> f64 {
    weighted(j.rays, j.nodes, j.triangles)
}

/// Rays, nodes and triangles weighted by the catalog's FLOP per unit.
fn weighted(rays: u64, nodes: u64, triangles: u64) -> f64 {
    rays as f64 * RAY_FLOP + nodes as f64 * NODE_FLOP + triangles as f64 * TRIANGLE_FLOP
}

/// Everything measured.
#[derive(Clone, Debug, Serialize)]
pub struct Calibration {
    /// The scene the rays came from.
    pub scene: String,
    /// CPU cores of this machine (one CPU device each in the platform file).
    pub cores: usize,
    /// One core, then the adapter if measured.
    pub devices: Vec<DeviceCalibration>,
    /// Disk reads.
    pub disk: LinkFit,
    /// Uploads to the adapter, if measured.
    pub upload: Option<LinkFit>,
    /// The devices and channels measured in a live frame, if one ran: what the platform
    /// file's models take.
    pub in_frame: Option<InFrame>,
}

/// The model names the platform file defines.
const CPU_MODEL: &str = "local-core-calibrated";
const GPU_MODEL: &str = "local-gpu-calibrated";

/// Measures this machine on `scene`: one CPU core, and the wgpu adapter `gpu` if given.
pub fn calibrate(
    scene: &Scene,
    request: &CalibrateRequest,
    gpu: Option<&WgpuKernel>,
) -> Result<Calibration, HarnessError> {
    let blocks = BlockSet::build(scene, request.blocks, request.subdivision)?;
    let lights = LightSet::new(scene);
    let shading = ShadingContext::new(scene, &lights, request.settings);
    let cpu_ctx = JobContext {
        blocks: &blocks,
        shading,
        kernel: &CpuKernel,
    };
    let queues = in_pool(None, || {
        jobs::queues(&cpu_ctx, request.settings.spp, request.queues)
    })??;
    let cpu_jobs = in_pool(Some(1), || {
        jobs::time_jobs(&cpu_ctx, &queues, &request.sizes, request.repeats)
    })??;
    let mut devices = vec![DeviceCalibration::new(
        "cpu",
        "one CPU core (a one-thread pool)".into(),
        CPU_MODEL,
        cpu_jobs,
    )];
    let mut upload = None;
    if let Some(gpu) = gpu {
        let gpu_ctx = JobContext {
            kernel: gpu as &dyn IntersectKernel,
            ..cpu_ctx
        };
        for q in &queues {
            gpu.make_resident(blocks.block(q.block))?;
        }
        // The host side of a GPU job (shading, routing) runs on one core, as a device's would.
        let gpu_jobs = in_pool(Some(1), || {
            jobs::time_jobs(&gpu_ctx, &queues, &request.sizes, request.repeats)
        })??;
        devices.push(DeviceCalibration::new(
            "gpu",
            gpu.adapter_name().to_owned(),
            GPU_MODEL,
            gpu_jobs,
        ));
        upload = Some(links::upload(gpu, request.repeats)?);
    }
    if let Some(d) = devices
        .iter()
        .find(|d| d.work.slope.is_nan() || d.work.slope <= 0.0)
    {
        return Err(HarnessError::Argument {
            name: "sizes".into(),
            message: format!(
                "the {} jobs' times do not grow with their work (slope {:e} s per FLOP); \
                 give sizes further apart",
                d.kind, d.work.slope
            ),
        });
    }
    let mut calibration = Calibration {
        scene: scene.name.clone(),
        cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        devices,
        disk: links::disk(&request.scratch, request.repeats)?,
        upload,
        in_frame: None,
    };
    if let Some(block_dir) = &request.live_frame {
        // The isolated figures steer the frame's policy; the frame's own measures replace them.
        // A temporary platform file, removed when dropped.
        let interim = interim_platform(&request.scratch, &calibration.platform_toml())?;
        let probes = (&calibration.disk, calibration.upload.as_ref());
        calibration.in_frame = Some(in_frame::measure(scene, interim.path(), probes, block_dir)?);
    }
    Ok(calibration)
}

/// Writes `toml` to a temporary platform file in `dir` (`.harness-calibrate-*.toml`), removed
/// when the returned handle drops.
fn interim_platform(dir: &Path, toml: &str) -> Result<tempfile::NamedTempFile, HarnessError> {
    let fail = |e: std::io::Error| HarnessError::Output {
        path: dir.to_owned(),
        message: e.to_string(),
    };
    let mut file = tempfile::Builder::new()
        .prefix(".harness-calibrate-")
        .suffix(".toml")
        .tempfile_in(dir)
        .map_err(fail)?;
    file.write_all(toml.as_bytes()).map_err(fail)?;
    Ok(file)
}

impl Calibration {
    /// Returns the disk figures the platform file takes: the live frame's block reads if it
    /// ran, else the file probe's.
    pub fn disk_fit(&self) -> &LinkFit {
        self.in_frame.as_ref().map_or(&self.disk, |f| &f.disk)
    }

    /// Returns the link figures the platform file takes, as for [`Calibration::disk_fit`].
    pub fn upload_fit(&self) -> Option<&LinkFit> {
        match &self.in_frame {
            Some(InFrame {
                upload: Some(u), ..
            }) => Some(u),
            _ => self.upload.as_ref(),
        }
    }

    /// Returns the work line a device's model takes: the live frame's, if it ran and its
    /// jobs' times grew with their work, else the isolated jobs'.
    pub fn work_fit(&self, device: &DeviceCalibration) -> Line {
        let in_frame = self
            .in_frame
            .as_ref()
            .and_then(|f| match device.kind.as_str() {
                "gpu" => f.gpu,
                _ => Some(f.cpu),
            });
        in_frame.filter(|l| l.slope > 0.0).unwrap_or(device.work)
    }

    /// Returns the platform file of this machine as measured: one CPU device per core, the
    /// adapter as a GPU if it was measured, the disk and link figures, and the device models.
    pub fn platform_toml(&self) -> String {
        let mut t = String::new();
        let disk = self.disk_fit();
        let _ = writeln!(
            t,
            "# This machine as `harness calibrate` measured it on the {} scene: one CPU device\n\
             # per core{}. Device models are fitted to timed jobs (time = setup + work / rate,\n\
             # work weighted as the catalog weighs it); the disk and the link to the adapter are\n\
             # timed transfers. Main memory and the adapter's memory are not measured: they are\n\
             # local.toml's figures. An adapter that runs on the CPU (lavapipe) shares the cores\n\
             # with the CPU devices, which the simulator does not know.",
            self.scene,
            if self.upload.is_some() {
                ", and the wgpu adapter as a GPU"
            } else {
                ""
            }
        );
        let _ = writeln!(
            t,
            "description = \"this machine as harness calibrate measured it ({} CPU cores{})\"\n",
            self.cores,
            self.devices
                .get(1)
                .map(|d| format!(", {}", d.device.replace('"', "'")))
                .unwrap_or_default()
        );
        let _ = writeln!(
            t,
            "[[node]]\nname = \"local\"\nmain_memory = {{ gb = 16.0 }}\n\
             # {} {} fitted, R2 {:.3}{}\n\
             disk = {{ bandwidth_mb_s = {:?}, latency_ms = {:?} }}\n",
            disk.samples,
            if self.in_frame.is_some() {
                "block reads of a live frame"
            } else {
                "file reads"
            },
            disk.r2,
            if disk.trusted {
                ""
            } else {
                "; the page cache could not be emptied, so this is memory's speed"
            },
            disk.bandwidth_b_s / 1e6,
            disk.latency_s * 1e3
        );
        let cpus: Vec<String> = (0..self.cores).map(|i| format!("cpu{i}")).collect();
        for cpu in &cpus {
            let _ = writeln!(
                t,
                "[[node.cpu]]\nname = \"{cpu}\"\nmodel = \"{CPU_MODEL}\"\n"
            );
        }
        if self.upload.is_some() {
            let _ = writeln!(t, "[[node.gpu]]\nname = \"gpu\"\nmodel = \"{GPU_MODEL}\"\n");
        }
        let quoted: Vec<String> = cpus.iter().map(|c| format!("\"{c}\"")).collect();
        self.write_compositions(&mut t, &quoted);
        for d in &self.devices {
            self.write_model(&mut t, d);
        }
        t
    }

    /// Writes the compositions of the CPU devices `quoted` (their names in quotes): one
    /// device alone, two, all; the same with the adapter beside them.
    fn write_compositions(&self, t: &mut String, quoted: &[String]) {
        // One CPU device alone leaves the other cores to the engine and its I/O; two are what
        // `local` has; then all. The same with the adapter beside them.
        let mut counts = vec![1, 2, self.cores];
        counts.retain(|&n| n <= self.cores);
        counts.dedup();
        for &n in &counts {
            let _ = writeln!(
                t,
                "[[composition]]\nname = \"{n}cpu\"\ndevices = [{}]\n",
                quoted[..n].join(", ")
            );
        }
        if self.upload.is_some() {
            for &n in counts.iter().filter(|&&n| n > 1 || self.cores == 1) {
                let _ = writeln!(
                    t,
                    "[[composition]]\nname = \"{n}cpu+gpu\"\ndevices = [{}, \"gpu\"]\n",
                    quoted[..n].join(", ")
                );
            }
        }
    }

    /// Writes a device's model as fitted.
    fn write_model(&self, t: &mut String, d: &DeviceCalibration) {
        let per_ray: Vec<String> = d
            .per_ray
            .iter()
            .map(|(kind, l)| {
                format!(
                    "{kind} {:.1} us + {:.1} ns/ray (R2 {:.3})",
                    l.setup_s * 1e6,
                    l.slope * 1e9,
                    l.r2
                )
            })
            .collect();
        let work = self.work_fit(d);
        let gflops = 1e-9 / work.slope;
        let spec = format!(
            "{}, measured by harness calibrate: {} {}, setup {:.1} us and {:.3} GFLOPS of \
             weighted work (R2 {:.3}); isolated jobs' timing-model lines {}",
            d.device,
            work.jobs,
            if work == d.work {
                "isolated jobs"
            } else {
                "jobs of a live frame"
            },
            work.setup_s * 1e6,
            gflops,
            work.r2,
            per_ray.join(", ")
        );
        let _ = writeln!(
            t,
            "[models.{}]\nkind = \"{}\"\nspec = {:?}\ngflops = {:?}\nefficiency = 1.0\nsetup_us = {:?}",
            d.model,
            d.kind,
            spec,
            gflops,
            (work.setup_s * 1e6).max(0.0)
        );
        if d.kind == "gpu"
            && let Some(link) = self.upload_fit()
        {
            let _ = writeln!(
                t,
                "memory_gb = 2.0\n# {} uploads fitted, R2 {:.3}, latency {:.1} us\npcie_gb_s = {:?}",
                link.samples,
                link.r2,
                link.latency_s * 1e6,
                link.bandwidth_b_s / 1e9
            );
        }
        let _ = writeln!(t);
    }
}
