//! The engine: simulate mode here (virtual time, discrete events, deterministic), and live
//! mode in [`live`]'s hooks (the same loop on the wall clock with this machine's devices).
//!
//! The kernels really run, on this machine, to produce the real rays; time comes from the
//! device models applied to the kernels' work counters. Each compute device runs one job at a
//! time, each medium moves one transfer at a time, memories hold blocks within their capacity
//! (LRU eviction of unpinned blocks), and a GPU that cannot overlap copies with kernels is busy
//! during its transfers. When no ray is left, every device's framebuffer travels to the client
//! and is summed (AdditiveCompose); the frame ends when the last one lands.
//!
//! Same-time events are handled in the order they were scheduled; within an instant the
//! engine starts transfers and jobs device by device in id order, each device's planned jobs
//! in plan order. The scheduler is called after the events of an instant, when a device has
//! nothing to do while jobs wait or when new jobs have arrived.

mod events;
mod live;
mod passes;
mod prefetch;
pub mod state;
pub mod trace;

use std::collections::{BTreeMap, VecDeque};
use std::time::Instant;

use schedulers::dcg::{ChannelKind, MediumId, MemoryKind};
use schedulers::platform::PlatformInstance;
use schedulers::scheduler::block_fetch_path;
use schedulers::{
    BlockId, ChunkId, Datum, DeviceId, DevicePlan, DeviceState, JobId, JobKind, MemoryId,
    PendingJob, Residency, Scheduler, SchedulerView, SimTime, TimingModel,
};

use crate::error::HarnessError;
use crate::tracer::film::Film;
use crate::tracer::jobs::{JobContext, JobOutput, Segments, ray_intersect, shadow_ray_intersect};
use crate::tracer::stats::RayStats;
use crate::tracer::work_items::{RayWorkItem, ShadowWorkItem};
use events::{Event, EventQueue};
pub use live::{LiveSetup, check_live, gpu_devices, run_live};
pub use passes::PassSample;
use state::{Chunk, DeviceRuntime, FilmTransfer, Items, Job, Planned, Running, Transfer};
use trace::Span;

/// Events after which a run is declared stuck.
const MAX_EVENTS: u64 = 200_000_000;

/// What a simulated run needs.
pub struct EngineSetup<'a> {
    /// Blocks, shading and kernel.
    pub ctx: JobContext<'a>,
    /// The platform composition, sized for the scene.
    pub platform: &'a PlatformInstance,
    /// The policy.
    pub scheduler: Box<dyn Scheduler>,
    /// Relative standard deviation of the seeded noise on job durations (0: exact).
    pub noise: f64,
    /// Seed of that noise.
    pub noise_seed: u64,
    /// Whether to record every job and transfer as a span.
    pub record_spans: bool,
    /// Bytes each block occupies in a memory and moves over a channel, by block id.
    pub block_bytes: Vec<u64>,
    /// Progressive passes: each sample's camera rays are created when the previous sample's
    /// rays have all finished, and the image is kept at the end of every pass. Otherwise
    /// every sample's camera rays are created at time zero.
    pub progressive: bool,
}

/// What a simulated run measured.
#[derive(Debug)]
pub struct EngineRun {
    /// The composed image.
    pub film: Film,
    /// Ray counters.
    pub stats: RayStats,
    /// Simulated frame time, AdditiveCompose included.
    pub frame_time: SimTime,
    /// Simulated seconds of AdditiveCompose (from the last job's end to the last framebuffer's arrival).
    pub compose_s: f64,
    /// Bytes moved per channel kind.
    pub bytes_moved: BTreeMap<ChannelKind, u64>,
    /// Seconds devices' next jobs waited for their data, summed over devices.
    pub fetch_stall_s: f64,
    /// Per device: name and share of the frame time it spent running jobs.
    pub utilisation: Vec<(String, f64)>,
    /// Per memory: name and the most bytes of blocks it held.
    pub peak_resident: Vec<(String, u64)>,
    /// Blocks evicted.
    pub evictions: u64,
    /// Bytes moved by prefetches (a policy's transfers for jobs it expects) whose block no
    /// job used where it landed before it was evicted or the frame ended.
    pub wasted_prefetch_bytes: u64,
    /// Simulated seconds of the hops of jobs' transfers (blocks and ray chunks), summed.
    pub job_transfer_s: f64,
    /// The part of those seconds during which the device whose job needed the hop was
    /// running another job: transfer time hidden behind computation.
    pub hidden_transfer_s: f64,
    /// Bytes of the blocks at least one job used.
    pub used_block_bytes: u64,
    /// The policy's own figures (name, value).
    pub scheduler_figures: Vec<(&'static str, f64)>,
    /// E-jobs run.
    pub jobs: u64,
    /// Events handled.
    pub events: u64,
    /// Wall seconds inside the scheduler.
    pub scheduler_wall_s: f64,
    /// Calls of the scheduler.
    pub scheduler_calls: u64,
    /// Wall seconds inside the intersection kernels.
    pub kernel_wall_s: f64,
    /// Wall seconds inside the jobs (kernels plus the shading and routing they feed).
    pub job_wall_s: f64,
    /// Every job run: device index, kind, rays and simulated seconds (for calibration).
    pub job_samples: Vec<JobSample>,
    /// With progressive passes, each pass as it ended; otherwise empty.
    pub passes: Vec<PassSample>,
    /// Track names (devices, then media), for traces.
    pub tracks: Vec<String>,
    /// Spans, if recorded.
    pub spans: Vec<Span>,
    /// Live runs: the bytes of blocks the main-memory cache and the adapter really held at
    /// most; `None` for simulated runs.
    pub measured_peak: Option<MeasuredPeak>,
    /// Live runs: every block hop as measured; empty for simulated runs.
    pub transfer_samples: Vec<TransferSample>,
}

/// What a live run's memories really held at most, in bytes of blocks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeasuredPeak {
    /// The main-memory cache: blocks read from their files.
    pub main: u64,
    /// The adapter: resident blocks' buffers.
    pub gpu: u64,
}

/// One job as it ran.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JobSample {
    /// The device's index.
    pub device: usize,
    /// RayIntersect or ShadowRayIntersect.
    pub kind: JobKind,
    /// Its rays.
    pub rays: u64,
    /// Its simulated duration in seconds.
    pub seconds: f64,
    /// The duration the timing model predicted when the job started, in seconds.
    pub predicted_seconds: f64,
    /// BVH nodes the kernel visited.
    pub nodes: u64,
    /// Triangles it tested.
    pub triangles: u64,
}

