//! A run of the engine: one scene, one platform composition, one scheduler, simulated or live.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::Instant;

use scenes::blocks::{BlockStore, StoreReport};
use scenes::{BlockSet, LightSet, Scene, Subdivision};
use schedulers::platform::{Overrides, Platform, PlatformInstance, SceneSize};
use schedulers::registry::PolicySpec;
use serde::{Deserialize, Serialize};

use engine::{EngineSetup, FaultPlan, JobSample, PassSample};

use crate::bound::{BlockWork, BoundInput};
use crate::cost::{PeakMemory, RunCost, WallSplit};
use crate::error::HarnessError;
use crate::faults::FaultSchedule;
use crate::kernel_choice::KernelChoice;
use crate::limits;
use crate::live::{LiveSetup, check_live, gpu_devices, run_live};
use crate::mode::{Mode, default_block_dir};
use crate::noise::duration_factor;
use crate::pool::in_pool;
use crate::regime::{Regime, RegimeInput, measure};
use crate::scale::similar::Cut;
use crate::scale::{Knobs, scene_size};
use crate::tracer::film::Film;
use crate::tracer::jobs::JobContext;
use crate::tracer::limits::{MAX_DEPTH, MAX_SIDE, MAX_SPP};
use crate::tracer::shading::{RenderSettings, ShadingContext};
use crate::tracer::workload::FrameRun;

/// What to run.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRequest {
    /// Image size, samples, depth and seed.
    pub settings: RenderSettings,
    /// SceneData blocks.
    pub blocks: usize,
    /// How the scene is cut into blocks.
    pub subdivision: Subdivision,
    /// A shipped platform's name or a platform file.
    pub platform: String,
    /// The composition (the whole platform when `None`).
    pub composition: Option<String>,
    /// The policy, its text read and checked once.
    pub scheduler: PolicySpec,
    /// Changes to the platform's figures.
    pub overrides: Overrides,
    /// Relative standard deviation of the noise on job durations.
    pub noise: f64,
    /// Worker threads for the kernels (all cores when `None`).
    pub threads: Option<usize>,
    /// The intersection kernel.
    pub kernel: KernelChoice,
    /// Whether to record spans for a trace.
    pub record_spans: bool,
    /// Fixed-size pages: every block occupies and moves as many bytes as the largest.
    pub pages: bool,
    /// Progressive passes of one sample each, the next started when the last ends.
    pub progressive: bool,
    /// Simulated, or live on this machine's devices.
    pub mode: Mode,
    /// Live runs: where block files are kept ([`default_block_dir`] when `None`).
    pub block_dir: Option<PathBuf>,
    /// The scale knobs (simulated runs only; neutral by default).
    pub knobs: Knobs,
    /// Faults to inject (simulated runs only): none when `None`.
    pub faults: Option<FaultSchedule>,
    /// Whether to show a progress line on stderr while the run goes (a terminal's).
    pub progress: bool,
}

impl RunRequest {
    /// Checks what the request says on its own, as `harness run` refuses it: an image of 1
    /// to [`MAX_SIDE`] pixels a side, 1 to [`MAX_SPP`] samples, a depth of 1 to [`MAX_DEPTH`], noise
    /// in [0, 10], positive finite memory and LAN overrides, and the knobs
    /// ([`Knobs::check`]). The error names the parameter.
    pub fn check(&self) -> Result<(), HarnessError> {
        let s = &self.settings;
        let bad = |name: &str, message: String| HarnessError::Argument {
            name: name.into(),
            message,
        };
        for (name, value, most) in [
            ("width", s.width, MAX_SIDE),
            ("height", s.height, MAX_SIDE),
            ("spp", s.spp, MAX_SPP),
            ("depth", s.max_depth, MAX_DEPTH),
        ] {
            if !(1..=most).contains(&value) {
                return Err(bad(name, format!("{value} is not in 1..={most}")));
            }
        }
        if !(self.noise.is_finite() && (0.0..=10.0).contains(&self.noise)) {
            return Err(bad("noise", format!("{} must be in [0, 10]", self.noise)));
        }
        let o = &self.overrides;
        for (name, value) in [
            ("gpu-memory-blocks", o.gpu_memory.and_then(|c| c.blocks)),
            ("main-memory-blocks", o.main_memory.and_then(|c| c.blocks)),
            ("lan-mb-s", o.lan_bandwidth_mb_s),
        ] {
            if value.is_some_and(|v| !(v.is_finite() && v > 0.0)) {
                return Err(bad(name, "must be positive".into()));
            }
        }
        self.knobs.check()
    }

