//! The frame line and bar charts share: the title, plotters' axes, and plotters' legend where
//! it hides no data (in a free corner, else above the data in added headroom, else beside the
//! plot); the chart draws its data into it. Plotters draws a legend inside a chart's plot area
//! only, so the legend is a chart of its own, the size of its box, where it goes.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::element::{Drawable, PointCollection};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters_backend::DrawingErrorKind;

use super::style::{DESC_SIZE, GRID, TICK_SIZE, TITLE_SIZE, marker, name_at, text, tick_label};

/// Size of a line or bar chart in pixels.
pub(super) const SIZE: (u32, u32) = (900, 600);
/// Width of a legend entry's glyph, in pixels.
const GLYPH: i32 = 30;
/// Space between a legend entry's glyph and its label, in pixels.
const GAP: i32 = 6;
/// Space around the chart, in pixels.
pub(super) const MARGIN: u32 = 15;
/// Height of the x axis' tick labels and description, in pixels.
pub(super) const X_AREA: u32 = TICK_SIZE + DESC_SIZE + 22;
/// Ticks asked of plotters on the y axis.
const Y_TICKS: usize = 8;
/// Space between the legend and the plot area's edge, in pixels.
const INSET: i32 = 10;
/// Space the legend keeps from the data, in pixels.
const CLEAR: i32 = 6;
/// Space between the legend's box and its entries, in pixels (plotters' default).
const PAD: i32 = 10;
/// Space between the plot area and a legend beside it, in pixels.
pub(super) const BESIDE: i32 = 15;
/// The largest share of the plot height a legend may take above the data.
const MAX_HEADROOM: f64 = 0.45;

/// The chart the data is drawn into: x as the chart chose, y linear.
pub(super) type Chart<'a, DB, X> = ChartContext<'a, DB, Cartesian2d<X, RangedCoordf64>>;

/// What the legend should not hide: the rectangle between two corners in data coordinates
/// (a marker, an error bar, a bar, a point along a line).
pub(super) type Obstacle = ((f64, f64), (f64, f64));

/// How a legend entry shows its series: in its colour, a line, a marker, both, or neither (a
/// filled square: a bar, a span).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Glyph {
    /// The series' colour.
    pub colour: RGBColor,
    /// Whether a line goes through the glyph.
    pub line: bool,
    /// The palette entry whose marker the glyph shows, if any.
    pub marker: Option<usize>,
}

impl Glyph {
    /// Returns the filled square of a colour.
    pub(super) fn swatch(colour: RGBColor) -> Self {
        let (line, marker) = (false, None);
        Glyph {
            colour,
            line,
            marker,
        }
    }
}

/// A legend entry's glyph with its left middle at a pixel. It draws itself with the backend's
/// primitives: plotters' composed elements (`EmptyElement::at(p) + ...`) need a backend that
/// lives for `'static`, and ours borrow the buffers they draw into.
struct Placed(Glyph, (i32, i32));

impl<'a> PointCollection<'a, (i32, i32)> for &'a Placed {
    type Point = &'a (i32, i32);
    type IntoIter = [&'a (i32, i32); 1];
    fn point_iter(self) -> Self::IntoIter {
        [&self.1]
    }
}

impl<DB: DrawingBackend> Drawable<DB> for Placed {
    fn draw<I: Iterator<Item = (i32, i32)>>(
        &self,
        mut at: I,
        backend: &mut DB,
        parent: (u32, u32),
    ) -> Result<(), DrawingErrorKind<DB::ErrorType>> {
        let Some((x, y)) = at.next() else {
            return Ok(());
        };
        let Glyph {
            colour,
            line,
            marker: mark,
        } = self.0;
        if !line && mark.is_none() {
            return backend.draw_rect((x + 6, y - 7), (x + GLYPH - 6, y + 7), &colour, true);
        }
        if line {
            backend.draw_path([(x, y), (x + GLYPH, y)], &colour.stroke_width(2))?;
        }
        if let Some(i) = mark {
            let m = marker::<DB>(i, (x + GLYPH / 2, y), colour);
            m.draw((&m).point_iter().iter().copied(), backend, parent)?;
        }
        Ok(())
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

/// Where the legend goes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Place {
    /// In a corner of the plot area, `(left, bottom)`.
    Corner(bool, bool),
    /// In the upper right corner, above the data, taking this share of the plot's height.
    Headroom(f64),
    /// Right of the plot area.
    Beside,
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
    let mut area = root.margin(m, m, m, 0);
    if !frame.title.is_empty() {
        let style = fitted_title(&area, frame.title)?;
        area = area.titled(frame.title, style).map_err(e)?;
    }
    let y_ticks = |y: &Range<f64>| RangedCoordf64::from(y.clone()).key_points(Y_TICKS);
    let build = |y: Range<f64>, x_area: u32, right: u32| -> Result<Chart<'a, DB, X>, String> {
        let label = tick_label(&y_ticks(&y));
        let y_area = widest(&area, y_ticks(&y).iter().map(label))?;
        ChartBuilder::on(&area)
            .margin_right(right)
            .x_label_area_size(x_area)
            .y_label_area_size(y_area + DESC_SIZE + 25)
            .build_cartesian_2d(x(), y)
            .map_err(e)
    };

