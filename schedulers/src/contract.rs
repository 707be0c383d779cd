//! The contract of a policy's answer, checked against the view it answered, so that a policy
//! can be checked on a hand-built view as the engine checks it on every call.
//!
//! An answer keeps the contract when every plan names a device of the graph that is not lost
//! (no path crosses a lost memory either); every job it
//! assigns is pending, or planned and unstarted on a device the answer names, and is assigned
//! once; every transfer carries one of its job's data, once, along a chain of channels from a
//! memory where that datum is (or is on its way to, or a planned transfer will bring it to)
//! to the device's memory; every datum not there has a transfer; and every prefetch carries a
//! block to the device's memory from a memory that holds it or awaits it (a prefetch, for a
//! job that does not exist, waits for no planned load; one of a block already there or on its
//! way is dropped, not checked).

use std::collections::BTreeSet;

use crate::dcg::MemoryId;
use crate::job::{Datum, JobId};
use crate::scheduler::{DevicePlan, PendingJob, SchedulerView, TransferPlan};

/// Returns the first way `plans` break the contract against `view`, as a message naming the
/// device, the job and the datum, or `Ok` when they keep it.
pub fn check_answer(view: &SchedulerView, plans: &[DevicePlan]) -> Result<(), String> {
    let devices = view.dcg.devices.len();
    if let Some(plan) = plans.iter().find(|p| p.device.0 as usize >= devices) {
        return Err(format!("plan for unknown device {}", plan.device.0));
    }
    if let Some(plan) = plans.iter().find(|p| view.dcg.device_lost(p.device)) {
        return Err(format!(
            "plan for {}, which is lost",
            view.dcg.device(plan.device).name
        ));
    }
    for plan in plans {
        let replaceable = view.replaceable(plan.device).count();
        if plan.kept > replaceable {
            return Err(format!(
                "the plan for {} keeps {} jobs of the {replaceable} it may replace",
                view.dcg.device(plan.device).name,
                plan.kept
            ));
        }
    }
    // The planned jobs an answer may reassign: those of a device it names, past the kept ones.
    let reassignable: BTreeSet<JobId> = plans
        .iter()
        .flat_map(|p| view.replaceable(p.device).skip(p.kept).map(|j| j.id))
        .collect();
    let replaced = |job: &PendingJob| reassignable.contains(&job.id);
    let mut assigned: Vec<JobId> = Vec::new();
    for plan in plans {
        let device = view.dcg.device(plan.device);
        for prefetch in &plan.prefetch {
            check_prefetch(view, prefetch, device.memory, &device.name)?;
        }
        for assignment in &plan.jobs {
            let job = view
                .pending
                .iter()
                .chain(view.planned_jobs.iter().filter(|j| replaced(j)))
                .find(|j| j.id == assignment.job)
                .filter(|_| !assigned.contains(&assignment.job))
                .ok_or_else(|| {
                    format!(
                        "job {} assigned to {} is not waiting (unknown, running, or assigned twice)",
                        assignment.job.0, device.name
                    )
                })?;
            assigned.push(job.id);
            check_assignment(view, job, &assignment.transfers, device.memory)
                .map_err(|m| format!("job {} on {}: {m}", job.id.0, device.name))?;
        }
    }
    Ok(())
}

/// Checks one assignment of `job` to a device whose memory is `target`: each transfer carries
/// one of the job's data once, along a chain of channels from where that datum is (or is on
/// its way to) to `target`, and every datum not on `target` has a transfer.
pub fn check_assignment(
    view: &SchedulerView,
    job: &PendingJob,
    transfers: &[TransferPlan],
    target: MemoryId,
) -> Result<(), String> {
    let dcg = view.dcg;
    let residency = view.residency;
    let mut seen = Vec::new();
    for t in transfers {
        if seen.contains(&t.datum) {
            return Err(format!("{:?} has two transfers", t.datum));
        }
        seen.push(t.datum);
        if t.path.iter().any(|c| c.0 as usize >= dcg.channels.len()) {
            return Err(format!("{:?} takes a channel that does not exist", t.datum));
        }
        let Some(&first) = t.path.first() else {
            return Err(format!("{:?} has an empty path", t.datum));
        };
        let source = dcg.channel(first).from;
        let at_source = match t.datum {
            Datum::Block(b) => b == job.block && view.holds_awaits_or_plans(source, b),
            Datum::RayChunk(id) => job.chunks.iter().any(|c| c.id == id && c.memory == source),
        };
        if !at_source {
            return Err(format!(
                "{:?} is not one of the job's data, or is not where its path starts",
                t.datum
            ));
        }
        if !dcg.is_path(&t.path, source, target) {
            return Err(format!(
                "the path of {:?} does not lead to the device's memory",
                t.datum
            ));
        }
    }
    let block_there = residency.holds_or_awaits(target, job.block);
    if !block_there && !seen.contains(&Datum::Block(job.block)) {
        return Err(format!(
            "block {} is not there and no transfer brings it",
            job.block.0
        ));
    }
    if let Some(c) = job
        .chunks
        .iter()
        .find(|c| c.memory != target && !seen.contains(&Datum::RayChunk(c.id)))
    {
        return Err(format!(
            "ray chunk {} is elsewhere and no transfer brings it",
            c.id.0
        ));
    }
    Ok(())
}

