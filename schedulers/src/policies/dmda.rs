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

use crate::dcg::{ComputeDevice, MemoryId};
use crate::scheduler::{
    Assignment, DevicePlan, PendingJob, RayChunk, Reads, Scheduler, SchedulerView, fetch_on_demand,
    on_demand,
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
    /// Blocks its queue already brings, by block id: a later job of the block pays no fetch
    /// in the estimate (its plan still carries the transfer, which the engine skips).
    coming: Vec<bool>,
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
                let mut coming = vec![false; view.residency.blocks()];
                for j in &kept {
                    coming[j.block.0 as usize] = true;
                }
                Queue {
                    available: (view.devices[d.id.0 as usize].busy_until - view.now).secs()
                        + queued,
                    coming,
                    kept,
                    new: Vec::new(),
                }
            })
            .collect();
        let live: Vec<&ComputeDevice> = view.dcg.live_devices().collect();
        let mut fifo: Vec<_> = view.pending.iter().collect();
        fifo.sort_by_key(|j| (j.created, j.id));
        for job in fifo {
            let (best, end) = least_end_device(view, &live, job, &queues);
            let queue = &mut queues[best.0 as usize];
            queue.available = end;
            queue.coming[job.block.0 as usize] = true;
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

/// Returns the first device (in id order) of least expected end for `job`, and that end.
/// Devices are estimated in the order of a lower bound on their end, until the bound shows
/// that no device left can end first.
fn least_end_device(
    view: &SchedulerView,
    live: &[&ComputeDevice],
    job: &PendingJob,
    queues: &[Queue],
) -> (crate::DeviceId, f64) {
    let holders = view.residency.holders(job.block);
    let queue = |d: &ComputeDevice| &queues[d.id.0 as usize];
    let mut bounds: Vec<(f64, usize)> = live
        .iter()
        .enumerate()
        .map(|(k, d)| (least_end(view, d, job, &holders, queue(d)), k))
        .collect();
    bounds.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut best: Option<(usize, f64)> = None;
    for (bound, k) in bounds {
        if best.is_some_and(|(b, end)| bound > end || (bound == end && k > b)) {
            break;
        }
        let end = expected_end(view, live[k], job, &holders, queue(live[k]));
        if best.is_none_or(|(b, least)| end < least || (end == least && k < b)) {
            best = Some((k, end));
        }
    }
    let (k, end) = best.expect("a platform has a compute device");
    (live[k].id, end)
}

/// Returns when `job` is expected to end on `device` after its queue: its availability, the
/// estimated transfers of the data it lacks ([`fetch_on_demand`]'s, a block its queue already
/// brings left out; [`SchedulerView::transfer_estimate`]'s sum) and the estimated execution.
/// `holders` are the memories that hold the job's block.
fn expected_end(
    view: &SchedulerView,
    device: &ComputeDevice,
    job: &PendingJob,
    holders: &[MemoryId],
    queue: &Queue,
) -> f64 {
    let dcg = view.dcg;
    let target = device.memory;
    end_with(view, device, job, holders, queue, |c| {
        dcg.fastest_time(&[c.memory], target, c.bytes)
            .expect("memories are connected")
    })
}

/// Returns a lower bound on [`expected_end`]: each chunk's transfer bounded below by
/// [`crate::Dcg::reach`] (shrunk by far more than the rounding of the sums it stands for, so
/// that the bound holds in floating point too).
fn least_end(
    view: &SchedulerView,
    device: &ComputeDevice,
    job: &PendingJob,
    holders: &[MemoryId],
    queue: &Queue,
) -> f64 {
    let target = device.memory;
    end_with(view, device, job, holders, queue, |c| {
        let (latency, per_byte) = view.dcg.reach(c.memory, target);
        (latency + c.bytes as f64 * per_byte) * (1.0 - 1e-9)
    })
}

/// Returns [`expected_end`] with each chunk's transfer (from a memory other than the device's)
/// as `chunk` gives it.
fn end_with(
    view: &SchedulerView,
    device: &ComputeDevice,
    job: &PendingJob,
    holders: &[MemoryId],
    queue: &Queue,
    chunk: impl Fn(&RayChunk) -> f64,
) -> f64 {
    let target = device.memory;
    let block = (!view.holds_or_awaits(target, job.block) && !queue.coming[job.block.0 as usize])
        .then(|| {
            view.dcg
                .fastest_time(holders, target, view.residency.block_bytes(job.block))
                .expect("every device reaches a disk, and disks hold every block")
        });
    let chunks = job.chunks.iter().filter(|c| c.memory != target).map(chunk);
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
