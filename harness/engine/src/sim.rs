//! The simulated backend: virtual time. A job runs the moment it starts (the kernels really
//! run, to produce the real rays), and lasts what its device's model says of the work its
//! kernel counted (times the ray weight), times a factor the caller gives per job (seeded
//! noise, or 1); every hop lands at its channel's modelled end.

use std::time::Instant;

use schedulers::dcg::{Channel, MemoryKind};
use schedulers::platform::PlatformInstance;
use schedulers::platform::catalog::KernelCost;
use schedulers::{BlockId, DeviceId, JobId};

use crate::EngineError;
use crate::backend::{Backend, Cargo, Completions, JobStart, MeasuredPeak, MoveStart};
use crate::workload::{Counters, JobInput, Workload};

/// Virtual time: jobs run in place, durations from the device models.
pub struct Simulated<'a, W> {
    workload: &'a W,
    costs: &'a [KernelCost],
    ray_weight: u64,
    noise: &'a dyn Fn(JobId) -> f64,
}

impl<'a, W: Workload> Simulated<'a, W> {
    /// Returns the backend of `platform`'s device models, each job's duration multiplied by
    /// `noise` of its id; each traced ray's work counts `ray_weight` times.
    pub fn new(
        workload: &'a W,
        platform: &'a PlatformInstance,
        ray_weight: u64,
        noise: &'a dyn Fn(JobId) -> f64,
    ) -> Self {
        Self {
            workload,
            costs: &platform.costs,
            ray_weight,
            noise,
        }
    }
}

impl<W: Workload> Backend<W> for Simulated<'_, W> {
    fn wall_clock(&self) -> bool {
        false
    }

    fn start_job(
        &mut self,
        device: DeviceId,
        job: JobInput<W>,
    ) -> Result<JobStart<W>, EngineError<W::Error>> {
        let start = Instant::now();
        let (id, rays) = (job.id, (job.rays.len() + job.shadows.len()) as u64);
        let output = self.workload.run(job).map_err(EngineError::Workload)?;
        let wall_s = start.elapsed().as_secs_f64();
        let w = self.ray_weight;
        let (nodes, triangles) = output.stats.work();
        let seconds = self.costs[device.0 as usize].duration(rays * w, nodes * w, triangles * w)
            * (self.noise)(id);
        Ok(JobStart::Ran {
            output,
            seconds,
            wall_s,
        })
    }

    fn start_move(
        &mut self,
        _channel: &Channel,
        _to: MemoryKind,
        _cargo: Cargo,
    ) -> Result<MoveStart, EngineError<W::Error>> {
        Ok(MoveStart::Modelled)
    }

    fn evicted(&mut self, _blocks: &[BlockId], _kind: MemoryKind) {}

    fn await_completions(&mut self) -> Result<Completions<W>, EngineError<W::Error>> {
        unreachable!("a simulated run hands nothing over")
    }

    fn measured_peak(&self) -> Option<MeasuredPeak> {
        None
    }
}
