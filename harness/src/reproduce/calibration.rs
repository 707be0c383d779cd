//! Calibration (the paper's Fig. 2): the time of every job against its queue size, for each
//! device model and job kind, with the least-squares line `TExec = TSetup + n * c` the timing
//! model assumes and its R^2. One run: the kitchen on the workstation with every GPU. In
//! simulate mode a job's time comes from its kernel work, so the scatter around the line is
//! how much rays' work varies at the same queue size.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use schedulers::JobKind;

use super::Showcase;
use crate::engine::JobSample;
use crate::error::HarnessError;
use crate::output::write_atomically;
use crate::plot::{Axis, LineChart, Point, Series, write_line_chart};
use crate::sweep::SweepOptions;
use crate::tracer::shading::RenderSettings;

/// The frame of the calibration run.
const SETTINGS: RenderSettings = RenderSettings {
    width: 128,
    height: 128,
    spp: 2,
    max_depth: 5,
    seed: 1,
};

/// A least-squares line `seconds = setup + per_ray * rays`, and how well it fits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fit {
    /// Intercept, seconds.
    pub setup_s: f64,
    /// Slope, seconds per ray.
    pub per_ray_s: f64,
    /// Coefficient of determination.
    pub r2: f64,
    /// Jobs fitted.
    pub jobs: usize,
}

/// Returns the least-squares line through the (rays, seconds) points.
pub fn fit(points: &[(f64, f64)]) -> Fit {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), &(x, y)| (a + x / n, b + y / n));
    let sxx: f64 = points.iter().map(|&(x, _)| (x - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|&(x, y)| (x - mx) * (y - my)).sum();
    let syy: f64 = points.iter().map(|&(_, y)| (y - my).powi(2)).sum();
    let per_ray_s = if sxx > 0.0 { sxy / sxx } else { 0.0 };
    let setup_s = my - per_ray_s * mx;
    let residual: f64 = points
        .iter()
        .map(|&(x, y)| (y - setup_s - per_ray_s * x).powi(2))
        .sum();
    Fit {
        setup_s,
        per_ray_s,
        r2: if syy > 0.0 { 1.0 - residual / syy } else { 1.0 },
        jobs: points.len(),
    }
}

/// What the calibration produced: files (relative to the output directory) and the fits
/// by (device model, job kind).
pub struct Calibration {
    /// The CSV and the plots.
    pub files: Vec<PathBuf>,
    /// The fits.
    pub fits: Vec<(String, JobKind, Fit)>,
}

/// Runs the calibration and writes `calibration.csv` and one plot per job kind.
pub fn run(
    showcase: &Showcase,
    out: &Path,
    options: SweepOptions,
) -> Result<Calibration, HarnessError> {
    let result = showcase.run(SETTINGS, "work-queue", false, options)?;
    let models = &result.devices;
    let samples = &result.run.job_samples;
    let mut csv = String::from("device,model,kind,rays,seconds\n");
    for s in samples {
        let (name, model) = &models[s.device];
        let _ = writeln!(
            csv,
            "{name},{model},{},{},{}",
            s.kind.label(),
            s.rays,
            s.seconds
        );
    }
    let csv_path = out.join("calibration.csv");
    write_atomically(&csv_path, csv.as_bytes())?;
    let mut files = vec![PathBuf::from("calibration.csv")];
    let mut fits = Vec::new();
    for kind in JobKind::ALL {
        let (chart, kind_fits) = chart(kind, samples, models);
        for file in write_line_chart(&chart, &out.join(format!("calibration-{}", kind.label())))? {
            files.push(file.strip_prefix(out).unwrap_or(&file).to_owned());
        }
        fits.extend(kind_fits.into_iter().map(|(model, f)| (model, kind, f)));
    }
    Ok(Calibration { files, fits })
}

/// Returns the scatter of one job kind's jobs by device model with each model's line.
fn chart(
    kind: JobKind,
    samples: &[JobSample],
    models: &[(String, String)],
) -> (LineChart, Vec<(String, Fit)>) {
    let mut by_model: BTreeMap<&str, Vec<(f64, f64)>> = BTreeMap::new();
    for s in samples.iter().filter(|s| s.kind == kind) {
        by_model
            .entry(models[s.device].1.as_str())
            .or_default()
            .push((s.rays as f64, s.seconds * 1e3));
    }
    let mut series = Vec::new();
    let mut fits = Vec::new();
    for (k, (model, points)) in by_model.into_iter().enumerate() {
        let line = fit(&points);
        let top = points.iter().map(|p| p.0).fold(0.0, f64::max);
        series.push(Series {
            label: format!("{model} jobs"),
            joined: false,
            style: Some(k),
            points: points
                .iter()
                .map(|&(x, y)| Point {
                    x,
                    y,
                    interval: None,
                })
                .collect(),
        });
        series.push(Series {
            label: format!(
                "{model} fit: {:.1} us + {:.2} ns/ray, R2 {:.3}",
                line.setup_s * 1e3,
                line.per_ray_s * 1e6,
                line.r2
            ),
            joined: true,
            style: Some(k),
            points: [0.0, top]
                .into_iter()
                .map(|x| Point {
                    x,
                    y: line.setup_s + line.per_ray_s * x,
                    interval: None,
                })
                .collect(),
        });
        // The fit is in milliseconds per job; the summary keeps seconds.
        fits.push((
            model.to_owned(),
            Fit {
                setup_s: line.setup_s * 1e-3,
                per_ray_s: line.per_ray_s * 1e-3,
                ..line
            },
        ));
    }
    let chart = LineChart {
        title: format!("{} jobs", kind.label()),
        x_label: "rays in the job (queue size)".into(),
        y_label: "simulated job time (ms)".into(),
        x: Axis::Numeric { log: false },
        series,
    };
    (chart, fits)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_fits_itself_exactly() {
        let points: Vec<(f64, f64)> = (0..10).map(|i| (i as f64, 2.0 + 0.5 * i as f64)).collect();
        let f = fit(&points);
        assert!((f.setup_s - 2.0).abs() < 1e-12 && (f.per_ray_s - 0.5).abs() < 1e-12);
        assert!((f.r2 - 1.0).abs() < 1e-12);
        let noisy = [(0.0, 0.0), (1.0, 2.0), (2.0, 1.0), (3.0, 3.0)];
        assert!(fit(&noisy).r2 < 1.0);
    }
}
