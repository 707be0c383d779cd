//! Lower bounds on static transfer times between memories: for every pair, the least latency
//! and the least seconds per byte of any path (each least apart), found once per target memory
//! when first asked for and kept by the graph.

use super::per_target::PerTarget;
use super::{Dcg, MemoryId};

/// By target memory: per source memory, (latency, seconds per byte).
pub(super) type Reach = PerTarget<Vec<(f64, f64)>>;

impl Dcg {
    /// Returns the least latency and the least seconds per byte of any path from `from` to
    /// `target` (infinite where none leads there): no transfer of `b` bytes takes less than
    /// latency + b * seconds per byte. Found for every source at once, the first time a
    /// target is asked for.
    #[inline]
    pub fn reach(&self, from: MemoryId, target: MemoryId) -> (f64, f64) {
        self.reach.get(target, || self.reach_to(target))[from.0 as usize]
    }

    /// Returns the bounds from every memory to `target`.
    #[cold]
    fn reach_to(&self, target: MemoryId) -> Vec<(f64, f64)> {
        let latency = self.costs_to(target, |c| self.channel(c).latency);
        let per_byte = self.costs_to(target, |c| 1.0 / self.channel(c).bandwidth);
        latency.into_iter().zip(per_byte).collect()
    }
}
