//! Line charts: one line with markers per series, 95% intervals as error bars.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use plotters::coord::types::RangedCoordf64;

use super::frame::{self, Chart, Frame, Glyph, Obstacle, SIZE, extent, padded, y_range};
use super::render::{Figure, write_figure};
use super::style::{colour, marker};
use crate::error::HarnessError;

/// A line chart: a line per series over a shared x axis.
#[derive(Clone, Debug, PartialEq)]
pub struct LineChart {
    /// Drawn above the plot.
    pub title: String,
    /// The x axis' description, units included (`"blocks"`).
    pub x_label: String,
    /// The y axis' description, units included (`"throughput (M rays/s)"`).
    pub y_label: String,
    /// What the x values are.
    pub x: Axis,
    /// The lines, in legend order.
    pub series: Vec<Series>,
}

/// What a line chart's x values are.
#[derive(Clone, Debug, PartialEq)]
pub enum Axis {
    /// Numbers, on a linear or (`log`, base 10, all x positive) logarithmic scale.
    Numeric {
        /// Whether the scale is logarithmic.
        log: bool,
    },
    /// Names (platform compositions such as `"2cpu+1gpu"`), evenly spaced in this order; a
    /// point's x is the index of its name.
    Categories(Vec<String>),
}

/// One line.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    /// The legend's label for it.
    pub label: String,
    /// Its points; drawn in order of x. Points whose x or y is not finite are left out.
    pub points: Vec<Point>,
    /// True to join the points with a line; false for markers alone (a scatter).
    pub joined: bool,
    /// The palette entry (colour and marker) to draw it with; its index when `None`. Two
    /// series that share one read as a pair: a joined series given a style is drawn as a bare
    /// line, the fit of the scatter beside it.
    pub style: Option<usize>,
}

/// One point of a line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// The x value (a category's index on [`Axis::Categories`]).
    pub x: f64,
    /// The y value.
    pub y: f64,
    /// A 95% interval `(low, high)` around `y`, drawn as an error bar.
    pub interval: Option<(f64, f64)>,
}

/// Writes the chart as `STEM.svg` and `STEM.png` (900 x 600); returns both paths.
pub fn write_line_chart(chart: &LineChart, stem: &Path) -> Result<Vec<PathBuf>, HarnessError> {
    write_figure(chart, stem)
}

impl LineChart {
    /// Returns each series' points whose x and y are finite, in order of x.
    fn drawn_points(&self) -> Vec<Vec<Point>> {
        self.series
            .iter()
            .map(|s| {
                let mut points: Vec<Point> = s
                    .points
                    .iter()
                    .filter(|p| p.x.is_finite() && p.y.is_finite())
                    .copied()
                    .collect();
                points.sort_by(|a, b| a.x.total_cmp(&b.x));
                points
            })
            .collect()
    }

    /// Returns what is wrong with the chart's data, if anything.
    fn check(&self) -> Result<(), String> {
        for s in &self.series {
            for p in s.points.iter().filter(|p| p.x.is_finite()) {
                match &self.x {
                    Axis::Numeric { log: true } if p.x <= 0.0 => {
                        return Err(format!(
                            "series {:?}: x = {} on a logarithmic axis",
                            s.label, p.x
                        ));
                    }
                    Axis::Categories(names)
                        if p.x < 0.0 || p.x.fract() != 0.0 || p.x >= names.len() as f64 =>
                    {
                        return Err(format!(
                            "series {:?}: x = {} is not the index of one of the {} categories",
                            s.label,
                            p.x,
                            names.len()
                        ));
                    }
                    _ => {}
                }
            }
        }
        Ok(())
    }

    /// Returns what a legend should not hide: the markers with their error bars, and the
    /// lines.
    fn obstacles(&self, lines: &[Vec<Point>]) -> Vec<Obstacle> {
        let mut out = Vec::new();
        for (series, line) in self.series.iter().zip(lines) {
            out.extend(line.iter().map(|p| {
                let (lo, hi) = p.interval.unwrap_or((p.y, p.y));
                Obstacle::Area((p.x, lo.min(p.y)), (p.x, hi.max(p.y)))
            }));
            if series.joined {
                let segments = line.windows(2);
                out.extend(segments.map(|w| Obstacle::Line((w[0].x, w[0].y), (w[1].x, w[1].y))));
            }
        }
        out
    }

    /// Returns whether the `i`th series shows markers: all but a joined series given a style,
    /// which is the bare fit line of the scatter beside it.
    fn has_markers(&self, i: usize) -> bool {
        !self.series[i].joined || self.series[i].style.is_none()
    }

    /// Returns the `i`th series' palette entry.
    fn style(&self, i: usize) -> usize {
        self.series[i].style.unwrap_or(i)
    }

