//! Scheduling for out-of-core ray batching.
//!
//! A scheduler knows nothing of geometry: it sees jobs by kind, block ids, byte sizes and ray
//! counts, and the device connectivity graph ([`dcg`]) of a [`platform`]: compute devices,
//! memories and the channels between them. It answers with [`Assignment`]s: a job for a device
//! and the transfers, as paths through the graph, that bring its data there. The
//! [`TimingModel`] is what schedulers believe about durations; the engine knows the truth.
//!
//! Every policy is one file under [`policies`] and one line in [`registry`].
#![warn(missing_docs)]

pub mod contract;
pub mod dcg;
pub mod job;
pub mod limits;
pub mod params;
pub mod platform;
pub mod policies;
pub mod registry;
pub mod residency;
pub mod scheduler;
pub mod synthetic;
pub mod time;
pub mod timing;

pub use dcg::{ChannelId, Dcg, DeviceId, MemoryId};
pub use job::{BlockId, ChunkId, Datum, JobId, JobKind};
pub use residency::Residency;
pub use scheduler::{
    Assignment, Calls, DevicePlan, DeviceState, Fetch, PendingJob, PlannedLoad, RayChunk,
    Scheduler, SchedulerView, TransferPlan,
};
pub use time::SimTime;
pub use timing::TimingModel;