/// One block hop of a live run, as measured: what the channel's model must predict.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TransferSample {
    /// The channel's kind (disk reads, uploads).
    pub kind: ChannelKind,
    /// Bytes of the block.
    pub bytes: u64,
    /// Wall seconds from the hand-over to the landing.
    pub seconds: f64,
}

/// Runs one frame.
pub fn simulate(setup: EngineSetup) -> Result<EngineRun, HarnessError> {
    let mut engine = Engine::new(setup);
    engine.run()?;
    engine.finish()
}

struct Engine<'a> {
    ctx: JobContext<'a>,
    platform: &'a PlatformInstance,
    scheduler: Box<dyn Scheduler>,
    noise: f64,
    noise_seed: u64,
    record_spans: bool,
    now: SimTime,
    events: EventQueue,
    timing: TimingModel,
    residency: Residency,
    pending: BTreeMap<JobId, Job>,
    /// The pending job that new rays join, per kind and block.
    open: [Vec<Option<JobId>>; 2],
    next_job: u64,
    next_chunk: u64,
    devices: Vec<DeviceRuntime>,
    /// When each medium's last hop ends as modelled. Simulated, it never moves earlier: a hop
    /// starts only on a medium that is free, and ends no earlier than it starts.
    media_busy_until: Vec<SimTime>,
    client_film: Film,
    films: Vec<(DeviceId, FilmTransfer)>,
    compose_started: Option<SimTime>,
    /// New jobs arrived since the scheduler's last call.
    new_jobs: bool,
    /// A device ran out of work since the scheduler's last call.
    fell_idle: bool,
    stats: RayStats,
    bytes_moved: BTreeMap<ChannelKind, u64>,
    evictions: u64,
    prefetches: prefetch::PrefetchLedger,
    job_transfer_s: f64,
    hidden_transfer_s: f64,
    used_blocks: Vec<bool>,
    job_samples: Vec<JobSample>,
    progressive: bool,
    /// Samples whose camera rays have been created.
    passes_created: u32,
    passes: Vec<PassSample>,
    jobs_run: u64,
    scheduler_wall_s: f64,
    scheduler_calls: u64,
    /// The scheduler's view, kept for its room.
    views: state::ViewBuffers,
    kernel_wall_s: f64,
    job_wall_s: f64,
    tracks: Vec<String>,
    spans: Vec<Span>,
    /// Live mode's threads, clock and cache; `None` when simulating.
    live: Option<live::Live<'a>>,
    /// Live mode's measured block hops.
    transfer_samples: Vec<TransferSample>,
}

impl<'a> Engine<'a> {
    fn new(setup: EngineSetup<'a>) -> Self {
        let dcg = &setup.platform.dcg;
        let blocks = setup.ctx.blocks.blocks.len();
        let settings = setup.ctx.shading.settings;
        let mut tracks: Vec<String> = dcg.devices.iter().map(|d| d.name.clone()).collect();
        tracks.extend((0..dcg.media).map(|m| medium_name(setup.platform, m)));
        Self {
            ctx: setup.ctx,
            platform: setup.platform,
            scheduler: setup.scheduler,
            noise: setup.noise,
            noise_seed: setup.noise_seed,
            record_spans: setup.record_spans,
            now: SimTime::ZERO,
            events: EventQueue::default(),
            timing: TimingModel::new(&setup.platform.costs, blocks),
            residency: Residency::new(dcg, setup.block_bytes),
            pending: BTreeMap::new(),
            open: [vec![None; blocks], vec![None; blocks]],
            next_job: 0,
            next_chunk: 0,
            devices: dcg
                .devices
                .iter()
                .map(|_| DeviceRuntime {
                    plan: VecDeque::new(),
                    prefetch: Vec::new(),
                    running: None,
                    estimated_end: SimTime::ZERO,
                    copy_busy_until: SimTime::ZERO,
                    film: Film::new(settings.width, settings.height),
                    busy_s: 0.0,
                    waiting_since: None,
                    stall_s: 0.0,
                })
                .collect(),
            media_busy_until: vec![SimTime::ZERO; dcg.media as usize],
            client_film: Film::new(settings.width, settings.height),
            films: Vec::new(),
            compose_started: None,
            new_jobs: false,
            fell_idle: false,
            stats: RayStats::default(),
            bytes_moved: BTreeMap::new(),
            evictions: 0,
            prefetches: prefetch::PrefetchLedger::default(),
            job_transfer_s: 0.0,
            hidden_transfer_s: 0.0,
            used_blocks: vec![false; blocks],
            job_samples: Vec::new(),
            progressive: setup.progressive,
            passes_created: 0,
            passes: Vec::new(),
            jobs_run: 0,
            scheduler_wall_s: 0.0,
            scheduler_calls: 0,
            views: state::ViewBuffers::default(),
            kernel_wall_s: 0.0,
            job_wall_s: 0.0,
            tracks,
            spans: Vec::new(),
            live: None,
            transfer_samples: Vec::new(),
        }
    }

    /// Adds a job's output: deposits to the framebuffer of `device` (the client's when
    /// `None`), counters, and its rays as chunks on `memory`.
    fn deliver(
        &mut self,
        output: JobOutput,
        memory: MemoryId,
        device: Option<usize>,
    ) -> Vec<(JobKind, BlockId, u64)> {
        let film = match device {
            Some(d) => &mut self.devices[d].film,
            None => &mut self.client_film,
        };
        output.deposits.iter().for_each(|d| film.add(d));
        self.stats.add(&output.stats);
        let rays = output
            .rays
            .into_iter()
            .enumerate()
            .map(|(b, r)| (JobKind::RayIntersect, b, Items::rays(r)));
        let shadows = output
            .shadows
            .into_iter()
            .enumerate()
            .map(|(b, s)| (JobKind::ShadowRayIntersect, b, Items::shadows(s)));
        let mut summary = Vec::new();
        for (kind, block, items) in rays
            .chain(shadows)
            .filter(|(_, _, items)| !items.is_empty())
        {
            let block = BlockId(block as u32);
            summary.push((kind, block, items.len() as u64));
            self.add_chunk(kind, block, memory, items);
        }
        summary
    }

