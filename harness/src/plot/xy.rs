//! The frame line and bar charts share: the title, both axes with their ticks and labels, and
//! a legend where it hides no data (in a free corner, else above the data in added headroom,
//! else beside the plot); the chart draws its data into it.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::legend::{Corner, INSET, Legend, free_corner};
use super::style::{DESC_SIZE, GRID, TICK_SIZE, TITLE_SIZE, text, text_size};
use super::ticks::{Linear, Ticked};

/// Size of a line or bar chart in pixels.
pub(super) const SIZE: (u32, u32) = (900, 600);
/// Space around the chart, in pixels.
const MARGIN: i32 = 15;
/// The largest share of the plot height a legend may take above the data.
const MAX_HEADROOM: f64 = 0.45;

/// The coordinates both charts draw in: x and y as `f64` with the ticks chosen here.
pub(super) type Coord = Cartesian2d<Ticked, Ticked>;

/// The chart the data is drawn into.
pub(super) type Chart<'a, DB> = ChartContext<'a, DB, Coord>;

/// The x axis: its range, ticks and how a tick is labelled.
pub(super) struct XAxis {
    /// The range shown.
    pub range: (f64, f64),
    /// The tick positions.
    pub ticks: Vec<f64>,
    /// A tick's label.
    pub label: Box<dyn Fn(f64) -> String>,
}

/// Everything but the data.
pub(super) struct Frame<'c> {
    /// The title.
    pub title: &'c str,
    /// The x axis' description.
    pub x_label: &'c str,
    /// The y axis' description.
    pub y_label: &'c str,
    /// The x axis.
    pub x: XAxis,
    /// Whether vertical grid lines mark the x ticks.
    pub x_grid: bool,
    /// The y range the data needs.
    pub y: (f64, f64),
    /// The legend.
    pub legend: Legend,
    /// What the legend should not hide, `[x0, y0, x1, y1]` in data coordinates.
    pub obstacles: Vec<[f64; 4]>,
}

/// Where the legend goes.
enum Placement {
    Inside(Corner),
    Beside,
}

/// Draws the frame, then the data with `data`, then the legend.
pub(super) fn draw<DB, F>(
    root: &DrawingArea<DB, Shift>,
    frame: &Frame,
    data: F,
) -> Result<(), String>
where
    DB: DrawingBackend,
    F: FnOnce(&mut Chart<'_, DB>, &DrawingArea<DB, Shift>) -> Result<(), String>,
{
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (width, height) = root.dim_in_pixel();
    let (width, height) = (width as i32, height as i32);
    let title_h = if frame.title.is_empty() {
        0
    } else {
        text_size(root, frame.title, TITLE_SIZE)?.1 as i32 + 10
    };

    // The x tick labels: turned upright when they would overlap.
    let x_labels: Vec<String> = frame.x.ticks.iter().map(|t| (frame.x.label)(*t)).collect();
    let mut x_label_w = 0;
    for l in x_labels.iter().filter(|l| !l.is_empty()) {
        x_label_w = x_label_w.max(text_size(root, l, TICK_SIZE)?.0 as i32);
    }
    let y_area = |ticks: &Linear| -> Result<i32, String> {
        let mut w = 0;
        for t in &ticks.values {
            w = w.max(text_size(root, &ticks.label(*t), TICK_SIZE)?.0 as i32);
        }
        Ok(w + DESC_SIZE as i32 + 25)
    };
    let mut right = MARGIN + 10;
    // The plot width before the legend's placement is known (it may narrow it).
    let first_plot_w = (width - MARGIN - right - y_area(&Linear::new(frame.y, 8))?).max(50);
    let (x_lo, x_hi) = frame.x.range;
    let spacing = frame
        .x
        .ticks
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(f64::INFINITY, f64::min)
        / (x_hi - x_lo)
        * f64::from(first_plot_w);
    let upright = f64::from(x_label_w + 12) > spacing;
    let x_area = if upright {
        x_label_w + DESC_SIZE as i32 + 24
    } else {
        TICK_SIZE as i32 + DESC_SIZE as i32 + 22
    };
    let plot_h = (height - 2 * MARGIN - title_h - x_area).max(50);

    // The legend: in a free corner, else above the data, else beside the plot.
    let legend_size = frame.legend.size(root)?;
    let covers = (
        f64::from(legend_size.0 + INSET + 4) / f64::from(first_plot_w),
        f64::from(legend_size.1 + INSET + 4) / f64::from(plot_h),
    );
    let (y_lo, y_hi) = frame.y;
    let obstacles: Vec<[f64; 4]> = frame
        .obstacles
        .iter()
        .map(|o| {
            [
                (o[0] - x_lo) / (x_hi - x_lo),
                (o[1] - y_lo) / (y_hi - y_lo),
                (o[2] - x_lo) / (x_hi - x_lo),
                (o[3] - y_lo) / (y_hi - y_lo),
            ]
        })
        .collect();
    let (placement, y_range) = if frame.legend.entries.is_empty() {
        (Placement::Inside(Corner::UpperRight), frame.y)
    } else if let Some(corner) = free_corner(covers, &obstacles) {
        (Placement::Inside(corner), frame.y)
    } else if covers.1 <= MAX_HEADROOM {
        let top = y_lo + (y_hi - y_lo) / (1.0 - covers.1 - 0.02);
        (Placement::Inside(Corner::UpperRight), (y_lo, top))
    } else {
        right += legend_size.0 + 15;
        (Placement::Beside, frame.y)
    };
    let y_ticks = Linear::new(y_range, 8);

    let mut builder = ChartBuilder::on(root);
    builder
        .margin(MARGIN)
        .margin_right(right)
        .x_label_area_size(x_area)
        .y_label_area_size(y_area(&y_ticks)?);
    if !frame.title.is_empty() {
        builder.caption(frame.title, text(TITLE_SIZE));
    }
    let mut chart = builder
        .build_cartesian_2d(
            Ticked::new((x_lo, x_hi), frame.x.ticks.clone()),
            Ticked::new(y_range, y_ticks.values.clone()),
        )
        .map_err(e)?;
    let x_formatter = |v: &f64| {
        if upright {
            String::new()
        } else {
            (frame.x.label)(*v)
        }
    };
    let y_formatter = |v: &f64| y_ticks.label(*v);
    let mut mesh = chart.configure_mesh();
    if !frame.x_grid {
        mesh.disable_x_mesh();
    }
    mesh.x_desc(frame.x_label)
        .y_desc(frame.y_label)
        .axis_desc_style(text(DESC_SIZE))
        .label_style(text(TICK_SIZE))
        .x_label_formatter(&x_formatter)
        .y_label_formatter(&y_formatter)
        .bold_line_style(GRID)
        .light_line_style(TRANSPARENT)
        .draw()
        .map_err(e)?;
    let (xs, ys) = chart.plotting_area().get_pixel_range();
    if upright {
        // Read bottom to top, ending just below the axis under the tick.
        let style = text(TICK_SIZE)
            .transform(FontTransform::Rotate270)
            .pos(Pos::new(HPos::Right, VPos::Center));
        for (t, label) in frame.x.ticks.iter().zip(&x_labels) {
            let (px, _) = chart.backend_coord(&(*t, y_range.0));
            root.draw_text(label, &style, (px, ys.end + 10))
                .map_err(e)?;
        }
    }

    data(&mut chart, root)?;

    let origin = match placement {
        Placement::Inside(corner) => corner.origin((xs, ys), legend_size),
        Placement::Beside => (xs.end + 15, ys.start),
    };
    frame.legend.draw(root, origin)
}
