//! Gantt charts of a run's timeline: a row per track (devices, then channels), each span a
//! bar coloured by its category.
//!
//! Spans are drawn at the resolution of the image: each row is cut into one-pixel columns,
//! each column takes the colour of the category that covers most of it, and runs of columns
//! of one colour become one rectangle. A chart of 100 000 spans so draws as fast as one of a
//! hundred, and its SVG stays small; a span narrower than a pixel still shows when it is the
//! main occupant of its column.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::legend::{Entry, Glyph, Legend};
use super::render::{Figure, write_figure};
use super::style::{DESC_SIZE, GRID, TICK_SIZE, TITLE_SIZE, colour, text, text_size};
use super::ticks::{self, Linear, Ticked};
use crate::error::HarnessError;
use engine::Span;

/// Width of a Gantt chart in pixels.
const WIDTH: u32 = 1200;
/// Space around the chart, in pixels.
const MARGIN: i32 = 15;
/// Height of the x axis' labels and description, in pixels.
const X_AREA: i32 = TICK_SIZE as i32 + DESC_SIZE as i32 + 22;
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
    /// The rows' names, top to bottom.
    pub tracks: Vec<String>,
    /// The spans.
    pub spans: Vec<GanttSpan>,
}

/// One span of a Gantt chart.
#[derive(Clone, Debug, PartialEq)]
pub struct GanttSpan {
    /// Its row: an index into [`Gantt::tracks`].
    pub track: usize,
    /// Start time in seconds.
    pub start: f64,
    /// End time in seconds.
    pub end: f64,
    /// What it is; spans of one category share a colour and a legend entry.
    pub category: String,
}

impl Gantt {
    /// Returns the chart of a run's trace spans, x in simulated seconds; a span whose track is
    /// not among `tracks` gets a row of its own below them.
    pub fn from_spans(title: impl Into<String>, mut tracks: Vec<String>, spans: &[Span]) -> Self {
        let mut index: HashMap<String, usize> = tracks
            .iter()
            .enumerate()
            .map(|(i, t)| (t.clone(), i))
            .collect();
        let spans = spans
            .iter()
            .map(|s| {
                let track = *index.entry(s.track.clone()).or_insert_with(|| {
                    tracks.push(s.track.clone());
                    tracks.len() - 1
                });
                GanttSpan {
                    track,
                    start: s.start_s,
                    end: s.end_s,
                    category: s.category.clone(),
                }
            })
            .collect();
        Self {
            title: title.into(),
            x_label: "simulated time (s)".into(),
            tracks,
            spans,
        }
    }

    /// Returns the categories in legend order, each with its palette colour index.
    fn categories(&self) -> Vec<(&str, usize)> {
        let mut seen: Vec<&str> = Vec::new();
        for s in &self.spans {
            if !seen.contains(&s.category.as_str()) {
                seen.push(&s.category);
            }
        }
        let mut out: Vec<(&str, usize)> = KNOWN
            .iter()
            .filter(|(name, _)| seen.contains(name))
            .copied()
            .collect();
        let others = seen.iter().filter(|c| !KNOWN.iter().any(|(k, _)| k == *c));
        out.extend(
            others
                .enumerate()
                .map(|(i, c)| (*c, OTHERS.get(i).copied().unwrap_or(i))),
        );
        out
    }

    /// Returns the height of a row in pixels.
    fn row(&self) -> u32 {
        let n = self.tracks.len().max(1) as u32;
        if n <= 32 { ROW } else { (ROW * 32 / n).max(12) }
    }

    /// Returns the time range shown.
    fn time_range(&self) -> (f64, f64) {
        let times = self.spans.iter().flat_map(|s| [s.start, s.end]);
        match ticks::extent(times) {
            Some((lo, hi)) if hi > lo.min(0.0) => {
                let lo = lo.min(0.0);
                (lo, hi + (hi - lo) * 0.01)
            }
            _ => (0.0, 1.0),
        }
    }
}

