//! `harness kernel-bench`: the wgpu kernel's rays per second beside the CPU kernel's on
//! batches of a scene's camera and diffuse rays against one block holding the whole scene, and
//! how closely the two kernels' hits agree, batch size by batch size.
//!
//! Each kernel answers every batch once untimed (the wgpu kernel grows its buffers there; the
//! answers are the ones compared), then is timed over whole calls for at least
//! [`BenchRequest::min_seconds`]. The CSV and its plot are rewritten after every row, so that
//! a run stopped by a time limit keeps what it measured.

use std::path::{Path, PathBuf};
use std::time::Instant;

use kernels::compare::HitAgreement;
use kernels::sample_rays::camera_and_bounce_batches;
use kernels::{CpuKernel, IntersectKernel, KernelError, KernelHit, KernelRay, WgpuKernel};
use scenes::{BlockSet, Scene, SceneBlock, Subdivision};

use crate::error::HarnessError;
use crate::plot::{Axis, LineChart, Point, Series, write_line_chart};
use crate::sweep::write_rows;

/// What to time.
#[derive(Clone, Debug)]
pub struct BenchRequest {
    /// Batch sizes, rays.
    pub sizes: Vec<usize>,
    /// Least wall seconds each kernel is timed for on each batch.
    pub min_seconds: f64,
}

/// Whole calls of one kernel on one batch, timed together.
#[derive(Clone, Copy, Debug)]
pub struct Timing {
    /// Calls made.
    pub calls: usize,
    /// Their wall seconds.
    pub seconds: f64,
    /// Their dispatches' GPU seconds from timestamp queries (wgpu on adapters with them).
    pub dispatch_seconds: Option<f64>,
}

/// One batch timed on both kernels.
#[derive(Clone, Debug)]
pub struct BenchRow {
    /// `camera` or `diffuse`.
    pub kind: &'static str,
    /// Rays in the batch.
    pub rays: usize,
    /// The wgpu kernel's calls.
    pub wgpu: Timing,
    /// The CPU kernel's calls (every core).
    pub cpu: Timing,
    /// The wgpu kernel's hits against the CPU kernel's.
    pub agreement: HitAgreement,
}

/// What a throughput is measured over.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// The wgpu kernel's calls by the wall clock: rays up, dispatch, hits back.
    Wgpu,
    /// The wgpu kernel's dispatches alone, by GPU timestamps.
    Dispatch,
    /// The CPU kernel's calls by the wall clock.
    Cpu,
}

impl Measure {
    /// Every measure, in the CSV's and the legend's order.
    pub const ALL: [Self; 3] = [Self::Wgpu, Self::Dispatch, Self::Cpu];

    /// Returns its label in the legend.
    fn label(self) -> &'static str {
        match self {
            Self::Wgpu => "wgpu",
            Self::Dispatch => "wgpu dispatch",
            Self::Cpu => "cpu",
        }
    }
}

impl BenchRow {
    /// Returns the rays per second of `measure`; `None` for dispatches on an adapter without
    /// timestamps.
    pub fn rays_per_s(&self, measure: Measure) -> Option<f64> {
        let (timing, seconds) = match measure {
            Measure::Wgpu => (&self.wgpu, Some(self.wgpu.seconds)),
            Measure::Dispatch => (&self.wgpu, self.wgpu.dispatch_seconds),
            Measure::Cpu => (&self.cpu, Some(self.cpu.seconds)),
        };
        Some((self.rays * timing.calls) as f64 / seconds?)
    }
}

/// Times both kernels on `scene` in one block for every size and ray kind; after each row
/// writes `csv` and its plot (`csv` without its extension, `.svg` and `.png`). Returns the
/// files written.
pub fn bench(
    scene: &Scene,
    gpu: &WgpuKernel,
    request: &BenchRequest,
    csv: &Path,
) -> Result<Vec<PathBuf>, HarnessError> {
    let whole = BlockSet::build(scene, 1, Subdivision::KdTree)?;
    let block = &whole.blocks[0];
    gpu.make_resident(block)?;
    let mut rows = Vec::new();
    let mut files = Vec::new();
    for &size in &request.sizes {
        let (camera, diffuse) = camera_and_bounce_batches(&scene.camera, block, size)?;
        for (kind, rays) in [("camera", camera), ("diffuse", diffuse)] {
            let row = time_batch(gpu, block, kind, &rays, request.min_seconds)?;
            eprintln!("{}", describe(&row));
            rows.push(row);
            files = write(gpu, &rows, csv)?;
        }
    }
    Ok(files)
}

