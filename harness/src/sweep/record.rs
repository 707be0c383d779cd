//! One tidy CSV row per run: the run's parameters, then its measurements; units in the column
//! names. Wall-clock columns end in `wall_s`; in simulated rows every other column is the same
//! when an experiment is rerun with the same seeds. Live rows (`mode` = `live`) measure this
//! machine: their times change from run to run, their image hash does not.

use serde::Serialize;

use super::grid::RunSpec;
use crate::mode::Mode;
use crate::run::RunSummary;

/// One run of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RunRecord {
    /// The experiment's name.
    pub experiment: String,
    /// Scene.
    pub scene: String,
    /// Platform.
    pub platform: String,
    /// Composition.
    pub composition: String,
    /// Scheduler.
    pub scheduler: String,
    /// Maximum path length.
    pub depth: u32,
    /// Seed.
    pub seed: u64,
    /// Image width, pixels.
    pub width_px: u32,
    /// Image height, pixels.
    pub height_px: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// SceneData blocks.
    pub blocks: usize,
    /// GPU memories in blocks (empty: the platform's own).
    pub gpu_memory_blocks: Option<f64>,
    /// Main memories in blocks (empty: the platform's own).
    pub main_memory_blocks: Option<f64>,
    /// LAN bandwidth, MB/s (empty: the platform's own).
    pub lan_mb_s: Option<f64>,
    /// Relative standard deviation of the noise on job durations.
    pub noise: f64,
    /// Fixed-size pages (every block counted at the largest block's bytes).
    pub pages: bool,
    /// Progressive passes of one sample each.
    pub progressive: bool,
    /// `simulate`, or `live` on this machine's devices.
    pub mode: Mode,
    /// `ok`, or why the run failed.
    pub status: String,
    /// Frame time, seconds (simulated, or measured in live runs).
    pub frame_time_s: Option<f64>,
    /// Rays shot per second of frame time.
    pub throughput_rays_per_s: Option<f64>,
    /// Rays shot (radiance and shadow).
    pub rays: Option<u64>,
    /// Ray-block intersection tests.
    pub ray_block_intersections: Option<u64>,
    /// Bytes moved over every channel.
    pub moved_bytes: Option<u64>,
    /// Bytes read from disks.
    pub disk_bytes: Option<u64>,
    /// Bytes moved from main memories to GPUs.
    pub host_to_device_bytes: Option<u64>,
    /// Bytes moved from GPUs to main memories.
    pub device_to_host_bytes: Option<u64>,
    /// Bytes moved over the LAN.
    pub lan_bytes: Option<u64>,
    /// Simulated seconds devices' next jobs waited for data, summed over devices.
    pub fetch_stall_s: Option<f64>,
    /// Mean share of the frame the devices spent running jobs (0 to 1).
    pub mean_utilisation: Option<f64>,
    /// Blocks evicted.
    pub evictions: Option<u64>,
    /// The main memory's budget: its capacity in bytes of blocks (the first node's).
    pub main_memory_budget_bytes: Option<u64>,
    /// Most bytes of blocks the main memory held, as the residency counts them (the first
    /// node's).
    pub main_memory_peak_bytes: Option<u64>,
    /// Live runs: most bytes of blocks the main-memory cache really held.
    pub measured_main_peak_bytes: Option<u64>,
    /// Live runs: most bytes of block buffers the adapter really held.
    pub measured_gpu_peak_bytes: Option<u64>,
    /// E-jobs run.
    pub jobs: Option<u64>,
    /// Bytes of prefetches no job used.
    pub wasted_prefetch_bytes: Option<u64>,
    /// Simulated seconds of jobs' transfer hops, summed.
    pub job_transfer_s: Option<f64>,
    /// Share of that transfer time hidden behind computation (0 to 1).
    pub hidden_transfer_share: Option<f64>,
    /// Lower bound on the frame time (compute or I/O), seconds.
    pub lower_bound_s: Option<f64>,
    /// Lower bound over frame time (0 to 1).
    pub efficiency: Option<f64>,
    /// gmb-predict: predicted jobs chosen.
    pub predicted_jobs: Option<f64>,
    /// gmb-predict: share of predicted jobs chosen on ray counts the actual counts proved wrong.
    pub mis_ordering_rate: Option<f64>,
    /// gmb-predict: share of predicted jobs with T-jobs whose rays never came.
    pub mis_fetching_rate: Option<f64>,
    /// gmb-predict: the two rates summed, as Table 2 sums them.
    pub prediction_miss_rate: Option<f64>,
    /// The timing model's mean relative error over the run's jobs (0 to 1 and beyond).
    pub timing_model_error: Option<f64>,
    /// RMSE of the image against the experiment's reference (empty without one).
    pub rmse: Option<f64>,
    /// SHA-256 of the image (the same for every scheduler and platform).
    pub image_hash: String,
    /// Wall seconds of the run.
    pub wall_s: Option<f64>,
    /// Wall seconds inside the scheduler.
    pub scheduler_wall_s: Option<f64>,
    /// Calls of the scheduler.
    pub scheduler_calls: Option<u64>,
}

