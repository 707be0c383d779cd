//! What a render writes: images and the JSON summary, each written whole or not at all.

pub mod image;
pub mod summary;

use std::io::Write;
use std::path::Path;

use crate::error::HarnessError;

/// Writes `bytes` to `path` through a synced temporary file in the same directory, persisted
/// by a rename, so a failure or a kill never leaves a partly written file in place of an
/// earlier one. The file gets the mode a plain create gives (0666 less the umask on Unix).
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), HarnessError> {
    let fail = |e: std::io::Error| HarnessError::Output {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path
        .file_name()
        .map_or("output".into(), |n| n.to_string_lossy());
    let mut temporary = temporary_in(dir, &format!(".{name}.")).map_err(fail)?;
    temporary.write_all(bytes).map_err(fail)?;
    temporary.as_file().sync_all().map_err(fail)?;
    temporary.persist(path).map_err(|e| fail(e.error))?;
    Ok(())
}

/// Creates a temporary file in `dir` (removed when dropped), named after what it becomes
/// (`prefix`, then a random part, then `.tmp`, so one a killed run leaves says what it was),
/// with the mode of a plain create rather than tempfile's private 0600.
fn temporary_in(dir: &Path, prefix: &str) -> std::io::Result<tempfile::NamedTempFile> {
    let mut builder = tempfile::Builder::new();
    builder.prefix(prefix).suffix(".tmp");
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    builder.tempfile_in(dir)
}