    /// Draws the lines, their error bars and markers.
    fn draw_lines<DB: DrawingBackend, X: Ranged<ValueType = f64>>(
        &self,
        chart: &mut Chart<'_, DB, X>,
        root: &DrawingArea<DB, Shift>,
        lines: &[Vec<Point>],
    ) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        for (i, (series, line)) in self.series.iter().zip(lines).enumerate() {
            let (style, c) = (self.style(i), colour(self.style(i)));
            for p in line {
                let Some((lo, hi)) = p.interval.filter(|(l, h)| l.is_finite() && h.is_finite())
                else {
                    continue;
                };
                let ((x, top), (_, bottom)) = (
                    chart.backend_coord(&(p.x, hi)),
                    chart.backend_coord(&(p.x, lo)),
                );
                let bar = [(x - 5, top), (x + 5, top), (x, top), (x, bottom)];
                let bar = bar.into_iter().chain([(x - 5, bottom), (x + 5, bottom)]);
                root.draw(&PathElement::new(bar.collect::<Vec<_>>(), c))
                    .map_err(e)?;
            }
            if series.joined {
                let path = line.iter().map(|p| (p.x, p.y));
                chart
                    .draw_series(LineSeries::new(path, c.stroke_width(2)))
                    .map_err(e)?;
            }
            for p in line.iter().filter(|_| self.has_markers(i)) {
                root.draw(&marker(style, chart.backend_coord(&(p.x, p.y)), c))
                    .map_err(e)?;
            }
        }
        Ok(())
    }
}

