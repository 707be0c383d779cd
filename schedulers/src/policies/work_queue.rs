//! `work-queue`: one global FIFO of jobs; an idle device takes the oldest; its data are fetched
//! on demand over the statically fastest path; nothing is prefetched.

use crate::scheduler::{DevicePlan, Reads, Scheduler, SchedulerView, on_demand};

/// The work-queue policy. It keeps no state: the FIFO is the pending jobs by creation.
#[derive(Clone, Copy, Debug, Default)]
pub struct WorkQueue;

impl Scheduler for WorkQueue {
    fn reads(&self) -> Reads {
        Reads::NONE
    }

    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let mut fifo: Vec<_> = view.pending.iter().collect();
        fifo.sort_by_key(|j| (j.created, j.id));
        let mut fifo = fifo.into_iter();
        let mut plans = Vec::new();
        for device in view.dcg.live_devices() {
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic::Fixture;
    use crate::{DeviceId, JobId, SimTime};

    #[test]
    fn idle_devices_take_the_oldest_jobs_in_order() {
        let mut fixture = Fixture::new(6, 8);
        // The last job is the oldest, the first the newest; device 0 is busy.
        for (i, job) in fixture.pending.iter_mut().enumerate() {
            job.created = SimTime(1_000 * (8 - i as u64));
        }
        fixture.devices[0].planned = vec![JobId(99)];
        let plans = WorkQueue.schedule(&fixture.view());
        let taken: Vec<(u32, u64)> = plans
            .iter()
            .map(|p| (p.device.0, p.jobs[0].job.0))
            .collect();
        assert_eq!(taken, vec![(1, 7), (2, 6), (3, 5), (4, 4), (5, 3)]);
        assert!(
            plans
                .iter()
                .all(|p| p.jobs.len() == 1 && p.device != DeviceId(0))
        );
    }
}