    /// Queues rays at their block: they join the open job of their kind and block, or open
    /// one. A job is open until it starts. Rays join the job's chunk on their memory if it has
    /// one that is not moving; otherwise they make a chunk of their own, which gets a transfer
    /// over the statically fastest path if it joins a planned job away from its device. A
    /// device's head takes no new transfer (it is about to run): rays away from its device
    /// open a new job instead.
    fn add_chunk(&mut self, kind: JobKind, block: BlockId, memory: MemoryId, items: Items) {
        self.new_jobs = true;
        let open = self.open[kind.index()][block.0 as usize];
        if let Some(id) = open
            && let Some(job) = self.pending.get_mut(&id)
        {
            if let Some(chunk) = job.chunks.iter_mut().find(|c| c.memory == memory) {
                chunk.items.append(items);
                return;
            }
            let chunk = self.new_chunk(memory, items);
            let job = self.pending.get_mut(&id).expect("pending");
            job.chunks.push(chunk);
            return;
        }
        let items = match open {
            Some(id) => match self.join_planned(id, memory, items) {
                None => return,
                Some(items) => items,
            },
            None => items,
        };
        let chunk = self.new_chunk(memory, items);
        let id = JobId(self.next_job);
        self.next_job += 1;
        self.open[kind.index()][block.0 as usize] = Some(id);
        self.pending.insert(
            id,
            Job {
                id,
                kind,
                block,
                chunks: vec![chunk],
                created: self.now,
            },
        );
    }

    /// Returns a new chunk of rays on a memory.
    fn new_chunk(&mut self, memory: MemoryId, items: Items) -> Chunk {
        self.next_chunk += 1;
        Chunk {
            id: ChunkId(self.next_chunk - 1),
            memory,
            items,
        }
    }

    /// Adds rays on `memory` to the planned job `id`: to its chunk there if that one is not
    /// moving, or as a chunk with a transfer to the device's memory unless the job is its
    /// device's head (the rays are handed back).
    fn join_planned(&mut self, id: JobId, memory: MemoryId, items: Items) -> Option<Items> {
        let (d, p) = self
            .devices
            .iter()
            .enumerate()
            .find_map(|(d, rt)| rt.plan.iter().position(|p| p.job.id == id).map(|p| (d, p)))
            .expect("an open job that is not pending is planned");
        let planned = &mut self.devices[d].plan[p];
        let still = |chunk: &Chunk| {
            !planned
                .transfers
                .iter()
                .any(|t| t.plan.datum == Datum::RayChunk(chunk.id) && t.started())
        };
        if let Some(i) = planned
            .job
            .chunks
            .iter()
            .position(|c| c.memory == memory && still(c))
        {
            planned.job.chunks[i].items.append(items);
            return None;
        }
        let dcg = &self.platform.dcg;
        let target = dcg.devices[d].memory;
        if planned.promoted && memory != target {
            return Some(items);
        }
        let chunk = self.new_chunk(memory, items);
        let planned = &mut self.devices[d].plan[p];
        if chunk.memory != target {
            let (path, _) = dcg
                .fastest_path(&[chunk.memory], target, chunk.bytes())
                .expect("memories are connected");
            planned.push_transfer(Transfer {
                plan: schedulers::TransferPlan {
                    datum: Datum::RayChunk(chunk.id),
                    path,
                },
                hop: 0,
                in_flight: false,
            });
        }
        planned.job.chunks.push(chunk);
        None
    }

    fn run(&mut self) -> Result<(), HarnessError> {
        self.create_first_passes();
        loop {
            self.advance()?;
            let idle = self
                .devices
                .iter()
                .any(|d| d.running.is_none() && d.plan.is_empty());
            if self.new_jobs || self.fell_idle || (idle && !self.pending.is_empty()) {
                self.new_jobs = false;
                self.fell_idle = false;
                self.call_scheduler()?;
                self.advance()?;
            }
            if self.compose_started.is_none() && self.drained() {
                if self.next_pass() {
                    continue;
                }
                self.start_compose();
                self.advance()?;
            }
            if self.live.as_ref().is_some_and(|l| l.waiting()) && self.events.next_time().is_none()
            {
                self.await_completions()?;
            }
            let Some(time) = self.events.next_time() else {
                break;
            };
            // Live events are queued when they happen, so the clock is at or past them.
            self.now = self.now.max(time);
            while let Some(event) = self.events.pop_at(time) {
                self.handle(event)?;
            }
            if self.events.handled() > MAX_EVENTS {
                return Err(self.stuck("the event bound was reached"));
            }
        }
        if !self.drained() || self.films.iter().any(|(_, f)| f.hop < f.path.len()) {
            return Err(self.stuck("no event is pending"));
        }
        Ok(())
    }

    /// Returns true when no job waits, is planned or runs.
    fn drained(&self) -> bool {
        self.pending.is_empty()
            && self
                .devices
                .iter()
                .all(|d| d.running.is_none() && d.plan.is_empty())
    }

    /// Returns the error of a run that cannot go on, naming what each device's next job
    /// waits for.
    fn stuck(&self, why: &str) -> HarnessError {
        let dcg = &self.platform.dcg;
        let planned: usize = self.devices.iter().map(|d| d.plan.len()).sum();
        let mut waits = Vec::new();
        for (device, rt) in dcg.devices.iter().zip(&self.devices) {
            let Some(head) = rt.plan.front() else {
                continue;
            };
            let b = head.job.block;
            let transfers: Vec<String> = head
                .transfers
                .iter()
                .filter(|t| !t.arrived())
                .map(|t| {
                    let at = t
                        .plan
                        .path
                        .get(t.hop)
                        .map(|&c| dcg.memory(dcg.channel(c).from).name.as_str())
                        .unwrap_or("?");
                    format!(
                        "{:?} at {at} (hop {}/{})",
                        t.plan.datum,
                        t.hop,
                        t.plan.path.len()
                    )
                })
                .collect();
            waits.push(format!(
                "{}: job {} on block {} (held: {}), waiting transfers [{}]",
                device.name,
                head.job.id.0,
                b.0,
                self.residency.holds(device.memory, b),
                transfers.join(", ")
            ));
        }
        let memories: Vec<String> = dcg
            .memories
            .iter()
            .filter(|m| m.kind != MemoryKind::Disk)
            .map(|m| {
                format!(
                    "{} {}/{} bytes",
                    m.name,
                    self.residency.used(m.id),
                    m.capacity
                )
            })
            .collect();
        HarnessError::Engine(format!(
            "run stalled at {}: {why}, but {} jobs wait and {planned} are planned; {}; memories: {}",
            self.now,
            self.pending.len(),
            if waits.is_empty() {
                "no device has a job planned (the scheduler left them idle)".to_owned()
            } else {
                waits.join("; ")
            },
            memories.join(", ")
        ))
    }

