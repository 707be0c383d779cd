//! Grouped bar charts: for each category a bar per series.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::frame::{self, Frame, Glyph, SIZE, extent, y_range};
use super::render::{Figure, write_figure};
use super::style::colour;
use crate::error::HarnessError;

/// Share of a category's width its group of bars takes.
const GROUP: f64 = 0.8;

/// A grouped bar chart.
#[derive(Clone, Debug, PartialEq)]
pub struct BarChart {
    /// Drawn above the plot.
    pub title: String,
    /// The x axis' description (what the categories are).
    pub x_label: String,
    /// The y axis' description, units included.
    pub y_label: String,
    /// The groups, left to right.
    pub categories: Vec<String>,
    /// Each series' label and its value per category (as many as there are categories); a
    /// value that is not finite draws no bar.
    pub series: Vec<(String, Vec<f64>)>,
}

/// Writes the chart as `STEM.svg` and `STEM.png` (900 x 600); returns both paths.
pub fn write_bar_chart(chart: &BarChart, stem: &Path) -> Result<Vec<PathBuf>, HarnessError> {
    write_figure(chart, stem)
}

impl BarChart {
    /// Returns each drawn bar: series, `[x0, x1]` and value.
    fn bars(&self) -> Vec<(usize, [f64; 2], f64)> {
        let width = GROUP / self.series.len().max(1) as f64;
        let mut out = Vec::new();
        for (s, (_, values)) in self.series.iter().enumerate() {
            for (c, v) in values.iter().enumerate().filter(|(_, v)| v.is_finite()) {
                let x0 = c as f64 - GROUP / 2.0 + width * s as f64;
                out.push((s, [x0 + width * 0.05, x0 + width * 0.95], *v));
            }
        }
        out
    }
}

impl Figure for BarChart {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        if let Some((label, values)) = self
            .series
            .iter()
            .find(|(_, v)| v.len() != self.categories.len())
        {
            return Err(format!(
                "series {label:?} has {} values for {} categories",
                values.len(),
                self.categories.len()
            ));
        }
        let bars = self.bars();
        // The bars stand on 0.
        let values = bars.iter().map(|b| b.2).chain([0.0]);
        let frame = Frame {
            title: &self.title,
            x_label: &self.x_label,
            y_label: &self.y_label,
            x_names: Some(&self.categories),
            x_grid: false,
            y: y_range(extent(values)),
            legend: (self.series.iter().enumerate())
                .map(|(i, (label, _))| (label.as_str(), Glyph::swatch(colour(i))))
                .collect(),
            obstacles: bars
                .iter()
                .map(|(_, [x0, x1], v)| ((*x0, 0.0), (*x1, *v)))
                .collect(),
        };
        let n = self.categories.len().max(1) as f64;
        let x = || RangedCoordf64::from(-0.5..n - 0.5);
        frame::draw(root, &frame, x, |chart, _| {
            chart
                .draw_series(bars.iter().map(|(s, [x0, x1], v)| {
                    Rectangle::new([(*x0, 0.0), (*x1, *v)], colour(*s).filled())
                }))
                .map_err(|e| e.to_string())?;
            Ok(())
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_support::assert_writes;

    /// Idle shares of three schedulers on three platforms, one missing.
    fn chart() -> BarChart {
        BarChart {
            title: "Idle time by scheduler".into(),
            x_label: "platform".into(),
            y_label: "idle share (%)".into(),
            categories: ["workstation", "cluster4a", "cluster8h"]
                .map(String::from)
                .to_vec(),
            series: vec![
                ("GMB".into(), vec![12.0, 18.5, 25.0]),
                ("work-queue".into(), vec![30.0, 41.0, 55.0]),
                ("round-robin".into(), vec![22.0, 35.0, f64::NAN]),
            ],
        }
    }

    #[test]
    fn bar_charts_write_svg_and_png_with_every_label() {
        let chart = chart();
        let mut texts = vec![
            &chart.title,
            &chart.x_label,
            &chart.y_label,
            &chart.categories[2],
        ];
        texts.extend(chart.series.iter().map(|(label, _)| label));
        let texts: Vec<&str> = texts.iter().map(|t| t.as_str()).collect();
        assert_writes("bars", |stem| write_bar_chart(&chart, stem), &texts);
    }

    #[test]
    fn mismatched_series_and_missing_directories_are_output_errors() {
        let dir = tempfile::tempdir().unwrap();
        let mut bad = chart();
        bad.series[0].1.pop();
        let err = write_bar_chart(&bad, &dir.path().join("bad")).unwrap_err();
        assert!(matches!(err, HarnessError::Output { .. }), "{err}");
        let err = write_bar_chart(&chart(), &dir.path().join("no/such/dir/bars")).unwrap_err();
        assert!(matches!(err, HarnessError::Output { .. }), "{err}");
    }
}
