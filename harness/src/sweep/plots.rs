//! An experiment's plots: for each plot of the file, the rows it selects (from the runs or a
//! detail table) grouped into series; a point is the mean of an x value's rows (over seeds and
//! whatever else varies) with a 95% interval, or, for `curve` and `points`, one row.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::detail::DetailRow;
use super::fit::fit;
use super::record::RunRecord;
use crate::error::HarnessError;
use crate::plot::{Axis, BarChart, LineChart, Point, Series, write_bar_chart, write_line_chart};
use crate::schema::{Experiment, PlotSpec};

/// A row a plot can select: a run's, or a detail table's.
pub trait Row {
    /// A column's value as text, `None` for a column the row lacks.
    fn text(&self, column: &str) -> Option<String>;
    /// A column's value as a number, if it is one.
    fn number(&self, column: &str) -> Option<f64>;
    /// Whether the row comes from a run that succeeded.
    fn succeeded(&self) -> bool;
}

impl Row for RunRecord {
    fn text(&self, column: &str) -> Option<String> {
        RunRecord::text(self, column)
    }
    fn number(&self, column: &str) -> Option<f64> {
        RunRecord::number(self, column)
    }
    fn succeeded(&self) -> bool {
        self.status == "ok"
    }
}

impl Row for DetailRow {
    fn text(&self, column: &str) -> Option<String> {
        DetailRow::text(self, column)
    }
    fn number(&self, column: &str) -> Option<f64> {
        DetailRow::number(self, column)
    }
    fn succeeded(&self) -> bool {
        true
    }
}

/// A row of named cells, for tests.
#[cfg(test)]
pub struct Cells(pub Vec<(&'static str, String)>);

#[cfg(test)]
impl Row for Cells {
    fn text(&self, column: &str) -> Option<String> {
        self.0
            .iter()
            .find(|(c, _)| *c == column)
            .map(|(_, v)| v.clone())
    }
    fn number(&self, column: &str) -> Option<f64> {
        self.text(column)?.parse().ok()
    }
    fn succeeded(&self) -> bool {
        true
    }
}

/// Draws every plot of the experiment into `out` from the runs' rows and the detail tables
/// (by name); returns the files written.
pub fn draw(
    experiment: &Experiment,
    records: &[RunRecord],
    tables: &BTreeMap<String, Vec<DetailRow>>,
    out: &Path,
) -> Result<Vec<PathBuf>, HarnessError> {
    let mut files = Vec::new();
    for spec in &experiment.plots {
        let rows: Vec<&dyn Row> = match tables.get(&spec.table) {
            Some(rows) => rows.iter().map(|r| r as &dyn Row).collect(),
            None => records.iter().map(|r| r as &dyn Row).collect(),
        };
        let rows = selected(spec, &rows);
        let stem = out.join(&spec.file);
        files.extend(match spec.kind.as_str() {
            "bars" => write_bar_chart(&Table::of(spec, &rows).bars(spec), &stem)?,
            "curve" | "points" => write_line_chart(&scatter(spec, &rows), &stem)?,
            _ => write_line_chart(&Table::of(spec, &rows).lines(spec), &stem)?,
        });
    }
    Ok(files)
}

/// Returns whether a row ran under a paper-regime preset (its `regime` column names one).
pub fn in_paper_regime(row: &dyn Row) -> bool {
    row.text("regime").is_some_and(|r| !r.is_empty())
}

/// Returns whether a row renders the paper's frame (its `paper_frame` column names one).
pub fn at_paper_frame(row: &dyn Row) -> bool {
    row.text("paper_frame").is_some_and(|f| !f.is_empty())
}

/// Returns the rows a plot selects: of successful runs, matching its `where`, with an x value;
/// unless its `where` names a `regime`, the rows without a paper-regime preset, and unless it
/// names a `paper_frame`, the rows at the experiment's frame.
fn selected<'a>(spec: &PlotSpec, rows: &[&'a dyn Row]) -> Vec<&'a dyn Row> {
    let any_regime = spec.filter.contains_key("regime");
    let any_frame = spec.filter.contains_key("paper_frame");
    rows.iter()
        .copied()
        .filter(|r| r.succeeded() && !text(*r, &spec.x).is_empty())
        .filter(|r| any_regime || !in_paper_regime(*r))
        .filter(|r| any_frame || !at_paper_frame(*r))
        .filter(|r| {
            spec.filter
                .iter()
                .all(|(column, value)| r.text(column).as_deref() == Some(value.as_str()))
        })
        .collect()
}