impl Figure for LineChart {
    fn size(&self) -> (u32, u32) {
        SIZE
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        self.check()?;
        let lines = self.drawn_points();
        let points = || lines.iter().flatten();
        let ys = points().flat_map(|p| {
            let (lo, hi) = p.interval.unwrap_or((p.y, p.y));
            [p.y, lo, hi]
        });
        let mut y = y_range(extent(ys));
        if y.start == 0.0 {
            // Room below a zero baseline, so markers on it are not cut by the axis.
            y.start = -0.02 * y.end;
        }
        let frame = Frame {
            title: &self.title,
            x_label: &self.x_label,
            y_label: &self.y_label,
            x_names: match &self.x {
                Axis::Categories(names) => Some(names),
                Axis::Numeric { .. } => None,
            },
            x_grid: true,
            y,
            legend: (self.series.iter().enumerate())
                .map(|(i, s)| {
                    let c = colour(self.style(i));
                    let glyph = match self.has_markers(i) {
                        true => Glyph::Marker(self.style(i), c),
                        false => Glyph::Line(c),
                    };
                    (s.label.as_str(), glyph)
                })
                .collect(),
            obstacles: self.obstacles(&lines),
        };
        let xs = || points().map(|p| p.x);
        match &self.x {
            Axis::Categories(names) => {
                let n = names.len().max(1) as f64;
                let x = || RangedCoordf64::from(-0.4..n - 0.6);
                frame::draw(root, &frame, x, |c, root| self.draw_lines(c, root, &lines))
            }
            Axis::Numeric { log: false } => {
                let (lo, hi) = padded(extent(xs()), 0.04);
                let x = || RangedCoordf64::from(lo..hi);
                frame::draw(root, &frame, x, |c, root| self.draw_lines(c, root, &lines))
            }
            Axis::Numeric { log: true } => {
                let (lo, hi) = padded(extent(xs().map(f64::log10)), 0.04);
                // The data's own x values are the ticks when there are few of them.
                let mut ticks: Vec<f64> = xs().collect();
                ticks.sort_by(f64::total_cmp);
                ticks.dedup();
                let axis = || {
                    let axis = LogCoord::from((10f64.powf(lo)..10f64.powf(hi)).log_scale());
                    let ticks = if (2..=10).contains(&ticks.len()) {
                        ticks.clone()
                    } else {
                        axis.key_points(10)
                    };
                    axis.with_key_points(ticks)
                };
                frame::draw(root, &frame, axis, |c, root| {
                    self.draw_lines(c, root, &lines)
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_support::{assert_written, sample_dir};

    /// Throughput of three schedulers over platform compositions, with intervals.
    fn compositions() -> LineChart {
        let names = ["1cpu", "2cpu", "2cpu+1gpu", "2cpu+2gpu", "4cpu+4gpu"];
        let series = ["GMB", "work-queue", "round-robin"]
            .iter()
            .enumerate()
            .map(|(s, label)| Series {
                label: label.to_string(),
                joined: true,
                style: None,
                points: (0..names.len())
                    .map(|i| {
                        let y = (1.0 + i as f64) * (3.0 - s as f64) * 0.8;
                        Point {
                            x: i as f64,
                            y,
                            interval: Some((y * 0.92, y * 1.08)),
                        }
                    })
                    .collect(),
            })
            .collect();
        LineChart {
            title: "Throughput by platform".into(),
            x_label: "platform composition".into(),
            y_label: "throughput (M rays/s)".into(),
            x: Axis::Categories(names.iter().map(|n| n.to_string()).collect()),
            series,
        }
    }

    /// Frame time over block counts on a log axis.
    fn blocks() -> LineChart {
        LineChart {
            title: "Frame time by block count".into(),
            x_label: "blocks".into(),
            y_label: "frame time (s)".into(),
            x: Axis::Numeric { log: true },
            series: (0..4)
                .map(|s| Series {
                    label: format!("scheduler {s}"),
                    joined: true,
                    style: None,
                    points: [1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0]
                        .iter()
                        .map(|b: &f64| Point {
                            x: *b,
                            y: 10.0 / (1.0 + s as f64) + b.sqrt() * (1.0 + s as f64),
                            interval: None,
                        })
                        .collect(),
                })
                .collect(),
        }
    }

    #[test]
    fn line_charts_write_svg_and_png_with_every_label() {
        let dir = tempfile::tempdir().unwrap();
        for (name, chart) in [("compositions", compositions()), ("blocks", blocks())] {
            let paths = write_line_chart(&chart, &dir.path().join(name)).unwrap();
            let mut texts = vec![
                chart.title.as_str(),
                chart.x_label.as_str(),
                chart.y_label.as_str(),
            ];
            texts.extend(chart.series.iter().map(|s| s.label.as_str()));
            assert_written(&paths, &texts);
            if let Some(samples) = sample_dir() {
                write_line_chart(&chart, &samples.join(name)).unwrap();
            }
        }
    }

    #[test]
    fn crowded_charts_keep_the_legend_off_the_data() {
        let dir = tempfile::tempdir().unwrap();
        // Long category names turn upright; a rising and a falling line leave no corner free,
        // so the legend gets headroom above the data.
        let names: Vec<String> = (1..=14).map(|i| format!("{i}cpu+{i}gpu+lan")).collect();
        let line = |label: &str, f: &dyn Fn(f64) -> f64| Series {
            label: label.into(),
            joined: true,
            style: None,
            points: (0..names.len())
                .map(|i| Point {
                    x: i as f64,
                    y: f(i as f64),
                    interval: None,
                })
                .collect(),
        };
        let crossing = LineChart {
            title: "Crossing lines".into(),
            x_label: "platform composition".into(),
            y_label: "speed-up (x)".into(),
            x: Axis::Categories(names.clone()),
            series: vec![line("rising", &|x| x), line("falling", &|x| 13.0 - x)],
        };
        // Twelve series: too tall a legend for headroom, so it goes beside the plot.
        let many = LineChart {
            title: "Many series".into(),
            x_label: "rays per batch (k)".into(),
            y_label: "throughput (M rays/s)".into(),
            x: Axis::Numeric { log: false },
            series: (0..12)
                .map(|s| Series {
                    label: format!("scheduler {s}"),
                    joined: true,
                    style: None,
                    points: (0..=10)
                        .map(|i| Point {
                            x: f64::from(i) * 64.0,
                            y: f64::from(s) + f64::from(i) * 0.5,
                            interval: None,
                        })
                        .collect(),
                })
                .collect(),
        };
        for (name, chart) in [("crossing", crossing), ("many", many)] {
            let paths = write_line_chart(&chart, &dir.path().join(name)).unwrap();
            let mut texts = vec![chart.title.as_str()];
            texts.extend(chart.series.iter().map(|s| s.label.as_str()));
            assert_written(&paths, &texts);
            if let Some(samples) = sample_dir() {
                write_line_chart(&chart, &samples.join(name)).unwrap();
            }
        }
    }

    #[test]
    fn categories_label_the_x_axis() {
        let dir = tempfile::tempdir().unwrap();
        let paths = write_line_chart(&compositions(), &dir.path().join("c")).unwrap();
        assert_written(&paths, &["2cpu+1gpu", "4cpu+4gpu"]);
    }

    #[test]
    fn a_missing_directory_is_an_output_error() {
        let stem = Path::new("/nonexistent-plot-dir/sub/chart");
        match write_line_chart(&blocks(), stem) {
            Err(HarnessError::Output { path, .. }) => {
                assert!(path.starts_with("/nonexistent-plot-dir"), "{path:?}")
            }
            other => panic!("expected an output error, got {other:?}"),
        }
    }

    #[test]
    fn bad_x_values_are_output_errors() {
        let dir = tempfile::tempdir().unwrap();
        let mut chart = blocks();
        chart.series[0].points[0].x = 0.0;
        let err = write_line_chart(&chart, &dir.path().join("log")).unwrap_err();
        assert!(matches!(err, HarnessError::Output { .. }), "{err}");
        assert!(err.to_string().contains("logarithmic"), "{err}");
        let mut chart = compositions();
        chart.series[1].points[0].x = 7.0;
        let err = write_line_chart(&chart, &dir.path().join("cat")).unwrap_err();
        assert!(err.to_string().contains("categories"), "{err}");
    }

    #[test]
    fn empty_and_degenerate_charts_still_draw() {
        let dir = tempfile::tempdir().unwrap();
        let mut chart = blocks();
        chart.series.clear();
        write_line_chart(&chart, &dir.path().join("empty")).unwrap();
        chart.x = Axis::Numeric { log: false };
        chart.series = vec![Series {
            label: "one".into(),
            joined: true,
            style: None,
            points: vec![
                Point {
                    x: 3.0,
                    y: 2.0,
                    interval: None,
                },
                Point {
                    x: f64::NAN,
                    y: 1.0,
                    interval: None,
                },
            ],
        }];
        let paths = write_line_chart(&chart, &dir.path().join("one")).unwrap();
        assert_written(&paths, &["one"]);
    }
}