/// The columns that say what ran (the rest say what it measured); detail tables repeat them.
pub const PARAMETERS: usize = 18;

/// Every column, in order (plots and filters name these).
pub const COLUMNS: [&str; 51] = [
    "experiment",
    "scene",
    "platform",
    "composition",
    "scheduler",
    "depth",
    "seed",
    "width_px",
    "height_px",
    "spp",
    "blocks",
    "gpu_memory_blocks",
    "main_memory_blocks",
    "lan_mb_s",
    "noise",
    "pages",
    "progressive",
    "mode",
    "status",
    "frame_time_s",
    "throughput_rays_per_s",
    "rays",
    "ray_block_intersections",
    "moved_bytes",
    "disk_bytes",
    "host_to_device_bytes",
    "device_to_host_bytes",
    "lan_bytes",
    "fetch_stall_s",
    "mean_utilisation",
    "evictions",
    "main_memory_budget_bytes",
    "main_memory_peak_bytes",
    "measured_main_peak_bytes",
    "measured_gpu_peak_bytes",
    "jobs",
    "wasted_prefetch_bytes",
    "job_transfer_s",
    "hidden_transfer_share",
    "lower_bound_s",
    "efficiency",
    "predicted_jobs",
    "mis_ordering_rate",
    "mis_fetching_rate",
    "prediction_miss_rate",
    "timing_model_error",
    "rmse",
    "image_hash",
    "wall_s",
    "scheduler_wall_s",
    "scheduler_calls",
];

