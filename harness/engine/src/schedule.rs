//! A run's fault schedule, resolved against its platform: devices and nodes lost at instants,
//! channels slowed over intervals. It becomes a list of steps, each the platform as it stands
//! from its instant on (what is lost marked in its graph, slowed channels at their reduced
//! bandwidth), which the engine switches to when the step's instant comes.

use schedulers::SimTime;
use schedulers::dcg::{ChannelId, DeviceId, MemoryId, MemoryKind};
use schedulers::platform::PlatformInstance;

/// One fault, by the platform's ids.
#[derive(Clone, Debug, PartialEq)]
pub enum Fault {
    /// A device lost at an instant: its running job, its partial framebuffer and its planned
    /// work; its memory too when it is a GPU's own (a CPU's is its node's main memory, which
    /// stays with the node's disk and other devices).
    Device {
        /// The device.
        device: DeviceId,
        /// When.
        at: SimTime,
    },
    /// A node lost at an instant: every device, memory (its disk's copies included) and
    /// channel of it.
    Node {
        /// The node.
        node: u32,
        /// When.
        at: SimTime,
    },
    /// A channel's bandwidth divided by `factor` from `from` until `until`. A hop takes the
    /// bandwidth of the instant it starts.
    Slow {
        /// The channel.
        channel: ChannelId,
        /// The factor, above 0.
        factor: f64,
        /// From when.
        from: SimTime,
        /// Until when.
        until: SimTime,
    },
}

/// A change of the platform at an instant.
#[derive(Debug)]
pub struct FaultStep {
    /// When it happens.
    pub at: SimTime,
    /// The platform from then on.
    pub platform: PlatformInstance,
    /// What happens, in words (`lost ws/gtx580`).
    pub label: String,
}

/// A run's faults as steps in time order.
#[derive(Debug, Default)]
pub struct FaultPlan {
    /// The steps, by time (ties in the schedule's order).
    pub steps: Vec<FaultStep>,
}

/// Why a fault schedule cannot apply to a platform.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum FaultError {
    /// The client composes the image on this node's memory: losing it loses the frame.
    #[error("node {0} holds the client's memory, where the image is composed: it cannot be lost")]
    ClientNode(String),
    /// The fault names nothing of the platform.
    #[error("{0}")]
    Unknown(String),
}

impl FaultPlan {
    /// Returns the steps `faults` make of `base`: after each one, the devices and memories
    /// lost so far are gone and the slowdowns under way apply.
    pub fn new(base: &PlatformInstance, faults: &[Fault]) -> Result<Self, FaultError> {
        let dcg = &base.dcg;
        let mut changes: Vec<(SimTime, usize, String)> = Vec::new();
        for (i, fault) in faults.iter().enumerate() {
            match fault {
                Fault::Device { device, at } => {
                    let d = dcg
                        .devices
                        .get(device.0 as usize)
                        .ok_or_else(|| FaultError::Unknown(format!("no device {}", device.0)))?;
                    changes.push((*at, i, format!("lost {}", d.name)));
                }
                Fault::Node { node, at } => {
                    let name = node_name(base, *node)
                        .ok_or_else(|| FaultError::Unknown(format!("no node {node}")))?;
                    if dcg.memory(dcg.client).node == *node {
                        return Err(FaultError::ClientNode(name));
                    }
                    changes.push((*at, i, format!("lost node {name}")));
                }
                Fault::Slow {
                    channel,
                    factor,
                    from,
                    until,
                } => {
                    let c = dcg
                        .channels
                        .get(channel.0 as usize)
                        .ok_or_else(|| FaultError::Unknown(format!("no channel {}", channel.0)))?;
                    let name = format!("{}->{}", dcg.memory(c.from).name, dcg.memory(c.to).name);
                    changes.push((*from, i, format!("{name} slowed x{factor}")));
                    changes.push((*until, i, format!("{name} back to speed")));
                }
            }
        }
        changes.sort_by_key(|&(at, i, _)| (at, i));
        // Faults at one instant make one step.
        let mut steps: Vec<FaultStep> = Vec::new();
        for (at, _, label) in changes {
            match steps.last_mut() {
                Some(step) if step.at == at => step.label = format!("{}, {label}", step.label),
                _ => steps.push(FaultStep {
                    at,
                    platform: platform_at(base, faults, at),
                    label,
                }),
            }
        }
        Ok(Self { steps })
    }

    /// Returns true when a step loses a device or a memory (not only slows channels).
    pub fn loses(&self) -> bool {
        self.steps.last().is_some_and(|s| {
            let dcg = &s.platform.dcg;
            dcg.devices.iter().any(|d| dcg.device_lost(d.id))
                || dcg.memories.iter().any(|m| dcg.memory_lost(m.id))
        })
    }
}

/// Returns a node's name: what its memories' names begin with (`a3` of `a3/main`).
pub fn node_name(platform: &PlatformInstance, node: u32) -> Option<String> {
    let memory = platform.dcg.memories.iter().find(|m| m.node == node)?;
    Some(
        memory
            .name
            .split_once('/')
            .map_or(memory.name.as_str(), |(n, _)| n)
            .to_owned(),
    )
}

/// Returns the platform at `at`: every device and node lost at or before it gone, every
/// slowdown under way then applied (in the schedule's order).
fn platform_at(base: &PlatformInstance, faults: &[Fault], at: SimTime) -> PlatformInstance {
    let dcg = &base.dcg;
    let mut devices = Vec::new();
    let mut memories = Vec::new();
    for fault in faults {
        match *fault {
            Fault::Device { device, at: t } if t <= at => {
                devices.push(device);
                let memory = dcg.device(device).memory;
                let shared = dcg
                    .devices
                    .iter()
                    .any(|d| d.id != device && d.memory == memory);
                if !shared && memory != dcg.client && dcg.memory(memory).kind == MemoryKind::Gpu {
                    memories.push(memory);
                }
            }
            Fault::Node { node, at: t } if t <= at => {
                memories.extend(dcg.memories.iter().filter(|m| m.node == node).map(|m| m.id));
            }
            _ => {}
        }
    }
    let mut platform = base.clone();
    platform.dcg = dcg.without(&devices, &memories);
    for fault in faults {
        if let Fault::Slow {
            channel,
            factor,
            from,
            until,
        } = *fault
            && from <= at
            && at < until
        {
            platform.dcg = platform.dcg.slowed(channel, factor);
        }
    }
    platform
}

/// Returns the devices and memories lost in `after` and not in `before`.
pub(crate) fn newly_lost(
    before: &PlatformInstance,
    after: &PlatformInstance,
) -> (Vec<DeviceId>, Vec<MemoryId>) {
    let (b, a) = (&before.dcg, &after.dcg);
    let devices = a.devices.iter().map(|d| d.id);
    let memories = a.memories.iter().map(|m| m.id);
    (
        devices
            .filter(|&d| a.device_lost(d) && !b.device_lost(d))
            .collect(),
        memories
            .filter(|&m| a.memory_lost(m) && !b.memory_lost(m))
            .collect(),
    )
}
