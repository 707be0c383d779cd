//! What consumes time: compute devices (one job at a time), media (one hop at a time, the
//! channels that share them), and the hop timing that occupies a medium.

use std::collections::VecDeque;

use schedulers::dcg::{ChannelId, ChannelKind, MediumId};
use schedulers::{BlockId, Fetch, MemoryId, PendingJob, SimTime};

use crate::EngineError;
use crate::backend::{Backend, Cargo, MoveStart};
use crate::engine::Engine;
use crate::events::Event;
use crate::plans::Planned;
use crate::prefetch::Prefetch;
use crate::workload::{JobOutput, Workload};

/// A compute device at run time.
pub struct DeviceRuntime<W: Workload> {
    /// Planned jobs in order.
    pub plan: VecDeque<Planned<W>>,
    /// Block transfers for jobs the policy expects, in order.
    pub prefetch: Vec<Prefetch>,
    /// When its plan's transfers leave, as its last plan said.
    pub fetch: Fetch,
    /// The running job.
    pub running: Option<Running<W>>,
    /// The timing model's estimate of the running job's end.
    pub estimated_end: SimTime,
    /// Until when a copy occupies it (GPUs that cannot overlap copies with kernels).
    pub copy_busy_until: SimTime,
    /// Its partial framebuffer.
    pub film: W::Film,
    /// Seconds spent running jobs.
    pub busy_s: f64,
    /// Since when its next job has waited for data, if it does.
    pub waiting_since: Option<SimTime>,
    /// Seconds its next job waited for data.
    pub stall_s: f64,
}

impl<W: Workload> DeviceRuntime<W> {
    /// Returns an idle device with a black framebuffer.
    pub fn new(film: W::Film) -> Self {
        Self {
            plan: VecDeque::new(),
            prefetch: Vec::new(),
            fetch: Fetch::Ahead,
            running: None,
            estimated_end: SimTime::ZERO,
            copy_busy_until: SimTime::ZERO,
            film,
            busy_s: 0.0,
            waiting_since: None,
            stall_s: 0.0,
        }
    }
}

/// A job running on a device, with what it produced (delivered when it ends).
pub struct Running<W: Workload> {
    /// The job's id, kind, block and ray count.
    pub view: PendingJob,
    /// What it produced (a job handed to the backend: empty until its completion).
    pub output: JobOutput<W>,
    /// When it started.
    pub start: SimTime,
    /// When it ends (a job handed to the backend: the timing model's estimate).
    pub end: SimTime,
    /// The duration the timing model predicted at its start, seconds.
    pub predicted: f64,
    /// The pins it holds.
    pub pins: Vec<(MemoryId, BlockId)>,
    /// Whether it was handed to the backend (its wall time is then its duration).
    pub handed: bool,
}

/// The media: when each one's last hop ends as modelled, and the hops handed to the backend
/// that have not landed.
pub struct Media {
    /// When each medium's last hop ends as modelled. In virtual time it never moves earlier:
    /// a hop starts only on a medium that is free, and ends no earlier than it starts.
    pub busy_until: Vec<SimTime>,
    /// The hop each medium moves for the backend now, if any.
    pub moving: Vec<Option<Moving>>,
}

impl Media {
    /// Returns `media` free media.
    pub fn new(media: usize) -> Self {
        Self {
            busy_until: vec![SimTime::ZERO; media],
            moving: (0..media).map(|_| None).collect(),
        }
    }
}

/// A block's hop handed to the backend: its end is not known until it lands.
#[derive(Clone, Copy, Debug)]
pub struct Moving {
    /// The channel it crosses.
    pub channel: ChannelId,
    /// The block.
    pub block: BlockId,
    /// Whether its source copy is pinned until it lands.
    pub pinned: bool,
    /// The event its landing raises.
    pub event: Event,
    /// For a job's hop: the device, and the seconds it had spent running jobs when the hop
    /// left (what it computes meanwhile hides the hop).
    pub busy_before: Option<(usize, f64)>,
}

