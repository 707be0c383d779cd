//! Every timed job of a calibration as a CSV, and the paper's Fig. 2 on this machine beside
//! it: each job's wall time against its rays, with each device's and kind's least-squares line.

use std::path::{Path, PathBuf};

use super::Calibration;
use crate::error::HarnessError;
use crate::plot::{Axis, LineChart, write_line_chart};
use crate::sweep::plots::{Scatter, scatter_chart};
use crate::sweep::write_rows;

/// Writes `csv` (a row per timed job) and its plot (`csv` without its extension, `.svg` and
/// `.png`); returns the three files.
pub fn write_jobs(calibration: &Calibration, csv: &Path) -> Result<Vec<PathBuf>, HarnessError> {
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
    write_rows(csv, |w| {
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
    let chart = LineChart {
        title: format!("Real jobs here ({})", calibration.scene),
        x_label: "rays in the job (queue size)".into(),
        y_label: "wall time of the job (ms)".into(),
        x: Axis::Numeric { log: false },
        series: Vec::new(),
    };
    let chart = scatter_chart(chart, series, Scatter::Fitted);
    let mut files = vec![csv.to_owned()];
    files.extend(write_line_chart(&chart, &csv.with_extension(""))?);
    Ok(files)
}
