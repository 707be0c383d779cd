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
    /// The platform cannot work, or its file cannot be read.
    #[error(transparent)]
    Platform(#[from] schedulers::platform::PlatformError),
    /// An experiment file is malformed or names something unknown.
    #[error("{experiment}: {message}")]
    Experiment {
        /// The experiment's name or file.
        experiment: String,
        /// What is wrong, with the field or line.
        message: String,
    },
    /// A scheduler name is not known.
    #[error("{0}")]
    UnknownScheduler(String),
    /// A scheduler answered with an assignment that breaks the trait's contract.
    #[error("scheduler broke its contract: {0}")]
    Scheduler(String),
    /// The engine could not finish the frame.
    #[error("{0}")]
    Engine(String),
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
            Self::Scene(_)
            | Self::Argument { .. }
            | Self::Output { .. }
            | Self::Platform(_)
            | Self::Experiment { .. }
            | Self::UnknownScheduler(_) => 2,
            Self::Kernel(_) | Self::LostRays(_) | Self::Scheduler(_) | Self::Engine(_) => 1,
        }
    }
}

impl From<engine::EngineError<HarnessError>> for HarnessError {
    fn from(error: engine::EngineError<HarnessError>) -> Self {
        match error {
            engine::EngineError::Stalled(message) | engine::EngineError::Lost(message) => {
                Self::Engine(message)
            }
            engine::EngineError::Contract(message) => Self::Scheduler(message),
            engine::EngineError::Workload(error) => error,
        }
    }
}
