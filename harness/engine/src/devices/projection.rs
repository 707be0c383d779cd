//! The timelines the scheduler's view gives: each device's planned jobs and each medium's
//! planned hops placed as the engine is expected to run them, so that a device's planned end
//! includes its jobs' waits for their data and a medium's the transfers already placed on it.
//!
//! Hops are placed in the engine's order (by their job's place in its device's list, then by
//! device): each leaves when its datum is on the hop's source (now, the arrival of a load on
//! its way, or of a hop placed before it), its medium is free and, for a device that fetches
//! on demand, the device is free for its job; it takes the channel's latency and bytes over
//! bandwidth. A block hop to where the block is, or is bound by another transfer, moves
//! nothing: it waits for that copy, as the engine does. A job starts when its device is free and its last
//! transfer has landed, and takes the timing model's TExec. A GPU that cannot overlap copies
//! is not held up by its copies here (the engine does hold it).

use schedulers::dcg::Dcg;
use schedulers::{BlockId, Datum, Fetch, MemoryId, PlannedLoad, Residency, SimTime};

use super::Devices;
use super::plans::{Planned, Transfer};
use crate::media::Media;
use crate::workload::Workload;

/// Which planned jobs a projection places.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Placing {
    /// Those a plan can no longer replace (one of their transfers has left).
    Committed,
    /// Every planned job.
    Everything,
}

/// Placed timelines: when each device and medium is expected free, and the blocks expected on
/// memories by planned transfers. Its room is kept from one placement to the next.
#[derive(Debug, Default)]
pub(crate) struct Projection {
    /// By device.
    pub(crate) devices: Vec<SimTime>,
    /// By medium.
    pub(crate) media: Vec<SimTime>,
    /// The last expected landing of a planned hop of each block on each memory.
    loads: Loads,
}

/// Per (memory, block), the landing of the last planned hop placed there, in a table of
/// every pair that is cleared by the pairs it set.
#[derive(Debug, Default)]
struct Loads {
    /// Blocks per memory (a row's length).
    blocks: usize,
    /// By memory, then block.
    at: Vec<Option<SimTime>>,
    /// The entries set, in the order they were first set.
    set: Vec<u32>,
}

impl Loads {
    /// Empties the table, sized for `memories` memories of `blocks` blocks.
    fn reset(&mut self, memories: usize, blocks: usize) {
        if self.blocks != blocks || self.at.len() != memories * blocks {
            self.blocks = blocks;
            self.at = vec![None; memories * blocks];
            self.set.clear();
        }
        for &i in &self.set {
            self.at[i as usize] = None;
        }
        self.set.clear();
    }

    fn index(&self, memory: MemoryId, block: BlockId) -> usize {
        memory.0 as usize * self.blocks + block.0 as usize
    }

    fn get(&self, memory: MemoryId, block: BlockId) -> Option<SimTime> {
        self.at[self.index(memory, block)]
    }

    fn insert(&mut self, memory: MemoryId, block: BlockId, t: SimTime) {
        let i = self.index(memory, block);
        if self.at[i].replace(t).is_none() {
            self.set.push(i as u32);
        }
    }
}

impl Projection {
    /// Returns the planned loads of blocks not yet on, nor on their way to, their memory, by
    /// memory and block.
    pub(crate) fn planned_loads(&self, residency: &Residency) -> Vec<PlannedLoad> {
        let loads = &self.loads;
        let mut set = loads.set.clone();
        set.sort_unstable();
        set.into_iter()
            .map(|i| {
                let i = i as usize;
                let memory = MemoryId((i / loads.blocks) as u32);
                let block = BlockId((i % loads.blocks) as u32);
                (memory, block, loads.at[i].expect("set"))
            })
            .filter(|&(memory, block, _)| !residency.holds_or_awaits(memory, block))
            .map(|(memory, block, arrival)| PlannedLoad {
                memory,
                block,
                arrival,
            })
            .collect()
    }
}

/// What a projection reads besides the devices: the instant, the graph, where blocks are and
/// when the media are free.
#[derive(Clone, Copy)]
pub(crate) struct Snapshot<'v> {
    /// The instant.
    pub(crate) now: SimTime,
    /// The platform's graph.
    pub(crate) dcg: &'v Dcg,
    /// Where blocks are and are bound.
    pub(crate) residency: &'v Residency,
    /// The media.
    pub(crate) media: &'v Media,
}

