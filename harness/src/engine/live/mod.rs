//! The engine, live mode: the same event loop and the same policies on wall-clock time, with
//! this machine's real devices doing the work.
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

use kernels::{CpuKernel, WgpuKernel};
use scenes::SceneBlock;
use scenes::blocks::store::BlockStore;
use schedulers::dcg::{DeviceKind, MemoryKind};
use schedulers::platform::PlatformInstance;
use schedulers::{BlockId, ChannelId, JobKind, MemoryId, SimTime};

use super::events::Event;
use super::{Engine, EngineRun, EngineSetup, MeasuredPeak, TransferSample};
use crate::error::HarnessError;
use crate::tracer::jobs::{JobContext, Segments};
use crate::tracer::work_items::{RayWorkItem, ShadowWorkItem};
use threads::{Completion, JobTask, MoveTask, Source};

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
pub fn run_live(setup: EngineSetup, live: LiveSetup) -> Result<EngineRun, HarnessError> {
    check_live(setup.platform, setup.noise, setup.record_spans)?;
    if live.gpu.is_none() && gpu_devices(setup.platform) > 0 {
        return Err(argument(
            "platform",
            "it has a GPU device and no wgpu adapter was opened",
        ));
    }
    std::thread::scope(|scope| {
        let machinery = Live::start(scope, &setup, live)?;
        let mut engine = Engine::new(setup);
        engine.live = Some(machinery);
        engine.run()?;
        engine.finish()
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
    if noise != 0.0 {
        return Err(argument(
            "noise",
            "live runs take their durations from the clock",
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

/// The live machinery of a run: the device and medium threads, the completion channel, the
/// clock and the main-memory block cache.
pub(super) struct Live<'a> {
    start: Instant,
    jobs: Vec<Sender<JobTask<'a>>>,
    moves: Vec<Sender<MoveTask>>,
    done: Receiver<Completion>,
    /// Tasks sent and not yet completed.
    in_flight: usize,
    /// The block each medium moves now, and where to.
    moving: Vec<Option<(MemoryId, BlockId)>>,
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

impl<'a> Live<'a> {
    /// Spawns a thread per compute device and per medium.
    fn start<'s>(
        scope: &'s std::thread::Scope<'s, 'a>,
        setup: &EngineSetup<'a>,
        live: LiveSetup<'a>,
    ) -> Result<Self, HarnessError> {
        let dcg = &setup.platform.dcg;
        let (done_tx, done) = channel();
        let mut jobs = Vec::new();
        for device in &dcg.devices {
            let ctx = JobContext {
                kernel: match (device.kind, live.gpu) {
                    (DeviceKind::Gpu, Some(gpu)) => gpu,
                    _ => &CpuKernel,
                },
                ..setup.ctx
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
            jobs,
            moves,
            done,
            in_flight: 0,
            moving: vec![None; dcg.media as usize],
            gpu: live.gpu,
            main_budget: main.capacity,
            cache: vec![None; setup.ctx.blocks.blocks.len()],
            cache_bytes: 0,
            peak_cache_bytes: 0,
            gpu_budget: memory(MemoryKind::Gpu).map_or(0, |m| m.capacity),
            peak_gpu_bytes: 0,
            blocks: &setup.ctx.blocks.blocks,
        })
    }

    /// Returns the wall-clock time since the frame began.
    pub(super) fn clock(&self) -> SimTime {
        SimTime::from_secs(self.start.elapsed().as_secs_f64())
    }

    /// Returns true while a job or a move is out.
    pub(super) fn waiting(&self) -> bool {
        self.in_flight > 0
    }

    /// Drops evicted blocks from the cache, or their buffers from the adapter.
    pub(super) fn evicted(&mut self, blocks: &[BlockId], kind: MemoryKind) {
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

    /// Returns what the cache and the adapter held at most.
    pub(super) fn measured_peak(&self) -> MeasuredPeak {
        MeasuredPeak {
            main: self.peak_cache_bytes,
            gpu: self.peak_gpu_bytes,
        }
    }

    /// Returns whether medium `m`'s thread is moving a block now (its end is not known, so the
    /// engine's `media_busy_until` holds the model's estimate, as the policies see it).
    pub(super) fn is_moving(&self, m: usize) -> bool {
        self.moving[m].is_some()
    }
}

/// What a device is handed for a job: the block read into main memory, or (on the GPU) the
/// block whose buffers the adapter holds.
fn job_geometry<'a>(
    live: &Live<'a>,
    kind: DeviceKind,
    block: BlockId,
) -> Result<Source<'a>, HarnessError> {
    let b = block.0 as usize;
    match kind {
        DeviceKind::Cpu => live.cache[b].clone().map(Source::Loaded).ok_or_else(|| {
            HarnessError::Engine(format!(
                "live: block {b} is not in the main-memory cache when its job starts"
            ))
        }),
        DeviceKind::Gpu => Ok(Source::Resident(&live.blocks[b])),
    }
}

impl Engine<'_> {
    /// Hands a job to its device's thread; its end arrives as a completion.
    pub(super) fn dispatch_job(
        &mut self,
        d: usize,
        kind: JobKind,
        block: BlockId,
        rays: Segments<RayWorkItem>,
        shadows: Segments<ShadowWorkItem>,
    ) -> Result<(), HarnessError> {
        let device = &self.platform.dcg.devices[d];
        let live = self.live.as_mut().expect("live mode");
        let geometry = job_geometry(live, device.kind, block)?;
        live.jobs[d]
            .send(JobTask {
                kind,
                geometry,
                rays,
                shadows,
            })
            .map_err(|_| HarnessError::Engine(format!("live: {}'s thread is gone", device.name)))?;
        live.in_flight += 1;
        Ok(())
    }

    /// Hands a block's hop over `channel` to its medium's thread: a read of the block's file
    /// into main memory, or an upload to the adapter. `event` is handled when it lands.
    pub(super) fn dispatch_move(
        &mut self,
        channel: ChannelId,
        block: BlockId,
        event: Event,
    ) -> Result<(), HarnessError> {
        let dcg = &self.platform.dcg;
        let c = dcg.channel(channel);
        let busy_before = match event {
            Event::TransferHop { device, .. } => {
                let d = device.0 as usize;
                Some((d, self.busy_so_far(d)))
            }
            _ => None,
        };
        let live = self.live.as_mut().expect("live mode");
        live.moving[c.medium.0 as usize] = Some((c.to, block));
        let uid = live.blocks[block.0 as usize].uid;
        let work = match dcg.memory(c.to).kind {
            // A copy back from the adapter is read from the block's file instead: the adapter
            // holds the geometry, not the shading data the file carries too.
            MemoryKind::Main => threads::Move::Read { uid },
            MemoryKind::Gpu => {
                let cached = live.cache[block.0 as usize].clone().ok_or_else(|| {
                    HarnessError::Engine(format!(
                        "live: block {} leaves main memory for the GPU but is not cached",
                        block.0
                    ))
                })?;
                // The upload reads the cached copy until it is done: it may not be evicted.
                self.residency.pin(c.from, block);
                threads::Move::Upload(cached)
            }
            MemoryKind::Disk => unreachable!("blocks are never written back to disk"),
        };
        live.moves[c.medium.0 as usize]
            .send(MoveTask {
                channel,
                block,
                work,
                event,
                started: Instant::now(),
                busy_before,
            })
            .map_err(|_| HarnessError::Engine("live: a medium's thread is gone".into()))?;
        live.in_flight += 1;
        Ok(())
    }

    /// Waits for the next completion (and takes every other one already there), applies what
    /// each brought and queues its event at the current time.
    pub(super) fn await_completions(&mut self) -> Result<(), HarnessError> {
        let live = self.live.as_mut().expect("live mode");
        let first = live
            .done
            .recv()
            .map_err(|_| HarnessError::Engine("live: every worker thread is gone".into()))?;
        let mut completions = vec![first];
        completions.extend(live.done.try_iter());
        live.in_flight -= completions.len();
        self.now = self.now.max(live.clock());
        for completion in completions {
            self.arrive(completion)?;
        }
        self.hold_overdue_moves();
        Ok(())
    }

    /// Moves still out past their modelled end are shown ending now, not in the past, as a
    /// simulated run would never show them: the medium busy, the block on its way.
    fn hold_overdue_moves(&mut self) {
        let live = self.live.as_ref().expect("live mode");
        for (m, moving) in live.moving.iter().enumerate() {
            if let Some((to, block)) = *moving {
                self.media_busy_until[m] = self.media_busy_until[m].max(self.now);
                self.residency.postpone(to, block, self.now);
            }
        }
    }

    /// Returns the seconds device `d` has spent running jobs so far, the running one's
    /// share included.
    fn busy_so_far(&self, d: usize) -> f64 {
        let rt = &self.devices[d];
        rt.busy_s
            + rt.running
                .as_ref()
                .map_or(0.0, |r| (self.now - r.start).secs())
    }

    /// Applies one completion: a job's output, or a block landed (cached, or on the adapter).
    fn arrive(&mut self, completion: Completion) -> Result<(), HarnessError> {
        match completion {
            Completion::Job { device, output } => {
                let output = output?;
                let running = self.devices[device.0 as usize]
                    .running
                    .as_mut()
                    .expect("a live job completes on a device that runs it");
                running.output = output;
                self.events.push(self.now, Event::JobEnd(device));
            }
            Completion::Moved {
                channel,
                block,
                loaded,
                event,
                started,
                busy_before,
            } => {
                let loaded = loaded?;
                let dcg = &self.platform.dcg;
                let c = dcg.channel(channel);
                self.media_busy_until[c.medium.0 as usize] = self.now;
                if dcg.memory(c.to).kind == MemoryKind::Gpu {
                    self.residency.unpin(c.from, block);
                }
                self.live.as_mut().expect("live mode").moving[c.medium.0 as usize] = None;
                if let Some(gpu) = dcg.blocking_device(channel) {
                    self.devices[gpu.0 as usize].copy_busy_until = self.now;
                }
                let seconds = started.elapsed().as_secs_f64();
                self.transfer_samples.push(TransferSample {
                    kind: c.kind,
                    bytes: self.residency.block_bytes(block),
                    seconds,
                });
                if let Some((d, before)) = busy_before {
                    // The part of the hop during which the device that needs it computed.
                    self.job_transfer_s += seconds;
                    self.hidden_transfer_s += (self.busy_so_far(d) - before).clamp(0.0, seconds);
                }
                let live = self.live.as_mut().expect("live mode");
                match loaded {
                    Some(read) => {
                        let b = read.id.0 as usize;
                        if let Some(old) = live.cache[b].replace(Arc::new(read)) {
                            live.cache_bytes -= old.byte_size();
                        }
                        live.cache_bytes += live.cache[b].as_ref().expect("just put").byte_size();
                        live.peak_cache_bytes = live.peak_cache_bytes.max(live.cache_bytes);
                        if live.cache_bytes > live.main_budget {
                            return Err(HarnessError::Engine(format!(
                                "live: the main-memory cache holds {} bytes, over its budget of {}",
                                live.cache_bytes, live.main_budget
                            )));
                        }
                    }
                    None => {
                        let held = live.gpu.map_or(0, WgpuKernel::resident_bytes);
                        live.peak_gpu_bytes = live.peak_gpu_bytes.max(held);
                        if held > live.gpu_budget {
                            return Err(HarnessError::Engine(format!(
                                "live: the adapter holds {held} bytes of blocks, over its budget of {}",
                                live.gpu_budget
                            )));
                        }
                    }
                }
                self.events.push(self.now, event);
            }
        }
        Ok(())
    }
}
