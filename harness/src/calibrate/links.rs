//! Measuring this machine's channels: reads of files that are not in the page cache (the
//! disk -> main memory channel), and uploads of buffers to the wgpu adapter (main -> GPU),
//! each at sizes from 1 to 64 MiB.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use kernels::WgpuKernel;
use rand_xoshiro::SplitMix64;
use rand_xoshiro::rand_core::{Rng as _, SeedableRng as _};
use scenes::blocks::store::drop_cached_pages;

use crate::error::HarnessError;
use crate::sweep::fit::fit;

/// A channel's measured figures: `seconds = latency + bytes / bandwidth`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LinkFit {
    /// Latency, seconds (the fit's intercept, at least zero).
    pub latency_s: f64,
    /// Bandwidth, bytes per second.
    pub bandwidth_b_s: f64,
    /// The fit's R^2.
    pub r2: f64,
    /// Transfers measured.
    pub samples: usize,
    /// Whether the measurement is what it claims: for disk reads, that the page cache could
    /// be emptied of the file before each read (otherwise the figure is memory's).
    pub trusted: bool,
}

impl LinkFit {
    /// Fits (bytes, seconds) samples. A slope that noise makes non-positive falls back to the
    /// mean rate of the largest transfer.
    pub(super) fn of(samples: &[(f64, f64)], trusted: bool) -> Self {
        let line = fit(samples);
        let largest = samples
            .iter()
            .copied()
            .fold((0.0, 0.0), |a, s| if s.0 > a.0 { s } else { a });
        let bandwidth_b_s = if line.slope > 0.0 {
            1.0 / line.slope
        } else {
            largest.0 / largest.1.max(1e-12)
        };
        Self {
            latency_s: line.intercept.max(0.0),
            bandwidth_b_s,
            r2: line.r2,
            samples: samples.len(),
            trusted,
        }
    }
}

impl LinkFit {
    /// Fits the latency of `samples` (bytes, seconds) at a bandwidth measured elsewhere:
    /// the mean of each transfer's time less its bytes at that bandwidth (at least zero).
    /// Blocks are all of a size, so their own line cannot tell latency from bandwidth; the
    /// probe's large transfers can.
    pub(super) fn latency_at(samples: &[(f64, f64)], bandwidth_b_s: f64) -> Self {
        let excess: f64 = samples
            .iter()
            .map(|&(bytes, seconds)| seconds - bytes / bandwidth_b_s)
            .sum::<f64>()
            / samples.len().max(1) as f64;
        Self {
            latency_s: excess.max(0.0),
            bandwidth_b_s,
            r2: crate::sweep::fit::r2_of_line(samples, excess.max(0.0), 1.0 / bandwidth_b_s),
            samples: samples.len(),
            trusted: true,
        }
    }
}

/// Sizes the probes move, bytes.
const SIZES: [usize; 4] = [1 << 20, 4 << 20, 16 << 20, 64 << 20];

/// Reads files of several sizes written in `dir`, each after asking the kernel to drop its
/// pages from the cache, `repeats` times per size (the fastest kept); removes them after
/// (temporaries named `.harness-calibrate-*.bin`).
pub fn disk(dir: &Path, repeats: usize) -> Result<LinkFit, HarnessError> {
    let fail = |e: std::io::Error| HarnessError::Output {
        path: dir.to_owned(),
        message: e.to_string(),
    };
    let mut samples = Vec::new();
    let mut trusted = true;
    for &size in &SIZES {
        let result = (|| {
            let mut file = tempfile::Builder::new()
                .prefix(".harness-calibrate-")
                .suffix(".bin")
                .tempfile_in(dir)?;
            file.write_all(&probe_bytes(size))?;
            file.as_file().sync_all()?;
            let mut best = f64::INFINITY;
            for _ in 0..repeats.max(1) {
                trusted &= drop_cached_pages(file.as_file());
                let start = Instant::now();
                let read = std::fs::read(file.path())?;
                best = best.min(start.elapsed().as_secs_f64());
                debug_assert_eq!(read.len(), size);
            }
            Ok(best)
        })();
        samples.push((size as f64, result.map_err(fail)?));
    }
    Ok(LinkFit::of(&samples, trusted))
}

/// Uploads buffers of the probe's sizes to the adapter, `repeats` times each (the fastest
/// kept), and fits the times.
pub fn upload(kernel: &WgpuKernel, repeats: usize) -> Result<LinkFit, HarnessError> {
    let mut samples = Vec::new();
    for &size in &SIZES {
        let data = probe_bytes(size);
        let mut best = f64::INFINITY;
        for _ in 0..repeats.max(1) {
            best = best.min(kernel.timed_upload(&data)?);
        }
        samples.push((size as f64, best));
    }
    Ok(LinkFit::of(&samples, true))
}

/// Bytes that do not compress (a SplitMix64 stream), so that no layer below makes a transfer
/// cheaper.
fn probe_bytes(size: usize) -> Vec<u8> {
    let mut bytes = vec![0; size];
    SplitMix64::seed_from_u64(0).fill_bytes(&mut bytes);
    bytes
}