    /// Builds the scheduler's view (in the buffers kept from the last call) and calls it;
    /// the policy's own wall time is counted, the view's building is the engine's.
    fn view_and_schedule(&mut self) -> Vec<DevicePlan> {
        let mut views = std::mem::take(&mut self.views);
        state::refill(&mut views.pending, self.pending.values());
        state::refill(
            &mut views.planned,
            self.devices
                .iter()
                .flat_map(|d| d.plan.iter().filter(|p| !p.started()).map(|p| &p.job)),
        );
        views
            .devices
            .resize_with(self.devices.len(), DeviceState::default);
        for ((device, d), state) in self
            .platform
            .dcg
            .devices
            .iter()
            .zip(&self.devices)
            .zip(&mut views.devices)
        {
            let free_at = if d.running.is_some() {
                d.estimated_end.max(self.now)
            } else {
                self.now
            };
            let committed: f64 = d
                .plan
                .iter()
                .filter(|p| p.started())
                .map(|p| {
                    self.timing
                        .exec(device.id, p.job.kind, p.job.block, p.job.rays())
                })
                .sum();
            state.running = d.running.as_ref().map(|r| r.view.clone());
            state.running_until = free_at;
            state.busy_until = free_at.after(committed);
            state.planned.clear();
            state.planned.extend(d.plan.iter().map(|p| p.job.id));
        }
        let view = SchedulerView {
            now: self.now,
            dcg: &self.platform.dcg,
            timing: &self.timing,
            residency: &self.residency,
            devices: &views.devices,
            media_busy_until: &self.media_busy_until,
            pending: &views.pending,
            planned_jobs: &views.planned,
        };
        let start = Instant::now();
        let plans = self.scheduler.schedule(&view);
        self.scheduler_wall_s += start.elapsed().as_secs_f64();
        self.scheduler_calls += 1;
        self.views = views;
        plans
    }

    fn call_scheduler(&mut self) -> Result<(), HarnessError> {
        let plans = self.view_and_schedule();
        self.apply(plans)
    }

    /// Replaces the unstarted plans of the devices named, after checking every assignment.
    fn apply(&mut self, plans: Vec<DevicePlan>) -> Result<(), HarnessError> {
        let bad = |m: String| HarnessError::Scheduler(m);
        for plan in &plans {
            let d = plan.device.0 as usize;
            if d >= self.devices.len() {
                return Err(bad(format!("plan for unknown device {d}")));
            }
            let old = std::mem::take(&mut self.devices[d].plan);
            for planned in old {
                if planned.started() {
                    self.devices[d].plan.push_back(planned);
                } else {
                    for &(m, b) in &planned.pins {
                        self.residency.unpin(m, b);
                    }
                    self.pending.insert(planned.job.id, planned.job);
                }
            }
        }
        for plan in plans {
            let platform = self.platform;
            let device = platform.dcg.device(plan.device);
            self.replace_prefetches(device, plan.prefetch)?;
            for assignment in plan.jobs {
                let mut job = self.pending.remove(&assignment.job).ok_or_else(|| {
                    bad(format!("job {} assigned to {} is not waiting (unknown, running, or assigned twice)", assignment.job.0, device.name))
                })?;
                let target = device.memory;
                self.check_assignment(&job, &assignment.transfers, target, &device.name)?;
                job.chunks.sort_by_key(|c| c.id);
                let transfers = assignment
                    .transfers
                    .into_iter()
                    .map(|plan| Transfer {
                        plan,
                        hop: 0,
                        in_flight: false,
                    })
                    .collect();
                self.devices[device.id.0 as usize]
                    .plan
                    .push_back(Planned::new(job, transfers));
            }
            self.promote(plan.device.0 as usize);
        }
        // A device left with nothing to do no longer waits for data: it is idle.
        for rt in &mut self.devices {
            if rt.running.is_none()
                && rt.plan.is_empty()
                && let Some(since) = rt.waiting_since.take()
            {
                rt.stall_s += (self.now - since).secs();
            }
        }
        Ok(())
    }

    /// Makes the device's first planned job its head: it pins its block on the device's memory
    /// if it is there or on its way, or the copy its block transfer brought part way. A
    /// transfer that cannot go on (what it brought was evicted while the job was not the
    /// head) is replaced by a fetch over the statically fastest path.
    fn promote(&mut self, d: usize) {
        let target = self.platform.dcg.devices[d].memory;
        let Some(head) = self.devices[d].plan.front() else {
            return;
        };
        if head.promoted {
            return;
        }
        let block = head.job.block;
        let mut pins = Vec::new();
        let mut transfers: Vec<Transfer> = Vec::new();
        let mut refetch = false;
        let there = self.residency.holds_or_awaits(target, block);
        for transfer in &self.devices[d].plan[0].transfers {
            if transfer.plan.datum != Datum::Block(block) {
                continue;
            }
            if there || transfer.in_flight {
                continue;
            }
            let next = transfer
                .plan
                .path
                .get(transfer.hop)
                .map(|&c| self.platform.dcg.channel(c).from);
            match next {
                // A copy this transfer brought part way is pinned for the next hop; the copy
                // it starts from is not (a hop from it re-routes if it is evicted), so that no
                // device's plan holds room in another device's memory.
                Some(from) if self.residency.holds(from, block) => {
                    if transfer.hop > 0 {
                        pins.push((from, block));
                    }
                }
                _ => refetch = true,
            }
        }
        let has_block_transfer = self.devices[d].plan[0]
            .transfers
            .iter()
            .any(|t| t.plan.datum == Datum::Block(block));
        if there {
            pins.push((target, block));
        } else if refetch || !has_block_transfer {
            let path = block_fetch_path(&self.platform.dcg, &self.residency, block, target);
            transfers.push(Transfer {
                plan: schedulers::TransferPlan {
                    datum: Datum::Block(block),
                    path,
                },
                hop: 0,
                in_flight: false,
            });
        }
        for &(m, b) in &pins {
            self.residency.pin(m, b);
        }
        let head = &mut self.devices[d].plan[0];
        for transfer in transfers {
            // Replaced in place: events name transfers by their index in the list.
            match head
                .transfers
                .iter()
                .position(|t| t.plan.datum == Datum::Block(block) && !t.in_flight)
            {
                Some(i) => {
                    head.transfers[i] = transfer;
                    head.wait(i);
                }
                None => head.push_transfer(transfer),
            }
        }
        head.pins.extend(pins);
        head.promoted = true;
    }

