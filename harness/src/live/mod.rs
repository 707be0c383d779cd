//! Live mode: the engine's backend on wall-clock time, with this machine's real devices doing
//! the work; the same event loop and the same policies as a simulated run.
//!
//! - Each CPU device is a rayon pool of its own (one thread: a catalog CPU model is one
//!   core), and the GPU device is the wgpu adapter, driven by a thread of its own. A started
//!   job goes to its device's thread; the engine learns its end from the completion.
//! - Blocks live once as files on disk ([`BlockStore`]). A block's hop into main memory reads
//!   its file with real I/O (the file's cached pages dropped first) into the main-memory cache;
//!   a hop into GPU memory uploads it to the adapter. Each medium's moves run on a thread of
//!   its own, one at a time, as the simulator moves them.
//! - Memories are held to their capacities, the run's byte budgets: the residency the policies
//!   see decides what is loaded and evicted, and what the cache and the adapter really hold is
//!   measured against the budget after every load (a load over it fails the run).
//! - Ray chunks and framebuffers stay in host memory: the wgpu kernel uploads the rays it
//!   traces inside its job, so their hops take no time here.
//!
//! The policies cannot tell the modes apart: they see the same view, with `now` the wall
//! clock since the frame began as of the last completion the engine took in; a move running
//! past its modelled end is shown ending now, as a simulated run would show it.
//!
//! A job's duration runs from the engine instant that started it to the instant it handled its
//! end, so it includes the engine's own delay around the job (taking in completions, the
//! policy's call): `harness calibrate` folds that into the device's setup, which is how the
//! simulator, whose engine costs nothing, accounts for it.

mod threads;

use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender, channel};
use std::time::Instant;

use engine::{
    Backend, Cargo, Completion, Completions, EngineError, EngineSetup, JobInput, JobStart,
    MeasuredPeak, MoveStart,
};
use kernels::{CpuKernel, WgpuKernel};
use scenes::SceneBlock;
use scenes::blocks::store::BlockStore;
use schedulers::dcg::{Channel, DeviceKind, MemoryKind};
use schedulers::platform::PlatformInstance;
use schedulers::{BlockId, DeviceId, SimTime};

use crate::error::HarnessError;
use crate::tracer::jobs::JobContext;
use crate::tracer::workload::FrameRun;
use threads::{Done, JobTask, Move, MoveTask, Source};

/// What live mode needs beyond a simulated run's setup.
#[derive(Clone, Copy)]
pub struct LiveSetup<'a> {
    /// The scene's blocks as files.
    pub store: &'a BlockStore,
    /// The adapter the platform's GPU device runs on (needed when it has one).
    pub gpu: Option<&'a WgpuKernel>,
}

/// Runs one frame live. The platform must be this machine's shape: one disk, one main memory,
/// at most one GPU device (the adapter), no network.
pub fn run_live<'a>(
    setup: EngineSetup<'_, JobContext<'a>>,
    live: LiveSetup<'a>,
) -> Result<FrameRun, HarnessError> {
    check_shape(setup.platform, setup.record_spans)?;
    if live.gpu.is_none() && gpu_devices(setup.platform) > 0 {
        return Err(argument(
            "platform",
            "it has a GPU device and no wgpu adapter was opened",
        ));
    }
    std::thread::scope(|scope| {
        let backend = Live::start(scope, setup.workload, setup.platform, live)?;
        Ok(engine::run(setup, backend)?)
    })
}

fn argument(name: &str, message: &str) -> HarnessError {
    HarnessError::Argument {
        name: name.into(),
        message: message.into(),
    }
}

/// Refuses, before anything is written or opened, what a live run cannot be: a platform of
/// several nodes or main memories or GPUs (this machine has one adapter), noise on durations
/// (the clock gives them), or a trace.
pub fn check_live(
    platform: &PlatformInstance,
    noise: f64,
    record_spans: bool,
) -> Result<(), HarnessError> {
    check_shape(platform, record_spans)?;
    if noise != 0.0 {
        return Err(argument(
            "noise",
            "live runs take their durations from the clock",
        ));
    }
    Ok(())
}

/// Refuses a platform that is not this machine's shape, or a trace.
fn check_shape(platform: &PlatformInstance, record_spans: bool) -> Result<(), HarnessError> {
    let dcg = &platform.dcg;
    let count = |kind| dcg.memories.iter().filter(|m| m.kind == kind).count();
    let refuse = |why: String| {
        Err(argument(
            "platform",
            &format!(
                "{} cannot run live on this machine: {why}",
                platform.platform
            ),
        ))
    };
    if count(MemoryKind::Disk) != 1 || count(MemoryKind::Main) != 1 {
        return refuse("live mode runs on one node (one disk, one main memory)".into());
    }
    let gpus = gpu_devices(platform);
    if gpus > 1 {
        return refuse(format!(
            "{gpus} GPU devices, and this machine has one adapter"
        ));
    }
    if record_spans {
        return Err(argument(
            "trace",
            "timelines are drawn from simulated runs (live spans are not recorded)",
        ));
    }
    Ok(())
}

