//! Checks the tests of every chart share.

use std::path::PathBuf;

/// Asserts that the writer returned `STEM.svg` and `STEM.png`, both there and not empty, and
/// that the SVG holds every text in `texts`.
pub(super) fn assert_written(paths: &[PathBuf], texts: &[&str]) {
    assert_eq!(paths.len(), 2, "{paths:?}");
    assert_eq!(paths[0].extension().unwrap(), "svg");
    assert_eq!(paths[1].extension().unwrap(), "png");
    let svg = std::fs::read_to_string(&paths[0]).expect("the SVG is there");
    for text in texts {
        assert!(
            svg.contains(text),
            "{text:?} is not in {}",
            paths[0].display()
        );
    }
    let png = std::fs::read(&paths[1]).expect("the PNG is there");
    assert!(
        png.starts_with(b"\x89PNG"),
        "{} is not a PNG",
        paths[1].display()
    );
    let image = image::load_from_memory(&png).expect("the PNG decodes");
    assert!(image.width() > 0 && image.height() > 0);
}

/// Returns where samples for viewing are written when `PLOT_SAMPLES` names a directory.
pub(super) fn sample_dir() -> Option<PathBuf> {
    let dir = PathBuf::from(std::env::var_os("PLOT_SAMPLES")?);
    std::fs::create_dir_all(&dir).ok()?;
    Some(dir)
}
