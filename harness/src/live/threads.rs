//! The threads of a live run: one per compute device, running its jobs one at a time, and one
//! per medium, moving its blocks one at a time. Each reports to the engine on one channel.

use std::sync::Arc;
use std::sync::mpsc::{Receiver, Sender};
use std::time::Instant;

use engine::RayQueue;
use kernels::WgpuKernel;
use scenes::SceneBlock;
use scenes::blocks::store::BlockStore;
use schedulers::dcg::MediumId;
use schedulers::{BlockId, DeviceId, JobKind};

use crate::error::HarnessError;
use crate::tracer::jobs::{JobContext, JobOutput, ray_intersect, shadow_ray_intersect};
use crate::tracer::work_items::{RayWorkItem, ShadowWorkItem};

/// Where a job's block geometry comes from.
pub(super) enum Source<'a> {
    /// Read from its file into main memory (a CPU device's job).
    Loaded(Arc<SceneBlock>),
    /// On the adapter: the block set's block names it (by uid); its host copy is not read.
    Resident(&'a SceneBlock),
}

/// A job for a device's thread.
pub(super) struct JobTask<'a> {
    /// RayIntersect or ShadowRayIntersect.
    pub kind: JobKind,
    /// The block.
    pub geometry: Source<'a>,
    /// Radiance rays (RayIntersect).
    pub rays: RayQueue<RayWorkItem>,
    /// Shadow rays (ShadowRayIntersect).
    pub shadows: RayQueue<ShadowWorkItem>,
}

/// What a medium moves.
pub(super) enum Move {
    /// Reads a block's file into main memory.
    Read {
        /// The uid the read block carries.
        uid: u64,
    },
    /// Uploads a cached block to the adapter.
    Upload(Arc<SceneBlock>),
}

/// A hop for a medium's thread.
pub(super) struct MoveTask {
    /// The medium it crosses.
    pub medium: MediumId,
    /// The block it moves.
    pub block: BlockId,
    /// What it moves.
    pub work: Move,
    /// When the engine handed it over (the medium is free then: the engine waits for it).
    pub started: Instant,
}

/// What a thread reports.
pub(super) enum Done<'a> {
    /// A job ended.
    Job {
        /// Its device.
        device: DeviceId,
        /// What it produced.
        output: Result<JobOutput<'a>, HarnessError>,
    },
    /// A hop landed.
    Moved {
        /// The medium it crossed.
        medium: MediumId,
        /// The block read into main memory (`None` for an upload).
        loaded: Result<Option<SceneBlock>, HarnessError>,
        /// When it was handed over.
        started: Instant,
    },
}

/// Runs a device's jobs in its pool until the engine hangs up.
pub(super) fn device<'a>(
    id: DeviceId,
    ctx: JobContext<'a>,
    pool: rayon::ThreadPool,
    gpu: Option<&WgpuKernel>,
    tasks: Receiver<JobTask>,
    done: Sender<Done<'a>>,
) {
    // The loop runs on the pool's one thread, so a job's parallel steps need no hand-over.
    pool.install(|| {
        for mut task in tasks {
            let output = caught("a job", || run_job(&ctx, gpu, &mut task));
            // The block goes before the engine hears of the end: it may evict it then.
            drop(task);
            if done.send(Done::Job { device: id, output }).is_err() {
                return;
            }
        }
    });
}

/// Runs `f`, turning a panic into an error: a thread that died would leave the engine waiting
/// for its completion forever.
fn caught<T>(what: &str, f: impl FnOnce() -> Result<T, HarnessError>) -> Result<T, HarnessError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|panic| {
        let message = panic
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "no message".into());
        Err(HarnessError::Engine(format!(
            "live: {what} panicked: {message}"
        )))
    })
}

fn run_job<'a>(
    ctx: &JobContext<'a>,
    gpu: Option<&WgpuKernel>,
    task: &mut JobTask,
) -> Result<JobOutput<'a>, HarnessError> {
    let block: &SceneBlock = match &task.geometry {
        Source::Loaded(block) => block,
        Source::Resident(block) => {
            // The kernel would upload a block it does not hold: in a live run that would be a
            // transfer nobody scheduled, so it is an error.
            if gpu.is_some_and(|g| !g.is_resident(block.uid)) && !block.bvh.nodes.is_empty() {
                return Err(HarnessError::Engine(format!(
                    "live: a job on block {} starts on the GPU, which does not hold it",
                    block.id.0
                )));
            }
            block
        }
    };
    Ok(match task.kind {
        JobKind::RayIntersect => ray_intersect(ctx, block, std::mem::take(&mut task.rays))?,
        JobKind::ShadowRayIntersect => {
            shadow_ray_intersect(ctx, block, std::mem::take(&mut task.shadows))?
        }
    })
}

/// Moves a medium's blocks until the engine hangs up.
pub(super) fn medium(
    store: &BlockStore,
    gpu: Option<&WgpuKernel>,
    tasks: Receiver<MoveTask>,
    done: Sender<Done>,
) {
    for task in tasks {
        let loaded = caught("a block's move", || match task.work {
            Move::Read { uid } => store
                .read(scenes::BlockId(task.block.0), uid)
                .map(Some)
                .map_err(HarnessError::from),
            Move::Upload(block) => match gpu {
                Some(gpu) => gpu.make_resident(&block).map(|()| None).map_err(Into::into),
                None => Err(HarnessError::Engine(
                    "live: an upload with no adapter".into(),
                )),
            },
        });
        let completion = Done::Moved {
            medium: task.medium,
            loaded,
            started: task.started,
        };
        if done.send(completion).is_err() {
            return;
        }
    }
}
