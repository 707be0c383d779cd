//! The frame line and bar charts share: the title, plotters' axes, and plotters' legend where
//! it hides no data (in a free corner, else above the data in added headroom, else beside the
//! plot); the chart draws its data into it. Plotters draws a legend inside a chart's plot area
//! only, so the legend is a chart of its own, the size of its box, where it goes.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::style::{DESC_SIZE, GRID, TICK_SIZE, TITLE_SIZE, marker, name_at, text, tick_label};

/// Size of a line or bar chart in pixels.
pub(super) const SIZE: (u32, u32) = (900, 600);
/// Width of a legend entry's glyph, in pixels.
pub(super) const GLYPH: i32 = 30;
/// Space around the chart, in pixels.
const MARGIN: u32 = 15;
/// Height of the x axis' tick labels and description, in pixels.
const X_AREA: u32 = TICK_SIZE + DESC_SIZE + 22;
/// Ticks asked of plotters on the y axis.
const Y_TICKS: usize = 8;
/// Space between the legend and the plot area's edge, in pixels.
const INSET: i32 = 10;
/// Space the legend keeps from the data, in pixels.
const CLEAR: i32 = 6;
/// Space between the legend's box and its entries, in pixels (plotters' default).
const PAD: i32 = 10;
/// The largest share of the plot height a legend may take above the data.
const MAX_HEADROOM: f64 = 0.45;

/// The chart the data is drawn into: x as the chart chose, y linear.
pub(super) type Chart<'a, DB, X> = ChartContext<'a, DB, Cartesian2d<X, RangedCoordf64>>;

/// What the legend should not hide, in data coordinates.
#[derive(Clone, Copy, Debug)]
pub(super) enum Obstacle {
    /// The rectangle between two corners (a marker, an error bar, a bar).
    Area((f64, f64), (f64, f64)),
    /// The straight line between two points.
    Line((f64, f64), (f64, f64)),
}

/// How a legend entry shows its series.
#[derive(Clone, Copy, Debug)]
pub(super) enum Glyph {
    /// The `i`th series' marker in its colour.
    Marker(usize, RGBColor),
    /// A line.
    Line(RGBColor),
    /// A filled square.
    Swatch(RGBColor),
}

impl Glyph {
    /// Returns the glyph with its left middle at pixel `(x, y)`.
    fn at<'a, DB: DrawingBackend>(self, (x, y): (i32, i32)) -> DynElement<'a, DB, (i32, i32)> {
        match self {
            Glyph::Marker(i, c) => marker(i, (x + GLYPH / 2, y), c),
            Glyph::Line(c) => {
                PathElement::new([(x, y), (x + GLYPH, y)], c.stroke_width(2)).into_dyn()
            }
            Glyph::Swatch(c) => {
                Rectangle::new([(x + 6, y - 7), (x + GLYPH - 6, y + 7)], c.filled()).into_dyn()
            }
        }
    }
}

/// Everything but the data.
pub(super) struct Frame<'c> {
    /// The title.
    pub title: &'c str,
    /// The x axis' description.
    pub x_label: &'c str,
    /// The y axis' description.
    pub y_label: &'c str,
    /// On a categorical x axis, the name at each index; numbers otherwise.
    pub x_names: Option<&'c [String]>,
    /// Whether vertical grid lines mark the x ticks.
    pub x_grid: bool,
    /// The y range the data needs.
    pub y: Range<f64>,
    /// The legend's entries, top to bottom.
    pub legend: Vec<(&'c str, Glyph)>,
    /// What the legend should not hide.
    pub obstacles: Vec<Obstacle>,
}