    /// Returns a simulated request of `scheduler` on the whole of `platform`: `blocks` k-d tree
    /// blocks, the platform's own figures, no noise, all cores, the CPU kernel, no spans,
    /// exact block sizes, every sample at once. Change what differs with struct update syntax.
    ///
    /// # Panics
    ///
    /// On a `scheduler` text the registry refuses: a request names a policy checked before
    /// (give a [`PolicySpec`] in place of the text, with struct update syntax, otherwise).
    pub fn new(settings: RenderSettings, blocks: usize, platform: &str, scheduler: &str) -> Self {
        Self {
            settings,
            blocks,
            subdivision: Subdivision::KdTree,
            platform: platform.into(),
            composition: None,
            scheduler: PolicySpec::parse(scheduler).expect("a registered policy's text"),
            overrides: Overrides::default(),
            noise: 0.0,
            threads: None,
            kernel: KernelChoice::default(),
            record_spans: false,
            pages: false,
            progressive: false,
            mode: Mode::Simulate,
            block_dir: None,
            knobs: Knobs::default(),
            faults: None,
            progress: false,
        }
    }
}

/// A finished run.
#[derive(Debug)]
pub struct RunResult {
    /// What the engine measured, the image included.
    pub run: FrameRun,
    /// The summary written with `--summary`.
    pub summary: RunSummary,
    /// Each compute device's name and device model, by device index.
    pub devices: Vec<(String, String)>,
}

