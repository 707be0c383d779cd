//! Gantt charts of a run's timeline: a row per track (devices, then channels), each span a
//! bar coloured by its category.
//!
//! Spans are drawn at the resolution of the image: each row is cut into one-pixel columns,
//! each column takes the colour of the category that covers most of it, and runs of columns
//! of one colour become one rectangle. A chart of 100 000 spans so draws as fast as one of a
//! hundred, and its SVG stays small; a span narrower than a pixel still shows when it is the
//! main occupant of its column.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::frame::{
    BESIDE, Glyph, MARGIN, X_AREA, draw_legend, extent, fitted_title, legend_size, widest,
};
use super::render::{Figure, write_figure};
use super::style::{DESC_SIZE, GRID, TICK_SIZE, TITLE_SIZE, colour, name_at, text, tick_label};
use crate::error::HarnessError;

/// Width of a Gantt chart in pixels.
const WIDTH: u32 = 1200;
/// Ticks asked of plotters on the time axis.
const X_TICKS: usize = 10;
/// Height of a row when there are few tracks, in pixels.
const ROW: u32 = 26;
/// Share of a row's height its bars take.
const BAR: f64 = 0.72;

/// The engine's span categories, in legend order, with their palette colours: the same
/// category gets the same colour in every chart.
const KNOWN: [(&str, usize); 6] = [
    ("RayIntersect", 0),
    ("ShadowRayIntersect", 1),
    ("block", 4),
    ("rays", 6),
    ("framebuffer", 2),
    ("dummy", 9),
];
/// Palette colours for other categories, in order of first appearance.
const OTHERS: [usize; 4] = [3, 5, 7, 8];

/// A Gantt chart.
#[derive(Clone, Debug, PartialEq)]
pub struct Gantt {
    /// Drawn above the plot.
    pub title: String,
    /// The x axis' description, units included (`"simulated time (s)"`).
    pub x_label: String,
    /// The rows' names, top to bottom; a span's track not among them gets a row below them.
    pub tracks: Vec<String>,
    /// The spans.
    pub spans: Vec<GanttSpan>,
}

/// One span of a Gantt chart.
#[derive(Clone, Debug, PartialEq)]
pub struct GanttSpan {
    /// Its row's name.
    pub track: String,
    /// What it is; spans of one category share a colour and a legend entry.
    pub category: String,
    /// Start time in seconds.
    pub start_s: f64,
    /// End time in seconds.
    pub end_s: f64,
}

impl Gantt {
    /// Returns the rows' names: [`Gantt::tracks`], then the spans' other tracks in order of
    /// first appearance.
    fn rows(&self) -> Vec<&str> {
        let tracks = self.tracks.iter().map(String::as_str);
        first_seen(tracks.chain(self.spans.iter().map(|s| s.track.as_str())))
    }

    /// Returns the categories in legend order, each with its palette colour index.
    fn categories(&self) -> Vec<(&str, usize)> {
        let seen = first_seen(self.spans.iter().map(|s| s.category.as_str()));
        let known = KNOWN
            .iter()
            .filter(|(name, _)| seen.contains(name))
            .copied();
        let others = seen.iter().filter(|c| !KNOWN.iter().any(|(k, _)| k == *c));
        let colours = OTHERS.iter().copied().chain(OTHERS.len()..);
        known.chain(others.copied().zip(colours)).collect()
    }

    /// Returns the height of a row in pixels for `rows` rows.
    fn row_height(rows: usize) -> u32 {
        let n = rows.max(1) as u32;
        if n <= 32 { ROW } else { (ROW * 32 / n).max(12) }
    }

    /// Returns the time range shown: from 0 (or before), with a little room after the end.
    fn time_range(&self) -> (f64, f64) {
        match extent(self.spans.iter().flat_map(|s| [s.start_s, s.end_s])) {
            Some((lo, hi)) if hi > lo.min(0.0) => (lo.min(0.0), hi + (hi - lo.min(0.0)) * 0.01),
            _ => (0.0, 1.0),
        }
    }
}

/// Returns the names in order of first appearance, each once.
fn first_seen<'a>(names: impl Iterator<Item = &'a str>) -> Vec<&'a str> {
    let mut seen = Vec::new();
    names.for_each(|n| {
        if !seen.contains(&n) {
            seen.push(n)
        }
    });
    seen
}

/// Writes the chart as `STEM.svg` and `STEM.png` (1200 wide, a row per track); returns both
/// paths.
pub fn write_gantt(gantt: &Gantt, stem: &Path) -> Result<Vec<PathBuf>, HarnessError> {
    write_figure(gantt, stem)
}