/// Writes the chart as `STEM.svg` and `STEM.png` (1200 wide, a row per track); returns both
/// paths.
pub fn write_gantt(gantt: &Gantt, stem: &Path) -> Result<Vec<PathBuf>, HarnessError> {
    write_figure(gantt, stem)
}

impl Figure for Gantt {
    fn size(&self) -> (u32, u32) {
        let chrome = 2 * MARGIN as u32 + TITLE_SIZE + 10 + X_AREA as u32;
        let rows = self.row() * self.tracks.len().max(1) as u32;
        let legend = 16 + 24 * self.categories().len() as u32;
        (WIDTH, chrome + rows.max(legend).max(120))
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        if let Some(s) = self.spans.iter().find(|s| s.track >= self.tracks.len()) {
            return Err(format!(
                "a span is on track {} of {}",
                s.track,
                self.tracks.len()
            ));
        }
        root.fill(&WHITE).map_err(e)?;
        let categories = self.categories();
        let legend = Legend {
            entries: categories
                .iter()
                .map(|(name, c)| Entry {
                    label: name.to_string(),
                    colour: colour(*c),
                    glyph: Glyph::Swatch,
                })
                .collect(),
        };
        let legend_size = legend.size(root)?;
        let mut label_w = 0;
        for t in &self.tracks {
            label_w = label_w.max(text_size(root, t, TICK_SIZE)?.0 as i32);
        }

        let n = self.tracks.len();
        let (t0, t1) = self.time_range();
        let x_ticks = Linear::new((t0, t1), 10);
        let rows: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let mut builder = ChartBuilder::on(root);
        builder
            .margin(MARGIN)
            .margin_right(MARGIN + legend_size.0 + if legend_size.0 > 0 { 15 } else { 0 })
            .x_label_area_size(X_AREA)
            .y_label_area_size(label_w + 20);
        if !self.title.is_empty() {
            builder.caption(&self.title, text(TITLE_SIZE));
        }
        let mut chart = builder
            .build_cartesian_2d(
                Ticked::new((t0, t1), x_ticks.values.clone()),
                Ticked::new((-0.5, n.max(1) as f64 - 0.5), rows),
            )
            .map_err(e)?;
        // Track 0 on top.
        let name = |v: &f64| {
            let row = v.round();
            if row < 0.0 || row as usize >= n {
                return String::new();
            }
            self.tracks[n - 1 - row as usize].clone()
        };
        let time = |v: &f64| x_ticks.label(*v);
        chart
            .configure_mesh()
            .disable_y_mesh()
            .x_desc(&self.x_label)
            .axis_desc_style(text(DESC_SIZE))
            .label_style(text(TICK_SIZE))
            .x_label_formatter(&time)
            .y_label_formatter(&name)
            .bold_line_style(GRID)
            .light_line_style(TRANSPARENT)
            .draw()
            .map_err(e)?;

        // Every other row shaded, so a bar's row is easy to follow to its name.
        let y_of = |track: usize| (n - 1 - track) as f64;
        chart
            .draw_series((0..n).filter(|t| t % 2 == 1).map(|t| {
                let y = y_of(t);
                Rectangle::new(
                    [(t0, y - 0.5), (t1, y + 0.5)],
                    RGBColor(243, 243, 243).filled(),
                )
            }))
            .map_err(e)?;

        let (xs, ys) = chart.plotting_area().get_pixel_range();
        let columns = (xs.end - xs.start).max(1) as usize;
        let index: HashMap<&str, usize> = categories
            .iter()
            .enumerate()
            .map(|(i, (name, _))| (*name, i))
            .collect();
        let raster = Raster::of(&self.spans, n, categories.len(), columns, (t0, t1), &index);
        let half = (f64::from(self.row()) * BAR / 2.0).round().max(1.0) as i32;
        for track in 0..n {
            let (_, cy) = chart.backend_coord(&(t0, y_of(track)));
            for (a, b, c) in raster.runs(track) {
                let fill = colour(categories[c].1).filled();
                root.draw(&Rectangle::new(
                    [
                        (xs.start + a as i32, cy - half),
                        (xs.start + b as i32, cy + half),
                    ],
                    fill,
                ))
                .map_err(e)?;
            }
        }

        legend.draw(root, (xs.end + 15, ys.start))
    }
}

