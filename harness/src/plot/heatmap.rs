//! Heat maps: panels side by side, each a grid of cells on two categorical axes of its own,
//! every cell coloured by its category (the palette's colours, a legend of the categories) or
//! by a value on a diverging scale around a centre (white at the centre, a legend of sample
//! values), with its text printed in it.

use std::ops::Range;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::frame::{BESIDE, Glyph, MARGIN, draw_legend, fitted_title, legend_size, widest};
use super::render::{Figure, write_figure};
use super::style::{DESC_SIZE, GRID, TICK_SIZE, colour, text};
use crate::error::HarnessError;

/// Width of one panel in pixels.
const PANEL: u32 = 380;
/// Height of the figure in pixels.
const HEIGHT: u32 = 560;
/// Room beside the panels for the y names and the legend, in pixels.
const ROOM: u32 = 420;
/// Lines of an x name (a name's lines are split at `\n`).
const X_LINES: u32 = 2;
/// Share of a cell's width and height its rectangle takes.
const FILL: f64 = 0.94;
/// The colour below the centre of a diverging scale (ColorBrewer RdBu's blue).
const BELOW: RGBColor = RGBColor(33, 102, 172);
/// The colour above it (RdBu's red).
const ABOVE: RGBColor = RGBColor(178, 24, 43);

/// A heat map of one or more panels.
#[derive(Clone, Debug, PartialEq)]
pub struct HeatMap {
    /// Drawn above the panels.
    pub title: String,
    /// The x axis' description, once under the panels.
    pub x_label: String,
    /// The y axis' description, left of the first panel.
    pub y_label: String,
    /// The panels, left to right.
    pub panels: Vec<Panel>,
    /// How a cell's value becomes its colour.
    pub shade: Shade,
}

/// One panel: its title, its axes' names and its cells.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    /// Drawn above the panel.
    pub title: String,
    /// The names of the columns, left to right (lines split at `\n`).
    pub x_names: Vec<String>,
    /// The names of the rows, bottom to top.
    pub y_names: Vec<String>,
    /// The cells; a position with no cell is left blank.
    pub cells: Vec<HeatCell>,
    /// A point to mark on the panel, if any.
    pub marker: Option<Marker>,
}

/// A point marked on a panel: a ring and its label.
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    /// Its place in column units (0 the first column; between columns where it falls
    /// between them; beyond the edge where it is off the map, then drawn at the edge with an
    /// arrow toward it).
    pub x: f64,
    /// Its place in row units, likewise.
    pub y: f64,
    /// Drawn beside it.
    pub label: String,
}

/// One cell of a panel.
#[derive(Clone, Debug, PartialEq)]
pub struct HeatCell {
    /// Its column.
    pub x: usize,
    /// Its row.
    pub y: usize,
    /// Its value: with [`Shade::Categories`], the index of its category.
    pub value: f64,
    /// Printed in the cell (nothing when empty).
    pub text: String,
}

/// How cells are coloured.
#[derive(Clone, Debug, PartialEq)]
pub enum Shade {
    /// A cell's value is the index of one of these names, drawn in the palette's colour of
    /// that index; the legend names every one.
    Categories(Vec<String>),
    /// A cell's value (positive) on a logarithmic scale: white at `centre`, blue below, red
    /// above, the full colour at the cells' largest distance from the centre.
    Diverging {
        /// The value drawn white.
        centre: f64,
    },
}

/// Writes the heat map as `STEM.svg` and `STEM.png`; returns both paths.
pub fn write_heat_map(map: &HeatMap, stem: &Path) -> Result<Vec<PathBuf>, HarnessError> {
    write_figure(map, stem)
}

impl HeatMap {
    /// Returns the largest |ln(value / centre)| of the cells (a diverging scale's reach),
    /// at least that of 1.05 so that a map of equal values has a scale.
    fn reach(&self, centre: f64) -> f64 {
        let distances = self.panels.iter().flat_map(|p| &p.cells).filter_map(|c| {
            let d = (c.value / centre).ln().abs();
            d.is_finite().then_some(d)
        });
        distances.fold(1.05f64.ln(), f64::max)
    }

    /// Returns the colour of a value, and the legend's entries (label and colour).
    fn palette(&self) -> (impl Fn(f64) -> RGBColor + '_, Vec<(String, RGBColor)>) {
        let (centre, reach) = match &self.shade {
            Shade::Categories(_) => (1.0, 1.0),
            Shade::Diverging { centre } => (*centre, self.reach(*centre)),
        };
        let shade = move |value: f64| match &self.shade {
            Shade::Categories(_) => colour(value.max(0.0) as usize),
            Shade::Diverging { .. } => diverging((value / centre).ln() / reach),
        };
        let legend = match &self.shade {
            Shade::Categories(names) => (names.iter().enumerate())
                .map(|(i, name)| (name.clone(), colour(i)))
                .collect(),
            Shade::Diverging { .. } => [1.0, 0.5, 0.0, -0.5, -1.0]
                .iter()
                .map(|t| {
                    let value = centre * (t * reach).exp();
                    (format!("{value:.2}"), diverging(*t))
                })
                .collect(),
        };
        (shade, legend)
    }
}

