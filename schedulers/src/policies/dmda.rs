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

use crate::dcg::ComputeDevice;
use crate::job::BlockId;
use crate::scheduler::{
    Assignment, DevicePlan, PendingJob, Reads, Scheduler, SchedulerView, fetch_on_demand, on_demand,
};

/// The dmda policy. It keeps no state: the queues are the devices' plans.
#[derive(Clone, Copy, Debug, Default)]
pub struct Dmda;

/// A device's queue as dmda extends it within one call.
struct Queue<'v> {
    /// The jobs a plan for it would replace, in order: kept, before the new ones.
    kept: Vec<&'v PendingJob>,
    /// Seconds from now until it is expected free after its queue.
    available: f64,
    /// Blocks its queue already brings: a later job of the block pays no fetch in the
    /// estimate (its plan still carries the transfer, which the engine skips).
    coming: Vec<BlockId>,
    /// The jobs this call gives it.
    new: Vec<Assignment>,
}

impl Scheduler for Dmda {
    fn reads(&self) -> Reads {
        Reads::COMMITTED
    }

    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        // Each device's queue as it stands: the jobs a plan would replace are kept, in order.
        let mut queues: Vec<Queue> = view
            .dcg
            .devices
            .iter()
            .map(|d| {
                let kept: Vec<&PendingJob> = view.replaceable(d.id).collect();
                let queued: f64 = kept
                    .iter()
                    .map(|j| view.timing.exec(d.id, j.kind, j.block, j.rays))
                    .sum();
                Queue {
                    available: (view.devices[d.id.0 as usize].busy_until - view.now).secs()
                        + queued,
                    coming: kept.iter().map(|j| j.block).collect(),
                    kept,
                    new: Vec::new(),
                }
            })
            .collect();
        let live: Vec<&ComputeDevice> = view.dcg.live_devices().collect();
        let mut fifo: Vec<_> = view.pending.iter().collect();
        fifo.sort_by_key(|j| (j.created, j.id));
        for job in fifo {
            let holders = view.residency.holders(job.block);
            let (best, end) = live
                .iter()
                .map(|d| {
                    (
                        d.id,
                        expected_end(view, d, job, &holders, &queues[d.id.0 as usize]),
                    )
                })
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .expect("a platform has a compute device");
            let queue = &mut queues[best.0 as usize];
            queue.available = end;
            queue.coming.push(job.block);
            queue.new.push(Assignment {
                job: job.id,
                transfers: fetch_on_demand(view, best, job),
            });
        }
        // Devices that got no new job keep their plans untouched.
        queues
            .into_iter()
            .zip(&view.dcg.devices)
            .filter(|(q, _)| !q.new.is_empty())
            .map(|(q, d)| {
                let mut jobs: Vec<Assignment> = q
                    .kept
                    .iter()
                    .map(|job| on_demand(view, d.id, job))
                    .collect();
                jobs.extend(q.new);
                DevicePlan::new(d.id, jobs)
            })
            .collect()
    }
}

/// Returns when `job` is expected to end on `device` after its queue: its availability, the
/// estimated transfers of the data it lacks ([`fetch_on_demand`]'s, a block its queue already
/// brings left out; [`SchedulerView::transfer_estimate`]'s sum) and the estimated execution.
/// `holders` are the memories that hold the job's block.
fn expected_end(
    view: &SchedulerView,
    device: &ComputeDevice,
    job: &PendingJob,
    holders: &[crate::MemoryId],
    queue: &Queue,
) -> f64 {
    let target = device.memory;
    let dcg = view.dcg;
    let block = (!view.holds_or_awaits(target, job.block) && !queue.coming.contains(&job.block))
        .then(|| {
            dcg.fastest_time(holders, target, view.residency.block_bytes(job.block))
                .expect("every device reaches a disk, and disks hold every block")
        });
    let chunks = job.chunks.iter().filter(|c| c.memory != target).map(|c| {
        dcg.fastest_time(&[c.memory], target, c.bytes)
            .expect("memories are connected")
    });
    let transfers: f64 = block.into_iter().chain(chunks).sum();
    queue.available + transfers + view.timing.exec(device.id, job.kind, job.block, job.rays)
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
