//! Checks the tests of every chart share.

use std::path::{Path, PathBuf};

use crate::error::HarnessError;

/// Writes a figure with `write` as `name` in a temporary directory (and again in the directory
/// `PLOT_SAMPLES` names, if any, for viewing); asserts that it wrote `STEM.svg` and a PNG that
/// decodes as `STEM.png`, and that the SVG holds every text in `texts`; returns the SVG.
pub(super) fn assert_writes(
    name: &str,
    write: impl Fn(&Path) -> Result<Vec<PathBuf>, HarnessError>,
    texts: &[&str],
) -> String {
    let dir = tempfile::tempdir().unwrap();
    let paths = write(&dir.path().join(name)).unwrap();
    let stem = dir.path().join(name).display().to_string();
    assert_eq!(
        paths,
        [format!("{stem}.svg"), format!("{stem}.png")].map(PathBuf::from)
    );
    let svg = std::fs::read_to_string(&paths[0]).expect("the SVG is there");
    for text in texts {
        assert!(svg.contains(text), "{text:?} is not in {name}.svg");
    }
    let png = std::fs::read(&paths[1]).expect("the PNG is there");
    let image = image::load_from_memory_with_format(&png, image::ImageFormat::Png);
    assert!(image.expect("the PNG decodes").width() > 0);
    if let Some(samples) = std::env::var_os("PLOT_SAMPLES") {
        std::fs::create_dir_all(&samples).unwrap();
        write(&Path::new(&samples).join(name)).unwrap();
    }
    svg
}