/// Draws the frame on a white `root`, then the data with `data` (given the chart on an x axis
/// from `x`, and `root` for what it draws in pixels), then the legend.
pub(super) fn draw<'a, DB, X, F>(
    root: &DrawingArea<DB, Shift>,
    frame: &Frame,
    x: impl Fn() -> X,
    data: F,
) -> Result<(), String>
where
    DB: DrawingBackend + 'a,
    X: Ranged<ValueType = f64> + ValueFormatter<f64>,
    F: FnOnce(&mut Chart<'a, DB, X>, &DrawingArea<DB, Shift>) -> Result<(), String>,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let m = MARGIN as i32;
    let area = root.margin(m, m, m, 0);
    let area = if frame.title.is_empty() {
        area
    } else {
        area.titled(frame.title, text(TITLE_SIZE)).map_err(e)?
    };
    let width = |s: &str| -> Result<i32, String> {
        Ok(area.estimate_text_size(s, &text(TICK_SIZE)).map_err(e)?.0 as i32)
    };
    let build = |y: Range<f64>, x_area: u32, right: u32| -> Result<Chart<'a, DB, X>, String> {
        let ticks = RangedCoordf64::from(y.clone()).key_points(Y_TICKS);
        let label = tick_label(&ticks);
        let mut y_area = 0;
        for tick in &ticks {
            y_area = y_area.max(width(&label(tick))?);
        }
        ChartBuilder::on(&area)
            .margin_right(right)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area as u32 + DESC_SIZE + 25)
            .build_cartesian_2d(x(), y)
            .map_err(e)
    };

    // Names turn upright when they would overlap.
    let probe = build(frame.y.clone(), X_AREA, MARGIN)?;
    let mut x_area = X_AREA;
    let mut upright = false;
    if let Some(names) = frame.x_names {
        let mut widest = 0;
        for name in names {
            widest = widest.max(width(name)?);
        }
        let spacing = probe.backend_coord(&(1.0, 0.0)).0 - probe.backend_coord(&(0.0, 0.0)).0;
        upright = widest + 12 > spacing;
        if upright {
            x_area = widest as u32 + DESC_SIZE + 24;
        }
    }

    // The legend: in a free corner, else above the data, else beside the plot.
    let labels: Vec<&str> = frame.legend.iter().map(|(label, _)| *label).collect();
    let legend = legend_size(&labels)?;
    let probe = build(frame.y.clone(), x_area, MARGIN)?;
    let (plot_w, plot_h) = probe.plotting_area().dim_in_pixel();
    let (y, right, corner) = match legend {
        None => (frame.y.clone(), MARGIN, None),
        Some(size) => match free_corner(size, (plot_w, plot_h), &in_pixels(&probe, frame)) {
            Some(corner) => (frame.y.clone(), MARGIN, Some(corner)),
            None => {
                let cover = f64::from(size.1 + INSET + CLEAR) / f64::from(plot_h);
                let Range { start, end } = frame.y;
                if cover <= MAX_HEADROOM {
                    let top = start + (end - start) / (1.0 - cover);
                    (
                        start..top,
                        MARGIN,
                        Some((plot_w as i32 - INSET - size.0, INSET)),
                    )
                } else {
                    (frame.y.clone(), MARGIN + size.0 as u32 + 15, None)
                }
            }
        },
    };

    let mut chart = build(y.clone(), x_area, right)?;
    let x_ticks = match frame.x_names {
        Some(names) => names.len().max(1),
        None => (chart.plotting_area().dim_in_pixel().0 as usize / 75).clamp(2, 10),
    };
    let x_number = tick_label(&x().key_points(x_ticks));
    let y_number = tick_label(&RangedCoordf64::from(y.clone()).key_points(Y_TICKS));
    let x_formatter = |v: &f64| match frame.x_names {
        Some(_) if upright => String::new(),
        Some(names) => name_at(names, *v),
        None => x_number(v),
    };
    let mut mesh = chart.configure_mesh();
    if !frame.x_grid {
        mesh.disable_x_mesh();
    }
    mesh.x_labels(x_ticks)
        .y_labels(Y_TICKS)
        .x_desc(frame.x_label)
        .y_desc(frame.y_label)
        .axis_desc_style(text(DESC_SIZE))
        .label_style(text(TICK_SIZE))
        .x_label_formatter(&x_formatter)
        .y_label_formatter(&y_number)
        .bold_line_style(GRID)
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(e)?;
    if let (true, Some(names)) = (upright, frame.x_names) {
        // Read bottom to top, ending just below the axis under the tick.
        let style = text(TICK_SIZE)
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Right, VPos::Center));
        let bottom = chart.plotting_area().get_pixel_range().1.end;
        for (i, name) in names.iter().enumerate() {
            let (px, _) = chart.backend_coord(&(i as f64, y.start));
            root.draw_text(name, &style, (px, bottom + 10)).map_err(e)?;
        }
    }

    data(&mut chart, root)?;

    let (xs, ys) = chart.plotting_area().get_pixel_range();
    let (x, y) = corner.map_or((xs.end + 15, ys.start), |(x, y)| {
        (xs.start + x, ys.start + y)
    });
    draw_legend(root, (x, y), &frame.legend)
}

/// Draws plotters' legend of `entries` with its top left corner at pixel `at` of `root`.
pub(super) fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    entries: &[(&str, Glyph)],
) -> Result<(), String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let labels: Vec<&str> = entries.iter().map(|(label, _)| *label).collect();
    let Some((w, h)) = legend_size(&labels)? else {
        return Ok(());
    };
    let area = root.clone().shrink(at, (w + 1, h + 1));
    let mut chart = ChartBuilder::on(&area)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(e)?;
    for &(label, glyph) in entries {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(e)?
            .label(label)
            .legend(move |p| glyph.at(p));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::Coordinate(0, 0))
        .legend_area_size(GLYPH)
        .margin(PAD)
        .label_font(text(TICK_SIZE))
        .background_style(WHITE)
        .border_style(RGBColor(170, 170, 170))
        .draw()
        .map_err(e)
}

