//! What a transfer out of or into a memory waits for: a channel is free once its medium and
//! the device its transfers block (a GPU that cannot overlap copies with kernels) are, so the
//! channels of one memory that share both wait alike. Kept once per graph, each pair once.

use super::{Channel, ChannelId, DeviceId, MediumId};

/// What a channel's transfers wait for: its medium, and the device they block, if any.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Wait {
    /// The channel's medium.
    pub medium: MediumId,
    /// The device whose compute timeline its transfers also occupy.
    pub device: Option<DeviceId>,
}

impl Wait {
    /// Returns what `channel`'s transfers wait for; `blocking` is each channel's device.
    pub(super) fn of(channel: &Channel, blocking: &[Option<DeviceId>]) -> Self {
        Self {
            medium: channel.medium,
            device: blocking[channel.id.0 as usize],
        }
    }
}

/// Per memory, the distinct [`Wait`]s of the channels out of it and of those into it.
#[derive(Clone, Debug)]
pub(super) struct Waits {
    out: Vec<Vec<Wait>>,
    into: Vec<Vec<Wait>>,
}

impl Waits {
    /// Returns the waits of the memories' channels: out of each along `outgoing` (the live
    /// channels, by memory), into each over every channel; `blocking` is each channel's
    /// device.
    pub(super) fn new(
        channels: &[Channel],
        outgoing: &[Vec<ChannelId>],
        blocking: &[Option<DeviceId>],
    ) -> Self {
        let mut into = vec![Vec::new(); outgoing.len()];
        for c in channels {
            add(&mut into[c.to.0 as usize], Wait::of(c, blocking));
        }
        let mut waits = Self {
            out: Vec::new(),
            into,
        };
        waits.leave_by(channels, outgoing, blocking);
        waits
    }

    /// Sets the waits out of each memory to those of the channels of `outgoing`.
    pub(super) fn leave_by(
        &mut self,
        channels: &[Channel],
        outgoing: &[Vec<ChannelId>],
        blocking: &[Option<DeviceId>],
    ) {
        self.out = (outgoing.iter())
            .map(|list| {
                let mut waits = Vec::new();
                for &c in list {
                    add(&mut waits, Wait::of(&channels[c.0 as usize], blocking));
                }
                waits
            })
            .collect();
    }

    /// Returns the distinct waits of the live channels out of `memory`.
    pub(super) fn leaving(&self, memory: usize) -> &[Wait] {
        &self.out[memory]
    }

    /// Returns the distinct waits of every channel into `memory`.
    pub(super) fn entering(&self, memory: usize) -> &[Wait] {
        &self.into[memory]
    }
}

/// Adds `wait` to `waits` unless it is there.
fn add(waits: &mut Vec<Wait>, wait: Wait) {
    if !waits.contains(&wait) {
        waits.push(wait);
    }
}

#[cfg(test)]
mod tests {
    use super::Wait;
    use crate::dcg::{Dcg, MemoryId};

    /// Returns the waits of `channels`, each once, sorted.
    fn set_of(dcg: &Dcg, channels: impl Iterator<Item = crate::dcg::ChannelId>) -> Vec<Wait> {
        let mut waits: Vec<Wait> = channels.map(|c| dcg.wait(c)).collect();
        waits.sort_by_key(|w| (w.medium, w.device));
        waits.dedup();
        waits
    }

    /// Returns `waits` in the order of [`set_of`].
    fn sorted(waits: &[Wait]) -> Vec<Wait> {
        let mut waits = waits.to_vec();
        waits.sort_by_key(|w| (w.medium, w.device));
        waits
    }

    #[test]
    fn a_memorys_waits_are_those_of_its_channels_each_once_and_a_lost_node_takes_its_own() {
        let whole = crate::dcg::cluster8h();
        let node: Vec<MemoryId> = (whole.memories.iter())
            .filter(|m| m.node == 3)
            .map(|m| m.id)
            .collect();
        let lost = whole.without(&[], &node);
        for dcg in [&whole, &lost] {
            let mut shared = false;
            for m in &dcg.memories {
                let out = set_of(dcg, dcg.outgoing(m.id).iter().copied());
                // Sorted, a list with a wait twice is not the set.
                assert_eq!(sorted(dcg.waits_out(m.id)), out, "out of {}", m.name);
                shared |= out.len() < dcg.outgoing(m.id).len();
                // Into a memory: every channel, lost or not.
                let into = (whole.channels.iter())
                    .filter(|c| c.to == m.id)
                    .map(|c| c.id);
                assert_eq!(
                    sorted(dcg.waits_into(m.id)),
                    set_of(dcg, into),
                    "into {}",
                    m.name
                );
            }
            // A node's channels to the others share its network card: fewer waits than channels.
            assert!(shared);
        }
        // The lost node's memories have no way out.
        assert!(node.iter().all(|&m| lost.waits_out(m).is_empty()));
    }
}
