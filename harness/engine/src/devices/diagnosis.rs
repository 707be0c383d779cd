//! What a run that cannot go on says: what each device's next job waits for, and what each
//! memory holds.

use schedulers::dcg::{Dcg, MemoryKind};
use schedulers::{BlockId, Residency, SimTime};

use super::Devices;
use crate::workload::Workload;

impl<W: Workload> Devices<W> {
    /// Returns what a run that cannot go on at `now` says (`why`, with `waiting` jobs no
    /// device has taken), naming what each device's next job waits for.
    pub(crate) fn stalled(
        &self,
        why: &str,
        now: SimTime,
        waiting: usize,
        dcg: &Dcg,
        residency: &Residency,
    ) -> String {
        let planned: usize = self.devices.iter().map(|d| d.plan.len()).sum();
        let mut waits = Vec::new();
        for (device, rt) in dcg.devices.iter().zip(&self.devices) {
            let Some(head) = rt.plan.front() else {
                continue;
            };
            let b = head.job.block;
            let transfers: Vec<String> = head
                .transfers
                .iter()
                .filter(|t| !t.arrived())
                .map(|t| {
                    let at = t
                        .plan
                        .path
                        .get(t.hop)
                        .map(|&c| dcg.memory(dcg.channel(c).from).name.as_str())
                        .unwrap_or("?");
                    format!(
                        "{:?} at {at} (hop {}/{})",
                        t.plan.datum,
                        t.hop,
                        t.plan.path.len()
                    )
                })
                .collect();
            waits.push(format!(
                "{}: job {} on block {} (held: {}), waiting transfers [{}]",
                device.name,
                head.job.id.0,
                b.0,
                residency.holds(device.memory, b),
                transfers.join(", ")
            ));
        }
        let memories: Vec<String> = dcg
            .memories
            .iter()
            .filter(|m| m.kind != MemoryKind::Disk)
            .map(|m| {
                let blocks = |pick: &dyn Fn(BlockId) -> bool| {
                    (0..residency.blocks() as u32)
                        .map(BlockId)
                        .filter(|&b| residency.holds_or_awaits(m.id, b) && pick(b))
                        .map(|b| format!("b{}", b.0))
                        .collect::<Vec<_>>()
                        .join(" ")
                };
                format!(
                    "{} {}/{} bytes (pinned: {}; held: {}; arriving: {})",
                    m.name,
                    residency.used(m.id),
                    m.capacity,
                    blocks(&|b| residency.is_pinned(m.id, b)),
                    blocks(&|b| residency.is_held(m.id, b)),
                    blocks(&|b| residency.arriving(m.id, b).is_some()),
                )
            })
            .collect();
        format!(
            "run stalled at {now}: {why}, but {waiting} jobs wait and {planned} are planned; {}; memories: {}",
            if waits.is_empty() {
                "no device has a job planned (the scheduler left them idle)".to_owned()
            } else {
                waits.join("; ")
            },
            memories.join(", ")
        )
    }
}
