//! A device's plans and prefetches given up to a fault: their pins and holds released, their
//! jobs and hops in flight handed back for the loop to settle.

use schedulers::dcg::{ChannelId, Dcg};
use schedulers::{Datum, DeviceId, Residency, SimTime};

use super::Devices;
use super::plans::{Planned, Transfer};
use crate::events::Event;
use crate::jobs::Job;
use crate::workload::Workload;

/// A hop in flight of a plan or prefetch given up: the event its landing raises, the channel
/// it crosses and what it moves.
pub(crate) struct InFlight {
    /// The event its landing raises.
    pub(crate) event: Event,
    /// The channel it crosses.
    pub(crate) channel: ChannelId,
    /// What it moves.
    pub(crate) datum: Datum,
}

impl<W: Workload> Devices<W> {
    /// Gives up device `d`'s plans and prefetches to a fault: their pins and holds are
    /// released, and the device no longer waits for data. Returns their jobs, and their hops in
    /// flight (events of plan epoch `epoch`), for the loop to settle.
    pub(crate) fn give_up(
        &mut self,
        d: usize,
        epoch: u32,
        now: SimTime,
        dcg: &Dcg,
        residency: &mut Residency,
    ) -> (Vec<Job<W>>, Vec<InFlight>) {
        let memory = dcg.devices[d].memory;
        let device = DeviceId(d as u32);
        let mut jobs = Vec::new();
        let mut hops = Vec::new();
        for planned in std::mem::take(&mut self.devices[d].plan) {
            let Planned {
                job,
                transfers,
                pins,
                held,
                ..
            } = planned;
            for (m, b) in pins {
                residency.unpin(m, b);
            }
            if held {
                residency.release(memory, job.block);
            }
            for (t, transfer) in transfers.iter().enumerate() {
                self.prefetches.abandoned(transfer);
                if transfer.in_flight {
                    let event = Event::TransferHop {
                        device,
                        job: job.id,
                        transfer: t,
                        epoch,
                    };
                    hops.push(InFlight::of(transfer, event));
                }
            }
            jobs.push(job);
        }
        for prefetch in std::mem::take(&mut self.devices[d].prefetch) {
            self.prefetches.dropped(prefetch.transfer.moved);
            if prefetch.transfer.in_flight {
                let event = Event::PrefetchHop {
                    device,
                    id: prefetch.id,
                };
                hops.push(InFlight::of(&prefetch.transfer, event));
            }
        }
        let rt = &mut self.devices[d];
        if let Some(since) = rt.waiting_since.take() {
            rt.stall_s += (now - since).secs();
        }
        (jobs, hops)
    }
}

impl InFlight {
    /// Returns the hop of `transfer` on its channel, whose landing raises `event`.
    fn of(transfer: &Transfer, event: Event) -> Self {
        Self {
            event,
            channel: transfer.plan.path[transfer.hop],
            datum: transfer.plan.datum,
        }
    }
}