/// Returns the smallest and largest of the values that are finite, if any.
pub(super) fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Returns the extent widened by `frac` of its width on each side; a single value gets a
/// unit-sized range around it, no value `(0, 1)`.
pub(super) fn padded(extent: Option<(f64, f64)>, frac: f64) -> (f64, f64) {
    match extent {
        None => (0.0, 1.0),
        Some((lo, hi)) if hi - lo <= f64::EPSILON * hi.abs().max(lo.abs()).max(1.0) => {
            let half = (lo.abs() * 0.1).max(0.5);
            (lo - half, hi + half)
        }
        Some((lo, hi)) => ((lo - (hi - lo) * frac), hi + (hi - lo) * frac),
    }
}

/// Returns the y range of values: from 0 when they are not negative and 0 is not far below
/// them, with a little room above the highest.
pub(super) fn y_range(extent: Option<(f64, f64)>) -> Range<f64> {
    match extent {
        Some((lo, hi)) if lo >= 0.0 && lo <= 0.5 * hi => 0.0..hi * 1.05,
        _ => {
            let (lo, hi) = padded(extent, 0.05);
            lo..hi
        }
    }
}

/// Returns the size in pixels of the legend plotters draws for `labels`; `None` without any.
pub(super) fn legend_size(labels: &[&str]) -> Result<Option<(i32, i32)>, String> {
    if labels.is_empty() {
        return Ok(None);
    }
    let mut lines = MultiLineText::<(i32, i32), &str>::new((0, 0), text(TICK_SIZE));
    for label in labels {
        lines.push_line(*label);
    }
    let (w, h) = lines.estimate_dimension().map_err(|e| e.to_string())?;
    Ok(Some((w + GLYPH + 2 * PAD, h + 2 * PAD)))
}

/// Returns the obstacles as rectangles `[x0, y0, x1, y1]` of pixels of the plot area; a line
/// as small squares along it.
fn in_pixels<DB: DrawingBackend, X: Ranged<ValueType = f64>>(
    chart: &Chart<'_, DB, X>,
    frame: &Frame,
) -> Vec<[i32; 4]> {
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    let px = |p: &(f64, f64)| {
        let (x, y) = chart.backend_coord(p);
        (x - xs.start, y - ys.start)
    };
    let rect = |(ax, ay): (i32, i32), (bx, by): (i32, i32)| {
        [ax.min(bx), ay.min(by), ax.max(bx), ay.max(by)]
    };
    let mut out = Vec::new();
    for o in &frame.obstacles {
        match o {
            Obstacle::Area(a, b) => out.push(rect(px(a), px(b))),
            Obstacle::Line(a, b) => {
                let (a, b) = (px(a), px(b));
                let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) / 4).max(1);
                out.extend((0..=steps).map(|k| {
                    let p = (a.0 + (b.0 - a.0) * k / steps, a.1 + (b.1 - a.1) * k / steps);
                    rect(p, p)
                }));
            }
        }
    }
    out
}

/// Returns the top left pixel, in the plot area of `plot` pixels, of the first corner (upper
/// right, upper left, lower right, lower left) where a legend of `size` keeps clear of every
/// obstacle (pixel rectangles `[x0, y0, x1, y1]` of the plot area).
fn free_corner((w, h): (i32, i32), plot: (u32, u32), obstacles: &[[i32; 4]]) -> Option<(i32, i32)> {
    let (right, bottom) = (plot.0 as i32 - INSET - w, plot.1 as i32 - INSET - h);
    if right < INSET || bottom < INSET {
        return None;
    }
    [
        (right, INSET),
        (INSET, INSET),
        (right, bottom),
        (INSET, bottom),
    ]
    .into_iter()
    .find(|&(x, y)| {
        !obstacles.iter().any(|o| {
            o[0] <= x + w + CLEAR && x - CLEAR <= o[2] && o[1] <= y + h + CLEAR && y - CLEAR <= o[3]
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_legend_avoids_the_data() {
        // A rising line on a 400 x 300 plot: the upper right and lower left are taken.
        let line: Vec<[i32; 4]> = (0..=100)
            .map(|i| [4 * i, 300 - 3 * i, 4 * i, 300 - 3 * i])
            .collect();
        assert_eq!(
            free_corner((120, 80), (400, 300), &line),
            Some((INSET, INSET))
        );
        // Data everywhere, or a legend too big for the plot: no corner.
        let full = [[0, 0, 400, 300]];
        assert_eq!(free_corner((120, 80), (400, 300), &full), None);
        assert_eq!(free_corner((500, 80), (400, 300), &[]), None);
    }

    #[test]
    fn ranges_start_at_zero_for_positive_values() {
        assert_eq!(y_range(Some((1.0, 10.0))), 0.0..10.5);
        assert!(y_range(Some((9.0, 10.0))).start > 8.0);
        assert_eq!(y_range(None), 0.0..1.0);
        let (lo, hi) = padded(Some((3.0, 3.0)), 0.05);
        assert!(lo < 3.0 && hi > 3.0);
    }
}