impl Figure for Gantt {
    fn size(&self) -> (u32, u32) {
        let rows = self.rows().len().max(1) as u32;
        let legend = 16 + 24 * self.categories().len() as u32;
        let plot = (Self::row_height(rows as usize) * rows)
            .max(legend)
            .max(120);
        (WIDTH, 2 * MARGIN + TITLE_SIZE + 10 + X_AREA + plot)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let (rows, categories) = (self.rows(), self.categories());
        let names: Vec<&str> = categories.iter().map(|(name, _)| *name).collect();
        let legend_w = legend_size(&names)?.map_or(0, |(w, _)| (w + BESIDE) as u32);
        let n = rows.len();
        let (t0, t1) = self.time_range();
        let mut builder = ChartBuilder::on(root);
        builder
            .margin(MARGIN)
            .margin_right(MARGIN + legend_w)
            .x_label_area_size(X_AREA)
            .y_label_area_size(widest(root, &rows)? + 20);
        if !self.title.is_empty() {
            builder.caption(&self.title, fitted_title(root, &self.title)?);
        }
        let y_range = RangedCoordf64::from(-0.5..n.max(1) as f64 - 0.5);
        let mut chart = builder.build_cartesian_2d(t0..t1, y_range).map_err(e)?;
        // Track 0 on top.
        let y_of = |track: usize| (n - 1 - track) as f64;
        let top_down: Vec<String> = rows.iter().rev().map(|r| r.to_string()).collect();
        let time = tick_label(&RangedCoordf64::from(t0..t1).key_points(X_TICKS));
        chart
            .configure_mesh()
            .disable_y_mesh()
            .y_labels(n.max(1))
            .x_desc(&self.x_label)
            .axis_desc_style(text(DESC_SIZE))
            .label_style(text(TICK_SIZE))
            .x_labels(X_TICKS)
            .x_label_formatter(&time)
            .y_label_formatter(&|v| name_at(&top_down, *v))
            .bold_line_style(GRID)
            .light_line_style(TRANSPARENT)
            .draw()
            .map_err(e)?;

        // Every other row shaded, so a bar's row is easy to follow to its name.
        let shade = RGBColor(243, 243, 243).filled();
        let shaded = (0..n)
            .filter(|t| t % 2 == 1)
            .map(|t| (y_of(t) - 0.5, y_of(t) + 0.5));
        let shaded = shaded.map(|(lo, hi)| Rectangle::new([(t0, lo), (t1, hi)], shade));
        chart.draw_series(shaded).map_err(e)?;

        let (xs, ys) = chart.plotting_area().get_pixel_range();
        let index = |names: &[&str], name: &str| names.iter().position(|n| *n == name).unwrap();
        let spans: Vec<(usize, usize, f64, f64)> = (self.spans.iter())
            .map(|s| {
                (
                    index(&rows, &s.track),
                    index(&names, &s.category),
                    s.start_s,
                    s.end_s,
                )
            })
            .collect();
        let columns = (xs.end - xs.start).max(1) as usize;
        let runs = runs(&spans, (n, categories.len(), columns), (t0, t1));
        let half = (f64::from(Self::row_height(n)) * BAR / 2.0)
            .round()
            .max(1.0) as i32;
        for (track, runs) in runs.iter().enumerate() {
            let (_, cy) = chart.backend_coord(&(t0, y_of(track)));
            for &(a, b, c) in runs {
                let (a, b) = (xs.start + a as i32, xs.start + b as i32);
                let fill = colour(categories[c].1).filled();
                root.draw(&Rectangle::new([(a, cy - half), (b, cy + half)], fill))
                    .map_err(e)?;
            }
        }

        let entries: Vec<(&str, Glyph)> = (categories.iter())
            .map(|(name, c)| (*name, Glyph::swatch(colour(*c))))
            .collect();
        draw_legend(root, (xs.end + BESIDE, ys.start), &entries)
    }
}

