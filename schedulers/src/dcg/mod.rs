//! The device connectivity graph (the paper's DCG, hence [`Dcg`]): compute devices, the
//! memories they compute on, and the directed channels between memories. Channels on one
//! shared medium (a NIC, a PCIe switch) move one transfer at a time between them.

mod backwards;
mod crossings;
mod loss;
mod only_paths;
mod path;
mod per_target;
mod reach;
mod waits;

pub use crossings::Crossing;
use crossings::Crossings;
use only_paths::OnlyPaths;
use path::PathMemo;
pub use path::{Path, SearchRoom};
use reach::{Inbound, Reach};
pub use waits::Wait;
use waits::Waits;

/// A compute device, by index in [`Dcg::devices`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct DeviceId(pub u32);
/// A memory, by index in [`Dcg::memories`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct MemoryId(pub u32);
/// A channel, by index in [`Dcg::channels`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ChannelId(pub u32);
/// A transfer medium, shared by one or more channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct MediumId(pub u32);

/// Where the blocks live at the start of a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Placement {
    /// Every disk holds every block (each node keeps a copy of the scene).
    #[default]
    EveryDisk,
    /// The blocks are dealt over the disks in turn: block `b` lives on the `b mod n`-th of the
    /// `n` disks only, so a node reads the others' blocks over the LAN.
    Spread,
}

impl Placement {
    /// Returns the placement a name gives (`every-disk`, `spread`).
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "every-disk" => Some(Self::EveryDisk),
            "spread" => Some(Self::Spread),
            _ => None,
        }
    }

    /// Returns its name.
    pub fn label(self) -> &'static str {
        match self {
            Self::EveryDisk => "every-disk",
            Self::Spread => "spread",
        }
    }
}

/// What a compute device is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DeviceKind {
    /// A CPU (or a share of its cores), computing on its node's main memory.
    Cpu,
    /// A GPU, computing on its own memory.
    Gpu,
}

/// What a memory is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum MemoryKind {
    /// A node's disk: every block's home; holds everything.
    Disk,
    /// A node's main memory.
    Main,
    /// A GPU's memory.
    Gpu,
}

/// What a channel connects, for per-kind byte counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ChannelKind {
    /// Disk to main memory.
    Disk,
    /// Main memory to GPU memory.
    HostToDevice,
    /// GPU memory to main memory.
    DeviceToHost,
    /// Main memory of one node to another's, over the LAN.
    Lan,
}

impl ChannelKind {
    /// Every kind, in a fixed order.
    pub const ALL: [ChannelKind; 4] = [
        ChannelKind::Disk,
        ChannelKind::HostToDevice,
        ChannelKind::DeviceToHost,
        ChannelKind::Lan,
    ];

    /// Returns the name used in summaries.
    pub fn label(self) -> &'static str {
        match self {
            ChannelKind::Disk => "disk",
            ChannelKind::HostToDevice => "host_to_device",
            ChannelKind::DeviceToHost => "device_to_host",
            ChannelKind::Lan => "lan",
        }
    }
}

/// A compute device.
#[derive(Clone, Debug, PartialEq)]
pub struct ComputeDevice {
    /// Its id.
    pub id: DeviceId,
    /// Its name in the platform file.
    pub name: String,
    /// CPU or GPU.
    pub kind: DeviceKind,
    /// Its model in the catalog.
    pub model: String,
    /// The memory it computes on.
    pub memory: MemoryId,
    /// Its node.
    pub node: u32,
    /// False for a GPU that cannot overlap copies with kernels: a transfer to or from its
    /// memory also occupies its compute timeline (the paper's dummy job).
    pub overlaps_copies: bool,
}

/// A memory.
#[derive(Clone, Debug, PartialEq)]
pub struct Memory {
    /// Its id.
    pub id: MemoryId,
    /// Its name (`node0/main`, `node0/gtx480`).
    pub name: String,
    /// Disk, main or GPU memory.
    pub kind: MemoryKind,
    /// Bytes of blocks it can hold (`u64::MAX` for disks).
    pub capacity: u64,
    /// Its node.
    pub node: u32,
}

/// A directed channel between two memories.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// Its id.
    pub id: ChannelId,
    /// Source memory.
    pub from: MemoryId,
    /// Destination memory.
    pub to: MemoryId,
    /// Payload bandwidth in bytes per second.
    pub bandwidth: f64,
    /// Latency in seconds, paid once per transfer.
    pub latency: f64,
    /// The medium it shares (its own unless the platform says otherwise).
    pub medium: MediumId,
    /// What it connects.
    pub kind: ChannelKind,
}

impl Channel {
    /// Returns the seconds a transfer of `bytes` occupies the channel: latency + bytes / bandwidth.
    pub fn transfer_time(&self, bytes: u64) -> f64 {
        self.latency + bytes as f64 / self.bandwidth
    }
}