    /// Checks one assignment against the trait's contract: every transfer carries one of the
    /// job's data, once, along a chain of channels from where that datum is (or is on its way
    /// to) to the device's memory, and every datum not there has a transfer.
    fn check_assignment(
        &self,
        job: &Job,
        transfers: &[schedulers::TransferPlan],
        target: MemoryId,
        device: &str,
    ) -> Result<(), HarnessError> {
        let bad = |m: String| HarnessError::Scheduler(format!("job {} on {device}: {m}", job.id.0));
        let dcg = &self.platform.dcg;
        let mut seen = Vec::new();
        for t in transfers {
            if seen.contains(&t.datum) {
                return Err(bad(format!("{:?} has two transfers", t.datum)));
            }
            seen.push(t.datum);
            if t.path.iter().any(|c| c.0 as usize >= dcg.channels.len()) {
                return Err(bad(format!(
                    "{:?} takes a channel that does not exist",
                    t.datum
                )));
            }
            let Some(&first) = t.path.first() else {
                return Err(bad(format!("{:?} has an empty path", t.datum)));
            };
            let source = dcg.channel(first).from;
            let at_source = match t.datum {
                Datum::Block(b) => b == job.block && self.residency.holds_or_awaits(source, b),
                Datum::RayChunk(id) => job.chunks.iter().any(|c| c.id == id && c.memory == source),
            };
            if !at_source {
                return Err(bad(format!(
                    "{:?} is not one of the job's data, or is not where its path starts",
                    t.datum
                )));
            }
            if !dcg.is_path(&t.path, source, target) {
                return Err(bad(format!(
                    "the path of {:?} does not lead to the device's memory",
                    t.datum
                )));
            }
        }
        let block_there = self.residency.holds_or_awaits(target, job.block);
        let block_transfer = transfers
            .iter()
            .find(|t| t.datum == Datum::Block(job.block));
        if !block_there && block_transfer.is_none() {
            return Err(bad(format!(
                "block {} is not there and no transfer brings it",
                job.block.0
            )));
        }
        if let Some(c) = job
            .chunks
            .iter()
            .find(|c| c.memory != target && !seen.contains(&Datum::RayChunk(c.id)))
        {
            return Err(bad(format!(
                "ray chunk {} is elsewhere and no transfer brings it",
                c.id.0
            )));
        }
        Ok(())
    }

    /// Starts every transfer hop and job that can start now, until nothing more can. Each pass
    /// tries what could start in the order of a scan of every plan's every transfer, skipping
    /// only what that scan would find unable to start (see [`Self::try_waiting_hops`]).
    fn advance(&mut self) -> Result<(), HarnessError> {
        loop {
            let mut progressed = false;
            for d in 0..self.devices.len() {
                // A ready job starts before later plans' copies, which on a GPU that cannot
                // overlap copies would otherwise hold it back.
                progressed |= self.try_start_job(d)?;
                for p in 0..self.devices[d].plan.len() {
                    progressed |= self.try_waiting_hops(d, p)?;
                }
            }
            for d in 0..self.devices.len() {
                progressed |= self.try_prefetch_hops(d)?;
            }
            for f in 0..self.films.len() {
                progressed |= self.try_film_hop(f)?;
            }
            if !progressed {
                break;
            }
        }
        for d in &mut self.devices {
            if d.running.is_none() && !d.plan.is_empty() && d.waiting_since.is_none() {
                d.waiting_since = Some(self.now);
            }
        }
        Ok(())
    }

    /// Returns true while a hop occupies the medium.
    fn medium_busy(&self, medium: MediumId) -> bool {
        let m = medium.0 as usize;
        // Live, a medium whose move is out is busy whatever the model's end says.
        self.media_busy_until[m] > self.now || self.live.as_ref().is_some_and(|l| l.is_moving(m))
    }

    /// Returns true when the channel's medium is free and, for a GPU that cannot overlap
    /// copies, the GPU runs no job.
    fn channel_ready(&self, channel: schedulers::ChannelId) -> bool {
        let dcg = &self.platform.dcg;
        if self.medium_busy(dcg.channel(channel).medium) {
            return false;
        }
        match dcg.blocking_device(channel) {
            Some(gpu) => {
                let g = &self.devices[gpu.0 as usize];
                g.running.is_none() && g.copy_busy_until <= self.now
            }
            None => true,
        }
    }

    /// Occupies a channel with a hop of `bytes` from now; `event` is handled when it lands.
    /// Simulated, the hop lasts the channel's transfer time. Live, a block's hop is handed to
    /// the medium's thread and lands when it is done; rays and framebuffers stay in host
    /// memory and land at once.
    fn occupy(
        &mut self,
        channel: schedulers::ChannelId,
        bytes: u64,
        cargo: Cargo,
        event: Event,
        name: impl FnOnce() -> String,
        category: &str,
    ) -> Result<(), HarnessError> {
        let dcg = &self.platform.dcg;
        let c = dcg.channel(channel);
        let (medium, kind) = (c.medium.0 as usize, c.kind);
        let modelled = self.now.after(c.transfer_time(bytes));
        // The medium's end as the policies see it, and when this engine may use it again.
        let (end, free) = match (&self.live, cargo) {
            (None, _) => (modelled, modelled),
            (Some(_), Cargo::Block(block)) => {
                self.dispatch_move(channel, block, event)?;
                (modelled, SimTime::NEVER)
            }
            (Some(_), Cargo::Rays) => (self.now, self.now),
        };
        if free != SimTime::NEVER {
            self.events.push(end, event);
        }
        self.media_busy_until[medium] = end;
        *self.bytes_moved.entry(kind).or_default() += bytes;
        if let Some(gpu) = dcg.blocking_device(channel) {
            self.devices[gpu.0 as usize].copy_busy_until = free;
            self.span(gpu.0 as usize, || "dummy".into(), "dummy", end);
        }
        let track = dcg.devices.len() + medium;
        self.span(track, name, category, end);
        Ok(())
    }

    /// Records a span from now to `end` on a track (devices, then media), if spans are kept.
    fn span(&mut self, track: usize, name: impl FnOnce() -> String, category: &str, end: SimTime) {
        if self.record_spans {
            self.spans.push(Span {
                track: self.tracks[track].clone(),
                name: name(),
                category: category.into(),
                start_s: self.now.secs(),
                end_s: end.secs(),
            });
        }
    }

