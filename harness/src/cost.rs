//! What a run cost the machine that ran it: wall time per traced ray, the shares of the run's
//! wall time spent in the policy, the kernels, the jobs' routing and the engine, and the
//! peak resident memory it held. Measured, not simulated: reruns and machines differ.

use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use serde::{Deserialize, Serialize};

/// Returns true for a summary key that this machine measures (a wall-clock field, ending in
/// `wall_s`, or the `cost` section): what two runs of the same inputs may hold differently.
pub fn measured_here(key: &str) -> bool {
    key.ends_with("wall_s") || key == "cost"
}

/// Returns true for a runs' CSV column that this machine measures: wall-clock columns
/// (ending in `wall_s`, and `wall_saved`) and `peak_rss_bytes`.
pub fn measured_column(name: &str) -> bool {
    name.ends_with("wall_s") || matches!(name, "wall_saved" | "peak_rss_bytes")
}

/// A run's own cost on this machine (the summary's `cost`). The shares split a simulated
/// run's wall time; in a live run devices run jobs side by side, so the jobs' shares are of
/// their summed seconds and may add up past one (the engine's is then 0).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RunCost {
    /// Wall seconds of the run over the rays it traced (each traced ray counted once).
    pub per_ray_wall_s: f64,
    /// Share of the run's wall time inside the policy's calls (the views it reads included).
    pub policy_share: f64,
    /// Share inside the intersection kernels.
    pub kernel_share: f64,
    /// Share inside jobs but outside the kernels: shading the hits, finding each ray's next
    /// block and queueing it there, giving back the rays done.
    pub routing_share: f64,
    /// The rest: the engine's own events, transfers and bookkeeping.
    pub engine_share: f64,
    /// Peak resident memory of the process during the run, in bytes (the scene and the
    /// blocks included); absent where the system does not say, or when other runs shared
    /// the process while it ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub peak_rss_bytes: Option<u64>,
    /// `peak_rss_bytes` over the frame's paths (every path is in flight at the frame's start
    /// unless passes are progressive).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bytes_per_path: Option<f64>,
}

/// Where a run's wall seconds went, as the engine measured them.
#[derive(Clone, Copy, Debug)]
pub struct WallSplit {
    /// The whole run.
    pub wall_s: f64,
    /// Inside the policy.
    pub scheduler_wall_s: f64,
    /// Inside jobs, kernels included.
    pub job_wall_s: f64,
    /// Inside the kernels.
    pub kernel_wall_s: f64,
}

impl RunCost {
    /// Returns the cost of a run that traced `rays` rays of `paths` paths, its wall time
    /// split as `wall`, holding `peak_rss_bytes` at most.
    pub fn new(wall: WallSplit, (rays, paths): (u64, u64), peak_rss_bytes: Option<u64>) -> Self {
        let share = |s: f64| {
            if wall.wall_s > 0.0 {
                (s / wall.wall_s).max(0.0)
            } else {
                0.0
            }
        };
        let policy_share = share(wall.scheduler_wall_s);
        let kernel_share = share(wall.kernel_wall_s);
        let routing_share = share(wall.job_wall_s - wall.kernel_wall_s);
        Self {
            per_ray_wall_s: wall.wall_s / rays.max(1) as f64,
            policy_share,
            kernel_share,
            routing_share,
            engine_share: (1.0 - policy_share - kernel_share - routing_share).max(0.0),
            peak_rss_bytes,
            bytes_per_path: peak_rss_bytes.map(|b| b as f64 / paths.max(1) as f64),
        }
    }
}

/// The runs of a process that measure their peak memory: a run alone in the process resets
/// the system's high-water mark at its start and reads it at its end, if no other run started
/// meanwhile.
#[derive(Debug)]
struct Runs {
    /// Runs measuring now.
    in_flight: AtomicUsize,
    /// Runs started in all.
    started: AtomicU64,
}

/// The process's runs.
static RUNS: Runs = Runs::new();

impl Runs {
    const fn new() -> Self {
        Self {
            in_flight: AtomicUsize::new(0),
            started: AtomicU64::new(0),
        }
    }
}