/// Returns the chart of a `curve` or `points` plot: every row a point of its series (x and y
/// numeric), a curve joined in x order, points with each series' least-squares line if asked.
fn scatter(spec: &PlotSpec, rows: &[&dyn Row]) -> LineChart {
    let mut by_series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for r in rows {
        let (Some(x), Some(y)) = (r.number(&spec.x), r.number(&spec.y)) else {
            continue;
        };
        let label = text(*r, &spec.series);
        match by_series.iter_mut().find(|(l, _)| *l == label) {
            Some((_, points)) => points.push((x, y * spec.scale)),
            None => by_series.push((label, vec![(x, y * spec.scale)])),
        }
    }
    let chart = LineChart {
        title: spec.title.clone(),
        x_label: spec.x_label.clone(),
        y_label: spec.y_label.clone(),
        x: Axis::Numeric { log: spec.log_x },
        series: Vec::new(),
    };
    let shape = if spec.kind == "curve" {
        Scatter::Curve
    } else if spec.fit {
        Scatter::Fitted
    } else {
        Scatter::Points
    };
    scatter_chart(chart, by_series, shape)
}

/// How a scatter chart draws its series.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scatter {
    /// Points joined in x order.
    Curve,
    /// Points alone.
    Points,
    /// Points with each series' least-squares line, its intercept, slope and R^2 in the legend.
    Fitted,
}

/// Returns `chart` (its series replaced) with one series per (label, points) in `shape`.
pub fn scatter_chart(
    mut chart: LineChart,
    series: Vec<(String, Vec<(f64, f64)>)>,
    shape: Scatter,
) -> LineChart {
    let point = |(x, y): (f64, f64)| Point {
        x,
        y,
        interval: None,
    };
    chart.series.clear();
    for (k, (label, mut points)) in series.into_iter().enumerate() {
        if shape == Scatter::Curve {
            points.sort_by(|a, b| a.0.total_cmp(&b.0));
        }
        let line = (shape == Scatter::Fitted && points.len() > 1).then(|| fit(&points));
        chart.series.push(Series {
            label: label.clone(),
            joined: shape == Scatter::Curve,
            style: Some(k),
            points: points.iter().copied().map(point).collect(),
        });
        if let Some(line) = line {
            let (lo, hi) = points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p.0), hi.max(p.0))
                });
            chart.series.push(Series {
                label: format!(
                    "{label} fit: {:.3} + {:.3e} x, R2 {:.3}",
                    line.intercept, line.slope, line.r2
                ),
                joined: true,
                style: Some(k),
                points: [lo, hi]
                    .into_iter()
                    .map(|x| point((x, line.intercept + line.slope * x)))
                    .collect(),
            });
        }
    }
    chart
}

/// The selected rows of one plot: x values and series in the order rows give them, and each
/// (series, x) cell's y values.
struct Table {
    xs: Vec<String>,
    numeric_x: bool,
    series: Vec<String>,
    cells: Vec<Vec<Vec<f64>>>,
}

impl Table {
    /// Returns the table of the rows a plot selected.
    fn of(spec: &PlotSpec, selected: &[&dyn Row]) -> Self {
        let mut xs: Vec<String> = Vec::new();
        let mut series: Vec<String> = Vec::new();
        for r in selected {
            let (x, s) = (text(*r, &spec.x), text(*r, &spec.series));
            if !xs.contains(&x) {
                xs.push(x);
            }
            if !series.contains(&s) {
                series.push(s);
            }
        }
        let numeric_x = selected.iter().all(|r| r.number(&spec.x).is_some());
        let mut cells = vec![vec![Vec::new(); xs.len()]; series.len()];
        for r in selected {
            let Some(y) = r.number(&spec.y) else { continue };
            let xi = xs
                .iter()
                .position(|x| *x == text(*r, &spec.x))
                .expect("listed");
            let si = series
                .iter()
                .position(|s| *s == text(*r, &spec.series))
                .expect("listed");
            cells[si][xi].push(y * spec.scale);
        }
        Self {
            xs,
            numeric_x,
            series,
            cells,
        }
    }