    /// Tries [`Self::try_hop`], in order, on each transfer of planned job `p` on device `d`
    /// that may have a hop to start, except where it would do nothing: transfers not in the
    /// plan's waiting list (on a channel or arrived), ray chunks whose hop's medium is busy
    /// (their channel is not ready), and every transfer while the plan is blocked (each is such
    /// a chunk). Drops from the list the transfers that now wait for no hop, and notes the
    /// medium of each chunk's hop that could not start and until when the plan is blocked.
    fn try_waiting_hops(&mut self, d: usize, p: usize) -> Result<bool, HarnessError> {
        if self.devices[d].plan[p].blocked_until > self.now {
            return Ok(false);
        }
        let mut progressed = false;
        let mut i = 0;
        while let Some(next) = self.next_to_try(d, p, i) {
            i = next;
            let waiting = self.devices[d].plan[p].waiting[i];
            progressed |= self.try_hop(d, p, waiting.transfer)?;
            let transfer = &self.devices[d].plan[p].transfers[waiting.transfer];
            if transfer.waits() {
                let medium = self.chunk_hop_medium(transfer);
                self.devices[d].plan[p].waiting[i].medium = medium;
                i += 1;
            } else {
                self.devices[d].plan[p].waiting.remove(i);
            }
        }
        self.devices[d].plan[p].blocked_until = self.blocked_until(d, p);
        Ok(progressed)
    }

    /// Returns until when no waiting transfer of plan `p` on device `d` can start a hop as
    /// far as its noted media tell: the earliest end of theirs, `SimTime::ZERO` if a transfer
    /// has none noted, and `SimTime::NEVER` if none waits. Live, a medium's end can move
    /// earlier (a move lands before its modelled end): nothing is known (`SimTime::ZERO`).
    fn blocked_until(&self, d: usize, p: usize) -> SimTime {
        if self.live.is_some() {
            return SimTime::ZERO;
        }
        self.devices[d].plan[p]
            .waiting
            .iter()
            .map(|w| {
                w.medium
                    .map_or(SimTime::ZERO, |m| self.media_busy_until[m.0 as usize])
            })
            .min()
            .unwrap_or(SimTime::NEVER)
    }

    /// Returns the medium of a ray chunk's next hop; `None` for a block, whose hop can
    /// complete without its medium (the block is found where the hop leads).
    fn chunk_hop_medium(&self, transfer: &Transfer) -> Option<MediumId> {
        match transfer.plan.datum {
            Datum::RayChunk(_) => Some(
                self.platform
                    .dcg
                    .channel(transfer.plan.path[transfer.hop])
                    .medium,
            ),
            Datum::Block(_) => None,
        }
    }

    /// Returns the position, from `from` on, of the next entry of the waiting list of plan `p`
    /// on device `d` that is not a ray chunk whose hop's medium is busy.
    fn next_to_try(&self, d: usize, p: usize, from: usize) -> Option<usize> {
        self.devices[d].plan[p].waiting[from..]
            .iter()
            .position(|w| !w.medium.is_some_and(|m| self.medium_busy(m)))
            .map(|i| from + i)
    }

    /// Starts the next hop of transfer `t` of planned job `p` on device `d` if it can.
    fn try_hop(&mut self, d: usize, p: usize, t: usize) -> Result<bool, HarnessError> {
        let transfer = &self.devices[d].plan[p].transfers[t];
        if !transfer.waits() {
            return Ok(false);
        }
        let channel = transfer.plan.path[transfer.hop];
        let datum = transfer.plan.datum;
        let (from, to) = {
            let c = self.platform.dcg.channel(channel);
            (c.from, c.to)
        };
        let job_id = self.devices[d].plan[p].job.id;
        let bytes = match datum {
            Datum::Block(b) => {
                let end = self
                    .platform
                    .dcg
                    .channel(*transfer.plan.path.last().expect("a hop is left"))
                    .to;
                if end != to && self.residency.holds_or_awaits(end, b) {
                    // The block reached (or is on its way to) the device's memory by another
                    // transfer: the rest of this one is moot once it is there.
                    if self.residency.holds(end, b) {
                        self.skip_to_arrival(d, p, t, end, b);
                        return Ok(true);
                    }
                    return Ok(false);
                }
                if self.residency.holds(to, b) {
                    // Another transfer brought it meanwhile: this hop is done without moving.
                    self.finish_block_hop(d, p, t, from, to, b);
                    return Ok(true);
                }
                if !self.residency.holds(from, b) {
                    // The copy a head's transfer would start from was evicted: fetch it again
                    // from where the block is now.
                    if self.devices[d].plan[p].promoted && transfer.hop == 0 {
                        self.reroute(d, p, t, b);
                        return Ok(true);
                    }
                    return Ok(false);
                }
                if self.residency.arriving(to, b).is_some() || !self.channel_ready(channel) {
                    return Ok(false);
                }
                // A later plan prefetches into free room only: it never evicts what the head
                // or another device may need.
                if !self.devices[d].plan[p].promoted
                    && self.residency.free(to) < self.residency.block_bytes(b)
                {
                    return Ok(false);
                }
                let arrival = self.now.after(
                    self.platform
                        .dcg
                        .channel(channel)
                        .transfer_time(self.residency.block_bytes(b)),
                );
                match self.residency.reserve(to, b, arrival) {
                    Ok(evicted) => self.note_evicted(to, &evicted),
                    Err(_) => return Ok(false),
                }
                self.residency.block_bytes(b)
            }
            Datum::RayChunk(id) => {
                if !self.channel_ready(channel) {
                    return Ok(false);
                }
                let chunk = self.devices[d].plan[p]
                    .job
                    .chunks
                    .iter()
                    .find(|c| c.id == id)
                    .expect("validated");
                if chunk.memory != from {
                    return Ok(false);
                }
                chunk.bytes()
            }
        };
        // Live runs measure the hop when it lands.
        if self.live.is_none() {
            let seconds = self.platform.dcg.channel(channel).transfer_time(bytes);
            self.job_transfer_s += seconds;
            // The part of the hop during which the device that needs it computes.
            if let Some(running) = &self.devices[d].running {
                self.hidden_transfer_s += seconds.min((running.end - self.now).secs());
            }
        }
        let event = Event::TransferHop {
            device: DeviceId(d as u32),
            job: job_id,
            transfer: t,
        };
        match datum {
            Datum::Block(b) => self.occupy(
                channel,
                bytes,
                Cargo::Block(b),
                event,
                || format!("block b{}", b.0),
                "block",
            ),
            Datum::RayChunk(_) => self.occupy(
                channel,
                bytes,
                Cargo::Rays,
                event,
                || format!("rays of job {}", job_id.0),
                "rays",
            ),
        }?;
        self.devices[d].plan[p].transfers[t].in_flight = true;
        Ok(true)
    }