/// How much of each one-pixel column of each row each category covers, in columns.
struct Raster {
    categories: usize,
    columns: usize,
    /// Indexed by `(track * categories + category) * columns + column`.
    cover: Vec<f64>,
}

impl Raster {
    /// Returns the coverage of `columns` columns spanning the time range `(t0, t1)`.
    fn of(
        spans: &[GanttSpan],
        tracks: usize,
        categories: usize,
        columns: usize,
        (t0, t1): (f64, f64),
        index: &HashMap<&str, usize>,
    ) -> Self {
        let mut cover = vec![0.0; tracks * categories * columns];
        // Columns fully covered, as differences: +1 where a run of them starts, -1 past its end.
        let mut full = vec![0.0; tracks * categories * (columns + 1)];
        let scale = columns as f64 / (t1 - t0);
        for s in spans {
            if !(s.start.is_finite() && s.end.is_finite()) {
                continue;
            }
            let Some(&c) = index.get(s.category.as_str()) else {
                continue;
            };
            let row = s.track * categories + c;
            let (lo, hi) = (s.start.min(s.end), s.start.max(s.end));
            let u0 = ((lo - t0) * scale).clamp(0.0, columns as f64);
            let u1 = ((hi - t0) * scale).clamp(0.0, columns as f64);
            let a = (u0.floor() as usize).min(columns - 1);
            let b = (u1.floor() as usize).min(columns - 1);
            let cover = &mut cover[row * columns..(row + 1) * columns];
            if a == b {
                // A zero-length span still marks its column, faintly.
                cover[a] += (u1 - u0).max(1e-6);
            } else {
                cover[a] += a as f64 + 1.0 - u0;
                cover[b] += u1 - b as f64;
                let full = &mut full[row * (columns + 1)..(row + 1) * (columns + 1)];
                full[a + 1] += 1.0;
                full[b] -= 1.0;
            }
        }
        for row in 0..tracks * categories {
            let mut run = 0.0;
            for col in 0..columns {
                run += full[row * (columns + 1) + col];
                cover[row * columns + col] += run;
            }
        }
        Self {
            categories,
            columns,
            cover,
        }
    }