/// Returns the colour at `t` of a diverging scale: white at 0, [`BELOW`] at -1 and beyond,
/// [`ABOVE`] at 1 and beyond.
fn diverging(t: f64) -> RGBColor {
    let (end, a) = if t < 0.0 { (BELOW, -t) } else { (ABOVE, t) };
    let a = if a.is_finite() { a.min(1.0) } else { 1.0 };
    let mix = |to: u8| (255.0 + (f64::from(to) - 255.0) * a).round() as u8;
    RGBColor(mix(end.0), mix(end.1), mix(end.2))
}

/// Returns black or white, whichever reads better on `background`.
fn ink(background: RGBColor) -> &'static RGBColor {
    let RGBColor(r, g, b) = background;
    let luma = 0.299 * f64::from(r) + 0.587 * f64::from(g) + 0.114 * f64::from(b);
    if luma < 120.0 { &WHITE } else { &BLACK }
}

/// What every panel of a map shares: its colours and the room for its axes' names.
struct Layout<'a, F> {
    shade: &'a F,
    x_area: u32,
    y_area: u32,
}

impl HeatMap {
    /// Draws one panel in `region` of `root` (the y description beside the first); returns
    /// its plot area's pixels, `(x, y)`.
    fn panel<DB: DrawingBackend, F: Fn(f64) -> RGBColor>(
        &self,
        root: &DrawingArea<DB, Shift>,
        region: &DrawingArea<DB, Shift>,
        (panel, first): (&Panel, bool),
        layout: &Layout<F>,
    ) -> Result<(Range<i32>, Range<i32>), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        let (nx, ny) = (panel.x_names.len().max(1), panel.y_names.len().max(1));
        let desc = if first { DESC_SIZE + 12 } else { 0 };
        let mut chart = ChartBuilder::on(region)
            .caption(&panel.title, text(DESC_SIZE))
            .margin_right(10)
            .x_label_area_size(layout.x_area)
            .y_label_area_size(layout.y_area + desc)
            .build_cartesian_2d(-0.5..nx as f64 - 0.5, -0.5..ny as f64 - 0.5)
            .map_err(e)?;
        let mut mesh = chart.configure_mesh();
        mesh.disable_mesh()
            .x_labels(0)
            .y_labels(0)
            .axis_desc_style(text(DESC_SIZE));
        if first {
            mesh.y_desc(&self.y_label);
        }
        mesh.draw().map_err(e)?;
        let (shade, h) = (layout.shade, FILL / 2.0);
        chart
            .draw_series(panel.cells.iter().map(|c| {
                let (x, y) = (c.x as f64, c.y as f64);
                Rectangle::new([(x - h, y - h), (x + h, y + h)], shade(c.value).filled())
            }))
            .map_err(e)?;
        let centred = Pos::new(HPos::Center, VPos::Center);
        chart
            .draw_series(panel.cells.iter().filter(|c| !c.text.is_empty()).map(|c| {
                let style = text(TICK_SIZE).color(ink(shade(c.value))).pos(centred);
                Text::new(c.text.clone(), (c.x as f64, c.y as f64), style)
            }))
            .map_err(e)?;
        if let Some(m) = &panel.marker {
            let edge = |v: f64, n: usize| v.clamp(-0.45, n as f64 - 0.55);
            let (x, y) = (edge(m.x, nx), edge(m.y, ny));
            let arrow = match (m.x > x, m.x < x, m.y > y, m.y < y) {
                (true, ..) => " \u{2192}",
                (_, true, ..) => " \u{2190}",
                (.., true, _) => " \u{2191}",
                (.., true) => " \u{2193}",
                _ => "",
            };
            chart
                .draw_series([Circle::new((x, y), 7, BLACK.stroke_width(3))])
                .map_err(e)?;
            let beside = text(TICK_SIZE).pos(Pos::new(HPos::Left, VPos::Center));
            let label = format!("{}{arrow}", m.label);
            let (px, py) = chart.backend_coord(&(x, y));
            root.draw_text(&label, &beside, (px + 10, py)).map_err(e)?;
        }
        let (xs, ys) = chart.plotting_area().get_pixel_range();
        let frame = [(xs.start, ys.start), (xs.end, ys.end)];
        root.draw(&Rectangle::new(frame, GRID.stroke_width(1)))
            .map_err(e)?;
        let below = text(TICK_SIZE).pos(Pos::new(HPos::Center, VPos::Top));
        for (k, name) in panel.x_names.iter().enumerate() {
            let (px, _) = chart.backend_coord(&(k as f64, 0.0));
            for (line, part) in name.split('\n').enumerate() {
                let py = ys.end + 6 + line as i32 * (TICK_SIZE as i32 + 4);
                root.draw_text(part, &below, (px, py)).map_err(e)?;
            }
        }
        let left = text(TICK_SIZE).pos(Pos::new(HPos::Right, VPos::Center));
        for (k, name) in panel.y_names.iter().enumerate() {
            let (_, py) = chart.backend_coord(&(0.0, k as f64));
            root.draw_text(name, &left, (xs.start - 6, py)).map_err(e)?;
        }
        Ok((xs, ys))
    }
}

