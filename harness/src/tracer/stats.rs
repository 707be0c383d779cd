//! Ray counters of a render, per depth, and the conservation check every run ends with.

use kernels::WorkCounters;
use serde::Serialize;

/// Rays created at one depth.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct DepthStats {
    /// Radiance rays created at this depth (camera rays at depth 0).
    pub radiance_rays: u64,
    /// Shadow rays sent from vertices at this depth.
    pub shadow_rays: u64,
}

/// Ray counters of a render or of one job.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct RayStats {
    /// Radiance rays created.
    pub radiance_created: u64,
    /// Radiance rays finished (shaded at their hit, or gone to the sky).
    pub radiance_finished: u64,
    /// Shadow rays created.
    pub shadow_created: u64,
    /// Shadow rays finished (occluded, or added to the framebuffer).
    pub shadow_finished: u64,
    /// Ray-block intersection tests (one per ray per block visited), both kinds.
    pub ray_block_intersections: u64,
    /// Kernel work: rays, BVH nodes and triangles over every ray-block test.
    pub work: WorkCounters,
    /// Rays created per depth.
    pub per_depth: Vec<DepthStats>,
    /// Rays created by paths traced again after a fault (camera rays and the rays they led
    /// to), both kinds.
    pub retraced: u64,
}

/// Rays were lost or duplicated: the tracer is broken. Every run ends with this check.
#[derive(Debug, thiserror::Error)]
#[error(
    "ray conservation violated: {radiance_created} radiance rays created, {radiance_finished} finished, \
     {radiance_given_up} given up to faults; {shadow_created} shadow rays created, {shadow_finished} \
     finished, {shadow_given_up} given up to faults"
)]
pub struct LostRays {
    /// Radiance rays created.
    pub radiance_created: u64,
    /// Radiance rays finished.
    pub radiance_finished: u64,
    /// Shadow rays created.
    pub shadow_created: u64,
    /// Shadow rays finished.
    pub shadow_finished: u64,
    /// Radiance rays given up: lost to a fault, or traced again and not needed.
    pub radiance_given_up: u64,
    /// Shadow rays given up, likewise.
    pub shadow_given_up: u64,
}

impl RayStats {
    /// Counts a radiance ray created at `depth`.
    pub fn radiance_created_at(&mut self, depth: u32) {
        self.radiance_created += 1;
        self.depth_mut(depth).radiance_rays += 1;
    }

    /// Counts a shadow ray sent from `depth`.
    pub fn shadow_created_at(&mut self, depth: u32) {
        self.shadow_created += 1;
        self.depth_mut(depth).shadow_rays += 1;
    }

    fn depth_mut(&mut self, depth: u32) -> &mut DepthStats {
        let depth = depth as usize;
        if self.per_depth.len() <= depth {
            self.per_depth.resize(depth + 1, DepthStats::default());
        }
        &mut self.per_depth[depth]
    }

    /// Adds another set of counters to these.
    pub fn add(&mut self, other: &RayStats) {
        self.radiance_created += other.radiance_created;
        self.radiance_finished += other.radiance_finished;
        self.shadow_created += other.shadow_created;
        self.shadow_finished += other.shadow_finished;
        self.ray_block_intersections += other.ray_block_intersections;
        self.retraced += other.retraced;
        self.work.add(&other.work);
        for (depth, d) in other.per_depth.iter().enumerate() {
            let mine = self.depth_mut(depth as u32);
            mine.radiance_rays += d.radiance_rays;
            mine.shadow_rays += d.shadow_rays;
        }
    }

    /// Returns every ray shot, each counted once however many blocks it visited.
    pub fn rays(&self) -> u64 {
        self.radiance_created + self.shadow_created
    }

    /// Checks that every ray created was finished once, or given up to a fault: lost with
    /// a device's memory or a job it ran, or traced again and dropped as not needed
    /// (`given_up`: radiance, shadow).
    pub fn check_conservation(&self, given_up: engine::GivenUp) -> Result<(), LostRays> {
        if self.radiance_created == self.radiance_finished + given_up.radiance
            && self.shadow_created == self.shadow_finished + given_up.shadow
        {
            Ok(())
        } else {
            Err(LostRays {
                radiance_created: self.radiance_created,
                radiance_finished: self.radiance_finished,
                shadow_created: self.shadow_created,
                shadow_finished: self.shadow_finished,
                radiance_given_up: given_up.radiance,
                shadow_given_up: given_up.shadow,
            })
        }
    }
}
