//! `greedy-locality`: an idle device takes the job whose block is already in its memory (or on
//! its way there), most rays first; when no such job waits, the largest one. Data are fetched
//! on demand over the statically fastest path; nothing is prefetched.

use std::cmp::Reverse;

use crate::scheduler::{DevicePlan, Reads, Scheduler, SchedulerView, on_demand};

/// The greedy-locality policy. It keeps no state.
#[derive(Clone, Copy, Debug, Default)]
pub struct GreedyLocality;

impl Scheduler for GreedyLocality {
    fn reads(&self) -> Reads {
        Reads::NONE
    }

    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let mut taken = vec![false; view.pending.len()];
        let mut plans = Vec::new();
        for device in view.dcg.live_devices() {
            if !view.devices[device.id.0 as usize].is_idle() {
                continue;
            }
            let best = view
                .pending
                .iter()
                .enumerate()
                .filter(|&(i, _)| !taken[i])
                .max_by_key(|(_, job)| {
                    (
                        view.holds_or_awaits(device.memory, job.block),
                        job.rays,
                        Reverse(job.id),
                    )
                });
            let Some((i, job)) = best else { break };
            taken[i] = true;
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
    use crate::{BlockId, DeviceId, JobId};

    /// Returns the job device 0 (a CPU, on main memory) takes when it alone is idle and two
    /// jobs wait: job 0 on `blocks.0` with 10 rays, job 1 on `blocks.1` with 100 000.
    fn taken(blocks: (u32, u32)) -> JobId {
        let mut fixture = Fixture::new(6, 2);
        fixture.pending[0].block = BlockId(blocks.0);
        fixture.pending[0].rays = 10;
        fixture.pending[1].block = BlockId(blocks.1);
        fixture.pending[1].rays = 100_000;
        for d in 1..6 {
            fixture.devices[d].planned = vec![JobId(99)];
        }
        let plans = GreedyLocality.schedule(&fixture.view());
        assert_eq!(plans.len(), 1);
        assert_eq!(plans[0].device, DeviceId(0));
        plans[0].jobs[0].job
    }

    #[test]
    fn a_resident_block_comes_before_more_rays() {
        // Main memory holds blocks 0 to 47 (the fixture's preload), not 200 or 201.
        assert_eq!(taken((0, 200)), JobId(0), "the small job on a held block");
        assert_eq!(
            taken((201, 200)),
            JobId(1),
            "no block held: the largest job"
        );
        assert_eq!(taken((1, 2)), JobId(1), "both held: the largest job");
    }
}