    /// Returns the line chart: one series per value of the series column.
    fn lines(&self, spec: &PlotSpec) -> LineChart {
        let x_of = |i: usize| {
            if self.numeric_x {
                self.xs[i].parse().unwrap_or(f64::NAN)
            } else {
                i as f64
            }
        };
        LineChart {
            title: spec.title.clone(),
            x_label: spec.x_label.clone(),
            y_label: spec.y_label.clone(),
            x: if self.numeric_x {
                Axis::Numeric { log: spec.log_x }
            } else {
                Axis::Categories(self.xs.clone())
            },
            series: self
                .series
                .iter()
                .zip(&self.cells)
                .map(|(label, row)| Series {
                    label: label.clone(),
                    joined: true,
                    style: None,
                    points: row
                        .iter()
                        .enumerate()
                        .filter(|(_, ys)| !ys.is_empty())
                        .map(|(i, ys)| {
                            let (mean, interval) = mean_and_interval(ys);
                            Point {
                                x: x_of(i),
                                y: mean,
                                interval,
                            }
                        })
                        .collect(),
                })
                .collect(),
        }
    }

    /// Returns the grouped bar chart: a group per x value, a bar per series (the mean).
    fn bars(&self, spec: &PlotSpec) -> BarChart {
        BarChart {
            title: spec.title.clone(),
            x_label: spec.x_label.clone(),
            y_label: spec.y_label.clone(),
            categories: self.xs.clone(),
            series: self
                .series
                .iter()
                .zip(&self.cells)
                .map(|(label, row)| {
                    let means = row
                        .iter()
                        .map(|ys| {
                            // No value is no bar, not a bar of zero.
                            if ys.is_empty() {
                                f64::NAN
                            } else {
                                mean_and_interval(ys).0
                            }
                        })
                        .collect();
                    (label.clone(), means)
                })
                .collect(),
        }
    }
}

/// Returns a row's value of a column as text.
fn text(row: &dyn Row, column: &str) -> String {
    row.text(column).unwrap_or_default()
}

/// Returns the distinct values of a column, in row order.
pub fn distinct(rows: &[&dyn Row], column: &str) -> Vec<String> {
    let mut values: Vec<String> = Vec::new();
    for r in rows {
        let v = text(*r, column);
        if !values.contains(&v) {
            values.push(v);
        }
    }
    values
}

/// Returns the mean of the values and, from two values on, its 95% interval (Student's t).
pub fn mean_and_interval(values: &[f64]) -> (f64, Option<(f64, f64)>) {
    let n = values.len();
    let mean = values.iter().sum::<f64>() / n.max(1) as f64;
    if n < 2 {
        return (mean, None);
    }
    let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let half = t_975(n - 1) * (variance / n as f64).sqrt();
    (mean, Some((mean - half, mean + half)))
}

/// Returns the 97.5% quantile of Student's t with `dof` degrees of freedom (beyond 30, the
/// value of the largest tabulated dof not above it, which errs wide).
fn t_975(dof: usize) -> f64 {
    const TABLE: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
        2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
        2.052, 2.048, 2.045, 2.042,
    ];
    match dof {
        0 => f64::NAN,
        1..=30 => TABLE[dof - 1],
        31..=39 => 2.042,
        40..=59 => 2.021,
        60..=119 => 2.000,
        _ => 1.980,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_interval_is_students() {
        let (mean, interval) = mean_and_interval(&[1.0, 2.0, 3.0]);
        assert_eq!(mean, 2.0);
        let (lo, hi) = interval.unwrap();
        // sd = 1, n = 3, t(2) = 4.303: half width 4.303 / sqrt(3).
        assert!((hi - mean - 4.303 / 3f64.sqrt()).abs() < 1e-9);
        assert!((mean - lo - 4.303 / 3f64.sqrt()).abs() < 1e-9);
        assert_eq!(mean_and_interval(&[5.0]), (5.0, None));
    }
}
