//! The engine's bookkeeping: jobs with their ray chunks, planned jobs with their transfers,
//! and each device's runtime state.

use std::collections::VecDeque;

use schedulers::dcg::MediumId;
use schedulers::{
    BlockId, ChunkId, DeviceState, JobId, JobKind, MemoryId, PendingJob, RayChunk, SimTime,
    TransferPlan,
};

use crate::tracer::film::Film;
use crate::tracer::jobs::{JobOutput, Segments};
use crate::tracer::work_items::{RayWorkItem, ShadowWorkItem};

/// Bytes of one radiance ray on the wire (a compact encoding of its work item).
pub const RAY_BYTES: u64 = 64;
/// Bytes of one shadow ray on the wire.
pub const SHADOW_RAY_BYTES: u64 = 48;

/// The rays of a chunk, as segments in order (see [`Segments`]) and their count.
#[derive(Debug)]
pub enum Items {
    /// Radiance rays.
    Rays(Segments<RayWorkItem>, usize),
    /// Shadow rays.
    Shadows(Segments<ShadowWorkItem>, usize),
}

impl Items {
    /// Returns radiance rays as items.
    pub fn rays(segments: Segments<RayWorkItem>) -> Self {
        let n = segments.iter().map(Vec::len).sum();
        Items::Rays(segments, n)
    }

    /// Returns shadow rays as items.
    pub fn shadows(segments: Segments<ShadowWorkItem>) -> Self {
        let n = segments.iter().map(Vec::len).sum();
        Items::Shadows(segments, n)
    }

    /// Returns true when it holds no ray.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Returns the number of rays.
    pub fn len(&self) -> usize {
        match self {
            Items::Rays(_, n) | Items::Shadows(_, n) => *n,
        }
    }

    /// Moves `other`'s rays (of the same kind) to the end of these.
    pub fn append(&mut self, other: Items) {
        match (self, other) {
            (Items::Rays(r, n), Items::Rays(o, m)) => {
                r.extend(o);
                *n += m;
            }
            (Items::Shadows(s, n), Items::Shadows(o, m)) => {
                s.extend(o);
                *n += m;
            }
            _ => unreachable!("a job's rays are of one kind"),
        }
    }
}

/// Rays produced together on one memory, waiting for one block.
#[derive(Debug)]
pub struct Chunk {
    /// Its id.
    pub id: ChunkId,
    /// Where it lies now.
    pub memory: MemoryId,
    /// The rays.
    pub items: Items,
}

impl Chunk {
    /// Returns the number of rays.
    pub fn rays(&self) -> u64 {
        self.items.len() as u64
    }

    /// Returns the bytes a transfer of it moves.
    pub fn bytes(&self) -> u64 {
        match &self.items {
            Items::Rays(_, n) => *n as u64 * RAY_BYTES,
            Items::Shadows(_, n) => *n as u64 * SHADOW_RAY_BYTES,
        }
    }
}

/// An E-job: a kind, a block and its rays.
#[derive(Debug)]
pub struct Job {
    /// Its id.
    pub id: JobId,
    /// RayIntersect or ShadowRayIntersect.
    pub kind: JobKind,
    /// The block.
    pub block: BlockId,
    /// Its rays, by where they lie.
    pub chunks: Vec<Chunk>,
    /// When it was created.
    pub created: SimTime,
}

impl Job {
    /// Returns the number of rays.
    pub fn rays(&self) -> u64 {
        self.chunks.iter().map(Chunk::rays).sum()
    }

    /// Returns the job as schedulers see it.
    pub fn view(&self) -> PendingJob {
        let mut view = PendingJob {
            id: self.id,
            kind: self.kind,
            block: self.block,
            rays: 0,
            chunks: Vec::new(),
            created: self.created,
        };
        self.view_into(&mut view);
        view
    }

    /// Writes the job as schedulers see it over `view`, reusing its room.
    pub fn view_into(&self, view: &mut PendingJob) {
        view.id = self.id;
        view.kind = self.kind;
        view.block = self.block;
        view.rays = self.rays();
        view.created = self.created;
        view.chunks.clear();
        view.chunks.extend(self.chunks.iter().map(|c| RayChunk {
            id: c.id,
            memory: c.memory,
            rays: c.rays(),
            bytes: c.bytes(),
        }));
    }

    /// Takes the chunks' rays, chunk by chunk (each as its segments), split by kind.
    pub fn take_items(&mut self) -> (Vec<Vec<RayWorkItem>>, Vec<Vec<ShadowWorkItem>>) {
        let mut rays = Vec::new();
        let mut shadows = Vec::new();
        for chunk in self.chunks.drain(..) {
            match chunk.items {
                Items::Rays(r, _) => rays.extend(r),
                Items::Shadows(s, _) => shadows.extend(s),
            }
        }
        (rays, shadows)
    }
}

/// A transfer of a planned job: the plan and how far along its path it is.
#[derive(Debug)]
pub struct Transfer {
    /// The datum and its path.
    pub plan: TransferPlan,
    /// Index of the next hop to start (the path's length once it has arrived).
    pub hop: usize,
    /// True while a hop is on its channel.
    pub in_flight: bool,
}

impl Transfer {
    /// Returns true once the datum is on the device's memory.
    pub fn arrived(&self) -> bool {
        !self.in_flight && self.hop == self.plan.path.len()
    }

    /// Returns true once any hop has left.
    pub fn started(&self) -> bool {
        self.in_flight || self.hop > 0
    }

    /// Returns true while a hop is left to start: it is neither on a channel nor arrived.
    pub fn waits(&self) -> bool {
        !self.in_flight && self.hop < self.plan.path.len()
    }
}