/// Returns each row's runs of one-pixel columns `[a, b)` of one category, the one covering
/// most of each column, for spans given as (row, category, start, end) and `columns` columns
/// spanning the time range `(t0, t1)`.
fn runs(
    spans: &[(usize, usize, f64, f64)],
    (rows, categories, columns): (usize, usize, usize),
    (t0, t1): (f64, f64),
) -> Vec<Vec<(usize, usize, usize)>> {
    // How much of a column each category covers, at `(row * columns + column) * categories`.
    let mut cover = vec![0.0; rows * columns * categories];
    let scale = columns as f64 / (t1 - t0);
    for &(row, c, start, end) in spans {
        if !(start.is_finite() && end.is_finite()) {
            continue;
        }
        let u0 = ((start.min(end) - t0) * scale).clamp(0.0, columns as f64);
        let u1 = ((start.max(end) - t0) * scale).clamp(0.0, columns as f64);
        let (a, b) = (
            (u0 as usize).min(columns - 1),
            (u1 as usize).min(columns - 1),
        );
        for col in a..=b {
            let overlap = match a == b {
                // A span within one column still marks it, faintly when of no length.
                true => (u1 - u0).max(1e-6),
                false => u1.min(col as f64 + 1.0) - u0.max(col as f64),
            };
            cover[(row * columns + col) * categories + c] += overlap;
        }
    }
    let mut out = vec![Vec::new(); rows];
    for (i, cell) in cover.chunks(categories.max(1)).enumerate() {
        let main = (0..categories).filter(|&c| cell[c] > 0.0);
        let Some(c) = main.max_by(|&x, &y| cell[x].total_cmp(&cell[y])) else {
            continue;
        };
        let (row, col): (usize, usize) = (i / columns, i % columns);
        match out[row].last_mut() {
            Some((_, end, last)) if *end == col && *last == c => *end = col + 1,
            _ => out[row].push((col, col + 1, c)),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use std::time::Instant;

    use super::*;
    use crate::plot::test_support::assert_writes;

    /// A chart of `jobs` spans over `devices` devices and their channels, a device's spans
    /// one after another, each category in turn.
    fn timeline(title: &str, jobs: usize, devices: usize) -> Gantt {
        let kinds = ["RayIntersect", "RayIntersect", "ShadowRayIntersect"];
        let kinds = [kinds.as_slice(), &["block", "rays"]].concat();
        let span = |j: usize| {
            let (d, category) = ((j / 5) % devices, kinds[j % 5]);
            let channel = if j % 5 >= 3 { "pcie" } else { "gpu" };
            let start = (j / devices) as f64 * 2e-4 + (j % 7) as f64 * 1e-5;
            GanttSpan {
                track: format!("{channel}{d}"),
                category: category.into(),
                start_s: start,
                end_s: start + 1e-4 + (j % 3) as f64 * 5e-5,
            }
        };
        let tracks = ["gpu", "pcie"].map(|c| (0..devices).map(move |d| format!("{c}{d}")));
        Gantt {
            title: title.into(),
            x_label: "simulated time (s)".into(),
            tracks: tracks.into_iter().flatten().collect(),
            spans: (0..jobs).map(span).collect(),
        }
    }

    #[test]
    fn gantt_charts_write_svg_and_png_with_every_label() {
        let gantt = timeline("GMB on workstation", 400, 3);
        let mut texts = vec!["GMB on workstation", "simulated time (s)", "gpu0", "pcie2"];
        texts.extend(["RayIntersect", "ShadowRayIntersect", "block", "rays"]);
        assert_writes("gantt", |stem| write_gantt(&gantt, stem), &texts);
    }

    #[test]
    fn a_hundred_thousand_spans_write_quickly() {
        let gantt = timeline("100 000 spans", 100_000, 15);
        assert_eq!(gantt.rows().len(), 30);
        let dir = tempfile::tempdir().unwrap();
        let started = Instant::now();
        write_gantt(&gantt, &dir.path().join("big")).unwrap();
        let took = started.elapsed();
        assert!(took.as_secs_f64() < 3.0, "took {took:?}");
        let svg = assert_writes("gantt-big", |stem| write_gantt(&gantt, stem), &["pcie14"]);
        assert!(svg.len() < 4_000_000, "the SVG has {} bytes", svg.len());
    }

    #[test]
    fn unknown_tracks_get_rows_and_missing_directories_are_output_errors() {
        let mut gantt = timeline("t", 20, 2);
        gantt.tracks = vec!["gpu1".into()];
        assert_eq!(gantt.rows(), ["gpu1", "gpu0", "pcie0", "pcie1"]);
        let texts = ["gpu0", "gpu1", "pcie0", "pcie1"];
        assert_writes("g", |stem| write_gantt(&gantt, stem), &texts);
        let err = write_gantt(&gantt, Path::new("/nonexistent-plot-dir/g")).unwrap_err();
        assert!(matches!(err, HarnessError::Output { .. }), "{err}");
    }

    #[test]
    fn columns_take_the_main_category() {
        // Categories 0 and 1 on row 0; the last span has no length.
        let spans = [(0, 0, 0.0, 0.6), (0, 1, 0.6, 1.0), (0, 1, 2.5, 2.5)];
        // Column 0 is mostly category 0; column 2 holds the zero-length span.
        assert_eq!(
            runs(&spans, (1, 2, 4), (0.0, 4.0))[0],
            [(0, 1, 0), (2, 3, 1)]
        );
        let fine = &runs(&spans, (1, 2, 40), (0.0, 4.0))[0];
        assert_eq!(fine, &[(0, 6, 0), (6, 10, 1), (25, 26, 1)]);
    }
}