    // Names turn upright when they would overlap.
    let probe = build(frame.y.clone(), X_AREA, MARGIN)?;
    let names = frame.x_names.unwrap_or_default();
    let spacing = probe.backend_coord(&(1.0, 0.0)).0 - probe.backend_coord(&(0.0, 0.0)).0;
    let widest_name = widest(&area, names)?;
    let upright = !names.is_empty() && widest_name as i32 + 12 > spacing;
    let x_area = if upright {
        widest_name + DESC_SIZE + 24
    } else {
        X_AREA
    };

    let labels: Vec<&str> = frame.legend.iter().map(|(label, _)| *label).collect();
    let legend = legend_size(&labels)?;
    let probe = build(frame.y.clone(), x_area, MARGIN)?;
    let (plot_w, plot_h) = probe.plotting_area().dim_in_pixel();
    let place = legend.map(|size| {
        let plot = (plot_w as i32, plot_h as i32);
        place(size, plot, &in_pixels(&probe, frame))
    });
    let Range { start, end } = frame.y;
    let (y, right) = match (place, legend) {
        (Some(Place::Headroom(cover)), _) => (start..start + (end - start) / (1.0 - cover), MARGIN),
        (Some(Place::Beside), Some((w, _))) => (frame.y.clone(), MARGIN + (w + BESIDE) as u32),
        _ => (frame.y.clone(), MARGIN),
    };

    let mut chart = build(y.clone(), x_area, right)?;
    let x_ticks = match frame.x_names {
        Some(names) => names.len().max(1),
        None => (chart.plotting_area().dim_in_pixel().0 as usize / 75).clamp(2, 10),
    };
    let x_number = tick_label(&x().key_points(x_ticks));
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
        .y_label_formatter(&tick_label(&y_ticks(&y)))
        .bold_line_style(GRID)
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(e)?;
    if upright {
        // Read bottom to top, ending just below the axis under the tick.
        let style = (text(TICK_SIZE).transform(FontTransform::Rotate270))
            .pos(Pos::new(HPos::Right, VPos::Center));
        let bottom = chart.plotting_area().get_pixel_range().1.end;
        for (i, name) in names.iter().enumerate() {
            let (px, _) = chart.backend_coord(&(i as f64, y.start));
            root.draw_text(name, &style, (px, bottom + 10)).map_err(e)?;
        }
    }

    data(&mut chart, root)?;

    let (Some(place), Some(size)) = (place, legend) else {
        return Ok(());
    };
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    let plot = (xs.end - xs.start, ys.end - ys.start);
    let (x, y) = match place {
        Place::Corner(left, bottom) => corner_at((left, bottom), size, plot),
        Place::Headroom(_) => corner_at((false, false), size, plot),
        Place::Beside => (plot.0 + BESIDE, 0),
    };
    draw_legend(root, (xs.start + x, ys.start + y), &frame.legend)
}

/// Returns the title style in the largest size, from the usual one down, at which the title
/// fits the area's width (shrunk no further than a legible least).
pub(super) fn fitted_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<TextStyle<'static>, String> {
    let room = area.dim_in_pixel().0;
    let mut size = TITLE_SIZE;
    loop {
        let style = text(size);
        let (w, _) = area
            .estimate_text_size(title, &style)
            .map_err(|e| e.to_string())?;
        if w <= room || size <= MIN_TITLE_SIZE {
            return Ok(style);
        }
        size -= 1;
    }
}

/// The least size a title is shrunk to.
const MIN_TITLE_SIZE: u32 = 12;