/// What `harness run --summary` writes. Wall-clock fields end in `wall_s`, and `cost` is
/// measured on the machine too; everything else is the same for the same inputs.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunSummary {
    /// Scene name.
    pub scene: String,
    /// Triangles in the scene.
    pub triangles: usize,
    /// Platform.
    pub platform: String,
    /// Composition.
    pub composition: String,
    /// Scheduler.
    pub scheduler: String,
    /// Seed.
    pub seed: u64,
    /// Samples per pixel.
    pub spp: u32,
    /// Maximum radiance rays per path.
    pub depth: u32,
    /// SceneData blocks.
    pub blocks: usize,
    /// Sum of the blocks' bytes (as stored: padded with `pages`, times the block-byte scale).
    pub scene_bytes: u64,
    /// Fixed-size pages: every block counted at the largest block's bytes.
    pub pages: bool,
    /// Image width.
    pub width: u32,
    /// Image height.
    pub height: u32,
    /// Noise on job durations.
    pub noise: f64,
    /// Progressive passes of one sample each.
    pub progressive: bool,
    /// The intersection kernel (`cpu`, `wgpu`; live runs: `cpu`, or `cpu+wgpu` with a GPU).
    pub kernel: String,
    /// `simulate`, or `live`: then times are wall-clock seconds on this machine.
    pub mode: String,
    /// Frame time in seconds, AdditiveCompose included: simulated, or measured live.
    pub frame_time_s: f64,
    /// Simulated seconds of AdditiveCompose.
    pub compose_s: f64,
    /// Radiance rays shot.
    pub radiance_rays: u64,
    /// Shadow rays shot.
    pub shadow_rays: u64,
    /// All rays shot, each counted once however many blocks it visited.
    pub rays: u64,
    /// Ray-block intersection tests.
    pub ray_block_intersections: u64,
    /// Rays per simulated second (each traced ray counted as the ray weight).
    pub throughput_rays_per_s: f64,
    /// With progressive passes, rays per second over the passes after the first (memories
    /// warm: the paper's peak throughput); absent with fewer than two passes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steady_rays_per_s: Option<f64>,
    /// Rays created.
    pub rays_created: u64,
    /// Rays finished: equal to `rays_created`, or the run fails.
    pub rays_finished: u64,
    /// SHA-256 of the accumulated fixed-point image.
    pub image_hash: String,
    /// Bytes moved over every channel.
    pub bytes_moved: u64,
    /// Bytes moved per channel kind.
    pub bytes_moved_by_kind: BTreeMap<String, u64>,
    /// Simulated seconds devices' next jobs waited for their data, summed over devices.
    pub fetch_stall_s: f64,
    /// Share of the frame each device spent running jobs.
    pub utilisation: BTreeMap<String, f64>,
    /// Most bytes of blocks each memory held, as the residency the policies see counts them
    /// (a load counts from its start).
    pub peak_resident_bytes: BTreeMap<String, u64>,
    /// Each memory's capacity in bytes of blocks: the run's budget.
    pub budget_bytes: BTreeMap<String, u64>,
    /// Live runs: bytes of blocks the main-memory cache (`main`) and the adapter (`gpu`)
    /// really held at most; empty for simulated runs.
    pub measured_peak_bytes: BTreeMap<String, u64>,
    /// Live runs: what opening the block files found (kept, written, replaced because they
    /// did not validate, stale temporaries removed); `None` for simulated runs.
    pub block_files: Option<scenes::blocks::StoreReport>,
    /// Blocks evicted.
    pub evictions: u64,
    /// Bytes moved by the policy's prefetches whose block no job used where it landed.
    pub wasted_prefetch_bytes: u64,
    /// What became of the policy's prefetches: issued, arrived (then used, evicted unused or
    /// unused at the end), never started, dropped part way.
    pub prefetches: engine::PrefetchCounts,
    /// Simulated seconds of the hops of jobs' transfers (blocks and ray chunks), summed.
    pub job_transfer_s: f64,
    /// Share of that transfer time hidden behind computation: the part of each hop during
    /// which the device whose job needed it was running another job (none without transfers).
    pub hidden_transfer_share: Option<f64>,
    /// A lower bound on the frame time: the larger of the compute bound (all the work the
    /// kernels did, spread over every device at its speed, setup ignored) and the I/O bound
    /// (every used block read off the disks once, all disks at once).
    pub lower_bound_s: f64,
    /// `lower_bound_s / frame_time_s`: how close the schedule came to the bound.
    pub efficiency: f64,
    /// A lower bound that also counts data movement, at least `lower_bound_s`: the optimum
    /// of a linear program over which share of each block's work each device does, with the
    /// bytes those shares need on the disks, the GPUs' links and the LAN (see
    /// [`crate::bound`]); absent when its program could not be solved (`data_bound_absent`
    /// says why).
    pub data_bound_s: Option<f64>,
    /// `data_bound_s / frame_time_s`, absent with the data bound.
    pub data_efficiency: Option<f64>,
    /// Why the data bound is absent; absent when it is not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data_bound_absent: Option<String>,
    /// The timing model's mean relative error over the E-jobs run: the mean of
    /// |predicted - simulated| / simulated, each prediction made when its job started.
    pub timing_model_error: f64,
    /// With progressive passes, the simulated second each pass's last ray finished.
    pub pass_end_s: Vec<f64>,
    /// The policy's own figures (for `gmb-predict`: its prediction misses), by name; each
    /// declared with a line in the policy's registry entry.
    #[serde(default)]
    pub figures: BTreeMap<String, f64>,
    /// E-jobs run.
    pub jobs: u64,
    /// E-jobs by their rays, in powers of two: entry k counts the jobs of 2^k to 2^(k+1) - 1
    /// rays (each traced ray counted as the ray weight).
    #[serde(default)]
    pub jobs_by_rays_log2: Vec<u64>,
    /// Events handled.
    pub events: u64,
    /// Wall seconds of the run (engine, kernels and scheduler).
    pub wall_s: f64,
    /// Wall seconds inside the intersection kernels.
    pub kernel_wall_s: f64,
    /// Wall seconds inside jobs: kernels plus the shading and routing they feed.
    pub job_wall_s: f64,
    /// Wall seconds inside the scheduler: its calls, and what it does with the news of
    /// finished jobs and lost devices.
    pub scheduler_wall_s: f64,
    /// Calls of the scheduler (its wall seconds over these: the cost of one decision).
    pub scheduler_calls: u64,
    /// Wall seconds to subdivide the scene and build its BVHs.
    pub build_wall_s: f64,
    /// What the run cost this machine: wall time per ray, where it went, peak memory.
    #[serde(default)]
    pub cost: RunCost,
    /// The scale knobs as applied (a preset's values filled in).
    pub knobs: Knobs,
    /// The ratios the run reached (a similar frame's: those of the frame it stands for).
    pub regime: Regime,
    /// A similar frame ([`crate::scale::similar`]): the frame it stands for and that frame's
    /// times and counts; absent when the run stands for itself. The fields above are the
    /// run as simulated, but for its bytes moved, which are already the large frame's (a ray
    /// weighs L times its bytes on the wire), and its shares and throughput, which are the
    /// same.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub similar: Option<SimilarSummary>,
    /// With a fault schedule: the schedule, what it lost and what recovery made again; absent
    /// without one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub faults: Option<FaultSummary>,
}

