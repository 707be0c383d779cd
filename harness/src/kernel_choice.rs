//! Which intersection kernel a run uses: every scheduler shares the same CPU and wgpu kernels.

use kernels::{CpuKernel, IntersectKernel, WgpuKernel};

use crate::error::HarnessError;

/// The kernels a run can use.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum KernelChoice {
    /// obvhs traversal on the CPU, parallel with rayon.
    #[default]
    Cpu,
    /// The WGSL compute kernel on the wgpu adapter (a real GPU, or lavapipe).
    Wgpu,
}

impl KernelChoice {
    /// Opens the kernel. The wgpu one fails when no adapter is found: an argument this
    /// machine cannot honour, so an error of input (exit code 2).
    pub fn open(self) -> Result<Box<dyn IntersectKernel>, HarnessError> {
        Ok(match self {
            KernelChoice::Cpu => Box::new(CpuKernel),
            KernelChoice::Wgpu => {
                Box::new(WgpuKernel::new().map_err(|e| HarnessError::Argument {
                    name: "kernel".into(),
                    message: e.to_string(),
                })?)
            }
        })
    }
}
