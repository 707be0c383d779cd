//! The regime's unit of time: the mean block fetch. `ties=within` reads "the same fetching
//! overhead" as arrivals within a share of it, and `horizon_fetches` sets the horizon in it,
//! so that both mean the same at every size of block, disk and frame.

use std::collections::BTreeMap;

use crate::dcg::MemoryId;
use crate::job::BlockId;
use crate::scheduler::SchedulerView;

/// Returns the mean block fetch time in seconds: a block of the mean bytes brought from the
/// disks that hold it to a device's memory over the statically fastest path (latency plus
/// bytes over bandwidth, hop by hop), averaged over the blocks and the devices not lost.
/// `None` when no device can be reached from a disk (every copy lost).
pub(crate) fn mean_block_fetch_s(view: &SchedulerView) -> Option<f64> {
    let dcg = view.dcg;
    let blocks = view.residency.blocks();
    if blocks == 0 {
        return None;
    }
    let bytes: u64 = (0..blocks)
        .map(|b| view.residency.block_bytes(BlockId(b as u32)))
        .sum();
    let mean = bytes / blocks as u64;
    // Blocks with the same homes fetch alike: one search per set of homes and device.
    let mut homes: BTreeMap<Vec<MemoryId>, usize> = BTreeMap::new();
    for b in 0..blocks as u32 {
        *homes.entry(dcg.homes(b)).or_default() += 1;
    }
    let (mut sum, mut weight) = (0.0, 0usize);
    for device in dcg.live_devices() {
        for (sources, &count) in &homes {
            if let Some((_, seconds)) = dcg.fastest_path(sources, device.memory, mean) {
                sum += seconds * count as f64;
                weight += count;
            }
        }
    }
    (weight > 0).then(|| sum / weight as f64)
}