/// Returns the width in pixels of the widest of `texts` in tick labels' style.
pub(super) fn widest<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    texts: impl IntoIterator<Item = impl AsRef<str>>,
) -> Result<u32, String> {
    let mut widest = 0;
    for t in texts {
        let (w, _) =
            (area.estimate_text_size(t.as_ref(), &text(TICK_SIZE))).map_err(|e| e.to_string())?;
        widest = widest.max(w);
    }
    Ok(widest)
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
            .legend(move |p| Placed(glyph, p));
    }
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::Coordinate(0, 0))
        .legend_area_size(GLYPH + GAP)
        .margin(PAD)
        .label_font(text(TICK_SIZE))
        .background_style(WHITE)
        .border_style(RGBColor(170, 170, 170))
        .draw()
        .map_err(e)
}

/// Returns the size in pixels of the legend plotters draws for `labels`; `None` without any.
pub(super) fn legend_size(labels: &[&str]) -> Result<Option<(i32, i32)>, String> {
    if labels.is_empty() {
        return Ok(None);
    }
    let mut lines = MultiLineText::<(i32, i32), &str>::new((0, 0), text(TICK_SIZE));
    labels.iter().for_each(|label| lines.push_line(*label));
    let (w, h) = lines.estimate_dimension().map_err(|e| e.to_string())?;
    Ok(Some((w + GLYPH + GAP + 2 * PAD, h + 2 * PAD)))
}

/// Returns the smallest and largest of the values that are finite, if any.
pub(super) fn extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let finite = values.into_iter().filter(|v| v.is_finite());
    finite.fold(None, |acc, v| match acc {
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

/// Returns the obstacles as rectangles `[x0, y0, x1, y1]` of pixels of the plot area.
fn in_pixels<DB: DrawingBackend, X: Ranged<ValueType = f64>>(
    chart: &Chart<'_, DB, X>,
    frame: &Frame,
) -> Vec<[i32; 4]> {
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    let px = |p: &(f64, f64)| {
        let (x, y) = chart.backend_coord(p);
        (x - xs.start, y - ys.start)
    };
    let rect = |((ax, ay), (bx, by)): ((i32, i32), (i32, i32))| {
        [ax.min(bx), ay.min(by), ax.max(bx), ay.max(by)]
    };
    frame
        .obstacles
        .iter()
        .map(|(a, b)| rect((px(a), px(b))))
        .collect()
}

/// Returns the top left pixel, in a plot area of `plot` pixels, of a legend of `size` in a
/// corner `(left, bottom)`.
fn corner_at((left, bottom): (bool, bool), (w, h): (i32, i32), plot: (i32, i32)) -> (i32, i32) {
    let x = if left { INSET } else { plot.0 - INSET - w };
    (x, if bottom { plot.1 - INSET - h } else { INSET })
}

/// Returns where a legend of `size` goes in a plot area of `plot` pixels with the obstacles
/// (pixel rectangles `[x0, y0, x1, y1]`): the first free corner (upper right, upper left,
/// lower right, lower left), else headroom when it takes little of the plot, else beside.
fn place(size: (i32, i32), plot: (i32, i32), obstacles: &[[i32; 4]]) -> Place {
    let ((w, h), fits) = (
        size,
        size.0 + 2 * INSET <= plot.0 && size.1 + 2 * INSET <= plot.1,
    );
    let free = |&(left, bottom): &(bool, bool)| {
        let (x, y) = corner_at((left, bottom), size, plot);
        !obstacles.iter().any(|o| {
            o[0] <= x + w + CLEAR && x - CLEAR <= o[2] && o[1] <= y + h + CLEAR && y - CLEAR <= o[3]
        })
    };
    let corners = [(false, false), (true, false), (false, true), (true, true)];
    let cover = f64::from(h + INSET + CLEAR) / f64::from(plot.1);
    match corners.iter().find(|c| fits && free(c)) {
        Some(&(left, bottom)) => Place::Corner(left, bottom),
        None if cover <= MAX_HEADROOM => Place::Headroom(cover),
        None => Place::Beside,
    }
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
        let plot = (400, 300);
        assert_eq!(place((120, 80), plot, &line), Place::Corner(true, false));
        // Data everywhere: headroom for a short legend, beside the plot for a tall one.
        let full = [[0, 0, 400, 300]];
        assert!(matches!(place((120, 80), plot, &full), Place::Headroom(c) if c < 0.35));
        assert_eq!(place((120, 200), plot, &full), Place::Beside);
        // Too wide for the plot: no corner.
        assert!(matches!(place((500, 80), plot, &[]), Place::Headroom(_)));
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