/// What a similar frame stands for: the large frame, and its figures (the run's times and
/// ray counts times L).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SimilarSummary {
    /// The large frame has L times the run's paths.
    pub l: u64,
    /// How the frame was cut.
    pub cut: Cut,
    /// The large frame's width.
    pub width: u32,
    /// The large frame's height.
    pub height: u32,
    /// The large frame's samples per pixel.
    pub spp: u32,
    /// The large frame's frame time, in seconds.
    pub frame_time_s: f64,
    /// The large frame's rays (each counted once).
    pub rays: u64,
    /// The large frame's ray-block intersection tests.
    pub ray_block_intersections: u64,
    /// The large frame's fetch stall, summed over devices.
    pub fetch_stall_s: f64,
    /// The large frame's lower bound on its frame time.
    pub lower_bound_s: f64,
    /// The large frame's data bound (absent with the run's).
    pub data_bound_s: Option<f64>,
}

/// What a run with faults reports beside the usual counters.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FaultSummary {
    /// The schedule as written.
    pub schedule: String,
    /// Each step as it happened: simulated second, and what.
    pub steps: Vec<(f64, String)>,
    /// The frame time of the same run without faults, when a time was given as its share.
    pub fault_free_frame_s: Option<f64>,
    /// `frame_time_s / fault_free_frame_s - 1`: what the faults cost.
    pub overhead: Option<f64>,
    /// The schedule's first fault's time as a share of the fault-free frame: as written when
    /// given as one (`50%`), else its seconds over the fault-free frame's.
    pub first_at_share: Option<f64>,
    /// Rays created by paths traced again (camera rays and the rays they led to).
    pub rays_retraced: u64,
    /// What was lost and what recovery made again.
    #[serde(flatten)]
    pub recovery: engine::RecoveryCounts,
}

/// Runs `scene` on the request's platform and scheduler in a pool of the requested threads.
pub fn run_scene(scene: &Scene, request: &RunRequest) -> Result<RunResult, HarnessError> {
    in_pool(request.threads, || run_in_pool(scene, request))?
}

fn run_in_pool(scene: &Scene, request: &RunRequest) -> Result<RunResult, HarnessError> {
    let build_start = Instant::now();
    let blocks = BlockSet::build(scene, request.blocks, request.subdivision)?;
    run_with_blocks(scene, &blocks, request, build_start.elapsed().as_secs_f64())
}

/// Returns the mean relative error of the jobs' predicted durations (0 without jobs).
fn timing_model_error(samples: &[JobSample]) -> f64 {
    let (sum, jobs) =
        samples
            .iter()
            .filter(|s| s.seconds > 0.0)
            .fold((0.0, 0usize), |(sum, n), s| {
                (
                    sum + (s.predicted_seconds - s.seconds).abs() / s.seconds,
                    n + 1,
                )
            });
    sum / jobs.max(1) as f64
}

/// Runs a frame live: the blocks stored as files (written once, kept across runs), and the
/// adapter opened afresh when the platform has a GPU device, so that what it holds is this
/// run's. Returns the run, the kernels' name and what opening the block files found.
fn live(
    setup: EngineSetup<JobContext>,
    blocks: &BlockSet,
    request: &RunRequest,
) -> Result<(FrameRun, String, Option<StoreReport>), HarnessError> {
    check_live(setup.platform, request.noise, setup.record_spans)?;
    let root = request.block_dir.clone().unwrap_or_else(default_block_dir);
    let (store, report) = BlockStore::open(&root, blocks)?;
    let has_gpu = gpu_devices(setup.platform) > 0;
    let gpu = has_gpu
        .then(|| {
            kernels::WgpuKernel::new().map_err(|e| HarnessError::Argument {
                name: "platform".into(),
                message: format!("its GPU device runs on the wgpu adapter: {e}"),
            })
        })
        .transpose()?;
    let name = if has_gpu { "cpu+wgpu" } else { "cpu" };
    let run = run_live(
        setup,
        LiveSetup {
            store: &store,
            gpu: gpu.as_ref(),
        },
    )?;
    Ok((run, name.to_owned(), Some(report)))
}

