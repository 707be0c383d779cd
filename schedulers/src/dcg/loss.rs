//! The graph after faults: devices and memories lost for good (their channels with them), and
//! channels slowed for a while. Ids stay as they were, so that everything indexed by them
//! still is; a lost channel leads nowhere, so no path crosses it.

use super::{ChannelId, ComputeDevice, Dcg, DeviceId, MemoryId};

impl Dcg {
    /// Returns the graph without `devices` and `memories`: they are marked lost, and every
    /// channel from or to a lost memory leaves the outgoing lists (no path takes it). A
    /// device computing on a lost memory is lost with it.
    pub fn without(&self, devices: &[DeviceId], memories: &[MemoryId]) -> Dcg {
        let mut dcg = self.clone();
        for &m in memories {
            dcg.lost_memories[m.0 as usize] = true;
        }
        for &d in devices {
            dcg.lost_devices[d.0 as usize] = true;
        }
        for d in &self.devices {
            if dcg.lost_memories[d.memory.0 as usize] {
                dcg.lost_devices[d.id.0 as usize] = true;
            }
        }
        let lost = dcg.lost_memories.clone();
        for list in &mut dcg.outgoing {
            list.retain(|&c| {
                let c = &self.channels[c.0 as usize];
                !lost[c.from.0 as usize] && !lost[c.to.0 as usize]
            });
        }
        (dcg.waits).leave_by(&dcg.channels, &dcg.outgoing, &dcg.blocking);
        dcg
    }

    /// Returns the graph with `channel`'s bandwidth divided by `factor` (a congested link, a
    /// slow disk).
    pub fn slowed(&self, channel: ChannelId, factor: f64) -> Dcg {
        let mut dcg = self.clone();
        dcg.channels[channel.0 as usize].bandwidth /= factor;
        dcg
    }

    /// Returns true when the device was lost to a fault.
    pub fn device_lost(&self, device: DeviceId) -> bool {
        self.lost_devices[device.0 as usize]
    }

    /// Returns true when the memory was lost to a fault.
    pub fn memory_lost(&self, memory: MemoryId) -> bool {
        self.lost_memories[memory.0 as usize]
    }

    /// Returns true when the channel leads from or to a lost memory.
    pub fn channel_lost(&self, channel: ChannelId) -> bool {
        let c = self.channel(channel);
        self.memory_lost(c.from) || self.memory_lost(c.to)
    }

    /// Returns the devices not lost, in id order: those a policy may plan on.
    pub fn live_devices(&self) -> impl Iterator<Item = &ComputeDevice> + '_ {
        self.devices.iter().filter(|d| !self.device_lost(d.id))
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_lost_node_takes_its_devices_and_channels() {
        let dcg = crate::dcg::cluster8h();
        let node: Vec<_> = dcg
            .memories
            .iter()
            .filter(|m| m.node == 3)
            .map(|m| m.id)
            .collect();
        let lost = dcg.without(&[], &node);
        for d in &dcg.devices {
            assert_eq!(lost.device_lost(d.id), d.node == 3, "{}", d.name);
        }
        assert_eq!(lost.live_devices().count(), dcg.devices.len() - 2);
        for c in &dcg.channels {
            let crosses = dcg.memory(c.from).node == 3 || dcg.memory(c.to).node == 3;
            assert_eq!(lost.channel_lost(c.id), crosses);
        }
        // No path enters or leaves the lost node; the others still reach each other.
        let (a, b) = (dcg.devices[0].memory, dcg.devices[4].memory);
        assert!(lost.fastest_path(&[a], b, 1 << 14).is_some());
        assert!(lost.fastest_path(&[a], node[0], 1 << 14).is_none());
        assert!(!lost.is_path(&dcg.fastest_path(&[a], node[0], 1).unwrap().0, a, node[0]));
        let slow = dcg.slowed(dcg.channels[0].id, 4.0);
        assert_eq!(slow.channels[0].bandwidth * 4.0, dcg.channels[0].bandwidth);
    }
}
