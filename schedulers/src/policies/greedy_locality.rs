//! `greedy-locality`: an idle device takes the job whose block is already in its memory (or on
//! its way there), most rays first; when no such job waits, the largest one. Data are fetched
//! on demand over the statically fastest path; nothing is prefetched.

use std::cmp::Reverse;

use crate::scheduler::{DevicePlan, Scheduler, SchedulerView, on_demand};

/// The greedy-locality policy. It keeps no state.
#[derive(Clone, Copy, Debug, Default)]
pub struct GreedyLocality;

impl Scheduler for GreedyLocality {
    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let mut taken = vec![false; view.pending.len()];
        let mut plans = Vec::new();
        for device in &view.dcg.devices {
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