/// Returns the bytes each block occupies and moves: its own, or with `pages` the largest
/// block's (fixed-size pages, as a paging system would store them).
pub fn wire_bytes(blocks: &BlockSet, pages: bool) -> Vec<u64> {
    let exact: Vec<u64> = blocks.blocks.iter().map(|b| b.byte_size()).collect();
    match (pages, exact.iter().max()) {
        (true, Some(&largest)) => vec![largest; exact.len()],
        _ => exact,
    }
}

/// What a request resolves to before it runs: the platform sized and scaled for the scene,
/// the knobs with a preset's values filled in, how a similar frame is cut, and the bytes
/// each block occupies and moves.
struct Resolved {
    instance: PlatformInstance,
    knobs: Knobs,
    cut: Cut,
    /// The frame traced: the request's, cut L-fold for a similar frame.
    settings: RenderSettings,
    block_bytes: Vec<u64>,
    size: SceneSize,
}

impl Resolved {
    /// Resolves a request on `blocks`: checks the knobs against the mode, fills in a preset,
    /// cuts a similar frame and scales the platform (block bytes, setups, and a similar
    /// frame's fixed costs).
    fn new(blocks: &BlockSet, request: &RunRequest) -> Result<Self, HarnessError> {
        request.check()?;
        let platform = Platform::load(&request.platform)?;
        if request.mode == Mode::Live && !request.knobs.neutral() {
            return Err(HarnessError::Argument {
                name: "mode".into(),
                message: "the scale knobs (block and setup scales, ray weight, memories in GB, \
                          disk, placement, regime, similar frames) change the model: simulated \
                          runs only"
                    .into(),
            });
        }
        let stored = wire_bytes(blocks, request.pages);
        let knobs = request.knobs.resolved(stored.iter().sum())?;
        limits::check_bytes(&stored, &knobs)?;
        let cut = Cut::of(&request.settings, knobs.similar, request.progressive)?;
        let block_bytes = knobs.scaled_bytes(stored);
        let size = scene_size(&block_bytes);
        let overrides = knobs.overrides(&request.overrides)?;
        let mut instance =
            platform.instantiate(request.composition.as_deref(), size, &overrides)?;
        for cost in &mut instance.costs {
            cost.setup_s *= knobs.setup_scale;
        }
        cut.scale(&mut instance);
        limits::check_steps(&instance, &block_bytes, &knobs, request.faults.as_ref())?;
        Ok(Self {
            instance,
            settings: cut.frame(request.settings),
            knobs,
            cut,
            block_bytes,
            size,
        })
    }

    /// Returns the request's fault plan on the resolved platform (`None` without faults),
    /// shares of the frame taken of `fault_free_s`; faults are refused live (paths are no
    /// longer than recovery follows: [`MAX_DEPTH`], which every request keeps to).
    fn fault_plan(
        &self,
        request: &RunRequest,
        fault_free_s: Option<f64>,
    ) -> Result<Option<FaultPlan>, HarnessError> {
        let Some(schedule) = &request.faults else {
            return Ok(None);
        };
        let refuse = |message: String| HarnessError::Argument {
            name: "faults".into(),
            message: format!("`{}`: {message}", schedule.text),
        };
        if request.mode == Mode::Live {
            return Err(refuse("faults are injected in simulated runs only".into()));
        }
        schedule
            .resolve(&self.instance, fault_free_s, self.cut.time_scale())
            .map(Some)
    }
}

/// Checks a request on `blocks` as its run would before it starts, without running it: the
/// request on its own, its platform and knobs resolved and held to the limits, its scheduler,
/// and its faults resolved on the platform (shares of the frame taken of a frame of a
/// second). A sweep checks every run so before the first.
pub fn check_request(blocks: &BlockSet, request: &RunRequest) -> Result<(), HarnessError> {
    let resolved = Resolved::new(blocks, request)?;
    resolved.fault_plan(request, Some(1.0))?;
    Ok(())
}

/// Returns the frame time of the request without its faults, when its fault times are
/// shares of that frame.
fn fault_free_frame(
    scene: &Scene,
    blocks: &BlockSet,
    request: &RunRequest,
    build_wall_s: f64,
) -> Result<Option<f64>, HarnessError> {
    match &request.faults {
        Some(schedule) if schedule.needs_fault_free_frame() => {
            let fault_free = RunRequest {
                faults: None,
                ..request.clone()
            };
            Ok(Some(
                run_with_blocks(scene, blocks, &fault_free, build_wall_s)?
                    .summary
                    .frame_time_s,
            ))
        }
        _ => Ok(None),
    }
}

