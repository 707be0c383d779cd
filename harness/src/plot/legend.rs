//! Legends: a box of entries (a glyph and a label), and a corner to put it in that hides no
//! data.

use std::ops::Range;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::style::{LEGEND_SIZE, Marker, draw_marker, text, text_size};

/// Space between the box's edge and its entries, in pixels.
const PAD: i32 = 8;
/// Height of one entry, in pixels.
const ROW: i32 = 24;
/// Width of an entry's glyph, in pixels.
const GLYPH: i32 = 30;
/// Space between the glyph and the label, in pixels.
const GAP: i32 = 8;
/// Space between the box and the plot area's edge, in pixels.
pub(super) const INSET: i32 = 10;

/// How an entry shows its series.
#[derive(Clone, Copy, Debug)]
pub(super) enum Glyph {
    /// A line through a marker (line charts).
    Line(Marker),
    /// A filled square (bars, spans).
    Swatch,
}

/// One legend entry.
#[derive(Clone, Debug)]
pub(super) struct Entry {
    /// The series' label.
    pub label: String,
    /// The series' colour.
    pub colour: RGBColor,
    /// The series' glyph.
    pub glyph: Glyph,
}

/// A legend: its entries, top to bottom.
#[derive(Clone, Debug, Default)]
pub(super) struct Legend {
    /// The entries.
    pub entries: Vec<Entry>,
}

impl Legend {
    /// Returns the box's width and height in pixels; (0, 0) without entries.
    pub fn size<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
    ) -> Result<(i32, i32), String> {
        if self.entries.is_empty() {
            return Ok((0, 0));
        }
        let mut text_w = 0;
        for e in self.entries.iter().filter(|e| !e.label.is_empty()) {
            text_w = text_w.max(text_size(area, &e.label, LEGEND_SIZE)?.0 as i32);
        }
        Ok((
            2 * PAD + GLYPH + GAP + text_w,
            2 * PAD + ROW * self.entries.len() as i32,
        ))
    }

    /// Draws the box with its top left corner at pixel `(x, y)`.
    pub fn draw<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        (x, y): (i32, i32),
    ) -> Result<(), String> {
        if self.entries.is_empty() {
            return Ok(());
        }
        let (w, h) = self.size(area)?;
        let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
        area.draw(&Rectangle::new([(x, y), (x + w, y + h)], WHITE.filled()))
            .map_err(e)?;
        area.draw(&Rectangle::new(
            [(x, y), (x + w, y + h)],
            RGBColor(170, 170, 170).stroke_width(1),
        ))
        .map_err(e)?;
        let label_style = text(LEGEND_SIZE).pos(Pos::new(HPos::Left, VPos::Center));
        for (i, entry) in self.entries.iter().enumerate() {
            let cy = y + PAD + ROW * i as i32 + ROW / 2;
            let gx = x + PAD;
            match entry.glyph {
                Glyph::Line(marker) => {
                    area.draw(&PathElement::new(
                        vec![(gx, cy), (gx + GLYPH, cy)],
                        entry.colour.stroke_width(2),
                    ))
                    .map_err(e)?;
                    draw_marker(area, marker, (gx + GLYPH / 2, cy), entry.colour)?;
                }
                Glyph::Swatch => area
                    .draw(&Rectangle::new(
                        [(gx + 6, cy - 7), (gx + GLYPH - 6, cy + 7)],
                        entry.colour.filled(),
                    ))
                    .map_err(e)?,
            }
            area.draw_text(&entry.label, &label_style, (gx + GLYPH + GAP, cy))
                .map_err(e)?;
        }
        Ok(())
    }
}

/// A corner of the plot area.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Corner {
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
}

impl Corner {
    /// The corners in order of preference.
    const ALL: [Corner; 4] = [
        Corner::UpperRight,
        Corner::UpperLeft,
        Corner::LowerRight,
        Corner::LowerLeft,
    ];

    /// Returns the top left pixel of a legend of `size` in this corner of the plot area.
    pub fn origin(self, (xs, ys): (Range<i32>, Range<i32>), (w, h): (i32, i32)) -> (i32, i32) {
        let left = xs.start + INSET;
        let right = xs.end - INSET - w;
        let top = ys.start + INSET;
        let bottom = ys.end - INSET - h;
        match self {
            Corner::UpperRight => (right, top),
            Corner::UpperLeft => (left, top),
            Corner::LowerRight => (right, bottom),
            Corner::LowerLeft => (left, bottom),
        }
    }

    /// Returns the part of the plot area, as `[x0, y0, x1, y1]` in fractions of it (y up),
    /// that a legend covering `(w, h)` of it takes in this corner.
    fn rect(self, (w, h): (f64, f64)) -> [f64; 4] {
        match self {
            Corner::UpperRight => [1.0 - w, 1.0 - h, 1.0, 1.0],
            Corner::UpperLeft => [0.0, 1.0 - h, w, 1.0],
            Corner::LowerRight => [1.0 - w, 0.0, 1.0, h],
            Corner::LowerLeft => [0.0, 0.0, w, h],
        }
    }
}

/// Returns the first corner, in order of preference, where a legend covering `size` (fractions
/// of the plot area, its inset included) overlaps none of the `obstacles` (`[x0, y0, x1, y1]`
/// in the same fractions).
pub(super) fn free_corner(size: (f64, f64), obstacles: &[[f64; 4]]) -> Option<Corner> {
    if size.0 >= 1.0 || size.1 >= 1.0 {
        return None;
    }
    Corner::ALL.into_iter().find(|corner| {
        let r = corner.rect(size);
        !obstacles
            .iter()
            .any(|o| o[0] <= r[2] && r[0] <= o[2] && o[1] <= r[3] && r[1] <= o[3])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_legend_avoids_the_data() {
        // A rising line: the upper right and lower left are taken.
        let line: Vec<[f64; 4]> = (0..=20)
            .map(|i| {
                let t = f64::from(i) / 20.0;
                [t, t, t, t]
            })
            .collect();
        assert_eq!(free_corner((0.3, 0.2), &line), Some(Corner::UpperLeft));
        // Data everywhere: no corner.
        let full = [[0.0, 0.0, 1.0, 1.0]];
        assert_eq!(free_corner((0.3, 0.2), &full), None);
    }
}
