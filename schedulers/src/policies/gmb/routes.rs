//! FindPath: the earliest (or, with static paths, the statically fastest) way of a block or a
//! ray chunk to a device's memory over the channels' timelines, and the upper bounds that
//! limit its searches (the lower bounds that prune them are `bounds`').

use super::planner::{BlockFetch, Fetch, Searched};
use super::{Candidate, Paths, Planner};
use crate::dcg::{ChannelId, MemoryId, Wait};
use crate::job::BlockId;
use crate::time::SimTime;

impl<'v> Planner<'v> {
    /// Returns when a datum leaving `from` at `t` lands at the end of channel `c`.
    pub(super) fn hop(&self, c: ChannelId, t: SimTime, bytes: u64) -> SimTime {
        t.max(self.channel_free(c))
            .after(self.view.dcg.channel(c).transfer_time(bytes))
    }

    /// Returns when `bytes` leaving the start of `path` at `t` land at its end.
    pub(super) fn along(&self, path: &[ChannelId], t: SimTime, bytes: u64) -> SimTime {
        path.iter().fold(t, |at, &c| self.hop(c, at, bytes))
    }

    /// Returns when the block's `bytes` leaving along channel `c` at `t` land at its end: no
    /// earlier than a copy there or on its way (the engine waits for the copy in flight).
    fn land(&self, c: ChannelId, t: SimTime, bytes: u64, block: BlockId) -> SimTime {
        let landed = self.hop(c, t, bytes);
        (self.block_there(self.view.dcg.channel(c).to, block))
            .map_or(landed, |there| landed.max(there))
    }

    /// Returns when channel `c` is free for another datum: the end of its medium's timeline,
    /// and of its GPU's where the GPU cannot overlap copies with kernels (it takes part in
    /// its copies: the paper's dummy job).
    pub(super) fn channel_free(&self, c: ChannelId) -> SimTime {
        self.free(self.view.dcg.wait(c))
    }

    /// Returns when what a channel waits for is free: its medium, and its blocking device.
    pub(super) fn free(&self, wait: Wait) -> SimTime {
        let gpu_free = (wait.device).map_or(SimTime::ZERO, |g| self.device_end[g.0 as usize]);
        self.medium_end[wait.medium.0 as usize].max(gpu_free)
    }

    /// Returns when the block is on `memory` already or by a load in flight or on the
    /// timelines, if it is.
    pub(super) fn block_there(&self, memory: MemoryId, block: BlockId) -> Option<SimTime> {
        self.arrivals.at(memory, block)
    }

    /// FindPath: the earliest way to bring the block to `target`, from every memory that holds
    /// it or will (the super source's edges), leaving no earlier than `floor`, over the
    /// channels' timelines; `None` when it cannot be there by `limit`.
    pub(super) fn find_path(
        &self,
        target: MemoryId,
        block: BlockId,
        limit: SimTime,
        floor: SimTime,
    ) -> Option<BlockFetch> {
        if let Some(there) = self.block_there(target, block) {
            // No route brings it earlier than the copy there or on its way (each hop into
            // the target lands no earlier than that copy), so the search would end at its
            // own start.
            return (there <= limit).then(|| (Vec::new(), target, there));
        }
        let dcg = self.view.dcg;
        let sources: Vec<(MemoryId, SimTime)> = self
            .arrivals
            .sources(block)
            .map(|(m, t)| (m, t.max(floor)))
            .collect();
        let sources = &sources[..];
        let bytes = self.view.residency.block_bytes(block);
        let landing = |c: ChannelId, t: SimTime| self.land(c, t, bytes, block);
        if self.settings.paths == Paths::Static {
            let memories: Vec<MemoryId> = sources.iter().map(|&(m, _)| m).collect();
            let (path, _) = dcg.fastest_path(&memories, target, bytes)?;
            let source = path.first().map_or(target, |&c| dcg.channel(c).from);
            let from = sources.iter().find(|&&(m, _)| m == source)?.1;
            let arrival = path.iter().fold(from, |t, &c| landing(c, t));
            return (arrival <= limit).then_some((path, source, arrival));
        }
        // A memory the block is already on its way to gets it no earlier by another route:
        // the engine waits for the copy in flight.
        // Every device reaches a disk, and disks hold every block: with no limit there is
        // always a path. The static path's arrival bounds the search (it finds that one or
        // an earlier), which prunes it and changes nothing else.
        let limit = limit.min(self.static_block_arrival(block, target, floor));
        let (path, arrival) = dcg.earliest_path_within(
            &mut self.room.borrow_mut(),
            sources,
            target,
            Some(limit),
            landing,
            self.hopeful(target, bytes, limit),
        )?;
        let source = path.first().map_or(target, |&c| dcg.channel(c).from);
        Some((path, source, arrival))
    }

    /// Returns the earliest path of `bytes` leaving `from` at `t` to `target`.
    pub(super) fn path_from(
        &self,
        from: MemoryId,
        t: SimTime,
        target: MemoryId,
        bytes: u64,
    ) -> (Vec<ChannelId>, SimTime) {
        self.path_within(from, t, target, bytes, SimTime::NEVER)
            .expect("memories are connected")
    }