/// Runs `scene` already cut into `blocks` (built from the request's block count and
/// subdivision, `build_wall_s` ago) on the current rayon pool. Sweeps and benches that run
/// many configurations on one block set build it once.
pub fn run_with_blocks(
    scene: &Scene,
    blocks: &BlockSet,
    request: &RunRequest,
    build_wall_s: f64,
) -> Result<RunResult, HarnessError> {
    let resolved = Resolved::new(blocks, request)?;
    let scheduler = request.scheduler.build(resolved.cut.time_scale());
    let lights = LightSet::new(scene);
    let shading = ShadingContext::new(scene, &lights, resolved.settings);
    // Live runs pick each device's kernel (the CPU's, the adapter's) themselves.
    let kernel = match request.mode {
        Mode::Simulate => request.kernel.open()?,
        Mode::Live => KernelChoice::Cpu.open()?,
    };
    let ctx = JobContext {
        blocks,
        shading,
        kernel: kernel.as_ref(),
    };
    let fault_free_s = fault_free_frame(scene, blocks, request, build_wall_s)?;
    let fault_plan = resolved.fault_plan(request, fault_free_s)?;
    let setup = EngineSetup {
        workload: &ctx,
        platform: &resolved.instance,
        scheduler,
        record_spans: request.record_spans,
        block_bytes: resolved.block_bytes.clone(),
        progressive: request.progressive,
        ray_weight: resolved.knobs.ray_weight,
        faults: fault_plan.as_ref(),
        wire: resolved.cut.wire(),
        progress: request
            .progress
            .then_some(&show_progress as &dyn Fn(engine::Progress)),
    };
    let noise = |job| duration_factor(request.noise, request.settings.seed, job);
    let peak_memory = PeakMemory::start();
    engine::ready_policy_clock();
    let start = Instant::now();
    let (run, kernel_name, block_files) = match request.mode {
        Mode::Simulate => (
            engine::simulate(setup, &noise)?,
            kernel.name().to_owned(),
            None,
        ),
        Mode::Live => live(setup, blocks, request)?,
    };
    let wall_s = start.elapsed().as_secs_f64();
    let peak_rss_bytes = peak_memory.finish();
    let ran = Ran {
        scene,
        blocks,
        request,
        resolved: &resolved,
        run: &run,
        kernel_name,
        block_files,
        fault_plan: fault_plan.as_ref(),
        fault_free_s,
        wall_s,
        peak_rss_bytes,
        build_wall_s,
    };
    let summary = ran.summary()?;
    let devices = resolved
        .instance
        .dcg
        .devices
        .iter()
        .map(|d| (d.name.clone(), d.model.clone()))
        .collect();
    Ok(RunResult {
        run,
        summary,
        devices,
    })
}

/// A finished run and what it ran: what its summary is made of.
struct Ran<'a> {
    scene: &'a Scene,
    blocks: &'a BlockSet,
    request: &'a RunRequest,
    resolved: &'a Resolved,
    run: &'a FrameRun,
    kernel_name: String,
    block_files: Option<StoreReport>,
    fault_plan: Option<&'a FaultPlan>,
    fault_free_s: Option<f64>,
    wall_s: f64,
    /// The process's peak resident bytes during the run, when it was measured.
    peak_rss_bytes: Option<u64>,
    build_wall_s: f64,
}