/// The peak resident memory of one run, from its start to [`PeakMemory::finish`].
#[derive(Debug)]
pub struct PeakMemory {
    runs: &'static Runs,
    /// The run's number among those started, when it started alone and could reset the mark.
    alone: Option<u64>,
}

impl PeakMemory {
    /// Starts measuring: resets the process's high-water mark (Linux's VmHWM) when no other
    /// run is measuring.
    pub fn start() -> Self {
        Self::start_among(&RUNS)
    }

    /// [`PeakMemory::start`] among `runs`.
    fn start_among(runs: &'static Runs) -> Self {
        let others = runs.in_flight.fetch_add(1, Ordering::SeqCst);
        let number = runs.started.fetch_add(1, Ordering::SeqCst) + 1;
        let reset = others == 0 && std::fs::write("/proc/self/clear_refs", "5").is_ok();
        Self {
            runs,
            alone: reset.then_some(number),
        }
    }

    /// Returns the peak resident bytes since the start, if the run was alone throughout and
    /// the system says.
    pub fn finish(self) -> Option<u64> {
        let alone = self.alone == Some(self.runs.started.load(Ordering::SeqCst));
        alone.then(high_water_mark).flatten()
    }
}

impl Drop for PeakMemory {
    /// The run no longer measures, finished or failed.
    fn drop(&mut self) {
        self.runs.in_flight.fetch_sub(1, Ordering::SeqCst);
    }
}

/// Returns the process's peak resident bytes since its mark was last reset (VmHWM).
fn high_water_mark() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    vm_hwm(&status)
}

/// Reads VmHWM (in kB) from the text of `/proc/self/status`, as bytes.
fn vm_hwm(status: &str) -> Option<u64> {
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line
        .trim_start_matches("VmHWM:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    Some(kb * 1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_split_the_wall_time() {
        let wall = WallSplit {
            wall_s: 10.0,
            scheduler_wall_s: 1.0,
            job_wall_s: 7.0,
            kernel_wall_s: 4.0,
        };
        let cost = RunCost::new(wall, (1000, 100), Some(5000));
        assert_eq!(cost.per_ray_wall_s, 0.01);
        assert_eq!(
            (cost.policy_share, cost.kernel_share, cost.routing_share),
            (0.1, 0.4, 0.3)
        );
        assert!((cost.engine_share - 0.2).abs() < 1e-12);
        assert_eq!(cost.bytes_per_path, Some(50.0));
        let none = RunCost::new(
            WallSplit {
                wall_s: 0.0,
                ..wall
            },
            (0, 0),
            None,
        );
        assert_eq!((none.policy_share, none.bytes_per_path), (0.0, None));
    }

    #[test]
    fn the_high_water_mark_is_read_in_bytes() {
        let status = "Name:\tharness\nVmPeak:\t  900 kB\nVmHWM:\t   13700 kB\nVmRSS:\t 12 kB\n";
        assert_eq!(vm_hwm(status), Some(13700 * 1024));
        assert_eq!(vm_hwm("Name:\tx\n"), None);
    }

    #[test]
    fn a_run_alone_reads_its_peak_and_one_beside_another_does_not() {
        // Runs of their own: the process's may be busy with other tests' runs.
        static OURS: Runs = Runs::new();
        let start = || PeakMemory::start_among(&OURS);
        let alone = start();
        let beside = start();
        assert_eq!(beside.finish(), None, "it started while another measured");
        assert_eq!(alone.finish(), None, "another started while it measured");
        let resettable = std::fs::write("/proc/self/clear_refs", "5").is_ok();
        let again = start();
        let big = vec![1u8; 64 << 20];
        let peak = again.finish();
        if resettable {
            assert!(peak.is_some_and(|p| p >= big.len() as u64), "{peak:?}");
        }
        drop(big);
        let failed = start();
        drop(failed);
        assert_eq!(
            OURS.in_flight.load(Ordering::SeqCst),
            0,
            "a run that failed measures no more"
        );
    }
}