/// Answers `rays` once on each kernel, compares the hits, and times each kernel.
fn time_batch(
    gpu: &WgpuKernel,
    block: &SceneBlock,
    kind: &'static str,
    rays: &[KernelRay],
    min_seconds: f64,
) -> Result<BenchRow, KernelError> {
    let mut cpu_hits = vec![KernelHit::MISS; rays.len()];
    let mut gpu_hits = cpu_hits.clone();
    CpuKernel.closest_hit(block, rays, &mut cpu_hits)?;
    gpu.closest_hit(block, rays, &mut gpu_hits)?;
    let agreement = HitAgreement::of(&cpu_hits, &gpu_hits);
    let cpu = time_calls(min_seconds, || {
        CpuKernel.closest_hit(block, rays, &mut cpu_hits)?;
        Ok(None)
    })?;
    let wgpu = time_calls(min_seconds, || {
        gpu.closest_hit(block, rays, &mut gpu_hits)?;
        Ok(gpu.last_gpu_seconds())
    })?;
    Ok(BenchRow {
        kind,
        rays: rays.len(),
        wgpu,
        cpu,
        agreement,
    })
}

/// Calls `call` until `min_seconds` have passed (once at least); each call returns its GPU
/// seconds where it has them, summed only when every call has them.
fn time_calls(
    min_seconds: f64,
    mut call: impl FnMut() -> Result<Option<f64>, KernelError>,
) -> Result<Timing, KernelError> {
    let start = Instant::now();
    let mut calls = 0;
    let mut dispatch_seconds = Some(0.0);
    loop {
        let gpu_seconds = call()?;
        calls += 1;
        dispatch_seconds = dispatch_seconds.zip(gpu_seconds).map(|(a, b)| a + b);
        let seconds = start.elapsed().as_secs_f64();
        if seconds >= min_seconds {
            return Ok(Timing {
                calls,
                seconds,
                dispatch_seconds,
            });
        }
    }
}

/// Describes a row in one line.
fn describe(row: &BenchRow) -> String {
    let m = |r: Option<f64>| r.map_or("-".into(), |r| format!("{:.2}", r / 1e6));
    let a = &row.agreement;
    format!(
        "{} {} rays: wgpu {} M rays/s (dispatch {}), cpu {} M rays/s; hits exact {:.4}%, \
         within tolerance {:.4}%, same counters {:.4}%",
        row.kind,
        row.rays,
        m(row.rays_per_s(Measure::Wgpu)),
        m(row.rays_per_s(Measure::Dispatch)),
        m(row.rays_per_s(Measure::Cpu)),
        100.0 * a.share(a.exact),
        100.0 * a.share(a.within_tolerance),
        100.0 * a.share(a.same_counters),
    )
}

/// Writes the rows as `csv` and their plot beside it; returns the files.
fn write(gpu: &WgpuKernel, rows: &[BenchRow], csv: &Path) -> Result<Vec<PathBuf>, HarnessError> {
    let info = gpu.adapter_info();
    let adapter = [
        info.name.clone(),
        format!("{:?}", info.backend),
        format!("{:?}", info.device_type),
        gpu.driver(),
    ];
    let cell = |r: Option<f64>| r.map_or(String::new(), |r| r.to_string());
    write_rows(csv, |w| {
        w.write_record([
            "adapter",
            "backend",
            "device_type",
            "driver",
            "kind",
            "rays",
            "wgpu_calls",
            "wgpu_rays_per_s",
            "wgpu_dispatch_rays_per_s",
            "cpu_calls",
            "cpu_rays_per_s",
            "exact_share",
            "within_tolerance_share",
            "same_counters_share",
        ])?;
        for row in rows {
            let a = &row.agreement;
            let mut record = adapter.to_vec();
            record.extend([
                row.kind.to_owned(),
                row.rays.to_string(),
                row.wgpu.calls.to_string(),
                cell(row.rays_per_s(Measure::Wgpu)),
                cell(row.rays_per_s(Measure::Dispatch)),
                row.cpu.calls.to_string(),
                cell(row.rays_per_s(Measure::Cpu)),
                a.share(a.exact).to_string(),
                a.share(a.within_tolerance).to_string(),
                a.share(a.same_counters).to_string(),
            ]);
            w.write_record(record)?;
        }
        Ok(())
    })?;
    let mut series = Vec::new();
    for measure in Measure::ALL {
        for kind in ["camera", "diffuse"] {
            let points: Vec<Point> = rows
                .iter()
                .filter(|r| r.kind == kind)
                .filter_map(|r| {
                    Some(Point {
                        x: r.rays as f64,
                        y: r.rays_per_s(measure)? / 1e6,
                        interval: None,
                    })
                })
                .collect();
            if !points.is_empty() {
                series.push(Series {
                    label: format!("{} {kind}", measure.label()),
                    points,
                    joined: true,
                    style: None,
                });
            }
        }
    }
    let chart = LineChart {
        title: format!("Closest hits on {}", info.name),
        x_label: "rays in the batch".into(),
        y_label: "throughput (M rays/s)".into(),
        x: Axis::Numeric { log: true },
        series,
    };
    let mut files = vec![csv.to_owned()];
    files.extend(write_line_chart(&chart, &csv.with_extension(""))?);
    Ok(files)
}
