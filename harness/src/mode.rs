//! Which engine mode a run uses: simulated time on the device models, or this machine's real
//! devices on the wall clock (docs/live.md).

use std::path::PathBuf;

/// The engine's modes.
#[derive(
    Clone,
    Copy,
    Debug,
    Default,
    PartialEq,
    Eq,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Virtual time, discrete events, deterministic: time comes from the device models.
    #[default]
    Simulate,
    /// Wall-clock time on this machine's CPU cores and wgpu adapter, blocks read from files.
    Live,
}

impl Mode {
    /// Returns the name used in summaries and CSV rows.
    pub fn label(self) -> &'static str {
        match self {
            Mode::Simulate => "simulate",
            Mode::Live => "live",
        }
    }
}

/// Returns where live runs keep block files when no directory is given: `harness-blocks` in
/// the system's temporary directory. Each block set has a subdirectory of its own there.
pub fn default_block_dir() -> PathBuf {
    std::env::temp_dir().join("harness-blocks")
}
