//! The error of a bad experiment file, naming the file and what is wrong.

use crate::error::HarnessError;

/// Returns the error of a bad experiment file: `source` names it, `message` says what is
/// wrong, with the field or line.
pub(crate) fn bad(source: &str, message: String) -> HarnessError {
    HarnessError::Experiment {
        experiment: source.into(),
        message,
    }
}
