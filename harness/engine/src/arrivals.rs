//! A job's outputs delivered: its deposits to a framebuffer, its counters summed, and its
//! rays queued at the blocks they wait for, joining each block's open job.

use schedulers::{BlockId, JobKind, MemoryId};

use crate::backend::Backend;
use crate::engine::Engine;
use crate::jobs::Rays;
use crate::workload::{Counters, Film, JobOutput, Workload};

impl<W: Workload, B: Backend<W>> Engine<'_, W, B> {
    /// Adds a job's output: deposits to the framebuffer of `device` (the client's when
    /// `None`), counters, and its rays as chunks on `memory`.
    pub(crate) fn deliver(
        &mut self,
        mut output: JobOutput<W>,
        memory: MemoryId,
        device: Option<usize>,
    ) -> Vec<(JobKind, BlockId, u64)> {
        if let Some(recovery) = &mut self.recovery {
            recovery.filter(self.workload, &mut output, device);
        }
        let film = match device {
            Some(d) => &mut self.devices[d].film,
            None => &mut self.compose.film,
        };
        output.deposits.iter().for_each(|d| film.add(d));
        self.stats.add(&output.stats);
        let rays = output
            .rays
            .into_iter()
            .enumerate()
            .map(|(b, r)| (JobKind::RayIntersect, b, Rays::Radiance(r)));
        let shadows = output
            .shadows
            .into_iter()
            .enumerate()
            .map(|(b, s)| (JobKind::ShadowRayIntersect, b, Rays::Shadow(s)));
        let mut summary = Vec::new();
        for (kind, block, rays) in rays.chain(shadows).filter(|(_, _, rays)| !rays.is_empty()) {
            let block = BlockId(block as u32);
            summary.push((kind, block, rays.len() as u64 * self.queues.weight()));
            self.add_chunk(kind, block, memory, rays);
        }
        summary
    }

    /// Queues rays at their block: they join the open job of their kind and block, or open
    /// one. A job is open until it starts. Rays join the job's chunk on their memory if it has
    /// one that is not moving; otherwise they make a chunk of their own, which gets a transfer
    /// over the statically fastest path if it joins a planned job away from its device. A
    /// device's head takes no new transfer (it is about to run): rays away from its device
    /// open a new job instead.
    fn add_chunk(&mut self, kind: JobKind, block: BlockId, memory: MemoryId, rays: Rays<W>) {
        self.new_jobs = true;
        let open = self.queues.open(kind, block);
        if let Some(id) = open
            && let Some(job) = self.queues.pending.get_mut(&id)
        {
            if let Some(chunk) = job.chunks.iter_mut().find(|c| c.memory == memory) {
                chunk.rays.append(rays);
                return;
            }
            let chunk = self.queues.chunk(memory, rays);
            let job = self.queues.pending.get_mut(&id).expect("pending");
            job.chunks.push(chunk);
            return;
        }
        let rays = match open {
            Some(id) => match self.join_planned(id, memory, rays) {
                None => return,
                Some(rays) => rays,
            },
            None => rays,
        };
        let chunk = self.queues.chunk(memory, rays);
        self.queues.open_job(kind, block, chunk, self.now);
    }
}
