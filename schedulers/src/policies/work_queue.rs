//! `work-queue`: one global FIFO of jobs; an idle device takes the oldest; its data are fetched
//! on demand over the statically fastest path; nothing is prefetched.

use crate::scheduler::{DevicePlan, Scheduler, SchedulerView, on_demand};

/// The work-queue policy. It keeps no state: the FIFO is the pending jobs by creation.
#[derive(Clone, Copy, Debug, Default)]
pub struct WorkQueue;

impl Scheduler for WorkQueue {
    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let mut fifo: Vec<_> = view.pending.iter().collect();
        fifo.sort_by_key(|j| (j.created, j.id));
        let mut fifo = fifo.into_iter();
        let mut plans = Vec::new();
        for device in &view.dcg.devices {
            if !view.devices[device.id.0 as usize].is_idle() {
                continue;
            }
            let Some(job) = fifo.next() else { break };
            plans.push(DevicePlan::new(
                device.id,
                vec![on_demand(view, device.id, job)],
            ));
        }
        plans
    }
}
