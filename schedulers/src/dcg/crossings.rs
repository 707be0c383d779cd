//! The media every way between two memories crosses: a transfer from a node's memory to
//! another node's crosses the first node's NIC whatever its route, so it cannot land before
//! that NIC is free and has moved it. Found once per target memory when first asked for and
//! kept by the graph, as [`Dcg::reach`]'s bounds are.

use super::backwards::Backwards;
use super::per_target::PerTarget;
use super::{Dcg, MediumId, MemoryId};

/// A medium every way crosses, with the least latency and the least seconds per byte of its
/// channels (each least apart): no transfer of `b` bytes on it takes less than latency + b *
/// seconds per byte.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    /// The medium.
    pub medium: MediumId,
    /// The least latency of its channels, in seconds.
    pub latency: f64,
    /// The least seconds per byte of its channels.
    pub per_byte: f64,
}

/// By target memory: per source memory, the media every way from it crosses.
pub(super) type Crossings = PerTarget<Vec<Vec<Crossing>>>;

impl Dcg {
    /// Returns the media that every path from `from` to `target` crosses (none when `from`
    /// is `target` or does not reach it), in medium order. Found for every source at once,
    /// the first time a target is asked for.
    #[inline]
    pub fn crossings(&self, from: MemoryId, target: MemoryId) -> &[Crossing] {
        &self.crossings.get(target, || self.crossings_to(target))[from.0 as usize]
    }

    /// Returns, per memory, the media every path from it to `target` crosses: for each
    /// medium, the memories that still reach the target without its channels are searched
    /// backwards from the target; a memory that reaches it only with them must cross it.
    #[cold]
    fn crossings_to(&self, target: MemoryId) -> Vec<Vec<Crossing>> {
        let n = self.memories.len();
        let mut floors = vec![(f64::INFINITY, f64::INFINITY); self.media as usize];
        for channel in self.live_channels() {
            let floor = &mut floors[channel.medium.0 as usize];
            *floor = (
                floor.0.min(channel.latency),
                floor.1.min(1.0 / channel.bandwidth),
            );
        }
        let back = Backwards::new(self, target);
        let all = back.search(|_| false).reaches;
        let mut rows = vec![Vec::new(); n];
        for (medium, &(latency, per_byte)) in floors.iter().enumerate() {
            if latency.is_infinite() {
                continue;
            }
            let medium = MediumId(medium as u32);
            let without = back.search(|c| c.medium == medium).reaches;
            for (m, row) in rows.iter_mut().enumerate() {
                if all[m] && !without[m] {
                    row.push(Crossing {
                        medium,
                        latency,
                        per_byte,
                    });
                }
            }
        }
        rows
    }
}

#[cfg(test)]
mod tests {
    use crate::dcg::{ChannelKind, Dcg, MediumId, MemoryId};

    /// Returns the media of the channels of `kind` from `from`.
    fn media(dcg: &Dcg, from: MemoryId, kind: ChannelKind) -> Vec<MediumId> {
        let mut media: Vec<MediumId> = (dcg.channels.iter())
            .filter(|c| c.from == from && c.kind == kind)
            .map(|c| c.medium)
            .collect();
        media.dedup();
        media
    }

    #[test]
    fn every_way_to_another_node_crosses_the_nic_of_the_node_it_leaves() {
        let dcg = crate::dcg::cluster8h();
        let memory = |name: &str| dcg.memories.iter().find(|m| m.name == name).unwrap().id;
        let (main, disk, gpu) = (memory("a0/main"), memory("a0/disk"), memory("a0/titan"));
        let (far_main, far_gpu) = (memory("b/main"), memory("b/titan"));
        let crossed = |from, to| -> Vec<MediumId> {
            dcg.crossings(from, to).iter().map(|c| c.medium).collect()
        };
        let nic = media(&dcg, main, ChannelKind::Lan);
        assert_eq!(nic.len(), 1, "one NIC per node");
        let upload = media(&dcg, far_main, ChannelKind::HostToDevice);
        let mut both = [nic.clone(), upload.clone()].concat();
        both.sort();
        assert_eq!(crossed(main, far_gpu), both);
        assert_eq!(crossed(main, far_main), nic);
        // From the node's disk: its disk and its NIC; from its GPU, the download as well.
        let mut from_disk = [media(&dcg, disk, ChannelKind::Disk), nic.clone()].concat();
        from_disk.sort();
        assert_eq!(crossed(disk, far_main), from_disk);
        let mut from_gpu = [media(&dcg, gpu, ChannelKind::DeviceToHost), nic.clone()].concat();
        from_gpu.sort();
        assert_eq!(crossed(gpu, far_main), from_gpu);
        assert!(crossed(main, main).is_empty());
        // Nothing reaches a disk.
        assert!(crossed(main, disk).is_empty());
        // Each medium's floor is its channels' least latency and seconds per byte.
        let lan = dcg.crossings(main, far_main)[0];
        let channel = dcg
            .channels
            .iter()
            .find(|c| c.medium == lan.medium)
            .unwrap();
        assert_eq!(lan.latency, channel.latency);
        assert_eq!(lan.per_byte, 1.0 / channel.bandwidth);
    }
}
