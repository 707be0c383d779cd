//! Lower bounds on static transfer times between memories: for every pair, the least latency
//! and the least seconds per byte of any path (each least apart), found once per target memory
//! when first asked for and kept by the graph.

use std::sync::OnceLock;

use super::{Dcg, MemoryId};

/// By target memory: per source memory, (latency, seconds per byte). A clone starts empty.
#[derive(Default)]
pub(super) struct Reach(Vec<OnceLock<Vec<(f64, f64)>>>);

impl Reach {
    /// Returns the table of a graph of `memories` memories, nothing found yet.
    pub(super) fn new(memories: usize) -> Self {
        Self((0..memories).map(|_| OnceLock::new()).collect())
    }
}

impl Clone for Reach {
    fn clone(&self) -> Self {
        Self::new(self.0.len())
    }
}

impl std::fmt::Debug for Reach {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Reach")
    }
}

impl Dcg {
    /// Returns the least latency and the least seconds per byte of any path from `from` to
    /// `target` (infinite where none leads there): no transfer of `b` bytes takes less than
    /// latency + b * seconds per byte. Found for every source at once, the first time a
    /// target is asked for.
    #[inline]
    pub fn reach(&self, from: MemoryId, target: MemoryId) -> (f64, f64) {
        let row = &self.reach.0[target.0 as usize];
        match row.get() {
            Some(row) => row[from.0 as usize],
            None => row.get_or_init(|| self.reach_to(target))[from.0 as usize],
        }
    }

    /// Returns the bounds from every memory to `target`.
    #[cold]
    fn reach_to(&self, target: MemoryId) -> Vec<(f64, f64)> {
        let latency = self.costs_to(target, |c| self.channel(c).latency);
        let per_byte = self.costs_to(target, |c| 1.0 / self.channel(c).bandwidth);
        latency.into_iter().zip(per_byte).collect()
    }
}
