//! `dmda`: StarPU's "deque model data aware" policy. Jobs are taken in the order they were
//! created; each goes to the device where it is expected to end first, the expected end being
//! the device's availability (its running and planned work, by the timing model) plus the
//! estimated transfer time of the data it lacks plus the estimated execution time. Every
//! waiting job is assigned at once and appended to its device's queue; a queued job is not
//! moved again. Data are fetched over the statically fastest path; the engine starts a queued
//! job's transfers while the jobs ahead of it run.
//!
//! This policy is the worked example of the extension guide (docs/schedulers.md, "Adding a
//! scheduler").

use crate::TransferPlan;
use crate::job::{BlockId, Datum};
use crate::scheduler::{
    Assignment, DevicePlan, Scheduler, SchedulerView, fetch_on_demand, on_demand,
};

/// The dmda policy. It keeps no state: the queues are the devices' plans.
#[derive(Clone, Copy, Debug, Default)]
pub struct Dmda;

impl Scheduler for Dmda {
    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let devices = &view.dcg.devices;
        // Each device's queue as it stands: the jobs a plan would replace are kept, in order.
        let mut plans: Vec<DevicePlan> = devices
            .iter()
            .map(|d| {
                let kept = view
                    .replaceable(d.id)
                    .map(|job| on_demand(view, d.id, job))
                    .collect();
                DevicePlan::new(d.id, kept)
            })
            .collect();
        let mut available: Vec<f64> = devices
            .iter()
            .map(|d| {
                let queued: f64 = view
                    .replaceable(d.id)
                    .map(|j| view.timing.exec(d.id, j.kind, j.block, j.rays))
                    .sum();
                (view.devices[d.id.0 as usize].busy_until - view.now).secs() + queued
            })
            .collect();
        // Blocks each device's queue already brings: a later job of the block pays no fetch
        // in the estimate (its plan still carries the transfer, which the engine skips).
        let mut coming: Vec<Vec<BlockId>> = devices
            .iter()
            .map(|d| view.replaceable(d.id).map(|j| j.block).collect())
            .collect();
        let mut fifo: Vec<_> = view.pending.iter().collect();
        fifo.sort_by_key(|j| (j.created, j.id));
        for job in fifo {
            let (best, end, transfers) = view
                .dcg
                .live_devices()
                .map(|d| {
                    let transfers = fetch_on_demand(view, d.id, job);
                    let fetched: Vec<TransferPlan> = transfers
                        .iter()
                        .filter(|t| {
                            t.datum != Datum::Block(job.block)
                                || !coming[d.id.0 as usize].contains(&job.block)
                        })
                        .cloned()
                        .collect();
                    let end = available[d.id.0 as usize]
                        + view.transfer_estimate(job, &fetched)
                        + view.timing.exec(d.id, job.kind, job.block, job.rays);
                    (d.id, end, transfers)
                })
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .expect("a platform has a compute device");
            available[best.0 as usize] = end;
            coming[best.0 as usize].push(job.block);
            plans[best.0 as usize].jobs.push(Assignment {
                job: job.id,
                transfers,
            });
        }
        // Devices that got no new job keep their plans untouched.
        plans.retain(|p| p.jobs.len() > view.replaceable(p.device).count());
        plans
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DeviceId;
    use crate::synthetic::Fixture;

    /// Returns the device each device's expected end puts job 0 on: the least of availability
    /// plus the estimated transfers plus the estimated execution.
    fn least_end(fixture: &Fixture) -> DeviceId {
        let view = fixture.view();
        let job = &view.pending[0];
        let end = |d: DeviceId| {
            let transfers = fetch_on_demand(&view, d, job);
            (view.devices[d.0 as usize].busy_until - view.now).secs()
                + view.transfer_estimate(job, &transfers)
                + view.timing.exec(d, job.kind, job.block, job.rays)
        };
        view.dcg
            .devices
            .iter()
            .map(|d| d.id)
            .min_by(|&a, &b| end(a).total_cmp(&end(b)))
            .unwrap()
    }

    fn chosen(fixture: &Fixture) -> DeviceId {
        Dmda.schedule(&fixture.view())
            .into_iter()
            .find(|p| !p.jobs.is_empty())
            .unwrap()
            .device
    }

    #[test]
    fn a_job_goes_to_the_device_of_least_expected_end() {
        let mut fixture = Fixture::new(6, 1);
        let first = least_end(&fixture);
        assert_eq!(chosen(&fixture), first);
        // The same device busy for a long while: the job goes elsewhere, where it ends first.
        fixture.devices[first.0 as usize].busy_until = fixture.now.after(1_000.0);
        let second = least_end(&fixture);
        assert_ne!(second, first);
        assert_eq!(chosen(&fixture), second);
    }
}
