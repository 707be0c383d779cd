//! Line charts: one line with markers per series, 95% intervals as error bars.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::frame::{self, Chart, Frame, Glyph, Obstacle, SIZE, extent, padded, y_range};
use super::render::{Figure, write_figure};
use super::style::{colour, marker};
use crate::error::HarnessError;

/// Points along each line segment a legend should not hide: at most 8 pixels apart on a
/// segment across the whole plot, so a line crossing the legend or its clearance is seen.
const SAMPLES: u32 = 128;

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
        let finite = |p: &&Point| p.x.is_finite() && p.y.is_finite();
        let sorted = |s: &Series| {
            let mut points: Vec<Point> = s.points.iter().filter(finite).copied().collect();
            points.sort_by(|a, b| a.x.total_cmp(&b.x));
            points
        };
        self.series.iter().map(sorted).collect()
    }

    /// Returns what is wrong with the chart's data, if anything.
    fn check(&self) -> Result<(), String> {
        for s in &self.series {
            for x in s.points.iter().map(|p| p.x).filter(|x| x.is_finite()) {
                let wrong = match &self.x {
                    Axis::Numeric { log: true } if x <= 0.0 => "on a logarithmic axis".into(),
                    Axis::Categories(names)
                        if x < 0.0 || x.fract() != 0.0 || x >= names.len() as f64 =>
                    {
                        let n = names.len();
                        format!("is not the index of one of the {n} categories")
                    }
                    _ => continue,
                };
                return Err(format!("series {:?}: x = {x} {wrong}", s.label));
            }
        }
        Ok(())
    }

    /// Returns what a legend should not hide: the markers with their error bars, and points
    /// along the lines, spaced evenly on the x axis' scale so that they lie on the drawn line.
    fn obstacles(&self, lines: &[Vec<Point>]) -> Vec<Obstacle> {
        let log = self.x == Axis::Numeric { log: true };
        let between = |a: f64, b: f64, t: f64| match log {
            true => a * (b / a).powf(t),
            false => a + (b - a) * t,
        };
        let mut out = Vec::new();
        for (series, line) in self.series.iter().zip(lines) {
            out.extend(line.iter().map(|p| {
                let (lo, hi) = p.interval.unwrap_or((p.y, p.y));
                ((p.x, lo.min(p.y)), (p.x, hi.max(p.y)))
            }));
            for w in line.windows(2).filter(|_| series.joined) {
                out.extend((1..SAMPLES).map(|k| {
                    let t = f64::from(k) / f64::from(SAMPLES);
                    let p = (between(w[0].x, w[1].x, t), w[0].y + (w[1].y - w[0].y) * t);
                    (p, p)
                }));
            }
        }
        out
    }

    /// Returns how the `i`th series looks: its line (if joined) and its palette entry's
    /// marker, but for a joined series given a style, the bare fit line of the scatter beside
    /// it.
    fn glyph(&self, i: usize) -> Glyph {
        let (s, style) = (&self.series[i], self.series[i].style.unwrap_or(i));
        let marker = (!s.joined || s.style.is_none()).then_some(style);
        Glyph {
            colour: colour(style),
            line: s.joined,
            marker,
        }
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
            let c = colour(series.style.unwrap_or(i));
            for p in line {
                let Some((lo, hi)) = p.interval.filter(|(l, h)| l.is_finite() && h.is_finite())
                else {
                    continue;
                };
                let (x, top) = chart.backend_coord(&(p.x, hi));
                let (_, bottom) = chart.backend_coord(&(p.x, lo));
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
            let Some(style) = self.glyph(i).marker else {
                continue;
            };
            for p in line {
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
        let x_names = match &self.x {
            Axis::Categories(names) => Some(names.as_slice()),
            Axis::Numeric { .. } => None,
        };
        let legend =
            (self.series.iter().enumerate()).map(|(i, s)| (s.label.as_str(), self.glyph(i)));
        let frame = Frame {
            title: &self.title,
            x_label: &self.x_label,
            y_label: &self.y_label,
            x_names,
            x_grid: true,
            y,
            legend: legend.collect(),
            obstacles: self.obstacles(&lines),
        };
        let xs = || points().map(|p| p.x);
        let (lo, hi) = match &self.x {
            Axis::Categories(names) => (-0.4, names.len().max(1) as f64 - 0.6),
            Axis::Numeric { log: false } => padded(extent(xs()), 0.04),
            Axis::Numeric { log: true } => {
                let (lo, hi) = padded(extent(xs().map(f64::log10)), 0.04);
                // The data's own x values are the ticks when there are few of them.
                let mut ticks: Vec<f64> = xs().collect();
                ticks.sort_by(f64::total_cmp);
                ticks.dedup();
                let axis = || {
                    let axis = LogCoord::from((10f64.powf(lo)..10f64.powf(hi)).log_scale());
                    let few = (2..=10).contains(&ticks.len()).then(|| ticks.clone());
                    let ticks = few.unwrap_or_else(|| axis.key_points(10));
                    axis.with_key_points(ticks)
                };
                return frame::draw(root, &frame, axis, |c, root| {
                    self.draw_lines(c, root, &lines)
                });
            }
        };
        let x = || RangedCoordf64::from(lo..hi);
        frame::draw(root, &frame, x, |c, root| self.draw_lines(c, root, &lines))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_support::assert_writes;

    /// Returns a joined series of the points `(x, f(x))`, without intervals.
    fn series(label: &str, xs: impl IntoIterator<Item = f64>, f: impl Fn(f64) -> f64) -> Series {
        let point = |x| Point {
            x,
            y: f(x),
            interval: None,
        };
        let points = xs.into_iter().map(point).collect();
        Series {
            label: label.into(),
            points,
            joined: true,
            style: None,
        }
    }

    /// Returns a chart of `series` on an `x` axis.
    fn chart(title: &str, x: Axis, series: Vec<Series>) -> LineChart {
        let (x_label, y_label) = ("rays per batch (k)".into(), "throughput (M rays/s)".into());
        LineChart {
            title: title.into(),
            x_label,
            y_label,
            x,
            series,
        }
    }

    /// Throughput of three schedulers over platform compositions, with intervals.
    fn compositions() -> LineChart {
        let names = ["1cpu", "2cpu", "2cpu+1gpu", "2cpu+2gpu", "4cpu+4gpu"].map(String::from);
        let series = (0..3).map(|s| {
            let mut line = series(&format!("policy {s}"), (0..5).map(f64::from), |i| {
                (1.0 + i) * (3.0 - f64::from(s))
            });
            for p in &mut line.points {
                p.interval = Some((p.y * 0.92, p.y * 1.08));
            }
            line
        });
        chart(
            "Throughput by platform",
            Axis::Categories(names.to_vec()),
            series.collect(),
        )
    }

    /// Frame time over block counts on a log axis.
    fn blocks() -> LineChart {
        let series = (0..4).map(|s| {
            let s = f64::from(s);
            let blocks = (0..7).map(|i| 2f64.powi(i));
            series(&format!("scheduler {s}"), blocks, |b| {
                10.0 / (1.0 + s) + b.sqrt() * (1.0 + s)
            })
        });
        chart(
            "Frame time by block count",
            Axis::Numeric { log: true },
            series.collect(),
        )
    }

    #[test]
    fn line_charts_write_svg_and_png_with_every_label() {
        // Long category names turn upright; a rising and a falling line leave no corner free,
        // so the legend gets headroom above the data.
        let names: Vec<String> = (1..=14).map(|i| format!("{i}cpu+{i}gpu+lan")).collect();
        let xs = || (0..14).map(f64::from);
        let lines = vec![
            series("rising", xs(), |x| x),
            series("falling", xs(), |x| 13.0 - x),
        ];
        let crossing = chart("Crossing", Axis::Categories(names), lines);
        // Twelve series: too tall a legend for headroom, so it goes beside the plot.
        let xs = || (0..=10).map(|i| f64::from(i) * 64.0);
        let many = (0..12).map(|s| {
            series(&format!("many {s}"), xs(), move |x| {
                f64::from(s) + x / 128.0
            })
        });
        let many = chart("Many series", Axis::Numeric { log: false }, many.collect());
        let charts = [compositions(), blocks(), crossing, many];
        for (name, chart) in ["compositions", "blocks", "crossing", "many"]
            .iter()
            .zip(&charts)
        {
            let mut texts = vec![&chart.title, &chart.x_label, &chart.y_label];
            texts.extend(chart.series.iter().map(|s| &s.label));
            let texts: Vec<&str> = texts.iter().map(|t| t.as_str()).collect();
            assert_writes(name, |stem| write_line_chart(chart, stem), &texts);
        }
        let names = ["2cpu+1gpu", "4cpu+4gpu"];
        assert_writes(
            "names",
            |stem| write_line_chart(&compositions(), stem),
            &names,
        );
    }

    #[test]
    fn legends_show_lines_markers_or_both() {
        let mut chart = blocks();
        chart.series[1].joined = false;
        chart.series[2].style = Some(1);
        let glyph = |line, marker: Option<usize>| Glyph {
            colour: colour(marker.unwrap_or(1)),
            line,
            marker,
        };
        assert_eq!(chart.glyph(0), glyph(true, Some(0)));
        assert_eq!(chart.glyph(1), glyph(false, Some(1)));
        assert_eq!(chart.glyph(2), glyph(true, None));
    }

    #[test]
    fn bad_x_values_and_missing_directories_are_output_errors() {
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
        let stem = Path::new("/nonexistent-plot-dir/sub/chart");
        match write_line_chart(&blocks(), stem) {
            Err(HarnessError::Output { path, .. }) => {
                assert!(path.starts_with("/nonexistent-plot-dir"), "{path:?}")
            }
            other => panic!("expected an output error, got {other:?}"),
        }
    }

    #[test]
    fn empty_and_degenerate_charts_still_draw() {
        let mut chart = blocks();
        chart.series.clear();
        assert_writes("empty", |stem| write_line_chart(&chart, stem), &[]);
        chart.x = Axis::Numeric { log: false };
        chart.series = vec![series("one", [3.0, f64::NAN], |_| 2.0)];
        assert_writes("one", |stem| write_line_chart(&chart, stem), &["one"]);
    }
}
