//! The one way between two memories, where there is only one: a GPU memory's data reach
//! another GPU of its node only through main memory. Along it a datum's arrival over the
//! timelines is what any search finds, so a bound can be that arrival itself. Found once per
//! target memory when first asked for and kept by the graph, as [`Dcg::reach`]'s bounds are.

use super::backwards::{Backwards, Reached};
use super::per_target::PerTarget;
use super::{ChannelId, Dcg, MemoryId, Path};

/// By target memory: per source memory, its only simple path there, if it has exactly one.
pub(super) type OnlyPaths = PerTarget<Vec<Option<Path>>>;

impl Dcg {
    /// Returns the only simple path from `from` to `target` (empty when they are one memory),
    /// or `None` when there are none or several. Found for every source at once, the first
    /// time a target is asked for.
    #[inline]
    pub fn only_path(&self, from: MemoryId, target: MemoryId) -> Option<&[ChannelId]> {
        self.only_paths.get(target, || self.only_paths_to(target))[from.0 as usize].as_deref()
    }

    /// Returns, per memory, its only simple path to `target`. A memory's way along the tree
    /// of a search backwards from the target is its only one unless the target can be reached
    /// from it without one of that way's channels (any other simple path leaves out one of
    /// them: a simple path with all of them is that way).
    #[cold]
    fn only_paths_to(&self, target: MemoryId) -> Vec<Option<Path>> {
        let n = self.memories.len();
        let back = Backwards::new(self, target);
        let Reached { reaches, next } = back.search(|_| false);
        // Per channel of the tree, the memories that reach the target without it.
        let mut without: Vec<Option<Vec<bool>>> = vec![None; self.channels.len()];
        for &c in next.iter().flatten() {
            without[c.0 as usize] = Some(back.search(|other| other.id == c).reaches);
        }
        (0..n)
            .map(|m| {
                if !reaches[m] {
                    return None;
                }
                let mut path = Vec::new();
                let mut at = m;
                while at != target.0 as usize {
                    let c = next[at].expect("a memory that reaches the target has a way");
                    let others = without[c.0 as usize].as_ref().expect("found for the tree");
                    if others[m] {
                        return None;
                    }
                    path.push(c);
                    at = self.channel(c).to.0 as usize;
                }
                Some(path)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use crate::dcg::ChannelKind;

    #[test]
    fn a_gpu_reaches_another_gpu_of_its_node_one_way_and_another_node_many() {
        let dcg = crate::dcg::cluster8h();
        let memory = |name: &str| dcg.memories.iter().find(|m| m.name == name).unwrap().id;
        let (main, gpu) = (memory("a0/main"), memory("a0/titan"));
        let far_gpu = memory("b/titan");
        let kinds = |from, to| -> Option<Vec<ChannelKind>> {
            let path = dcg.only_path(from, to)?;
            Some(path.iter().map(|&c| dcg.channel(c).kind).collect())
        };
        assert_eq!(kinds(gpu, main), Some(vec![ChannelKind::DeviceToHost]));
        assert_eq!(kinds(main, gpu), Some(vec![ChannelKind::HostToDevice]));
        assert_eq!(kinds(main, main), Some(vec![]));
        // Between nodes the LAN has a way through every other node's main memory.
        assert_eq!(kinds(gpu, far_gpu), None);
        // Nothing reaches a disk.
        assert_eq!(kinds(main, memory("a0/disk")), None);
    }
}