impl Figure for HeatMap {
    fn size(&self) -> (u32, u32) {
        (PANEL * self.panels.len().max(1) as u32 + ROOM, HEIGHT)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        root.fill(&WHITE).map_err(e)?;
        let (shade, legend) = self.palette();
        let entries: Vec<(&str, Glyph)> = (legend.iter())
            .map(|(label, c)| (label.as_str(), Glyph::swatch(*c)))
            .collect();
        let labels: Vec<&str> = entries.iter().map(|(label, _)| *label).collect();
        let legend_w = legend_size(&labels)?.map_or(0, |(w, _)| w + BESIDE);
        let m = MARGIN as i32;
        let mut area = root.margin(m, m, m, m + legend_w);
        if !self.title.is_empty() {
            let style = fitted_title(&area, &self.title)?;
            area = area.titled(&self.title, style).map_err(e)?;
        }
        let layout = Layout {
            shade: &shade,
            x_area: X_LINES * (TICK_SIZE + 4) + DESC_SIZE + 16,
            y_area: widest(root, self.panels.iter().flat_map(|p| &p.y_names))? + 12,
        };
        let regions = area.split_evenly((1, self.panels.len().max(1)));
        let mut drawn = Vec::new();
        for (i, (panel, region)) in self.panels.iter().zip(&regions).enumerate() {
            drawn.push(self.panel(root, region, (panel, i == 0), &layout)?);
        }
        let (Some((first, _)), Some((last, ys))) = (drawn.first(), drawn.last()) else {
            return Ok(());
        };
        draw_legend(root, (last.end + BESIDE, ys.start), &entries)?;
        // One description under all the panels.
        let py = ys.end + 12 + (X_LINES * (TICK_SIZE + 4)) as i32;
        let style = text(DESC_SIZE).pos(Pos::new(HPos::Center, VPos::Top));
        let px = (first.start + last.end) / 2;
        root.draw_text(&self.x_label, &style, (px, py)).map_err(e)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plot::test_support::assert_writes;

    /// Two panels of a 2 x 2 grid, one cell missing.
    fn map(shade: Shade, values: [f64; 7]) -> HeatMap {
        let cells = |values: &[f64]| {
            (values.iter().enumerate())
                .map(|(i, v)| HeatCell {
                    x: i % 2,
                    y: i / 2,
                    value: *v,
                    text: format!("{v:.2}"),
                })
                .collect()
        };
        let panel = |title: &str, values: &[f64]| Panel {
            marker: None,
            title: title.into(),
            x_names: vec!["1\n(0.1)".into(), "10\n(1.2)".into()],
            y_names: vec!["1 (40)".into(), "2 (80)".into()],
            cells: cells(values),
        };
        HeatMap {
            title: "Winners".into(),
            x_label: "block scale".into(),
            y_label: "samples".into(),
            panels: vec![
                panel("memory 4", &values[..4]),
                panel("memory 8", &values[4..]),
            ],
            shade,
        }
    }

    #[test]
    fn heat_maps_write_svg_and_png_with_their_names_and_cells() {
        let names = vec!["gmb".to_owned(), "budge2009".to_owned()];
        let winners = map(
            Shade::Categories(names),
            [0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0],
        );
        let texts = [
            "Winners",
            "memory 8",
            "(1.2)",
            "2 (80)",
            "budge2009",
            "samples",
        ];
        assert_writes("heat-winners", |s| write_heat_map(&winners, s), &texts);
        let ratios = map(
            Shade::Diverging { centre: 1.0 },
            [0.5, 1.0, 2.0, 1.25, 0.8, 1.1, 0.9],
        );
        // The legend reaches the farthest value from 1 each way: 2 and 1/2.
        let texts = ["2.00", "0.50", "1.25", "memory 4"];
        assert_writes("heat-ratios", |s| write_heat_map(&ratios, s), &texts);
    }

    #[test]
    fn the_diverging_scale_is_white_at_its_centre_and_saturates() {
        assert_eq!(diverging(0.0), WHITE);
        assert_eq!(diverging(-1.0), BELOW);
        assert_eq!(diverging(3.0), ABOVE);
        assert_eq!(ink(BELOW), &WHITE);
        assert_eq!(ink(WHITE), &BLACK);
    }
}
