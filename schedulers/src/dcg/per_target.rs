//! A table the graph keeps per target memory, each entry found the first time it is asked
//! for: the bounds on transfer times ([`Dcg::reach`]), the media every way crosses
//! ([`Dcg::crossings`]), the only ways ([`Dcg::only_path`]) and the fastest hop into each
//! memory ([`Dcg::inbound`]). A clone starts empty, so that a changed graph finds them again.
//!
//! [`Dcg::reach`]: super::Dcg::reach
//! [`Dcg::crossings`]: super::Dcg::crossings
//! [`Dcg::only_path`]: super::Dcg::only_path
//! [`Dcg::inbound`]: super::Dcg::inbound

use std::sync::OnceLock;

use super::MemoryId;

/// By target memory, an entry found once.
pub(super) struct PerTarget<T>(Vec<OnceLock<T>>);

impl<T> PerTarget<T> {
    /// Returns the table of a graph of `memories` memories, nothing found yet.
    pub(super) fn new(memories: usize) -> Self {
        Self((0..memories).map(|_| OnceLock::new()).collect())
    }

    /// Returns the entry of `target`, found by `find` the first time.
    #[inline]
    pub(super) fn get(&self, target: MemoryId, find: impl FnOnce() -> T) -> &T {
        let slot = &self.0[target.0 as usize];
        match slot.get() {
            Some(entry) => entry,
            None => slot.get_or_init(find),
        }
    }
}

impl<T> Clone for PerTarget<T> {
    fn clone(&self) -> Self {
        Self::new(self.0.len())
    }
}

impl<T> std::fmt::Debug for PerTarget<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PerTarget")
    }
}