    /// Completes block transfer `t` of plan `p` on device `d` without moving: the block is
    /// already on `end`, the device's memory. The pins it held on the way are released, and a
    /// head pins the block where it is.
    fn skip_to_arrival(&mut self, d: usize, p: usize, t: usize, end: MemoryId, block: BlockId) {
        let planned = &mut self.devices[d].plan[p];
        let mut kept = Vec::new();
        for pin in std::mem::take(&mut planned.pins) {
            if pin.1 == block && pin.0 != end {
                self.residency.unpin(pin.0, pin.1);
            } else {
                kept.push(pin);
            }
        }
        planned.pins = kept;
        if planned.promoted && !planned.pins.contains(&(end, block)) {
            self.residency.pin(end, block);
            planned.pins.push((end, block));
        }
        let transfer = &mut planned.transfers[t];
        transfer.hop = transfer.plan.path.len();
    }

    /// Replaces transfer `t` of plan `p` on device `d` by the statically fastest path from the
    /// block's holders now.
    fn reroute(&mut self, d: usize, p: usize, t: usize, block: BlockId) {
        let target = self.platform.dcg.devices[d].memory;
        let path = block_fetch_path(&self.platform.dcg, &self.residency, block, target);
        let transfer = &mut self.devices[d].plan[p].transfers[t];
        transfer.plan.path = path;
        transfer.hop = 0;
    }

    /// Completes a block hop: the block is on `to`, pinned for the next hop or for the job if
    /// the plan is its device's head; the pin on `from` this plan held is released.
    fn finish_block_hop(
        &mut self,
        d: usize,
        p: usize,
        t: usize,
        from: MemoryId,
        to: MemoryId,
        block: BlockId,
    ) {
        let planned = &mut self.devices[d].plan[p];
        if planned.promoted {
            self.residency.pin(to, block);
            planned.pins.push((to, block));
        }
        if let Some(i) = planned.pins.iter().position(|&pin| pin == (from, block)) {
            planned.pins.remove(i);
            self.residency.unpin(from, block);
        }
        let transfer = &mut planned.transfers[t];
        transfer.hop += 1;
    }

    fn handle(&mut self, event: Event) -> Result<(), HarnessError> {
        match event {
            Event::TransferHop {
                device,
                job,
                transfer,
            } => {
                let d = device.0 as usize;
                let p = self.devices[d]
                    .plan
                    .iter()
                    .position(|pl| pl.job.id == job)
                    .expect("started plans stay");
                let tr = &mut self.devices[d].plan[p].transfers[transfer];
                tr.in_flight = false;
                let channel = tr.plan.path[tr.hop];
                let (from, to) = {
                    let c = self.platform.dcg.channel(channel);
                    (c.from, c.to)
                };
                match tr.plan.datum {
                    Datum::Block(b) => {
                        self.residency.land(to, b);
                        self.finish_block_hop(d, p, transfer, from, to, b);
                    }
                    Datum::RayChunk(id) => {
                        tr.hop += 1;
                        let chunk = self.devices[d].plan[p]
                            .job
                            .chunks
                            .iter_mut()
                            .find(|c| c.id == id)
                            .expect("validated");
                        chunk.memory = to;
                    }
                }
                let planned = &mut self.devices[d].plan[p];
                if planned.transfers[transfer].waits() {
                    planned.wait(transfer);
                }
            }
            Event::JobEnd(device) => self.finish_job(device.0 as usize),
            Event::PrefetchHop { device, id } => self.land_prefetch_hop(device.0 as usize, id),
            Event::FilmHop(device) => {
                let f = self
                    .films
                    .iter()
                    .position(|(d, _)| *d == device)
                    .expect("film in flight");
                let film = &mut self.films[f].1;
                film.in_flight = false;
                film.hop += 1;
                if film.hop == film.path.len() {
                    self.client_film
                        .add_film(&self.devices[device.0 as usize].film);
                }
            }
        }
        Ok(())
    }

    /// Starts the device's next planned job if it is idle and the job's data are there.
    fn try_start_job(&mut self, d: usize) -> Result<bool, HarnessError> {
        let platform = self.platform;
        let device = &platform.dcg.devices[d];
        let rt = &self.devices[d];
        if rt.running.is_some() || rt.copy_busy_until > self.now {
            return Ok(false);
        }
        let Some(head) = rt.plan.front() else {
            return Ok(false);
        };
        // The cheapest test first: an idle device's head is tried in every pass.
        let ready = self.residency.holds(device.memory, head.job.block)
            && head.transfers.iter().all(Transfer::arrived)
            && head.job.chunks.iter().all(|c| c.memory == device.memory);
        if !ready {
            return Ok(false);
        }
        let mut planned = self.devices[d].plan.pop_front().expect("head exists");
        let open = &mut self.open[planned.job.kind.index()][planned.job.block.0 as usize];
        if *open == Some(planned.job.id) {
            *open = None;
        }
        self.promote(d);
        let view = planned.job.view();
        let (rays, shadows) = planned.job.take_items();
        let predicted = self
            .timing
            .exec(device.id, view.kind, view.block, view.rays);
        let (output, end) = if self.live.is_some() {
            self.dispatch_job(d, view.kind, view.block, rays, shadows)?;
            (JobOutput::default(), self.now.after(predicted))
        } else {
            self.run_job_now(d, &view, &rays, &shadows)?
        };
        self.residency.touch(device.memory, view.block);
        self.used_blocks[view.block.0 as usize] = true;
        self.prefetches.used(device.memory, view.block);
        let rt = &mut self.devices[d];
        if let Some(since) = rt.waiting_since.take() {
            rt.stall_s += (self.now - since).secs();
        }
        rt.estimated_end = self.now.after(predicted);
        self.span(
            d,
            || format!("{} b{}", view.kind.label(), view.block.0),
            view.kind.label(),
            end,
        );
        self.devices[d].running = Some(Running {
            view,
            output,
            start: self.now,
            end,
            predicted,
            pins: std::mem::take(&mut planned.pins),
        });
        if self.live.is_none() {
            self.events.push(end, Event::JobEnd(device.id));
        }
        self.jobs_run += 1;
        Ok(true)
    }

    /// Runs a job here and now (simulate mode); returns its output and its simulated end:
    /// the device's model applied to the work the kernel counted, with the seeded noise.
    fn run_job_now(
        &mut self,
        d: usize,
        view: &PendingJob,
        rays: &Segments<RayWorkItem>,
        shadows: &Segments<ShadowWorkItem>,
    ) -> Result<(JobOutput, SimTime), HarnessError> {
        let block = self.ctx.blocks.block(scenes::BlockId(view.block.0));
        let start = Instant::now();
        let output = match view.kind {
            JobKind::RayIntersect => ray_intersect(&self.ctx, block, rays)?,
            JobKind::ShadowRayIntersect => shadow_ray_intersect(&self.ctx, block, shadows)?,
        };
        self.job_wall_s += start.elapsed().as_secs_f64();
        self.kernel_wall_s += output.kernel_s;
        let work = &output.stats.work;
        let truth = self.platform.costs[d].duration(view.rays, work.nodes, work.triangles)
            * self.noise_factor(view.id);
        Ok((output, self.now.after(truth)))
    }

