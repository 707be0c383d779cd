//! The path tracer as the engine's workload: the camera rays of a sample pass, and
//! RayIntersect or ShadowRayIntersect on a block, with its framebuffer and ray counters.

use engine::{Counters, GivenUp, JobInput, PathPlace, Workload};
use schedulers::JobKind;

use super::film::{Deposit, Film};
use super::jobs::{
    JobContext, JobOutput, camera_rays, ray_intersect, replay_rays, shadow_ray_intersect,
};
use super::stats::RayStats;
use super::work_items::{RayWorkItem, ShadowWorkItem};
use crate::error::HarnessError;

/// What the engine measured of one frame of the path tracer.
pub type FrameRun = engine::EngineRun<Film, RayStats>;

impl<'a> Workload for JobContext<'a> {
    type Ray = RayWorkItem;
    type Shadow = ShadowWorkItem;
    type Film = Film;
    type Stats = RayStats;
    type Error = HarnessError;

    /// A compact encoding of a radiance ray's work item on the wire.
    const RAY_BYTES: u64 = 64;
    /// A compact encoding of a shadow ray's work item on the wire.
    const SHADOW_RAY_BYTES: u64 = 48;

    fn blocks(&self) -> usize {
        self.blocks.blocks.len()
    }

    fn samples(&self) -> u32 {
        self.shading.settings.spp
    }

    fn film(&self) -> Film {
        let settings = self.shading.settings;
        Film::new(settings.width, settings.height)
    }

    fn camera_rays(&self, sample: u32) -> JobOutput<'a> {
        camera_rays(self, sample)
    }

    fn run(&self, job: JobInput<Self>) -> Result<JobOutput<'a>, HarnessError> {
        let block = self.blocks.block(scenes::BlockId(job.block.0));
        Ok(match job.kind {
            JobKind::RayIntersect => ray_intersect(self, block, job.rays)?,
            JobKind::ShadowRayIntersect => shadow_ray_intersect(self, block, job.shadows)?,
        })
    }

    fn check(&self, stats: &RayStats, given_up: GivenUp) -> Result<(), HarnessError> {
        Ok(stats.check_conservation(given_up)?)
    }

    /// One path per pixel and sample: `sample * pixels + pixel`.
    fn paths(&self) -> u64 {
        self.shading.settings.paths()
    }

    fn ray_place(&self, ray: &RayWorkItem) -> PathPlace {
        let (pixel, sample, depth, replay) = ray.place();
        self.place(pixel, sample, depth, replay)
    }

    fn shadow_place(&self, ray: &ShadowWorkItem) -> PathPlace {
        let (pixel, sample, depth, replay) = ray.place();
        self.place(pixel, sample, depth, replay)
    }

    fn deposit_place(&self, deposit: &Deposit) -> (PathPlace, bool) {
        let o = deposit.origin;
        (
            self.place(deposit.pixel, o.sample, o.depth, o.replay),
            o.shadow,
        )
    }

    fn keep_ray(ray: &mut RayWorkItem) {
        ray.keep();
    }

    fn keep_shadow(ray: &mut ShadowWorkItem) {
        ray.keep();
    }

    fn replay(&self, paths: &[u64]) -> JobOutput<'a> {
        replay_rays(self, paths)
    }
}

impl JobContext<'_> {
    /// Returns the place of a ray or deposit of a pixel's sample at a depth.
    fn place(&self, pixel: u32, sample: u32, depth: u32, replay: bool) -> PathPlace {
        let settings = self.shading.settings;
        PathPlace {
            path: u64::from(sample) * u64::from(settings.width * settings.height)
                + u64::from(pixel),
            depth,
            replay,
        }
    }
}

impl engine::Film for Film {
    type Deposit = Deposit;

    fn add(&mut self, deposit: &Deposit) {
        Film::add(self, deposit);
    }

    fn add_film(&mut self, other: &Film) {
        Film::add_film(self, other);
    }

    /// Three 64-bit fixed-point sums per pixel.
    fn wire_bytes(&self) -> u64 {
        u64::from(self.width) * u64::from(self.height) * 3 * 8
    }
}

impl Counters for RayStats {
    fn add(&mut self, other: &RayStats) {
        RayStats::add(self, other);
    }

    fn work(&self) -> (u64, u64) {
        (self.work.nodes, self.work.triangles)
    }

    fn rays(&self) -> u64 {
        RayStats::rays(self)
    }

    fn finished(&self) -> u64 {
        self.radiance_finished + self.shadow_finished
    }
}
