//! E-jobs and the per-block ray queues they are made of: each (kind, block) has at most one
//! open job, which new rays join until it starts, and every job no device has taken waits in
//! [`BlockQueues`].

use std::collections::BTreeMap;

use schedulers::{BlockId, ChunkId, JobId, JobKind, MemoryId, PendingJob, RayChunk, SimTime};

use crate::queue::RayQueue;
use crate::workload::Workload;

/// Rays of one kind waiting for one block: a RayIntersect job's or a ShadowRayIntersect job's.
pub(crate) enum Rays<W: Workload + ?Sized> {
    /// Radiance rays.
    Radiance(RayQueue<W::Ray>),
    /// Shadow rays.
    Shadow(RayQueue<W::Shadow>),
}

impl<W: Workload + ?Sized> Rays<W> {
    /// Returns the number of rays.
    pub(crate) fn len(&self) -> usize {
        match self {
            Rays::Radiance(q) => q.len(),
            Rays::Shadow(q) => q.len(),
        }
    }

    /// Returns true when it holds no ray.
    pub(crate) fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Moves `other`'s rays (of the same kind) to the end of these.
    pub(crate) fn append(&mut self, other: Rays<W>) {
        match (self, other) {
            (Rays::Radiance(q), Rays::Radiance(o)) => q.append(o),
            (Rays::Shadow(q), Rays::Shadow(o)) => q.append(o),
            _ => unreachable!("a job's rays are of one kind"),
        }
    }

    /// Returns the bytes a transfer of them moves.
    pub(crate) fn bytes(&self) -> u64 {
        match self {
            Rays::Radiance(q) => q.len() as u64 * W::RAY_BYTES,
            Rays::Shadow(q) => q.len() as u64 * W::SHADOW_RAY_BYTES,
        }
    }
}

/// Rays produced together on one memory, waiting for one block.
pub(crate) struct Chunk<W: Workload + ?Sized> {
    /// Its id.
    pub(crate) id: ChunkId,
    /// Where it lies now.
    pub(crate) memory: MemoryId,
    /// The rays.
    pub(crate) rays: Rays<W>,
    /// How many rays each traced ray stands for (the run's ray weight).
    pub(crate) weight: u64,
    /// How many times its bytes each traced ray weighs on the wire: the ray weight times
    /// [`crate::Wire::rays`].
    pub(crate) wire: u64,
}

impl<W: Workload + ?Sized> Chunk<W> {
    /// Returns the number of rays it stands for: those traced, times the ray weight.
    pub(crate) fn len(&self) -> u64 {
        self.rays.len() as u64 * self.weight
    }

    /// Returns the bytes a transfer of it moves: the rays it stands for, as they weigh on
    /// the wire.
    pub(crate) fn bytes(&self) -> u64 {
        self.rays.bytes() * self.wire
    }
}

/// An E-job: a kind, a block and its rays, by where they lie.
pub(crate) struct Job<W: Workload + ?Sized> {
    /// Its id.
    pub(crate) id: JobId,
    /// RayIntersect or ShadowRayIntersect.
    pub(crate) kind: JobKind,
    /// The block.
    pub(crate) block: BlockId,
    /// Its rays, by where they lie.
    pub(crate) chunks: Vec<Chunk<W>>,
    /// When it was created.
    pub(crate) created: SimTime,
}

impl<W: Workload + ?Sized> Job<W> {
    /// Returns the number of rays.
    pub(crate) fn rays(&self) -> u64 {
        self.chunks.iter().map(Chunk::len).sum()
    }

    /// Returns the job as schedulers see it.
    pub(crate) fn view(&self) -> PendingJob {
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
    pub(crate) fn view_into(&self, view: &mut PendingJob) {
        view.id = self.id;
        view.kind = self.kind;
        view.block = self.block;
        view.rays = self.rays();
        view.created = self.created;
        view.chunks.clear();
        view.chunks.extend(self.chunks.iter().map(|c| RayChunk {
            id: c.id,
            memory: c.memory,
            rays: c.len(),
            bytes: c.bytes(),
        }));
    }

    /// Takes the chunks' rays, chunk by chunk, as one queue of each kind.
    pub(crate) fn take_rays(&mut self) -> (RayQueue<W::Ray>, RayQueue<W::Shadow>) {
        let mut rays = RayQueue::new();
        let mut shadows = RayQueue::new();
        for chunk in self.chunks.drain(..) {
            match chunk.rays {
                Rays::Radiance(q) => rays.append(q),
                Rays::Shadow(q) => shadows.append(q),
            }
        }
        (rays, shadows)
    }
}

/// The rays waiting for each block, by kind: every job no device has taken, and each (kind,
/// block)'s open job, the one new rays join until it starts.
pub(crate) struct BlockQueues<W: Workload + ?Sized> {
    /// Jobs not assigned to any device, by id.
    pending: BTreeMap<JobId, Job<W>>,
    /// The open job of each kind (index: [`JobKind::index`]) and block.
    open: [Vec<Option<JobId>>; 2],
    next_job: u64,
    next_chunk: u64,
    weight: u64,
    wire: u64,
}

impl<W: Workload + ?Sized> BlockQueues<W> {
    /// Returns empty queues for `blocks` blocks, each traced ray standing for `weight` rays
    /// and weighing `wire` times its bytes on the wire besides.
    pub(crate) fn new(blocks: usize, weight: u64, wire: u64) -> Self {
        Self {
            pending: BTreeMap::new(),
            open: [vec![None; blocks], vec![None; blocks]],
            next_job: 0,
            next_chunk: 0,
            weight,
            wire: weight * wire,
        }
    }