    /// Returns a track's runs of columns `[a, b)` of one main category each.
    fn runs(&self, track: usize) -> Vec<(usize, usize, usize)> {
        let mut out: Vec<(usize, usize, usize)> = Vec::new();
        for col in 0..self.columns {
            let main = (0..self.categories)
                .map(|c| {
                    (
                        c,
                        self.cover[(track * self.categories + c) * self.columns + col],
                    )
                })
                .filter(|(_, v)| *v > 0.0)
                .max_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(c, _)| c);
            let Some(c) = main else { continue };
            match out.last_mut() {
                Some(last) if last.1 == col && last.2 == c => last.1 = col + 1,
                _ => out.push((col, col + 1, c)),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use std::time::Instant;

    use super::*;
    use crate::plot::test_support::{assert_written, sample_dir};

    /// A timeline of `jobs` spans over `devices` devices and their channels.
    fn timeline(jobs: usize, devices: usize) -> Vec<Span> {
        let mut spans = Vec::with_capacity(jobs);
        let mut clock = vec![0.0f64; devices];
        let mut state = 12345u64;
        for j in 0..jobs {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let d = (state >> 33) as usize % devices;
            let length = 1e-4 + ((state >> 13) % 1000) as f64 * 2e-6;
            let (category, name) = match j % 5 {
                0 | 1 => ("RayIntersect", "RayIntersect b3"),
                2 => ("ShadowRayIntersect", "ShadowRayIntersect b1"),
                3 => ("block", "block b3"),
                _ => ("rays", "rays"),
            };
            let track = if category == "block" || category == "rays" {
                format!("pcie{d}")
            } else {
                format!("gpu{d}")
            };
            let start = clock[d] + if j % 7 == 0 { length } else { 0.0 };
            clock[d] = start + length;
            spans.push(Span {
                track,
                name: name.into(),
                category: category.into(),
                start_s: start,
                end_s: start + length,
            });
        }
        spans
    }

    fn tracks(devices: usize) -> Vec<String> {
        (0..devices)
            .map(|d| format!("gpu{d}"))
            .chain((0..devices).map(|d| format!("pcie{d}")))
            .collect()
    }

    #[test]
    fn gantt_charts_write_svg_and_png_with_every_label() {
        let dir = tempfile::tempdir().unwrap();
        let spans = timeline(400, 3);
        let gantt = Gantt::from_spans("GMB on workstation", tracks(3), &spans);
        let paths = write_gantt(&gantt, &dir.path().join("gantt")).unwrap();
        assert_written(
            &paths,
            &[
                "GMB on workstation",
                "simulated time (s)",
                "gpu0",
                "pcie2",
                "RayIntersect",
                "ShadowRayIntersect",
                "block",
                "rays",
            ],
        );
        if let Some(samples) = sample_dir() {
            write_gantt(&gantt, &samples.join("gantt")).unwrap();
        }
    }

    #[test]
    fn a_hundred_thousand_spans_write_quickly() {
        let dir = tempfile::tempdir().unwrap();
        let spans = timeline(100_000, 15);
        let gantt = Gantt::from_spans("100 000 spans", tracks(15), &spans);
        assert_eq!(gantt.tracks.len(), 30);
        let started = Instant::now();
        let paths = write_gantt(&gantt, &dir.path().join("big")).unwrap();
        let took = started.elapsed();
        assert!(took.as_secs_f64() < 3.0, "took {took:?}");
        assert_written(&paths, &["gpu14", "pcie14"]);
        let svg = std::fs::metadata(&paths[0]).unwrap().len();
        assert!(svg < 4_000_000, "the SVG has {svg} bytes");
        if let Some(samples) = sample_dir() {
            write_gantt(&gantt, &samples.join("gantt-big")).unwrap();
        }
    }

    #[test]
    fn unknown_tracks_get_rows_and_bad_tracks_are_output_errors() {
        let spans = timeline(20, 2);
        let gantt = Gantt::from_spans("t", vec!["gpu1".into()], &spans);
        assert_eq!(gantt.tracks[0], "gpu1");
        assert!(gantt.tracks.contains(&"pcie0".to_string()));
        assert_eq!(gantt.spans.len(), 20);
        let mut bad = gantt.clone();
        bad.spans[0].track = 99;
        let dir = tempfile::tempdir().unwrap();
        let err = write_gantt(&bad, &dir.path().join("bad")).unwrap_err();
        assert!(matches!(err, HarnessError::Output { .. }), "{err}");
        let err = write_gantt(&gantt, Path::new("/nonexistent-plot-dir/g")).unwrap_err();
        assert!(matches!(err, HarnessError::Output { .. }), "{err}");
    }

    #[test]
    fn columns_take_the_main_category() {
        let spans = [
            GanttSpan {
                track: 0,
                start: 0.0,
                end: 0.6,
                category: "a".into(),
            },
            GanttSpan {
                track: 0,
                start: 0.6,
                end: 1.0,
                category: "b".into(),
            },
            GanttSpan {
                track: 0,
                start: 2.5,
                end: 2.5,
                category: "b".into(),
            },
        ];
        let index: HashMap<&str, usize> = [("a", 0), ("b", 1)].into_iter().collect();
        let raster = Raster::of(&spans, 1, 2, 4, (0.0, 4.0), &index);
        // Column 0 is mostly a; column 2 holds a zero-length span.
        assert_eq!(raster.runs(0), vec![(0, 1, 0), (2, 3, 1)]);
        let raster = Raster::of(&spans, 1, 2, 40, (0.0, 4.0), &index);
        assert_eq!(raster.runs(0), vec![(0, 6, 0), (6, 10, 1), (25, 26, 1)]);
    }
}
