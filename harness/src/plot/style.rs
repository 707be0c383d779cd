//! What every chart shares: the font family and sizes, the colours, the markers.

use plotters::coord::Shift;
use plotters::prelude::*;

/// The font family the registered font is known by.
pub(super) const FONT: &str = "sans-serif";
/// Title size in pixels.
pub(super) const TITLE_SIZE: u32 = 26;
/// Axis description size in pixels.
pub(super) const DESC_SIZE: u32 = 20;
/// Tick label size in pixels.
pub(super) const TICK_SIZE: u32 = 17;
/// Legend text size in pixels.
pub(super) const LEGEND_SIZE: u32 = 17;
/// Grid lines.
pub(super) const GRID: RGBColor = RGBColor(225, 225, 225);

/// Tableau 10: distinct, and readable by most colour-blind readers together with the markers.
const PALETTE: [RGBColor; 10] = [
    RGBColor(0x4e, 0x79, 0xa7),
    RGBColor(0xf2, 0x8e, 0x2b),
    RGBColor(0xe1, 0x57, 0x59),
    RGBColor(0x76, 0xb7, 0xb2),
    RGBColor(0x59, 0xa1, 0x4f),
    RGBColor(0xed, 0xc9, 0x48),
    RGBColor(0xb0, 0x7a, 0xa1),
    RGBColor(0xff, 0x9d, 0xa7),
    RGBColor(0x9c, 0x75, 0x5f),
    RGBColor(0xba, 0xb0, 0xac),
];

/// Returns the `i`th colour (the palette repeats after ten).
pub(super) fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// A point marker's shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Marker {
    Circle,
    Square,
    Triangle,
    Diamond,
    Cross,
}

/// Returns the `i`th series' marker: with [`colour`], no two of the first 50 series look alike.
pub(super) fn marker(i: usize) -> Marker {
    [
        Marker::Circle,
        Marker::Square,
        Marker::Triangle,
        Marker::Diamond,
        Marker::Cross,
    ][(i + i / 10) % 5]
}

/// Draws a marker centred on pixel `(x, y)`.
pub(super) fn draw_marker<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    marker: Marker,
    (x, y): (i32, i32),
    colour: RGBColor,
) -> Result<(), String> {
    let fill = colour.filled();
    match marker {
        Marker::Circle => area.draw(&Circle::new((x, y), 5, fill)),
        Marker::Square => area.draw(&Rectangle::new([(x - 4, y - 4), (x + 4, y + 4)], fill)),
        Marker::Triangle => area.draw(&Polygon::new(
            vec![(x, y - 6), (x - 6, y + 4), (x + 6, y + 4)],
            fill,
        )),
        Marker::Diamond => area.draw(&Polygon::new(
            vec![(x, y - 6), (x + 6, y), (x, y + 6), (x - 6, y)],
            fill,
        )),
        Marker::Cross => {
            let stroke = colour.stroke_width(3);
            area.draw(&PathElement::new(
                vec![(x - 5, y - 5), (x + 5, y + 5)],
                stroke,
            ))
            .and_then(|()| {
                area.draw(&PathElement::new(
                    vec![(x - 5, y + 5), (x + 5, y - 5)],
                    stroke,
                ))
            })
        }
    }
    .map_err(|e| e.to_string())
}

/// Returns the text style of a size in the chart font.
pub(super) fn text(size: u32) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

/// Returns a text's width and height in pixels as the area would draw it.
pub(super) fn text_size<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    size: u32,
) -> Result<(u32, u32), String> {
    area.estimate_text_size(text, &self::text(size))
        .map_err(|e| e.to_string())
}
