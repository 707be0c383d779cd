//! The event queue of the simulation. Same-time events are handled in the order they were
//! scheduled (a sequence number breaks ties), so a run is deterministic.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use schedulers::{BlockId, DeviceId, JobId, SimTime};

/// Something that happens at an instant.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Event {
    /// The job running on the device ends.
    JobEnd(DeviceId),
    /// A hop of a job's transfer lands.
    TransferHop {
        /// The device the job is planned on.
        device: DeviceId,
        /// The job.
        job: JobId,
        /// Index of the transfer in the job's list.
        transfer: usize,
        /// The engine's plan epoch when the hop left (a fault gives up every plan and
        /// starts a new epoch: a hop of an older one lands for no plan).
        epoch: u32,
    },
    /// A hop of a device's prefetch lands.
    PrefetchHop {
        /// The device whose memory the prefetch brings a block to.
        device: DeviceId,
        /// The prefetch's id.
        id: u64,
    },
    /// A device's framebuffer hop lands (AdditiveCompose).
    FilmHop(DeviceId),
    /// The last copy of a block, moved out of a memory a head needs room in, lands (a run with
    /// faults only; see [`crate::faults::Faults::move_last_copy`]).
    LastCopyHop(BlockId),
    /// Step `0` of the fault plan happens.
    Fault(usize),
}

/// Events ordered by (time, scheduling order).
#[derive(Default)]
pub(crate) struct EventQueue {
    heap: BinaryHeap<Reverse<(SimTime, u64, Event)>>,
    sequence: u64,
    handled: u64,
}

impl EventQueue {
    /// Schedules an event.
    pub(crate) fn push(&mut self, time: SimTime, event: Event) {
        self.heap.push(Reverse((time, self.sequence, event)));
        self.sequence += 1;
    }

    /// Returns the time of the next event.
    pub(crate) fn next_time(&self) -> Option<SimTime> {
        self.heap.peek().map(|Reverse((t, _, _))| *t)
    }

    /// Removes and returns the next event if it happens at `time`.
    pub(crate) fn pop_at(&mut self, time: SimTime) -> Option<Event> {
        if self.next_time() == Some(time) {
            self.handled += 1;
            self.heap.pop().map(|Reverse((_, _, e))| e)
        } else {
            None
        }
    }

    /// Returns the number of events waiting to be handled.
    pub(crate) fn waiting(&self) -> usize {
        self.heap.len()
    }

    /// Returns the number of events handled so far.
    pub(crate) fn handled(&self) -> u64 {
        self.handled
    }
}