impl Ran<'_> {
    /// Returns the run's summary: what it was, what it measured, its bounds, its ratios.
    fn summary(self) -> Result<RunSummary, HarnessError> {
        let (run, resolved, request) = (self.run, self.resolved, self.request);
        let instance = &resolved.instance;
        let knobs = &resolved.knobs;
        let stats = &run.stats;
        let frame_time_s = run.frame_time.secs();
        let metrics = &run.metrics;
        let block_bytes = &resolved.block_bytes;
        let homes: Vec<_> = (0..block_bytes.len() as u32)
            .map(|b| instance.dcg.homes(b))
            .collect();
        let bounds = BoundInput {
            instance,
            work: &BlockWork::per_block(&metrics.job_samples, block_bytes.len()),
            block_bytes,
            homes: &homes,
        }
        .bounds();
        let settings = resolved.settings;
        let faults = self.faults(frame_time_s);
        let pass_end_s: Vec<f64> = run.passes.iter().map(|p| p.time_s).collect();
        let rays = stats.rays() * knobs.ray_weight;
        let regime = measure(&RegimeInput {
            instance,
            block_bytes,
            metrics,
            frame_time_s,
            rays,
            pass_end_s: &pass_end_s,
            similar: resolved.cut.l,
        });
        let similar = similar_summary(request, resolved, run, &bounds);
        Ok(RunSummary {
            scene: self.scene.name.clone(),
            triangles: self.scene.triangles.len(),
            platform: instance.platform.clone(),
            composition: instance.composition.clone(),
            scheduler: request.scheduler.text().to_owned(),
            seed: settings.seed,
            spp: settings.spp,
            depth: settings.max_depth,
            blocks: self.blocks.blocks.len(),
            scene_bytes: resolved.size.total_bytes,
            pages: request.pages,
            width: settings.width,
            height: settings.height,
            noise: request.noise,
            progressive: request.progressive,
            kernel: self.kernel_name,
            block_files: self.block_files,
            mode: request.mode.label().into(),
            frame_time_s,
            compose_s: run.compose_s,
            radiance_rays: stats.radiance_created,
            shadow_rays: stats.shadow_created,
            rays: stats.rays(),
            ray_block_intersections: stats.ray_block_intersections,
            throughput_rays_per_s: rays as f64 / frame_time_s.max(1e-12),
            steady_rays_per_s: steady_rays_per_s(&run.passes, knobs.ray_weight),
            rays_created: stats.radiance_created + stats.shadow_created,
            rays_finished: stats.radiance_finished + stats.shadow_finished,
            image_hash: run.film.hash(),
            bytes_moved: metrics.bytes_moved.values().sum(),
            bytes_moved_by_kind: by_label(&metrics.bytes_moved),
            fetch_stall_s: run.fetch_stall_s,
            utilisation: run.utilisation.iter().cloned().collect(),
            peak_resident_bytes: run.peak_resident.iter().cloned().collect(),
            budget_bytes: budgets(instance),
            measured_peak_bytes: run
                .measured_peak
                .map(|p| BTreeMap::from([("main".to_owned(), p.main), ("gpu".to_owned(), p.gpu)]))
                .unwrap_or_default(),
            evictions: metrics.evictions,
            wasted_prefetch_bytes: run.wasted_prefetch_bytes,
            prefetches: run.prefetches,
            job_transfer_s: metrics.job_transfer_s,
            hidden_transfer_share: (metrics.job_transfer_s > 0.0)
                .then(|| metrics.hidden_transfer_s / metrics.job_transfer_s),
            lower_bound_s: bounds.lower_bound_s,
            efficiency: bounds.lower_bound_s / frame_time_s.max(1e-12),
            data_bound_s: bounds.data_bound_s.as_ref().ok().copied(),
            data_efficiency: bounds
                .data_bound_s
                .as_ref()
                .ok()
                .map(|b| b / frame_time_s.max(1e-12)),
            data_bound_absent: bounds.data_bound_s.as_ref().err().cloned(),
            timing_model_error: timing_model_error(&metrics.job_samples),
            pass_end_s,
            figures: run
                .scheduler_figures
                .iter()
                .map(|&(name, value)| (name.to_owned(), value))
                .collect(),
            jobs: metrics.jobs,
            jobs_by_rays_log2: jobs_by_rays_log2(&metrics.job_samples),
            events: run.events,
            wall_s: self.wall_s,
            kernel_wall_s: metrics.kernel_wall_s,
            job_wall_s: metrics.job_wall_s,
            scheduler_wall_s: metrics.scheduler_wall_s,
            scheduler_calls: metrics.scheduler_calls,
            build_wall_s: self.build_wall_s,
            cost: RunCost::new(
                WallSplit {
                    wall_s: self.wall_s,
                    scheduler_wall_s: metrics.scheduler_wall_s,
                    job_wall_s: metrics.job_wall_s,
                    kernel_wall_s: metrics.kernel_wall_s,
                },
                (stats.rays(), settings.paths()),
                self.peak_rss_bytes,
            ),
            regime,
            knobs: knobs.clone(),
            similar,
            faults,
        })
    }

    /// Returns the faults section: the schedule, its steps, what it cost against the
    /// fault-free frame, what it lost and what recovery made again (`None` without faults).
    fn faults(&self, frame_time_s: f64) -> Option<FaultSummary> {
        let (schedule, plan, recovery) =
            match (&self.request.faults, self.fault_plan, self.run.recovery) {
                (Some(schedule), Some(plan), Some(recovery)) => (schedule, plan, recovery),
                _ => return None,
            };
        let fault_free_s = self.fault_free_s;
        Some(FaultSummary {
            schedule: schedule.text.clone(),
            // Steps after the frame's end do not happen (one at its last instant does).
            steps: plan
                .steps
                .iter()
                .filter(|s| s.at <= self.run.frame_time)
                .map(|s| (s.at.secs(), s.label.clone()))
                .collect(),
            fault_free_frame_s: fault_free_s,
            overhead: fault_free_s.map(|f| frame_time_s / f.max(1e-12) - 1.0),
            first_at_share: schedule.first_at_share(fault_free_s, self.resolved.cut.time_scale()),
            rays_retraced: self.run.stats.retraced,
            recovery,
        })
    }
}