/// Checks a prefetch for the device named `device`, whose memory is `target`: it carries a
/// block, along a path from a memory that holds it or awaits it to `target`. A prefetch of a
/// block on `target` or on its way there passes: the engine drops it.
pub fn check_prefetch(
    view: &SchedulerView,
    plan: &TransferPlan,
    target: MemoryId,
    device: &str,
) -> Result<(), String> {
    let Datum::Block(block) = plan.datum else {
        return Err(format!(
            "prefetch for {device} carries {:?}: only blocks are prefetched",
            plan.datum
        ));
    };
    if view.residency.holds_or_awaits(target, block) {
        return Ok(());
    }
    let dcg = view.dcg;
    let source = plan
        .path
        .first()
        .filter(|c| (c.0 as usize) < dcg.channels.len())
        .map(|&c| dcg.channel(c).from);
    let valid = source.is_some_and(|s| {
        view.residency.holds_or_awaits(s, block) && dcg.is_path(&plan.path, s, target)
    });
    if !valid {
        return Err(format!(
            "prefetch of block {} for {device}: its path does not lead from a memory holding it to the device's memory",
            block.0
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dcg::DeviceId;
    use crate::scheduler::{Assignment, fetch_on_demand};
    use crate::synthetic::Fixture;

    /// Returns the fixture's first job assigned to device `d` with its data fetched on demand.
    fn on_demand(fixture: &Fixture, d: u32) -> DevicePlan {
        let view = fixture.view();
        let job = &view.pending[0];
        DevicePlan::new(
            DeviceId(d),
            vec![Assignment {
                job: job.id,
                transfers: fetch_on_demand(&view, DeviceId(d), job),
            }],
        )
    }

    #[test]
    fn an_answer_fetching_on_demand_keeps_the_contract() {
        let fixture = Fixture::new(6, 20);
        for d in 0..6 {
            assert_eq!(
                check_answer(&fixture.view(), &[on_demand(&fixture, d)]),
                Ok(())
            );
        }
    }

    #[test]
    fn each_broken_rule_is_named() {
        let fixture = Fixture::new(6, 20);
        let view = fixture.view();
        let check = |plans: &[DevicePlan]| check_answer(&view, plans).unwrap_err();
        let good = on_demand(&fixture, 3);
        let mut unknown = good.clone();
        unknown.device = DeviceId(99);
        assert!(check(&[unknown]).contains("unknown device 99"));
        let mut twice = good.clone();
        twice.jobs.push(twice.jobs[0].clone());
        assert!(check(&[twice]).contains("assigned twice"));
        let mut missing = good.clone();
        missing.jobs[0].job = JobId(12_345);
        assert!(check(&[missing]).contains("not waiting"));
        let mut bare = good.clone();
        bare.jobs[0].transfers.clear();
        let message = check(&[bare]);
        assert!(
            message.contains("no transfer brings it"),
            "a datum left behind: {message}"
        );
        let mut doubled = good.clone();
        let first = doubled.jobs[0].transfers[0].clone();
        doubled.jobs[0].transfers.push(first);
        assert!(check(&[doubled]).contains("has two transfers"));
        let mut empty = good.clone();
        empty.jobs[0].transfers[0].path.clear();
        assert!(check(&[empty]).contains("empty path"));
        let mut chunk = good.clone();
        chunk.prefetch.push(TransferPlan {
            datum: Datum::RayChunk(crate::ChunkId(0)),
            path: Vec::new(),
        });
        assert!(check(&[chunk]).contains("only blocks are prefetched"));
    }

    #[test]
    fn a_planned_job_is_reassigned_only_with_its_device_named() {
        let fixture = Fixture::new(6, 20);
        let mut view = fixture.view();
        let planned = [view.pending[0].clone()];
        let mut devices = fixture.devices.clone();
        devices[1].planned = vec![planned[0].id];
        view.pending = &fixture.pending[1..];
        view.planned_jobs = &planned;
        view.devices = &devices;
        let moved = {
            let job = &planned[0];
            DevicePlan::new(
                DeviceId(2),
                vec![Assignment {
                    job: job.id,
                    transfers: fetch_on_demand(&view, DeviceId(2), job),
                }],
            )
        };
        assert!(check_answer(&view, std::slice::from_ref(&moved)).is_err());
        let emptied = DevicePlan::new(DeviceId(1), Vec::new());
        assert_eq!(check_answer(&view, &[emptied, moved]), Ok(()));
    }
}
