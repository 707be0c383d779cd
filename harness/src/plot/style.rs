//! What every chart shares: the font family and sizes, the colours, the markers, the number
//! format of the ticks.

use plotters::data::float::pretty_print_float;
use plotters::prelude::*;

/// The font family the registered font is known by.
pub(super) const FONT: &str = "sans-serif";
/// Title size in pixels.
pub(super) const TITLE_SIZE: u32 = 26;
/// Axis description size in pixels.
pub(super) const DESC_SIZE: u32 = 20;
/// Tick label and legend text size in pixels.
pub(super) const TICK_SIZE: u32 = 17;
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

/// Returns the `i`th series' marker centred on pixel `(x, y)`: a circle, square, triangle,
/// diamond or cross, so that with [`colour`] no two of the first 50 series look alike.
pub(super) fn marker<'a, DB: DrawingBackend>(
    i: usize,
    (x, y): (i32, i32),
    colour: RGBColor,
) -> DynElement<'a, DB, (i32, i32)> {
    let fill = colour.filled();
    match (i + i / 10) % 5 {
        0 => Circle::new((x, y), 5, fill).into_dyn(),
        1 => Rectangle::new([(x - 4, y - 4), (x + 4, y + 4)], fill).into_dyn(),
        2 => TriangleMarker::new((x, y), 6, fill).into_dyn(),
        3 => {
            let corners = vec![(x, y - 6), (x + 6, y), (x, y + 6), (x - 6, y)];
            Polygon::new(corners, fill).into_dyn()
        }
        _ => Cross::new((x, y), 4, colour.stroke_width(3)).into_dyn(),
    }
}

/// Returns the text style of a size in the chart font.
pub(super) fn text(size: u32) -> TextStyle<'static> {
    (FONT, size).into_font().color(&BLACK)
}

/// Returns a number as plotters writes it shortest (`2`, `0.25`, `16000`), in scientific
/// notation from a million up and below a thousandth (`2e7`).
pub(super) fn number(value: &f64) -> String {
    let scientific = *value != 0.0 && (value.abs() >= 1e6 || value.abs() < 1e-3);
    pretty_print_float(*value, scientific)
}

/// Returns how `ticks` are labelled: evenly spaced ones (a linear axis) all with as many
/// decimals as the finest of them needs (`0.0`, `0.5`, `1.0`), others by [`number`].
pub(super) fn tick_label(ticks: &[f64]) -> impl Fn(&f64) -> String + use<> {
    let even =
        (ticks.windows(3)).all(|w| ((w[2] - w[1]) - (w[1] - w[0])).abs() < 1e-9 * w[2].abs());
    let texts: Vec<String> = ticks.iter().map(number).collect();
    let decimals = texts
        .iter()
        .map(|t| t.split_once('.').map_or(0, |(_, d)| d.len()))
        .max();
    let plain = even && !texts.iter().any(|t| t.contains('e'));
    move |v| match decimals.filter(|_| plain) {
        Some(decimals) => format!("{v:.decimals$}"),
        None => number(v),
    }
}

/// Returns the name at an index position of a categorical axis, nothing between positions.
pub(super) fn name_at(names: &[String], position: f64) -> String {
    let i = position.round();
    let on = (position - i).abs() <= 1e-6 && i >= 0.0;
    on.then(|| names.get(i as usize).cloned())
        .flatten()
        .unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn linear_ticks_share_their_decimals_and_others_are_short() {
        let label = tick_label(&[0.0, 0.5, 1.0, 1.5]);
        assert_eq!(
            [label(&0.0), label(&1.0), label(&1.5)],
            ["0.0", "1.0", "1.5"]
        );
        let label = tick_label(&[0.0, 4000.0, 8000.0, 12000.0]);
        assert_eq!(label(&12000.0), "12000");
        let label = tick_label(&[1.25, 12.5, 118.0, 1250.0]);
        assert_eq!([label(&1.25), label(&118.0)], ["1.25", "118"]);
        assert_eq!(number(&2e7), "2e7");
    }
}