/// Returns what a similar frame stands for (`None` for a run that stands for itself): the
/// large frame, and its times and counts.
fn similar_summary(
    request: &RunRequest,
    resolved: &Resolved,
    run: &FrameRun,
    bounds: &crate::bound::Bounds,
) -> Option<SimilarSummary> {
    let l = resolved.cut.l;
    let times = l as f64;
    (l > 1).then(|| SimilarSummary {
        l,
        cut: resolved.cut,
        width: request.settings.width,
        height: request.settings.height,
        spp: request.settings.spp,
        frame_time_s: run.frame_time.secs() * times,
        rays: run.stats.rays() * l,
        ray_block_intersections: run.stats.ray_block_intersections * l,
        fetch_stall_s: run.fetch_stall_s * times,
        lower_bound_s: bounds.lower_bound_s * times,
        data_bound_s: bounds.data_bound_s.as_ref().ok().map(|b| b * times),
    })
}

/// Returns the bytes moved per channel kind, by the kind's label.
fn by_label(bytes: &BTreeMap<schedulers::dcg::ChannelKind, u64>) -> BTreeMap<String, u64> {
    (bytes.iter())
        .map(|(k, v)| (k.label().to_owned(), *v))
        .collect()
}

/// Returns each memory's capacity in bytes of blocks (disks aside): the run's budgets.
fn budgets(instance: &PlatformInstance) -> BTreeMap<String, u64> {
    (instance.dcg.memories.iter())
        .filter(|m| m.kind != schedulers::dcg::MemoryKind::Disk)
        .map(|m| (m.name.clone(), m.capacity))
        .collect()
}

/// Shows how a long run stands on one line of stderr, written over each time.
fn show_progress(p: engine::Progress) {
    eprint!(
        "\r  simulated {:.4} s, {:.2} M rays finished, {} events ",
        p.time_s,
        p.rays_finished as f64 / 1e6,
        p.events
    );
}

/// Returns the jobs counted by their rays in powers of two (a job of no ray counts as one).
fn jobs_by_rays_log2(jobs: &[JobSample]) -> Vec<u64> {
    let mut counts = Vec::new();
    for job in jobs {
        let k = job.rays.max(1).ilog2() as usize;
        if counts.len() <= k {
            counts.resize(k + 1, 0);
        }
        counts[k] += 1;
    }
    counts
}

impl RunSummary {
    /// Returns the share of the jobs with fewer than `rays` rays, counted in powers of two
    /// (`rays` rounded down to one); `None` without jobs.
    pub fn share_of_jobs_below(&self, rays: u64) -> Option<f64> {
        let total: u64 = self.jobs_by_rays_log2.iter().sum();
        let below: u64 = self
            .jobs_by_rays_log2
            .iter()
            .take(rays.max(1).ilog2() as usize)
            .sum();
        (total > 0).then(|| below as f64 / total as f64)
    }
}

/// Returns the throughput over the progressive passes after the first (memories warm, as
/// the paper's peak throughput is measured): the rays of passes 2 to n over the time from
/// the first pass's end to the last's (each traced ray counted as the ray weight); `None`
/// with fewer than two passes.
fn steady_rays_per_s(passes: &[PassSample<Film>], ray_weight: u64) -> Option<f64> {
    let (first, last) = (passes.first()?, passes.last()?);
    let seconds = last.time_s - first.time_s;
    (passes.len() > 1 && seconds > 0.0)
        .then(|| (last.rays - first.rays) as f64 * ray_weight as f64 / seconds)
}
