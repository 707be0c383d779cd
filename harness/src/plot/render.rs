//! Drawing a figure twice, as SVG and as PNG, and writing both files.

use std::ffi::OsString;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use image::ImageEncoder;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::font;
use crate::error::HarnessError;
use crate::output::write_atomically;

/// A chart that can draw itself on any plotters backend.
pub(super) trait Figure {
    /// Returns the image's width and height in pixels.
    fn size(&self) -> (u32, u32);

    /// Draws the chart on the whole area; says what failed.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// Writes `STEM.svg` and `STEM.png` (each whole or not at all); returns both paths.
pub(super) fn write_figure<F: Figure>(
    figure: &F,
    stem: &Path,
) -> Result<Vec<PathBuf>, HarnessError> {
    let svg_path = with_suffix(stem, "svg");
    let png_path = with_suffix(stem, "png");
    font::ensure(&svg_path)?;
    let fail = |path: &Path, message: String| HarnessError::Output {
        path: path.to_owned(),
        message,
    };
    let (width, height) = figure.size();
    let mut svg = String::new();
    let svg_backend = SVGBackend::with_string(&mut svg, (width, height));
    draw_on(figure, svg_backend).map_err(|m| fail(&svg_path, m))?;
    let mut rgb = vec![0u8; width as usize * height as usize * 3];
    let bitmap = BitMapBackend::with_buffer(&mut rgb, (width, height));
    draw_on(figure, bitmap).map_err(|m| fail(&png_path, m))?;
    let mut png = Vec::new();
    image::codecs::png::PngEncoder::new(&mut png)
        .write_image(&rgb, width, height, image::ExtendedColorType::Rgb8)
        .map_err(|e| fail(&png_path, e.to_string()))?;

    write_atomically(&svg_path, svg.as_bytes())?;
    write_atomically(&png_path, &png)?;
    Ok(vec![svg_path, png_path])
}

/// Draws the figure on a backend, turning a panic inside the plotting library into an error.
fn draw_on<DB: DrawingBackend>(figure: &impl Figure, backend: DB) -> Result<(), String> {
    let draw = || {
        let root = backend.into_drawing_area();
        figure.draw(&root)?;
        root.present().map_err(|e| e.to_string())
    };
    catch_unwind(AssertUnwindSafe(draw)).unwrap_or_else(|panic| {
        let what = (panic.downcast_ref::<&str>().map(|s| s.to_string()))
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown cause".into());
        Err(format!("drawing failed: {what}"))
    })
}

/// Returns `stem` with `.suffix` appended (not replacing an extension it may have).
fn with_suffix(stem: &Path, suffix: &str) -> PathBuf {
    let mut name = OsString::from(stem.as_os_str());
    name.push(".");
    name.push(suffix);
    PathBuf::from(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suffixes_are_appended() {
        assert_eq!(
            with_suffix(Path::new("out/fig.v2"), "svg"),
            PathBuf::from("out/fig.v2.svg")
        );
    }
}