    /// Returns the number of jobs no device has taken.
    pub(crate) fn waiting(&self) -> usize {
        self.pending.len()
    }

    /// Returns the jobs no device has taken, by id.
    pub(crate) fn jobs(&self) -> impl Iterator<Item = &Job<W>> {
        self.pending.values()
    }

    /// Takes job `id` from those waiting, for a device.
    pub(crate) fn take(&mut self, id: JobId) -> Option<Job<W>> {
        self.pending.remove(&id)
    }

    /// A job a device gave back waits again; one left without rays is closed instead.
    pub(crate) fn give_back(&mut self, job: Job<W>) {
        if job.chunks.is_empty() {
            self.close(job.kind, job.block, job.id);
        } else {
            self.pending.insert(job.id, job);
        }
    }

    /// Applies `lose` to every waiting job (it drops chunks), in id order; the jobs it leaves
    /// without rays are closed and gone.
    pub(crate) fn lose_rays(&mut self, mut lose: impl FnMut(&mut Job<W>)) {
        for job in self.pending.values_mut() {
            lose(job);
        }
        let gone: Vec<(JobKind, BlockId, JobId)> = self
            .pending
            .values()
            .filter(|j| j.chunks.is_empty())
            .map(|j| (j.kind, j.block, j.id))
            .collect();
        for (kind, block, id) in gone {
            self.close(kind, block, id);
        }
        self.pending.retain(|_, j| !j.chunks.is_empty());
    }

    /// Returns the open job of a kind and block, if there is one.
    fn open(&self, kind: JobKind, block: BlockId) -> Option<JobId> {
        self.open[kind.index()][block.0 as usize]
    }

    /// Adds rays on `memory` to the open job of their kind and block if it waits: to its
    /// chunk there, or as a chunk of their own. Otherwise hands them back, with the open job
    /// if there is one (a device has taken it).
    pub(crate) fn join_waiting(
        &mut self,
        kind: JobKind,
        block: BlockId,
        memory: MemoryId,
        rays: Rays<W>,
    ) -> Option<(Option<JobId>, Rays<W>)> {
        let open = self.open(kind, block);
        if let Some(id) = open
            && let Some(job) = self.pending.get_mut(&id)
        {
            if let Some(chunk) = job.chunks.iter_mut().find(|c| c.memory == memory) {
                chunk.rays.append(rays);
                return None;
            }
            let chunk = self.chunk(memory, rays);
            let job = self.pending.get_mut(&id).expect("pending");
            job.chunks.push(chunk);
            return None;
        }
        Some((open, rays))
    }

    /// Opens a waiting job of rays on `memory`, created `now`.
    pub(crate) fn open_job(
        &mut self,
        kind: JobKind,
        block: BlockId,
        memory: MemoryId,
        rays: Rays<W>,
        now: SimTime,
    ) {
        let chunk = self.chunk(memory, rays);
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
                created: now,
            },
        );
    }

    /// Closes job `id` to new rays: it starts.
    pub(crate) fn close(&mut self, kind: JobKind, block: BlockId, id: JobId) {
        let open = &mut self.open[kind.index()][block.0 as usize];
        if *open == Some(id) {
            *open = None;
        }
    }

    /// Returns a new chunk of rays on a memory.
    pub(crate) fn chunk(&mut self, memory: MemoryId, rays: Rays<W>) -> Chunk<W> {
        self.next_chunk += 1;
        Chunk {
            id: ChunkId(self.next_chunk - 1),
            memory,
            rays,
            weight: self.weight,
            wire: self.wire,
        }
    }

    /// Returns how many rays each traced ray stands for.
    pub(crate) fn weight(&self) -> u64 {
        self.weight
    }
}