/// A job assigned to a device and not yet running.
#[derive(Debug)]
pub struct Planned {
    /// The job.
    pub job: Job,
    /// Its transfers, added with [`Planned::push_transfer`] (events name them by index).
    pub transfers: Vec<Transfer>,
    /// Its transfers that may have a hop to start, by ascending index: every transfer that
    /// [`Transfer::waits`] is among them (others are dropped when next tried), so that the
    /// engine tries these only.
    pub waiting: Vec<Waiting>,
    /// Simulated runs: until when none of the waiting transfers can start a hop, every one a
    /// ray chunk whose hop's medium is busy until then at least (a simulated medium's end
    /// never moves earlier); `SimTime::ZERO` when not known. Reset when the list changes.
    pub blocked_until: SimTime,
    /// Pins this plan holds, released when it ends or is replaced: (memory, block). Only the
    /// head of a device's plan holds pins; later plans prefetch into free room only, and
    /// what they bring may be evicted (the head fetches it again).
    pub pins: Vec<(MemoryId, BlockId)>,
    /// True once it has been its device's head and taken its pins.
    pub promoted: bool,
}

impl Planned {
    /// Returns a job's plan with its transfers, none started, and no pins.
    pub fn new(job: Job, transfers: Vec<Transfer>) -> Self {
        Self {
            job,
            waiting: (0..transfers.len()).map(Waiting::new).collect(),
            transfers,
            blocked_until: SimTime::ZERO,
            pins: Vec::new(),
            promoted: false,
        }
    }

    /// Adds a transfer that has not started.
    pub fn push_transfer(&mut self, transfer: Transfer) {
        self.blocked_until = SimTime::ZERO;
        self.waiting.push(Waiting::new(self.transfers.len()));
        self.transfers.push(transfer);
    }

    /// Counts transfer `t` among those that may have a hop to start (it has one again, or a
    /// new one), with nothing known of that hop.
    pub fn wait(&mut self, t: usize) {
        self.blocked_until = SimTime::ZERO;
        match self.waiting.binary_search_by_key(&t, |w| w.transfer) {
            Ok(i) => self.waiting[i] = Waiting::new(t),
            Err(i) => self.waiting.insert(i, Waiting::new(t)),
        }
    }

    /// Returns true once any of its transfers has left: it can no longer be replaced.
    pub fn started(&self) -> bool {
        self.transfers.iter().any(Transfer::started)
    }
}

/// A transfer of a planned job that may have a hop to start.
#[derive(Clone, Copy, Debug)]
pub struct Waiting {
    /// Its index in the plan's transfers.
    pub transfer: usize,
    /// For a ray chunk whose hop could not start, the medium of that hop: the hop cannot start
    /// while the medium is busy. A chunk's next hop changes only once it has left.
    pub medium: Option<MediumId>,
}

impl Waiting {
    /// Returns transfer `t`, nothing known of its next hop.
    pub fn new(t: usize) -> Self {
        Self {
            transfer: t,
            medium: None,
        }
    }
}

/// A block transfer to a device's memory for a job the policy expects.
#[derive(Debug)]
pub struct Prefetch {
    /// Its id, unique in the run.
    pub id: u64,
    /// The block and its path.
    pub transfer: Transfer,
    /// Bytes its hops have moved so far.
    pub moved: u64,
}

/// A job running on a device, with what it produced (delivered when it ends).
#[derive(Debug)]
pub struct Running {
    /// The job's id, kind, block and ray count.
    pub view: PendingJob,
    /// What it produced (live runs: empty until its completion arrives).
    pub output: JobOutput,
    /// When it started.
    pub start: SimTime,
    /// When it ends (live runs: the timing model's estimate; the completion says when).
    pub end: SimTime,
    /// The duration the timing model predicted at its start, seconds.
    pub predicted: f64,
    /// The pins it holds.
    pub pins: Vec<(MemoryId, BlockId)>,
}

/// A compute device at run time.
#[derive(Debug)]
pub struct DeviceRuntime {
    /// Planned jobs in order.
    pub plan: VecDeque<Planned>,
    /// Block transfers for jobs the policy expects, in order.
    pub prefetch: Vec<Prefetch>,
    /// The running job.
    pub running: Option<Running>,
    /// The timing model's estimate of the running job's end.
    pub estimated_end: SimTime,
    /// Until when a copy occupies it (GPUs that cannot overlap copies with kernels).
    pub copy_busy_until: SimTime,
    /// Its partial framebuffer.
    pub film: Film,
    /// Seconds spent running jobs.
    pub busy_s: f64,
    /// Since when its next job has waited for data, if it does.
    pub waiting_since: Option<SimTime>,
    /// Seconds its next job waited for data.
    pub stall_s: f64,
}

/// A framebuffer on its way to the client (AdditiveCompose).
#[derive(Debug)]
pub struct FilmTransfer {
    /// The path.
    pub path: Vec<schedulers::ChannelId>,
    /// Index of the next hop.
    pub hop: usize,
    /// True while a hop is on its channel.
    pub in_flight: bool,
}

/// The jobs and devices of the scheduler's view, kept from call to call so that building the
/// next view reuses their room.
#[derive(Debug, Default)]
pub struct ViewBuffers {
    /// Jobs not assigned to any device.
    pub pending: Vec<PendingJob>,
    /// Jobs assigned and not started.
    pub planned: Vec<PendingJob>,
    /// Each device's state.
    pub devices: Vec<DeviceState>,
}

/// Writes the views of `jobs` over `views`, reusing the room of those there.
pub fn refill<'j>(views: &mut Vec<PendingJob>, jobs: impl Iterator<Item = &'j Job>) {
    let mut n = 0;
    for job in jobs {
        match views.get_mut(n) {
            Some(view) => job.view_into(view),
            None => views.push(job.view()),
        }
        n += 1;
    }
    views.truncate(n);
}