    /// Delivers a finished job's rays and deposits, refines the timing model, tells the policy.
    fn finish_job(&mut self, d: usize) {
        let running = self.devices[d].running.take().expect("a job runs");
        if self.live.is_some() {
            self.job_wall_s += (self.now - running.start).secs();
            self.kernel_wall_s += running.output.kernel_s;
        }
        let platform = self.platform;
        let device = &platform.dcg.devices[d];
        let seconds = (self.now - running.start).secs();
        self.devices[d].busy_s += seconds;
        self.job_samples.push(JobSample {
            device: d,
            kind: running.view.kind,
            rays: running.view.rays,
            seconds,
            predicted_seconds: running.predicted,
            nodes: running.output.stats.work.nodes,
            triangles: running.output.stats.work.triangles,
        });
        self.timing.observe(
            device.id,
            running.view.kind,
            running.view.block,
            running.view.rays,
            seconds,
        );
        for &(m, b) in &running.pins {
            self.residency.unpin(m, b);
        }
        let outputs = self.deliver(running.output, device.memory, Some(d));
        self.fell_idle |= self.devices[d].plan.is_empty();
        self.scheduler
            .job_finished(&running.view, device.id, &outputs);
    }

    /// Returns the seeded noise factor of a job's duration: 1 + noise * N(0, 1), at least 0.05.
    fn noise_factor(&self, job: JobId) -> f64 {
        if self.noise == 0.0 {
            return 1.0;
        }
        let key = crate::tracer::rng::PathKey {
            seed: self.noise_seed,
            pixel: job.0 as u32,
            sample: (job.0 >> 32) as u32,
        };
        let (u, v) = (
            f64::from(key.uniform(0, 0)).max(1e-9),
            f64::from(key.uniform(0, 1)),
        );
        let gaussian = (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos();
        (1.0 + self.noise * gaussian).max(0.05)
    }

    /// AdditiveCompose: every device's framebuffer sets off for the client.
    fn start_compose(&mut self) {
        self.compose_started = Some(self.now);
        let dcg = &self.platform.dcg;
        let bytes = film_bytes(&self.client_film);
        for device in &dcg.devices {
            if device.memory == dcg.client {
                self.client_film
                    .add_film(&self.devices[device.id.0 as usize].film);
            } else {
                let (path, _) = dcg
                    .fastest_path(&[device.memory], dcg.client, bytes)
                    .expect("memories are connected");
                self.films.push((
                    device.id,
                    FilmTransfer {
                        path,
                        hop: 0,
                        in_flight: false,
                    },
                ));
            }
        }
    }

    fn try_film_hop(&mut self, f: usize) -> Result<bool, HarnessError> {
        let (device, film) = &self.films[f];
        if film.in_flight || film.hop == film.path.len() || !self.channel_ready(film.path[film.hop])
        {
            return Ok(false);
        }
        let (device, channel) = (*device, film.path[film.hop]);
        let bytes = film_bytes(&self.client_film);
        self.occupy(
            channel,
            bytes,
            Cargo::Rays,
            Event::FilmHop(device),
            || format!("framebuffer of {}", self.platform.dcg.device(device).name),
            "framebuffer",
        )?;
        self.films[f].1.in_flight = true;
        Ok(true)
    }

    fn finish(mut self) -> Result<EngineRun, HarnessError> {
        self.stats.check_conservation()?;
        let wasted_prefetch_bytes = self.prefetches.finish();
        let frame = self.now.secs().max(1e-12);
        let dcg = &self.platform.dcg;
        Ok(EngineRun {
            frame_time: self.now,
            compose_s: self.compose_started.map_or(0.0, |t| (self.now - t).secs()),
            bytes_moved: self.bytes_moved,
            fetch_stall_s: self.devices.iter().map(|d| d.stall_s).sum(),
            utilisation: dcg
                .devices
                .iter()
                .zip(&self.devices)
                .map(|(d, rt)| (d.name.clone(), rt.busy_s / frame))
                .collect(),
            peak_resident: dcg
                .memories
                .iter()
                .filter(|m| m.kind != MemoryKind::Disk)
                .map(|m| (m.name.clone(), self.residency.peak(m.id)))
                .collect(),
            evictions: self.evictions,
            wasted_prefetch_bytes,
            job_transfer_s: self.job_transfer_s,
            hidden_transfer_s: self.hidden_transfer_s,
            used_block_bytes: (0..self.used_blocks.len())
                .filter(|&b| self.used_blocks[b])
                .map(|b| self.residency.block_bytes(BlockId(b as u32)))
                .sum(),
            scheduler_figures: self.scheduler.figures(),
            jobs: self.jobs_run,
            events: self.events.handled(),
            scheduler_wall_s: self.scheduler_wall_s,
            scheduler_calls: self.scheduler_calls,
            kernel_wall_s: self.kernel_wall_s,
            job_wall_s: self.job_wall_s,
            job_samples: self.job_samples,
            passes: self.passes,
            film: self.client_film,
            stats: self.stats,
            tracks: self.tracks,
            spans: self.spans,
            transfer_samples: std::mem::take(&mut self.transfer_samples),
            measured_peak: self.live.as_ref().map(live::Live::measured_peak),
        })
    }
}

/// What a hop moves: a block, or data that lives in host memory in live runs (ray chunks,
/// framebuffers).
#[derive(Clone, Copy)]
enum Cargo {
    Block(BlockId),
    Rays,
}

/// Bytes of a framebuffer on the wire: three 64-bit fixed-point sums per pixel.
fn film_bytes(film: &Film) -> u64 {
    u64::from(film.width) * u64::from(film.height) * 3 * 8
}

/// Returns a medium's track name: its channels' endpoints.
fn medium_name(platform: &PlatformInstance, medium: u32) -> String {
    let dcg = &platform.dcg;
    let channels: Vec<String> = dcg
        .channels
        .iter()
        .filter(|c| c.medium.0 == medium)
        .map(|c| format!("{}->{}", dcg.memory(c.from).name, dcg.memory(c.to).name))
        .collect();
    if channels.len() == 1 {
        channels[0].clone()
    } else {
        format!(
            "{} (shared: {})",
            channels[0].split("->").next().unwrap_or("medium"),
            channels.len()
        )
    }
}