/// The device connectivity graph (DCG, in Son and Yoon's words) of one platform composition:
/// which devices compute on which memory, and which channels move data between memories.
#[derive(Clone, Debug)]
pub struct Dcg {
    /// Compute devices.
    pub devices: Vec<ComputeDevice>,
    /// Memories.
    pub memories: Vec<Memory>,
    /// Channels. One changed in place after a path search needs [`Dcg::forget_paths`]; their
    /// ends and media are read once, by [`Dcg::new`], for what they wait for.
    pub channels: Vec<Channel>,
    /// Number of media (channels' `medium` ids are below it).
    pub media: u32,
    /// The memory where the client composes the image (node 0's main memory).
    pub client: MemoryId,
    /// Channels leaving each memory.
    outgoing: Vec<Vec<ChannelId>>,
    /// Per channel, the device whose compute timeline its transfers occupy.
    blocking: Vec<Option<DeviceId>>,
    /// Per memory, what the channels out of it and into it wait for.
    waits: Waits,
    /// Where the blocks live at the start of a frame.
    pub placement: Placement,
    /// Per device: lost to a fault (see [`Dcg::without`]).
    lost_devices: Vec<bool>,
    /// Per memory: lost to a fault.
    lost_memories: Vec<bool>,
    /// The fastest paths found so far.
    paths: PathMemo,
    /// The bounds on transfer times found so far.
    reach: Reach,
    /// The fastest hop into each memory, found so far.
    inbound: Inbound,
    /// The media every way crosses, found so far.
    crossings: Crossings,
    /// The only ways between memories, found so far.
    only_paths: OnlyPaths,
}

impl Dcg {
    /// Builds the graph; `client` is where frames are composed.
    pub fn new(
        devices: Vec<ComputeDevice>,
        memories: Vec<Memory>,
        channels: Vec<Channel>,
        client: MemoryId,
    ) -> Self {
        let mut outgoing = vec![Vec::new(); memories.len()];
        for c in &channels {
            outgoing[c.from.0 as usize].push(c.id);
        }
        let media = channels.iter().map(|c| c.medium.0 + 1).max().unwrap_or(0);
        let memories_len = memories.len();
        let blocking: Vec<Option<DeviceId>> = channels
            .iter()
            .map(|c| {
                devices
                    .iter()
                    .find(|d| !d.overlaps_copies && (d.memory == c.from || d.memory == c.to))
                    .map(|d| d.id)
            })
            .collect();
        let waits = Waits::new(&channels, &outgoing, &blocking);
        Self {
            lost_devices: vec![false; devices.len()],
            lost_memories: vec![false; memories.len()],
            devices,
            memories,
            channels,
            media,
            client,
            outgoing,
            blocking,
            waits,
            placement: Placement::EveryDisk,
            paths: PathMemo::default(),
            reach: Reach::new(memories_len),
            inbound: Inbound::new(memories_len),
            crossings: Crossings::new(memories_len),
            only_paths: OnlyPaths::new(memories_len),
        }
    }

    /// Returns a device.
    pub fn device(&self, id: DeviceId) -> &ComputeDevice {
        &self.devices[id.0 as usize]
    }

    /// Returns a memory.
    pub fn memory(&self, id: MemoryId) -> &Memory {
        &self.memories[id.0 as usize]
    }

    /// Returns a channel.
    pub fn channel(&self, id: ChannelId) -> &Channel {
        &self.channels[id.0 as usize]
    }

    /// Returns the channels leaving a memory.
    pub fn outgoing(&self, memory: MemoryId) -> &[ChannelId] {
        &self.outgoing[memory.0 as usize]
    }

    /// Returns what `channel`'s transfers wait for.
    pub fn wait(&self, channel: ChannelId) -> Wait {
        Wait::of(self.channel(channel), &self.blocking)
    }

    /// Returns what the live channels out of a memory wait for, each wait once.
    pub fn waits_out(&self, memory: MemoryId) -> &[Wait] {
        self.waits.leaving(memory.0 as usize)
    }

    /// Returns what every channel into a memory waits for, each wait once.
    pub fn waits_into(&self, memory: MemoryId) -> &[Wait] {
        self.waits.entering(memory.0 as usize)
    }

    /// Returns the disks, the blocks' homes.
    pub fn disks(&self) -> impl Iterator<Item = MemoryId> + '_ {
        self.memories
            .iter()
            .filter(|m| m.kind == MemoryKind::Disk)
            .map(|m| m.id)
    }

    /// Returns the disks that hold `block` at the start of a frame, as [`Dcg::placement`]
    /// deals the blocks (a lost disk holds nothing).
    pub fn homes(&self, block: u32) -> Vec<MemoryId> {
        let disks: Vec<MemoryId> = self.disks().collect();
        let mut homes = match self.placement {
            Placement::EveryDisk => disks,
            Placement::Spread => vec![disks[block as usize % disks.len()]],
        };
        homes.retain(|&m| !self.memory_lost(m));
        homes
    }

    /// Returns the device whose compute timeline a transfer on `channel` also occupies: the GPU
    /// at either end that cannot overlap copies with kernels.
    pub fn blocking_device(&self, channel: ChannelId) -> Option<DeviceId> {
        self.blocking[channel.0 as usize]
    }
}

/// Returns the graph of the shipped `cluster8h` platform's every node, for small blocks: the
/// tests' graph of several nodes.
#[cfg(test)]
fn cluster8h() -> Dcg {
    use crate::platform::{Overrides, Platform, SceneSize};
    let size = SceneSize {
        total_bytes: 1 << 20,
        largest_block: 1 << 14,
    };
    (Platform::load("cluster8h").expect("a shipped platform"))
        .instantiate(None, size, &Overrides::default())
        .expect("it instantiates")
        .dcg
}