    /// [`Planner::path_from`], or `None` when the bytes cannot be there by `limit`: along the
    /// only way there where there is one ([`Dcg::only_path`]), else searched.
    ///
    /// [`Dcg::only_path`]: crate::dcg::Dcg::only_path
    pub(super) fn path_within(
        &self,
        from: MemoryId,
        t: SimTime,
        target: MemoryId,
        bytes: u64,
        limit: SimTime,
    ) -> Option<(Vec<ChannelId>, SimTime)> {
        if self.settings.paths == Paths::Static {
            let (path, _) = self.view.dcg.fastest_path(&[from], target, bytes)?;
            let arrival = self.along(&path, t, bytes);
            return (arrival <= limit).then_some((path, arrival));
        }
        // The only way there, where there is one, is what the search would find.
        if let Some(path) = self.view.dcg.only_path(from, target) {
            let arrival = self.along(path, t, bytes);
            return (arrival <= limit).then(|| (path.to_vec(), arrival));
        }
        // The static path's arrival bounds the search, as FindPath's.
        let limit = limit.min(self.static_arrival(from, t, target, bytes));
        self.view.dcg.earliest_path_within(
            &mut self.room.borrow_mut(),
            &[(from, t)],
            target,
            Some(limit),
            |c, at| self.hop(c, at, bytes),
            self.hopeful(target, bytes, limit),
        )
    }

    /// Returns the test a search for `bytes` to `target` by `limit` prunes with: false for a
    /// memory and time from which [`Planner::static_bound`] says they cannot make it.
    pub(super) fn hopeful(
        &self,
        target: MemoryId,
        bytes: u64,
        limit: SimTime,
    ) -> impl Fn(MemoryId, SimTime) -> bool + '_ {
        move |from, t| limit == SimTime::NEVER || self.static_bound(from, t, target, bytes) <= limit
    }

    /// Returns an upper bound on when a candidate's data can all be on `target`, leaving no
    /// earlier than `floor`: their arrival over the timelines along one way each (FindPath
    /// finds no later one).
    pub(super) fn upper_bound(&self, c: &Candidate, target: MemoryId, floor: SimTime) -> SimTime {
        let block = match self.block_there(target, c.block) {
            Some(there) => there,
            None => self.static_block_arrival(c.block, target, floor),
        };
        let from = c.ready.max(floor);
        c.rays_from
            .largest()
            .filter(|&(memory, _)| memory != target)
            .map(|(memory, bytes)| self.static_arrival(memory, from, target, bytes))
            .fold(c.ready.max(block), SimTime::max)
    }

    /// Returns when the block (not on nor bound for `target`) lands there, over the timelines,
    /// along one way: the statically fastest path from the memory it is or will be on whose
    /// static bound is the least, leaving no earlier than `floor` ([`SimTime::NEVER`] when
    /// it is on no memory). FindPath's arrival is no later.
    fn static_block_arrival(&self, block: BlockId, target: MemoryId, floor: SimTime) -> SimTime {
        let dcg = self.view.dcg;
        let bytes = self.view.residency.block_bytes(block);
        let Some((source, from)) = self
            .arrivals
            .sources(block)
            .min_by_key(|&(m, t)| self.static_bound(m, t.max(floor), target, bytes))
        else {
            return SimTime::NEVER;
        };
        dcg.with_fastest_path(std::iter::once(source), target, bytes, |answer| {
            answer.map_or(SimTime::NEVER, |(path, _)| {
                (path.iter()).fold(from.max(floor), |t, &h| self.land(h, t, bytes, block))
            })
        })
    }

    /// Returns when `bytes` leaving `from` at `t` land on `target` over the timelines, along
    /// one way: the statically fastest path for the next power of two of bytes (a handful of
    /// paths per pair of memories, kept by the graph) ([`SimTime::NEVER`] when none leads
    /// there). FindPath's arrival is no later.
    fn static_arrival(&self, from: MemoryId, t: SimTime, target: MemoryId, bytes: u64) -> SimTime {
        let sized = bytes.checked_next_power_of_two().unwrap_or(bytes);
        self.view
            .dcg
            .with_fastest_path(std::iter::once(from), target, sized, |answer| {
                answer.map_or(SimTime::NEVER, |(path, _)| self.along(path, t, bytes))
            })
    }

    /// Returns how a candidate's data reach `target` (the searches from `searched` where
    /// they were made), or `None` as soon as some datum is found to land after `limit`: such
    /// a candidate loses to the one whose data are all there by `limit`, so the rest of its
    /// search is skipped.
    pub(super) fn evaluate(
        &self,
        c: &Candidate,
        target: MemoryId,
        searched: &mut Searched,
        limit: SimTime,
        floor: SimTime,
    ) -> Option<Fetch> {
        // Limits only fall from one candidate to the next, so a datum that could not make an
        // earlier limit cannot make this one.
        let (block, block_source, block_at) = (searched.blocks)
            .get_or_search(c.block, || self.find_path(target, c.block, limit, floor))
            .clone()?;
        let mut ready = c.ready.max(block_at);
        let from = c.ready.max(floor);
        for (memory, bytes) in c.rays_from.largest() {
            if ready > limit {
                return None;
            }
            if memory != target {
                let arrival = *(searched.rays).get_or_search((memory, from, bytes), || {
                    let found = self.path_within(memory, from, target, bytes, limit);
                    found.map(|(_, arrival)| arrival)
                });
                ready = ready.max(arrival?);
            }
        }
        (ready <= limit).then_some(Fetch {
            ready,
            block,
            block_source,
        })
    }
}
