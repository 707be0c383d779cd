//! The harness's error type and the exit code each error maps to.

use std::path::PathBuf;

use kernels::KernelError;
use scenes::SceneError;

use crate::tracer::stats::LostRays;

/// Every way a harness command can fail.
#[derive(Debug, thiserror::Error)]
pub enum HarnessError {
    /// The scene could not be loaded or built.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// A command-line value is out of range.
    #[error("--{name}: {message}")]
    Argument {
        /// The option, without dashes.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// An output file could not be written.
    #[error("{path}: {message}")]
    Output {
        /// The file.
        path: PathBuf,
        /// What failed.
        message: String,
    },
    /// A kernel failed.
    #[error(transparent)]
    Kernel(#[from] KernelError),
    /// A run lost or duplicated rays.
    #[error(transparent)]
    LostRays(#[from] LostRays),
}

impl HarnessError {
    /// Returns the process exit code: 2 for bad input (scene, arguments, output paths), 1 for
    /// failures of the harness itself.
    pub fn exit_code(&self) -> u8 {
        match self {
            Self::Scene(_) | Self::Argument { .. } | Self::Output { .. } => 2,
            Self::Kernel(_) | Self::LostRays(_) => 1,
        }
    }
}
