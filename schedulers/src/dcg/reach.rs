//! Lower bounds on static transfer times between memories: for every pair, the least latency
//! and the least seconds per byte of any path (each least apart), found once per target memory
//! when first asked for and kept by the graph; and the fastest hop into each memory.

use super::per_target::PerTarget;
use super::{Dcg, MemoryId};

/// By target memory: per source memory, (latency, seconds per byte).
pub(super) type Reach = PerTarget<Vec<(f64, f64)>>;

/// By target memory: the least latency and the most bandwidth of the channels into it.
pub(super) type Inbound = PerTarget<(f64, f64)>;

impl Dcg {
    /// Returns the least latency and the least seconds per byte of any path from `from` to
    /// `target` (infinite where none leads there): no transfer of `b` bytes takes less than
    /// latency + b * seconds per byte. Found for every source at once, the first time a
    /// target is asked for.
    #[inline]
    pub fn reach(&self, from: MemoryId, target: MemoryId) -> (f64, f64) {
        self.reach.get(target, || self.reach_to(target))[from.0 as usize]
    }

    /// Returns the least latency and the most bandwidth of any channel into `target` (lost
    /// ones included; infinity and zero when none leads there): no hop into it is faster.
    /// Found the first time it is asked for.
    #[inline]
    pub fn inbound(&self, target: MemoryId) -> (f64, f64) {
        *self.inbound.get(target, || {
            (self.channels.iter().filter(|c| c.to == target))
                .fold((f64::INFINITY, 0.0_f64), |(latency, bandwidth), c| {
                    (latency.min(c.latency), bandwidth.max(c.bandwidth))
                })
        })
    }

    /// Returns the bounds from every memory to `target`.
    #[cold]
    fn reach_to(&self, target: MemoryId) -> Vec<(f64, f64)> {
        let latency = self.costs_to(target, |c| self.channel(c).latency);
        let per_byte = self.costs_to(target, |c| 1.0 / self.channel(c).bandwidth);
        latency.into_iter().zip(per_byte).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::super::cluster8h;

    #[test]
    fn the_fastest_hop_into_a_memory_follows_its_channels_as_they_change() {
        let mut dcg = cluster8h();
        let written_out = |dcg: &super::Dcg, target| {
            let into: Vec<_> = dcg.channels.iter().filter(|c| c.to == target).collect();
            let latency = into.iter().map(|c| c.latency).reduce(f64::min);
            let bandwidth = into.iter().map(|c| c.bandwidth).reduce(f64::max);
            (latency.unwrap_or(f64::INFINITY), bandwidth.unwrap_or(0.0))
        };
        for m in &dcg.memories {
            assert_eq!(dcg.inbound(m.id), written_out(&dcg, m.id), "{}", m.name);
        }
        // The fastest channel into a memory slowed, on a copy and in place: found again.
        let target = dcg.devices.last().expect("the cluster has devices").memory;
        let fastest = (dcg.channels.iter().filter(|c| c.to == target))
            .max_by(|a, b| a.bandwidth.total_cmp(&b.bandwidth))
            .expect("a channel leads into every device's memory")
            .id;
        let before = dcg.inbound(target);
        let slow = dcg.slowed(fastest, 1e9);
        assert_eq!(slow.inbound(target), written_out(&slow, target));
        assert!(slow.inbound(target).1 < before.1);
        dcg.channels[fastest.0 as usize].latency /= 8.0;
        dcg.forget_paths();
        assert_eq!(dcg.inbound(target), written_out(&dcg, target));
        assert!(dcg.inbound(target).0 < before.0);
    }
}