impl<W: Workload, B: Backend<W>> Engine<'_, W, B> {
    /// Returns true while a hop occupies the medium.
    pub(crate) fn medium_busy(&self, medium: MediumId) -> bool {
        let m = medium.0 as usize;
        // A medium whose move is handed over is busy whatever the model's end says.
        self.media.busy_until[m] > self.now || self.media.moving[m].is_some()
    }

    /// Returns true when the channel's medium is free and, for a GPU that cannot overlap
    /// copies, the GPU runs no job.
    pub(crate) fn channel_ready(&self, channel: ChannelId) -> bool {
        let dcg = &self.platform.dcg;
        if self.medium_busy(dcg.channel(channel).medium) {
            return false;
        }
        match dcg.blocking_device(channel) {
            Some(gpu) => {
                let g = &self.devices[gpu.0 as usize];
                g.running.is_none() && g.copy_busy_until <= self.now
            }
            None => true,
        }
    }

    /// Occupies a channel with a hop of `bytes` from now; `event` is handled when it lands:
    /// at the channel's modelled end, at once, or when the backend says. Returns how the
    /// backend started it.
    pub(crate) fn occupy(
        &mut self,
        channel: ChannelId,
        bytes: u64,
        cargo: Cargo,
        event: Event,
        name: impl FnOnce() -> String,
        category: &str,
    ) -> Result<MoveStart, EngineError<W::Error>> {
        let dcg = &self.platform.dcg;
        let c = dcg.channel(channel);
        let (medium, kind) = (c.medium.0 as usize, c.kind);
        let modelled = self.now.after(c.transfer_time(bytes));
        let start = self.backend.start_move(c, dcg.memory(c.to).kind, cargo)?;
        // The medium's end as the policies see it, and when this engine may use it again.
        let (end, free) = match start {
            MoveStart::Modelled => (modelled, modelled),
            MoveStart::AtOnce => (self.now, self.now),
            MoveStart::Handed { pin_source } => {
                let Cargo::Block(block) = cargo else {
                    unreachable!("only blocks are handed to a medium")
                };
                if pin_source {
                    self.residency.pin(c.from, block);
                }
                let busy_before = match event {
                    Event::TransferHop { device, .. } => {
                        let d = device.0 as usize;
                        Some((d, self.busy_so_far(d)))
                    }
                    _ => None,
                };
                self.media.moving[medium] = Some(Moving {
                    channel,
                    block,
                    pinned: pin_source,
                    event,
                    busy_before,
                });
                self.handed += 1;
                (modelled, SimTime::NEVER)
            }
        };
        if free != SimTime::NEVER {
            self.events.push(end, event);
        }
        self.media.busy_until[medium] = end;
        *self.metrics.bytes_moved.entry(kind).or_default() += bytes;
        if let Cargo::Block(_) = cargo {
            self.metrics.block_bytes_moved += bytes;
            self.metrics.block_reads += u64::from(kind == ChannelKind::Disk);
        }
        let busy = &mut self.metrics.medium_busy_s;
        if busy.len() <= medium {
            busy.resize(medium + 1, 0.0);
        }
        busy[medium] += (end - self.now).secs();
        if let Some(gpu) = dcg.blocking_device(channel) {
            self.devices[gpu.0 as usize].copy_busy_until = free;
            self.trace
                .span(self.now, gpu.0 as usize, || "dummy".into(), "dummy", end);
        }
        let track = dcg.devices.len() + medium;
        self.trace.span(self.now, track, name, category, end);
        Ok(start)
    }

    /// Returns the seconds device `d` has spent running jobs so far, the running one's
    /// share included.
    pub(crate) fn busy_so_far(&self, d: usize) -> f64 {
        let rt = &self.devices[d];
        rt.busy_s
            + rt.running
                .as_ref()
                .map_or(0.0, |r| (self.now - r.start).secs())
    }
}
