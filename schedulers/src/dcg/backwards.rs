//! Searches backwards from a target memory over the live channels (those of the outgoing
//! lists, which a fault prunes): which memories reach it, and by which first channel. The
//! per-target tables of the media every way crosses and of the only ways are made of them.

use super::{Channel, ChannelId, Dcg, MemoryId};

/// The channels into each memory, and the target the searches go back from.
pub(super) struct Backwards<'g> {
    dcg: &'g Dcg,
    target: MemoryId,
    incoming: Vec<Vec<ChannelId>>,
}

/// What one search found: per memory, whether it reaches the target, and its first channel
/// towards it on the search's tree (`None` for the target and the memories that do not).
pub(super) struct Reached {
    pub(super) reaches: Vec<bool>,
    pub(super) next: Vec<Option<ChannelId>>,
}

impl<'g> Backwards<'g> {
    /// Returns the searches back from `target` in `dcg`.
    pub(super) fn new(dcg: &'g Dcg, target: MemoryId) -> Self {
        let mut incoming = vec![Vec::new(); dcg.memories.len()];
        for c in dcg.live_channels() {
            incoming[c.to.0 as usize].push(c.id);
        }
        Self {
            dcg,
            target,
            incoming,
        }
    }

    /// Returns what a search back from the target over the channels that `skip` does not
    /// name finds.
    pub(super) fn search(&self, skip: impl Fn(&Channel) -> bool) -> Reached {
        let n = self.incoming.len();
        let mut reached = Reached {
            reaches: vec![false; n],
            next: vec![None; n],
        };
        reached.reaches[self.target.0 as usize] = true;
        let mut stack = vec![self.target];
        while let Some(m) = stack.pop() {
            for &c in &self.incoming[m.0 as usize] {
                let channel = self.dcg.channel(c);
                let from = channel.from.0 as usize;
                if !skip(channel) && !reached.reaches[from] {
                    reached.reaches[from] = true;
                    reached.next[from] = Some(c);
                    stack.push(channel.from);
                }
            }
        }
        reached
    }
}

impl Dcg {
    /// Returns the live channels: those of the outgoing lists (a fault takes the channels
    /// from and to a lost memory out of them).
    pub(super) fn live_channels(&self) -> impl Iterator<Item = &Channel> {
        (self.outgoing.iter().flatten()).map(|&c| self.channel(c))
    }
}
