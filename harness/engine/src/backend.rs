//! What differs between a simulated run and a live one: the clock, and how a job and a hop
//! complete. The engine's loop, queues, plans and residency are the same for both.
//!
//! A simulated backend runs a job the moment it starts and says how long it lasts; every hop
//! lands at its modelled end. A live backend hands jobs and block hops to the machine's
//! devices and media, and reports their completions when the engine waits for them.

use schedulers::dcg::{Channel, ChannelKind, MediumId, MemoryKind};
use schedulers::{BlockId, DeviceId, SimTime};

use crate::EngineError;
use crate::workload::{JobInput, JobOutput, Workload};

/// How jobs run and data move.
pub trait Backend<W: Workload> {
    /// Returns true when time is the wall clock: a medium's move may then land before its
    /// modelled end, so nothing is known of when a busy medium frees.
    fn wall_clock(&self) -> bool;

    /// Starts `job` on `device`.
    fn start_job(
        &mut self,
        device: DeviceId,
        job: JobInput<W>,
    ) -> Result<JobStart<W>, EngineError<W::Error>>;

    /// Starts a hop of `cargo` over `channel`.
    fn start_move(
        &mut self,
        channel: &Channel,
        to: MemoryKind,
        cargo: Cargo,
    ) -> Result<MoveStart, EngineError<W::Error>>;

    /// Told that `blocks` left a memory of kind `kind`.
    fn evicted(&mut self, blocks: &[BlockId], kind: MemoryKind);

    /// Waits for the next completion of a job or move it was handed, and takes every other
    /// one already there; returns the clock then, and the completions. Called only while
    /// something handed over has not completed.
    fn await_completions(&mut self) -> Result<Completions<W>, EngineError<W::Error>>;

    /// Returns what the memories really held at most (`None` when nothing is measured).
    fn measured_peak(&self) -> Option<MeasuredPeak>;
}

/// The clock when completions were taken in, and the completions, in the order they came.
pub type Completions<W> = (SimTime, Vec<Completion<W>>);

/// How a job started.
pub enum JobStart<W: Workload> {
    /// It ran at once: its output, its duration and the wall seconds it took.
    Ran {
        /// What it produced.
        output: JobOutput<W>,
        /// Its duration in the run's time, seconds.
        seconds: f64,
        /// Wall seconds it took to run.
        wall_s: f64,
    },
    /// It was handed to the device; its end comes as a [`Completion::Job`].
    Handed,
}

/// How a hop started.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MoveStart {
    /// It lands at its channel's modelled end.
    Modelled,
    /// It lands at once (the data stay where they are).
    AtOnce,
    /// It was handed to the medium; it lands with a [`Completion::Moved`]. With `pin_source`,
    /// the copy it moves from is read until then and must not be evicted.
    Handed {
        /// Whether the source copy must stay until it lands.
        pin_source: bool,
    },
}

/// What a hop moves: a block, or rays and framebuffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Cargo {
    /// A block.
    Block(BlockId),
    /// Ray chunks or a framebuffer.
    Rays,
}

/// A job or a move handed over has completed.
pub enum Completion<W: Workload> {
    /// A job ended, with what it produced.
    Job {
        /// Its device.
        device: DeviceId,
        /// What it produced.
        output: JobOutput<W>,
    },
    /// A block's hop landed.
    Moved {
        /// The medium it crossed.
        medium: MediumId,
        /// Wall seconds from the hand-over to the landing.
        seconds: f64,
    },
}

/// What a live run's memories really held at most, in bytes of blocks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeasuredPeak {
    /// The main-memory cache: blocks read from their files.
    pub main: u64,
    /// The adapter: resident blocks' buffers.
    pub gpu: u64,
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
