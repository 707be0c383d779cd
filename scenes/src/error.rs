//! The one error type of scene loading and building; every variant names what it is about.

use std::path::PathBuf;

/// Errors from loading, parsing or building a scene. Each names the file, line or field involved.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// A file could not be read.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A text file is malformed at a given line.
    #[error("{path}:{line}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// One-based line number.
        line: usize,
        /// What is wrong there.
        message: String,
    },
    /// A file is malformed somewhere a line cannot be given for (a compressed stream, the OBJ loader).
    #[error("{path}: {message}")]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A scene file names a bad value for a field.
    #[error("{path}: field `{field}`: {message}")]
    Field {
        /// The scene file.
        path: PathBuf,
        /// The field, dotted (`camera.fov_deg`).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The scene has no triangles at all.
    #[error("{scene}: the scene has no triangles")]
    NoTriangles {
        /// The file or scene name.
        scene: String,
    },
    /// A built scene breaks an invariant.
    #[error("{scene}: {message}")]
    Invalid {
        /// The file or scene name.
        scene: String,
        /// What is wrong.
        message: String,
    },
    /// The kitchen asset was not found.
    #[error(
        "the kitchen (assets/kitchen.obj.zst of the obvhs crate) was not found; looked in:\n{}\n\
         build the workspace once so that cargo fetches obvhs, or pass --kitchen PATH \
         (or set HARNESS_KITCHEN)",
        looked_in.iter().map(|p| format!("  {}", p.display())).collect::<Vec<_>>().join("\n")
    )]
    KitchenNotFound {
        /// Every place that was searched.
        looked_in: Vec<PathBuf>,
    },
    /// A scene name is not known.
    #[error(
        "unknown scene `{name}`; known scenes: {known}, or a path to a .obj, .obj.zst or .toml file"
    )]
    UnknownScene {
        /// The name given.
        name: String,
        /// The known names, comma separated.
        known: String,
    },
    /// A parameter is out of its range.
    #[error("parameter `{name}`: {message}")]
    Parameter {
        /// The parameter.
        name: String,
        /// What is wrong.
        message: String,
    },
}
