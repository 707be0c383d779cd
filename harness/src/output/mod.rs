//! What a render writes: images and the JSON summary, each written whole or not at all.

pub mod image;
pub mod summary;

use std::io::Write;
use std::path::Path;

use crate::error::HarnessError;

/// Writes `bytes` to `path` through a temporary file in the same directory and a rename, so a
/// failure or a kill never leaves a partly written file in place of an earlier one.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), HarnessError> {
    let fail = |e: std::io::Error| HarnessError::Output {
        path: path.to_owned(),
        message: e.to_string(),
    };
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    let name = path.file_name().ok_or_else(|| HarnessError::Output {
        path: path.to_owned(),
        message: "not a file name".into(),
    })?;
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = std::fs::File::create(&tmp).and_then(|mut f| {
        f.write_all(bytes)?;
        f.sync_all()
    });
    if let Err(e) = result.and_then(|()| std::fs::rename(&tmp, path)) {
        let _ = std::fs::remove_file(&tmp);
        return Err(fail(e));
    }
    Ok(())
}
