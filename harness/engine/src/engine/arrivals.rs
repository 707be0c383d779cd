//! The loop's handlers for what arrives in the frame: a job's outputs delivered (its deposits
//! to a framebuffer, its counters summed, its rays queued at the blocks they wait for, joining
//! each block's open job), the camera rays of the sample passes, and AdditiveCompose started.

use schedulers::{BlockId, JobKind, MemoryId};

use super::Engine;
use crate::backend::Backend;
use crate::jobs::Rays;
use crate::workload::{JobOutput, Workload};

impl<W: Workload, B: Backend<W>> Engine<'_, W, B> {
    /// Adds a job's output: deposits to the framebuffer of `device` (the client's when
    /// `None`), counters, and its rays as chunks on `memory`. Returns the rays it sent to each
    /// kind and block (weighted).
    pub(super) fn deliver(
        &mut self,
        mut output: JobOutput<W>,
        memory: MemoryId,
        device: Option<usize>,
    ) -> Vec<(JobKind, BlockId, u64)> {
        if let Some(faults) = &mut self.faults {
            faults.filter(self.workload, &mut output, device);
        }
        self.frame.add(&output.deposits, &output.stats, device);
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
        self.policy.jobs_arrived();
        let Some((open, rays)) = self.queues.join_waiting(kind, block, memory, rays) else {
            return;
        };
        let rays = match open {
            Some(id) => {
                let dcg = &self.platform.dcg;
                match self
                    .devices
                    .join_planned(id, memory, rays, dcg, &mut self.queues)
                {
                    None => return,
                    Some(rays) => rays,
                }
            }
            None => rays,
        };
        self.queues.open_job(kind, block, memory, rays, self.now);
    }

    /// Creates the camera rays of the first pass, or of every sample when passes are not
    /// progressive.
    pub(super) fn create_first_passes(&mut self) {
        for _ in 0..self.frame.first_passes(self.workload.samples()) {
            self.create_pass();
        }
    }

    /// Called when no job waits, is planned or runs: records the pass that ended and creates
    /// the next. Returns false when every sample's rays are done.
    pub(super) fn next_pass(&mut self) -> bool {
        if !self.frame.pass_ended(self.now, self.workload.samples()) {
            return false;
        }
        self.create_pass();
        true
    }

    /// The client creates the camera rays of the next sample, now, on its memory.
    fn create_pass(&mut self) {
        let output = self.workload.camera_rays(self.frame.next_sample());
        let client = self.platform.dcg.client;
        self.deliver(output, client, None);
    }

    /// AdditiveCompose: every device's framebuffer sets off for the client. Composing again
    /// after a fault, only those with contributions since and not on their way already do.
    pub(super) fn start_compose(&mut self) {
        let faults = &self.faults;
        let composed = self.frame.start_compose(self.now, &self.platform.dcg, |d| {
            faults.as_ref().is_some_and(|f| f.film_holds_any(d))
        });
        for d in composed {
            self.composed(d);
        }
    }

    /// A device's framebuffer is summed into the image. With recovery, its contributions are
    /// safe there: the device's framebuffer starts black again, and its ledger empty.
    pub(super) fn composed(&mut self, d: usize) {
        if let Some(faults) = &mut self.faults {
            faults.film_composed(d);
            self.frame.clear_film(d, self.workload);
        }
    }
}
