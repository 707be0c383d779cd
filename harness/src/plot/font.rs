//! The font every chart's text is laid out with: a system TrueType file, registered with
//! plotters once per process.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::style::FontStyle;

use super::style::FONT;
use crate::error::HarnessError;

/// The font file used when [`FONT_ENV`] is not set (Debian's `fonts-dejavu-core`).
pub const DEFAULT_FONT: &str = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

/// The environment variable naming another TrueType font file to use instead of
/// [`DEFAULT_FONT`].
pub const FONT_ENV: &str = "HARNESS_FONT";

/// The outcome of the one registration: the font file's path and, on failure, why.
static REGISTERED: OnceLock<Result<(), (PathBuf, String)>> = OnceLock::new();

/// Registers the font on first use; fails, naming the font file looked for and how to install
/// it, when it cannot be read or parsed. `for_file` is the figure that needs it.
pub(super) fn ensure(for_file: &Path) -> Result<(), HarnessError> {
    match REGISTERED.get_or_init(register) {
        Ok(()) => Ok(()),
        Err((font, message)) => Err(HarnessError::Output {
            path: font.clone(),
            message: format!("{message} (needed to write {})", for_file.display()),
        }),
    }
}

/// Reads and registers the font ([`FONT_ENV`] if set and not empty, else [`DEFAULT_FONT`]),
/// which then lives as long as the process.
fn register() -> Result<(), (PathBuf, String)> {
    let path = std::env::var_os(FONT_ENV)
        .filter(|p| !p.is_empty())
        .map_or_else(|| PathBuf::from(DEFAULT_FONT), PathBuf::from);
    let bytes = load(&path).map_err(|message| (path.clone(), message))?;
    let not_a_font = format!("not a TrueType or OpenType font; {}", how_to_install());
    plotters::style::register_font(FONT, FontStyle::Normal, bytes).map_err(|_| (path, not_a_font))
}

/// Returns the font file's bytes, leaked: plotters keeps a `'static` reference to them.
fn load(path: &Path) -> Result<&'static [u8], String> {
    let bytes = std::fs::read(path)
        .map_err(|e| format!("cannot read the chart font ({e}); {}", how_to_install()))?;
    Ok(Box::leak(bytes.into_boxed_slice()))
}

/// Says how to get a usable font.
fn how_to_install() -> String {
    format!(
        "install it with `sudo apt-get install fonts-dejavu-core` (or `bash .ci/setup`), \
         or set {FONT_ENV} to a TrueType font file"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_missing_font_names_the_file_and_the_package() {
        let message = load(Path::new("/nonexistent/NoSuchFont.ttf")).unwrap_err();
        assert!(message.contains("fonts-dejavu-core"), "{message}");
        assert!(message.contains(FONT_ENV), "{message}");
    }

    #[test]
    fn the_font_registers() {
        ensure(Path::new("figure.svg")).expect("bash .ci/setup installs the font");
    }
}