impl RunRecord {
    /// Returns the row of a run: its parameters, and its summary (with the image's RMSE
    /// against a reference, where there is one) or why it failed.
    pub fn new(
        experiment: &str,
        spec: &RunSpec,
        outcome: Result<&RunSummary, String>,
        rmse: Option<f64>,
    ) -> Self {
        let summary = outcome.as_ref().ok();
        let by_kind =
            |kind: &str| summary.map(|s| s.bytes_moved_by_kind.get(kind).copied().unwrap_or(0));
        let figure = |name: &str| summary.and_then(|s| s.scheduler_figures.get(name).copied());
        Self {
            experiment: experiment.into(),
            scene: spec.scene.clone(),
            platform: spec.platform.clone(),
            composition: spec.composition.clone(),
            scheduler: spec.scheduler.clone(),
            depth: spec.settings.max_depth,
            seed: spec.settings.seed,
            width_px: spec.settings.width,
            height_px: spec.settings.height,
            spp: spec.settings.spp,
            blocks: spec.blocks,
            gpu_memory_blocks: spec.gpu_memory_blocks,
            main_memory_blocks: spec.main_memory_blocks,
            lan_mb_s: spec.lan_mb_s,
            noise: spec.noise,
            pages: spec.pages,
            progressive: spec.progressive,
            mode: spec.mode,
            status: match &outcome {
                Ok(_) => "ok".into(),
                Err(why) => why.clone(),
            },
            frame_time_s: summary.map(|s| s.frame_time_s),
            throughput_rays_per_s: summary.map(|s| s.throughput_rays_per_s),
            rays: summary.map(|s| s.rays),
            ray_block_intersections: summary.map(|s| s.ray_block_intersections),
            moved_bytes: summary.map(|s| s.bytes_moved),
            disk_bytes: by_kind("disk"),
            host_to_device_bytes: by_kind("host_to_device"),
            device_to_host_bytes: by_kind("device_to_host"),
            lan_bytes: by_kind("lan"),
            fetch_stall_s: summary.map(|s| s.fetch_stall_s),
            mean_utilisation: summary
                .map(|s| s.utilisation.values().sum::<f64>() / s.utilisation.len().max(1) as f64),
            evictions: summary.map(|s| s.evictions),
            main_memory_budget_bytes: summary.and_then(|s| main_memory(&s.budget_bytes)),
            main_memory_peak_bytes: summary.and_then(|s| main_memory(&s.peak_resident_bytes)),
            measured_main_peak_bytes: summary
                .and_then(|s| s.measured_peak_bytes.get("main").copied()),
            measured_gpu_peak_bytes: summary
                .and_then(|s| s.measured_peak_bytes.get("gpu").copied()),
            jobs: summary.map(|s| s.jobs),
            wasted_prefetch_bytes: summary.map(|s| s.wasted_prefetch_bytes),
            job_transfer_s: summary.map(|s| s.job_transfer_s),
            hidden_transfer_share: summary.and_then(|s| s.hidden_transfer_share),
            lower_bound_s: summary.map(|s| s.lower_bound_s),
            efficiency: summary.map(|s| s.efficiency),
            predicted_jobs: figure("predicted_jobs"),
            mis_ordering_rate: figure("mis_ordering_rate"),
            mis_fetching_rate: figure("mis_fetching_rate"),
            prediction_miss_rate: figure("prediction_miss_rate"),
            timing_model_error: summary.map(|s| s.timing_model_error),
            rmse,
            image_hash: summary.map(|s| s.image_hash.clone()).unwrap_or_default(),
            wall_s: summary.map(|s| s.wall_s),
            scheduler_wall_s: summary.map(|s| s.scheduler_wall_s),
            scheduler_calls: summary.map(|s| s.scheduler_calls),
        }
    }

    /// Returns a column's value as text (empty when absent), or `None` for an unknown column.
    pub fn text(&self, column: &str) -> Option<String> {
        let value = serde_json::to_value(self).ok()?;
        value.get(column).map(|v| match v {
            serde_json::Value::String(s) => s.clone(),
            serde_json::Value::Null => String::new(),
            other => other.to_string(),
        })
    }

    /// Returns a column's value as a number, if it is one.
    pub fn number(&self, column: &str) -> Option<f64> {
        serde_json::to_value(self).ok()?.get(column)?.as_f64()
    }
}

/// Returns the first main memory's figure of a per-memory map (memories are named
/// `<node>/main`, in node order).
fn main_memory(by_memory: &std::collections::BTreeMap<String, u64>) -> Option<u64> {
    by_memory
        .iter()
        .find(|(name, _)| name.ends_with("/main"))
        .map(|(_, &bytes)| bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracer::shading::RenderSettings;

    #[test]
    fn the_columns_are_the_csv_header() {
        let spec = RunSpec {
            scene: "cornell".into(),
            platform: "serial".into(),
            composition: "all".into(),
            scheduler: "work-queue".into(),
            settings: RenderSettings {
                width: 4,
                height: 4,
                spp: 1,
                max_depth: 2,
                seed: 1,
            },
            blocks: 2,
            gpu_memory_blocks: None,
            main_memory_blocks: None,
            lan_mb_s: None,
            noise: 0.0,
            pages: false,
            progressive: false,
            mode: Mode::Simulate,
        };
        let record = RunRecord::new("test", &spec, Err("failed".into()), None);
        let mut writer = csv::Writer::from_writer(Vec::new());
        writer.serialize(&record).unwrap();
        let text = String::from_utf8(writer.into_inner().unwrap()).unwrap();
        let header = text.lines().next().unwrap();
        assert_eq!(header, COLUMNS.join(","));
        assert_eq!(COLUMNS[PARAMETERS - 1], "mode");
        assert_eq!(COLUMNS[PARAMETERS], "status");
        assert_eq!(record.text("status").as_deref(), Some("failed"));
        assert_eq!(record.text("frame_time_s").as_deref(), Some(""));
        assert_eq!(record.number("depth"), Some(2.0));
        assert_eq!(record.text("no-such-column"), None);
    }
}