/// Returns the platform's GPU devices.
pub fn gpu_devices(platform: &PlatformInstance) -> usize {
    platform
        .dcg
        .devices
        .iter()
        .filter(|d| d.kind == DeviceKind::Gpu)
        .count()
}

/// The live backend of a run: the device and medium threads, the completion channel, the
/// clock and the main-memory block cache.
struct Live<'a> {
    start: Instant,
    /// Each device's kind and name, by id.
    devices: Vec<(DeviceKind, String)>,
    jobs: Vec<Sender<JobTask<'a>>>,
    moves: Vec<Sender<MoveTask>>,
    done: Receiver<Done<'a>>,
    gpu: Option<&'a WgpuKernel>,
    main_budget: u64,
    /// Blocks in main memory, read from their files, by block id.
    cache: Vec<Option<Arc<SceneBlock>>>,
    cache_bytes: u64,
    peak_cache_bytes: u64,
    gpu_budget: u64,
    peak_gpu_bytes: u64,
    /// Blocks of the block set, for the ids and uids of blocks resident on the adapter.
    blocks: &'a [SceneBlock],
}

/// Returns the error of a live run's machinery.
fn failed(message: String) -> EngineError<HarnessError> {
    EngineError::Workload(HarnessError::Engine(message))
}

impl<'a> Live<'a> {
    /// Spawns a thread per compute device and per medium.
    fn start<'s>(
        scope: &'s std::thread::Scope<'s, 'a>,
        ctx: &JobContext<'a>,
        platform: &PlatformInstance,
        live: LiveSetup<'a>,
    ) -> Result<Self, HarnessError> {
        let dcg = &platform.dcg;
        let (done_tx, done) = channel();
        let mut jobs = Vec::new();
        for device in &dcg.devices {
            let ctx = JobContext {
                kernel: match (device.kind, live.gpu) {
                    (DeviceKind::Gpu, Some(gpu)) => gpu,
                    _ => &CpuKernel,
                },
                ..*ctx
            };
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(1)
                .thread_name({
                    let name = device.name.clone();
                    move |_| format!("live {name}")
                })
                .build()
                .map_err(|e| HarnessError::Engine(format!("a pool for {}: {e}", device.name)))?;
            let (tx, rx) = channel();
            let done = done_tx.clone();
            let gpu = (device.kind == DeviceKind::Gpu)
                .then_some(live.gpu)
                .flatten();
            let id = device.id;
            scope.spawn(move || threads::device(id, ctx, pool, gpu, rx, done));
            jobs.push(tx);
        }
        let mut moves = Vec::new();
        for _ in 0..dcg.media {
            let (tx, rx) = channel();
            let done = done_tx.clone();
            let (store, gpu) = (live.store, live.gpu);
            scope.spawn(move || threads::medium(store, gpu, rx, done));
            moves.push(tx);
        }
        let memory = |kind| dcg.memories.iter().find(|m| m.kind == kind);
        let main = memory(MemoryKind::Main).expect("checked: one main memory");
        Ok(Self {
            start: Instant::now(),
            devices: dcg
                .devices
                .iter()
                .map(|d| (d.kind, d.name.clone()))
                .collect(),
            jobs,
            moves,
            done,
            gpu: live.gpu,
            main_budget: main.capacity,
            cache: vec![None; ctx.blocks.blocks.len()],
            cache_bytes: 0,
            peak_cache_bytes: 0,
            gpu_budget: memory(MemoryKind::Gpu).map_or(0, |m| m.capacity),
            peak_gpu_bytes: 0,
            blocks: &ctx.blocks.blocks,
        })
    }

    /// Returns the wall-clock time since the frame began.
    fn clock(&self) -> SimTime {
        SimTime::from_secs(self.start.elapsed().as_secs_f64())
    }

    /// What a device is handed for a job: the block read into main memory, or (on the GPU)
    /// the block whose buffers the adapter holds.
    fn job_geometry(&self, kind: DeviceKind, block: BlockId) -> Result<Source<'a>, HarnessError> {
        let b = block.0 as usize;
        match kind {
            DeviceKind::Cpu => self.cache[b].clone().map(Source::Loaded).ok_or_else(|| {
                HarnessError::Engine(format!(
                    "live: block {b} is not in the main-memory cache when its job starts"
                ))
            }),
            DeviceKind::Gpu => Ok(Source::Resident(&self.blocks[b])),
        }
    }

    /// Takes in a block that landed: read into the cache, or uploaded to the adapter; what
    /// either holds is measured against its budget.
    fn landed(&mut self, loaded: Option<SceneBlock>) -> Result<(), HarnessError> {
        match loaded {
            Some(read) => {
                let b = read.id.0 as usize;
                if let Some(old) = self.cache[b].replace(Arc::new(read)) {
                    self.cache_bytes -= old.byte_size();
                }
                self.cache_bytes += self.cache[b].as_ref().expect("just put").byte_size();
                self.peak_cache_bytes = self.peak_cache_bytes.max(self.cache_bytes);
                if self.cache_bytes > self.main_budget {
                    return Err(HarnessError::Engine(format!(
                        "live: the main-memory cache holds {} bytes, over its budget of {}",
                        self.cache_bytes, self.main_budget
                    )));
                }
            }
            None => {
                let held = self.gpu.map_or(0, WgpuKernel::resident_bytes);
                self.peak_gpu_bytes = self.peak_gpu_bytes.max(held);
                if held > self.gpu_budget {
                    return Err(HarnessError::Engine(format!(
                        "live: the adapter holds {held} bytes of blocks, over its budget of {}",
                        self.gpu_budget
                    )));
                }
            }
        }
        Ok(())
    }
}