impl<W: Workload> Devices<W> {
    /// Places the planned jobs `placing` names on the devices' and media's timelines, over
    /// `projection` (its room reused).
    pub(crate) fn project_into(&self, placing: Placing, at: Snapshot, projection: &mut Projection) {
        projection.devices.clear();
        projection.devices.extend(self.devices.iter().map(|d| {
            if d.running.is_some() {
                d.estimated_end.max(at.now)
            } else {
                at.now
            }
        }));
        projection.media.clear();
        projection.media.extend(at.media.free_from(at.now));
        projection
            .loads
            .reset(at.dcg.memories.len(), at.residency.blocks());
        for p in 0..self.deepest() {
            for d in 0..self.devices.len() {
                let Some(planned) = self.devices[d].plan.get(p) else {
                    continue;
                };
                if placing == Placing::Committed && !planned.started() {
                    continue;
                }
                self.place_job(d, planned, at, projection);
            }
        }
    }

    /// Returns the placement of the planned jobs `placing` names ([`Devices::project_into`]).
    pub(crate) fn project(&self, placing: Placing, at: Snapshot) -> Projection {
        let mut projection = Projection::default();
        self.project_into(placing, at, &mut projection);
        projection
    }

    /// Places one planned job of device `d`: its transfers' remaining hops, then the job.
    fn place_job(&self, d: usize, planned: &Planned<W>, at: Snapshot, projection: &mut Projection) {
        let device = &at.dcg.devices[d];
        let block = planned.job.block;
        // On demand, a job's transfers leave once the device is free for it.
        let floor = match self.devices[d].fetch {
            Fetch::Ahead => at.now,
            Fetch::OnDemand => projection.devices[d],
        };
        let mut ready = at.now;
        for transfer in &planned.transfers {
            ready = ready.max(place_transfer(planned, transfer, floor, at, projection));
        }
        if let Some(arrival) = at.residency.arriving(device.memory, block) {
            ready = ready.max(arrival);
        } else if !at.residency.holds(device.memory, block)
            && let Some(arrival) = projection.loads.get(device.memory, block)
        {
            ready = ready.max(arrival);
        }
        let exec = self
            .timing
            .exec(device.id, planned.job.kind, block, planned.job.rays());
        let free = &mut projection.devices[d];
        *free = (*free).max(ready).after(exec);
    }
}

/// Places a transfer's remaining hops; returns when its datum is expected on the device's
/// memory.
fn place_transfer<W: Workload>(
    planned: &Planned<W>,
    transfer: &Transfer,
    floor: SimTime,
    at: Snapshot,
    projection: &mut Projection,
) -> SimTime {
    let Snapshot {
        now,
        dcg,
        residency,
        media,
    } = at;
    if transfer.arrived() {
        return now;
    }
    let path = &transfer.plan.path;
    let (bytes, block) = match transfer.plan.datum {
        Datum::Block(b) => (residency.block_bytes(b), Some(b)),
        Datum::RayChunk(id) => (
            planned
                .job
                .chunks
                .iter()
                .find(|c| c.id == id)
                .map_or(0, |c| c.bytes()),
            None,
        ),
    };
    let mut hop = transfer.hop;
    let mut t = if transfer.in_flight {
        // The hop on its channel ends when its medium's hop does.
        let medium = dcg.channel(path[hop]).medium;
        hop += 1;
        media.busy_until(medium).max(now)
    } else {
        let from = dcg.channel(path[hop]).from;
        match block {
            Some(b) if !residency.holds(from, b) => residency
                .arriving(from, b)
                .or_else(|| projection.loads.get(from, b))
                .unwrap_or(now),
            _ => now,
        }
    };
    t = t.max(floor);
    for &c in &path[hop..] {
        let channel = dcg.channel(c);
        if let Some(b) = block {
            // The block on (or bound for) where this hop leads by another transfer: the
            // engine waits for that copy and moves nothing.
            let there = if residency.holds(channel.to, b) {
                Some(now)
            } else {
                residency
                    .arriving(channel.to, b)
                    .or_else(|| projection.loads.get(channel.to, b))
            };
            if let Some(at) = there {
                t = t.max(at);
                continue;
            }
        }
        let medium = &mut projection.media[channel.medium.0 as usize];
        t = t.max(*medium).after(channel.transfer_time(bytes));
        *medium = t;
        if let Some(b) = block {
            projection.loads.insert(channel.to, b, t);
        }
    }
    t
}