impl<'a> Backend<JobContext<'a>> for Live<'a> {
    fn wall_clock(&self) -> bool {
        true
    }

    /// Hands a job to its device's thread; its end arrives as a completion.
    fn start_job(
        &mut self,
        device: DeviceId,
        job: JobInput<JobContext<'a>>,
    ) -> Result<JobStart<JobContext<'a>>, EngineError<HarnessError>> {
        let (kind, name) = &self.devices[device.0 as usize];
        let geometry = self
            .job_geometry(*kind, job.block)
            .map_err(EngineError::Workload)?;
        self.jobs[device.0 as usize]
            .send(JobTask {
                kind: job.kind,
                geometry,
                rays: job.rays,
                shadows: job.shadows,
            })
            .map_err(|_| failed(format!("live: {name}'s thread is gone")))?;
        Ok(JobStart::Handed)
    }

    /// Hands a block's hop to its medium's thread: a read of the block's file into main
    /// memory, or an upload to the adapter. Rays and framebuffers stay in host memory: their
    /// hops land at once.
    fn start_move(
        &mut self,
        channel: &Channel,
        to: MemoryKind,
        cargo: Cargo,
    ) -> Result<MoveStart, EngineError<HarnessError>> {
        let Cargo::Block(block) = cargo else {
            return Ok(MoveStart::AtOnce);
        };
        let uid = self.blocks[block.0 as usize].uid;
        let work = match to {
            // A copy back from the adapter is read from the block's file instead: the adapter
            // holds the geometry, not the shading data the file carries too.
            MemoryKind::Main => Move::Read { uid },
            MemoryKind::Gpu => {
                Move::Upload(self.cache[block.0 as usize].clone().ok_or_else(|| {
                    failed(format!(
                        "live: block {} leaves main memory for the GPU but is not cached",
                        block.0
                    ))
                })?)
            }
            MemoryKind::Disk => unreachable!("blocks are never written back to disk"),
        };
        self.moves[channel.medium.0 as usize]
            .send(MoveTask {
                medium: channel.medium,
                block,
                work,
                started: Instant::now(),
            })
            .map_err(|_| failed("live: a medium's thread is gone".into()))?;
        // The upload reads the cached copy until it is done: it may not be evicted.
        Ok(MoveStart::Handed {
            pin_source: to == MemoryKind::Gpu,
        })
    }

    /// Drops evicted blocks from the cache, or their buffers from the adapter.
    fn evicted(&mut self, blocks: &[BlockId], kind: MemoryKind) {
        for &b in blocks {
            match kind {
                MemoryKind::Main => {
                    if let Some(block) = self.cache[b.0 as usize].take() {
                        self.cache_bytes -= block.byte_size();
                    }
                }
                MemoryKind::Gpu => {
                    if let Some(gpu) = self.gpu {
                        gpu.evict(self.blocks[b.0 as usize].uid);
                    }
                }
                _ => {}
            }
        }
    }

    fn await_completions(
        &mut self,
    ) -> Result<Completions<JobContext<'a>>, EngineError<HarnessError>> {
        let first = self
            .done
            .recv()
            .map_err(|_| failed("live: every worker thread is gone".into()))?;
        let mut done = vec![first];
        done.extend(self.done.try_iter());
        let clock = self.clock();
        let mut completions = Vec::with_capacity(done.len());
        for d in done {
            completions.push(match d {
                Done::Job { device, output } => Completion::Job {
                    device,
                    output: output.map_err(EngineError::Workload)?,
                },
                Done::Moved {
                    medium,
                    loaded,
                    started,
                } => {
                    let loaded = loaded.map_err(EngineError::Workload)?;
                    self.landed(loaded).map_err(EngineError::Workload)?;
                    Completion::Moved {
                        medium,
                        seconds: started.elapsed().as_secs_f64(),
                    }
                }
            });
        }
        Ok((clock, completions))
    }

    fn measured_peak(&self) -> Option<MeasuredPeak> {
        Some(MeasuredPeak {
            main: self.peak_cache_bytes,
            gpu: self.peak_gpu_bytes,
        })
    }
}
