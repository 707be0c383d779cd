//! Schedule's timelines: the devices' and media's ends, the loads placed on them, NextJob
//! (the candidate whose data arrive soonest, ties by the larger TExec) and the placing of a
//! chosen job and its T-jobs.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::collections::btree_map::Entry;

use super::bounds::{Counted, Queues};
use super::fetch_unit::mean_block_fetch_s;
use super::order::{Front, better};
use super::tables::{Arrivals, Tables};
use super::{Candidate, Origin, Settings, Ties};
use crate::DeviceId;
use crate::dcg::{ChannelId, MemoryId, SearchRoom};
use crate::job::{BlockId, Datum};
use crate::scheduler::{
    Assignment, DevicePlan, Fetch as DataFetch, SchedulerView, TransferPlan, block_fetch_path,
};
use crate::time::SimTime;

/// How a job's data reach a device's memory, and when the last of them is there.
#[derive(Clone, Debug)]
pub(crate) struct Fetch {
    /// When the job can start as far as its data go (and its `ready`).
    pub ready: SimTime,
    /// The block's hops, from the memory the search started at (none when it is there).
    pub(super) block: Vec<ChannelId>,
    /// That memory.
    pub(super) block_source: MemoryId,
}

/// A block's way to a memory: its hops, the memory they start from, and its arrival.
pub(super) type BlockFetch = (Vec<ChannelId>, MemoryId, SimTime);

/// The searches of one NextJob (or of one look for ties) on one target, by what they
/// searched for: each block's way, and the arrival of each (memory, time, bytes) of rays;
/// `None` where the datum could not make the limit of the search.
#[derive(Default)]
pub(super) struct Searched {
    pub(super) blocks: Memo<BlockId, Option<BlockFetch>>,
    pub(super) rays: Memo<(MemoryId, SimTime, u64), Option<SimTime>>,
}

/// What a search found, by what it searched for, in the order searched: a NextJob evaluates a
/// candidate or two, so a scan of a few entries finds one sooner than a tree would.
pub(super) struct Memo<K, V>(Vec<(K, V)>);

impl<K, V> Default for Memo<K, V> {
    fn default() -> Self {
        Self(Vec::new())
    }
}

impl<K: PartialEq, V> Memo<K, V> {
    /// Returns what was found for `key`, searched with `search` the first time.
    pub(super) fn get_or_search(&mut self, key: K, search: impl FnOnce() -> V) -> &V {
        let at = match self.0.iter().position(|(k, _)| *k == key) {
            Some(at) => at,
            None => {
                self.0.push((key, search()));
                self.0.len() - 1
            }
        };
        &self.0[at].1
    }
}

/// NextJob's answer: the candidate, how its data come, and the latest key that tied with
/// it (its own, or the window of `ties=within`).
#[derive(Clone, Debug)]
pub(crate) struct Choice {
    /// Index of the chosen candidate.
    pub index: usize,
    /// Its fetch.
    pub fetch: Fetch,
    /// Candidates whose key is at most this had the same fetching overhead.
    pub window: SimTime,
    /// What NextJob learned of each candidate's key, by index.
    keys: Vec<Known>,
}

/// What NextJob learned of a candidate's key.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Known {
    /// Not evaluated: a lower bound on its key, and what of its data the bound counts.
    Bound(SimTime, Counted),
    /// Its key.
    Key(SimTime),
    /// Its data land past a limit no earlier than the window.
    Late,
}
/// What placing a candidate did.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Placed {
    /// When the job is expected to end.
    pub end: SimTime,
    /// True when it brought a block transfer (for a predicted job: a prefetch).
    pub transfers_block: bool,
}

/// The timelines one call of Schedule builds.
pub(crate) struct Planner<'v> {
    pub(super) view: &'v SchedulerView<'v>,
    pub(super) settings: Settings,
    pub(super) horizon: SimTime,
    /// k - now, in seconds.
    horizon_s: f64,
    /// How far apart keys may be and still tie (zero but for `ties=within`).
    tolerance: SimTime,
    /// EndTime(p_d), by device.
    pub(super) device_end: Vec<SimTime>,
    /// EndTime of each medium's timeline (channels sharing a medium share it).
    pub(super) medium_end: Vec<SimTime>,
    /// Block loads on the timelines: (memory, block) -> arrival (what [`Arrivals`] records;
    /// the tests check the table against it), and the full path from a
    /// memory that holds or awaits the block.
    pub(super) loads: BTreeMap<(MemoryId, BlockId), (SimTime, Vec<ChannelId>)>,
    /// When each block is, or will be, on each memory.
    pub(super) arrivals: Arrivals,
    /// The room FindPath's searches work in.
    pub(super) room: RefCell<SearchRoom<SimTime>>,
    /// The room of NextJob's bounds.
    pub(super) queues_room: RefCell<Queues>,
    pub(super) jobs: Vec<Vec<Assignment>>,
    pub(super) prefetch: Vec<Vec<TransferPlan>>,
    /// Per device, whether the last plan Schedule gave it had prefetches (kept from call to
    /// call in [`Tables`]).
    prefetching: Vec<bool>,
}

impl<'v> Planner<'v> {
    /// Starts the timelines where the engine's planned work is believed to end (the plans of
    /// earlier calls are kept), with the horizon [`Settings::horizon_s`] ahead of now (in
    /// mean block fetch times where the settings measure it so, as `ties=within` does its
    /// tolerance).
    pub fn new(
        view: &'v SchedulerView<'v>,
        candidates: &[Candidate<'v>],
        tables: Tables,
        settings: &Settings,
    ) -> Self {
        let Tables {
            mut arrivals,
            room,
            queues,
            prefetching,
        } = tables;
        let dcg = view.dcg;
        let devices = dcg.devices.len();
        arrivals.start(view);
        let fetch_s = settings
            .needs_fetch_unit()
            .then(|| mean_block_fetch_s(view))
            .flatten();
        let horizon_s = settings.horizon_s(fetch_s);
        let tolerance = match (settings.ties, fetch_s) {
            (Ties::Within(share), Some(f)) => SimTime::from_secs(share * f),
            _ => SimTime::ZERO,
        };
        let mut planner = Self {
            view,
            arrivals,
            room: RefCell::new(room),
            queues_room: RefCell::new(queues),
            settings: *settings,
            horizon: view.now.after(horizon_s),
            horizon_s,
            tolerance,
            // A lost device's timeline never ends: no job is placed on it.
            device_end: view
                .devices
                .iter()
                .zip(&dcg.devices)
                .map(|(s, d)| match dcg.device_lost(d.id) {
                    true => SimTime::NEVER,
                    false => s.planned_until.max(view.now),
                })
                .collect(),
            medium_end: view
                .media_planned_until
                .iter()
                .map(|&t| t.max(view.now))
                .collect(),
            loads: BTreeMap::new(),
            prefetching,
            jobs: vec![Vec::new(); devices],
            prefetch: vec![Vec::new(); devices],
        };
        planner.consider(candidates);
        planner
    }

    /// Returns the device whose timeline ends first, if it ends before the horizon.
    pub fn next_device(&self) -> Option<DeviceId> {
        let (d, &end) = self
            .device_end
            .iter()
            .enumerate()
            .min_by_key(|&(d, &end)| (end, d))?;
        (end < self.horizon).then_some(DeviceId(d as u32))
    }

    /// Fills the arrival table's rows of the candidates' blocks, which the search reads.
    pub fn consider(&mut self, candidates: &[Candidate<'v>]) {
        for c in candidates {
            self.arrivals.fill(self.view, c.block);
        }
    }

    /// Returns TExec of a candidate on a device.
    pub(super) fn exec(&self, device: DeviceId, c: &Candidate) -> f64 {
        self.view.timing.exec(device, c.kind, c.block, c.rays)
    }

    /// Returns what NextJob compares first for data that can be on the device at `ready`:
    /// the arrival itself, or (ties by start) the later of it and the device's end.
    pub(super) fn key(&self, device: DeviceId, ready: SimTime) -> SimTime {
        match self.settings.ties {
            Ties::Literal => ready,
            Ties::Start | Ties::Within(_) => ready.max(self.device_end[device.0 as usize]),
        }
    }

    /// Returns when a job's data may leave for the device at the earliest: now when it
    /// prefetches, else once the device is free for the job (`prefetch=off`).
    fn floor(&self, device: DeviceId) -> SimTime {
        if self.settings.prefetch {
            self.view.now
        } else {
            self.device_end[device.0 as usize]
        }
    }

    /// NextJob: the candidate whose data can be on the device soonest (by [`Planner::key`]),
    /// ties by the larger TExec, then the lower index. Under `ties=within`, every candidate
    /// whose key is within the tolerance of the earliest ties, and among them the larger
    /// TExec wins, then the earlier key, then the lower index. The search stops as soon as
    /// no candidate left can beat the best, which under `ties=start` is often the first (the
    /// device's end is most candidates' key).
    pub fn next_job(&self, device: DeviceId, candidates: &[Candidate<'v>]) -> Option<Choice> {
        let target = self.view.dcg.device(device).memory;
        let floor = self.floor(device);
        let mut queues = self.queues(target);
        // Each candidate's bound on its key and its TExec on the front, and by index what the
        // bound counts of its data: the search mostly stops after a few candidates, so
        // a bound that already puts the candidate's key past the device's end starts with
        // what costs least and is raised when the candidate first comes to the front
        // ([`Planner::raise`]); one that does not says nothing of the key (the candidates
        // would come to the front by TExec alone), and is raised at once.
        let free = self.device_end[device.0 as usize];
        let mut front = Front::with_capacity(candidates.len());
        let mut keys = Vec::with_capacity(candidates.len());
        for c in candidates {
            let entry = (self.block_there(target, c.block).is_none())
                .then(|| self.entry_bound(c, &queues))
                .filter(|&entry| entry > free);
            let (bound, counted) = match entry {
                Some(entry) => (entry, Counted::Entry),
                None => self.raise(c, SimTime::ZERO, Counted::Entry, free, &mut queues),
            };
            let key = self.key(device, bound);
            front.push(key, self.exec(device, c));
            keys.push(Known::Bound(key, counted));
        }
        let mut searched = Searched::default();
        let mut found = Found::new(self.tolerance, keys);
        // The candidates still on the front are those not evaluated.
        let on = |keys: &[Known], i: usize| matches!(keys[i], Known::Bound(..));
        'front: while let Some((i, bound, exec)) = front.best(|i| on(&found.keys, i)) {
            if found.done(bound, exec, i) {
                break;
            }
            let c = &candidates[i];
            let Known::Bound(_, mut counted) = found.keys[i] else {
                unreachable!("a candidate on the front is not evaluated")
            };
            while counted != Counted::All {
                let (raised, more) = self.raise(c, bound, counted, free, &mut queues);
                let raised = self.key(device, raised);
                counted = more;
                if raised > bound {
                    found.raise(i, raised, counted);
                    front.set(i, raised);
                    continue 'front;
                }
            }
            front.leave(i);
            // A candidate whose data land past the window loses: its key is later.
            match self.evaluate(c, target, &mut searched, found.limit(), floor) {
                Some(fetch) => {
                    let key = self.key(device, fetch.ready);
                    found.add(i, fetch, key, exec);
                }
                None => found.late(i),
            }
        }
        self.keep_queues(queues);
        found.choice()
    }

    /// Returns the candidates other than the chosen one whose keys tied with it, those with
    /// the same fetching overhead (what prediction's mis-ordering counts), in their order:
    /// the keys NextJob found, and the others from their bounds or searched (`choice` is
    /// NextJob's on `device`, with the timelines as they are).
    pub fn tied(
        &self,
        device: DeviceId,
        candidates: &[Candidate<'v>],
        choice: &Choice,
    ) -> Vec<usize> {
        let target = self.view.dcg.device(device).memory;
        let floor = self.floor(device);
        let mut searched = Searched::default();
        let mut queues = self.queues(target);
        let mut tied = Vec::new();
        for (i, c) in candidates.iter().enumerate() {
            if i == choice.index {
                continue;
            }
            let ties = match choice.keys[i] {
                Known::Key(key) => key <= choice.window,
                Known::Late => false,
                Known::Bound(bound, counted) => {
                    bound <= choice.window
                        && (counted == Counted::All
                            || self.key(device, self.full_bound(c, &mut queues)) <= choice.window)
                        && (self.key(device, self.upper_bound(c, target, floor)) <= choice.window
                            || self
                                .evaluate(c, target, &mut searched, choice.window, floor)
                                .is_some_and(|f| self.key(device, f.ready) <= choice.window))
                }
            };
            if ties {
                tied.push(i);
            }
        }
        self.keep_queues(queues);
        tied
    }

    /// Merges a chosen candidate's T-jobs onto the channel timelines (its block's, then its
    /// chunks' in order) and the job onto the device's: it starts when the last of them lands
    /// and the device is free.
    pub fn place(&mut self, device: DeviceId, c: &Candidate<'v>, fetch: Fetch) -> Placed {
        let target = self.view.dcg.device(device).memory;
        let floor = self.floor(device);
        let (block_transfer, mut start) = self.merge_block(c.block, target, &fetch, floor);
        start = start.max(c.ready);
        let mut transfers: Vec<TransferPlan> = block_transfer.iter().cloned().collect();
        match &c.origin {
            Origin::Waiting(job) => {
                for chunk in job.chunks.iter().filter(|ch| ch.memory != target) {
                    let (path, _) = self.path_from(chunk.memory, floor, target, chunk.bytes);
                    let mut t = floor;
                    for &hop in &path {
                        t = self.occupy(hop, t, chunk.bytes);
                    }
                    start = start.max(t);
                    transfers.push(TransferPlan {
                        datum: Datum::RayChunk(chunk.id),
                        path,
                    });
                }
            }
            Origin::Predicted { .. } => {
                // Its rays do not exist yet: only its block can go ahead.
                let from = c.ready.max(floor);
                for (memory, bytes) in c.rays_from.iter() {
                    if memory != target {
                        start = start.max(self.path_from(memory, from, target, bytes).1);
                    }
                }
            }
        }
        let d = device.0 as usize;
        let start = self.device_end[d].max(start);
        let end = start.after(self.exec(device, c));
        self.device_end[d] = end;
        match &c.origin {
            Origin::Waiting(job) => self.jobs[d].push(Assignment {
                job: job.id,
                transfers,
            }),
            Origin::Predicted { .. } => {
                // A prefetch leaves from a copy that is there or on its way: one planned by a
                // kept job is not waited for, so it comes from where the block is now.
                let prefetch = block_transfer.clone().map(|mut t| {
                    let dcg = self.view.dcg;
                    let source = t.path.first().map(|&c| dcg.channel(c).from);
                    if source.is_some_and(|m| !self.view.holds_or_awaits(m, c.block)) {
                        t.path = block_fetch_path(dcg, self.view.residency, c.block, target);
                    }
                    t
                });
                self.prefetch[d].extend(prefetch);
            }
        }
        Placed {
            end,
            transfers_block: block_transfer.is_some(),
        }
    }

    /// Puts the block's hops on the timelines (each hop's landing becomes a load). Returns the
    /// transfer the engine needs (from a memory that holds or awaits the block) if the block
    /// is neither on nor on its way to `target`, and when the block is there.
    fn merge_block(
        &mut self,
        block: BlockId,
        target: MemoryId,
        fetch: &Fetch,
        floor: SimTime,
    ) -> (Option<TransferPlan>, SimTime) {
        let source = fetch.block_source;
        let mut t = self
            .block_there(source, block)
            .expect("the search starts where the block is or will be");
        if !fetch.block.is_empty() {
            t = t.max(floor);
        }
        let bytes = self.view.residency.block_bytes(block);
        let mut path = if self.view.holds_or_awaits(source, block) {
            Vec::new()
        } else {
            self.loads
                .get(&(source, block))
                .map(|(_, p)| p.clone())
                .unwrap_or_default()
        };
        for &hop in &fetch.block {
            t = self.occupy(hop, t, bytes);
            path.push(hop);
            let to = self.view.dcg.channel(hop).to;
            if let Entry::Vacant(slot) = self.loads.entry((to, block)) {
                slot.insert((t, path.clone()));
                self.arrivals.plan(self.view, to, block, t);
            }
        }
        let transfer = (!self.view.holds_or_awaits(target, block)).then(|| {
            if path.is_empty() {
                // Only a kept plan's load brings it there: the job still needs a transfer of
                // its own (the engine lets it wait for that load and skip to the arrival).
                path = block_fetch_path(self.view.dcg, self.view.residency, block, target);
            }
            TransferPlan {
                datum: Datum::Block(block),
                path,
            }
        });
        (transfer, t)
    }

    /// Puts a hop of `bytes` leaving at `t` on its channel's timeline; returns its landing.
    fn occupy(&mut self, hop: ChannelId, t: SimTime, bytes: u64) -> SimTime {
        let end = self.hop(hop, t, bytes);
        let dcg = self.view.dcg;
        self.medium_end[dcg.channel(hop).medium.0 as usize] = end;
        if let Some(gpu) = dcg.blocking_device(hop) {
            let busy = &mut self.device_end[gpu.0 as usize];
            *busy = (*busy).max(end);
        }
        end
    }

    /// Returns when the policy wants its next call: once the first device's timeline, as
    /// this call left it, ends within half the horizon.
    pub fn recall(&self) -> SimTime {
        let first_end = self
            .device_end
            .iter()
            .copied()
            .min()
            .unwrap_or(self.view.now);
        Settings::recall(first_end, self.horizon_s)
    }

    /// Returns the new plans of the devices this call may change, and the tables for the next
    /// call. A plan keeps a device's replaceable jobs, adds the call's, replaces its
    /// prefetches that have not left and sets when its transfers leave; one that adds no job
    /// and no prefetch changes nothing when the device can have no prefetch left (its last
    /// plan from Schedule had none: the engine's own answers bring none) and its transfers
    /// already leave ahead, as every device's do until a plan says otherwise (the engine's
    /// start and its own answers): such a device gets no plan.
    pub fn into_plans(self) -> (Vec<DevicePlan>, Tables) {
        let mut prefetching = self.prefetching;
        prefetching.resize(self.jobs.len(), false);
        let mut plans = Vec::new();
        for (d, (jobs, prefetch)) in self.jobs.into_iter().zip(self.prefetch).enumerate() {
            let device = DeviceId(d as u32);
            // With prefetching off, a plan also sets transfers to leave on demand again
            // (the engine's own answers set them ahead).
            let changes = !jobs.is_empty()
                || !prefetch.is_empty()
                || prefetching[d]
                || !self.settings.prefetch;
            if self.view.dcg.device_lost(device) || !changes {
                continue;
            }
            prefetching[d] = !prefetch.is_empty();
            // The plans of earlier calls stay: Schedule extends them.
            plans.push(DevicePlan {
                prefetch,
                fetch: if self.settings.prefetch {
                    DataFetch::Ahead
                } else {
                    DataFetch::OnDemand
                },
                ..DevicePlan::after_kept(self.view, device, jobs)
            });
        }
        (
            plans,
            Tables {
                arrivals: self.arrivals,
                room: self.room.into_inner(),
                queues: self.queues_room.into_inner(),
                prefetching,
            },
        )
    }
}

/// The candidates NextJob has evaluated: the best by [`better`] (keys tie when equal), or,
/// with a tolerance, every one, the window being fixed by the earliest key at the end; and
/// what it learned of each candidate's key.
struct Found {
    tolerance: SimTime,
    /// The earliest key found.
    earliest: SimTime,
    /// Without a tolerance: the best so far (index, fetch, key, TExec).
    best: Option<Evaluated>,
    /// With a tolerance: every candidate evaluated (index, fetch, key, TExec).
    evaluated: Vec<Evaluated>,
    /// By candidate.
    keys: Vec<Known>,
}

/// A candidate evaluated: its index, its fetch, its key and its TExec.
type Evaluated = (usize, Fetch, SimTime, f64);

impl Found {
    /// Starts with what is known of each candidate's key before any is evaluated.
    fn new(tolerance: SimTime, keys: Vec<Known>) -> Self {
        Self {
            tolerance,
            earliest: SimTime::NEVER,
            best: None,
            evaluated: Vec::new(),
            keys,
        }
    }

    /// Returns true when no candidate of this bound (or a later one in the order) can be
    /// chosen.
    fn done(&self, bound: SimTime, exec: f64, i: usize) -> bool {
        match &self.best {
            // A candidate's key is at least its bound: past the best (key, TExec, index)
            // none can win.
            Some((b, _, k, e)) => !better((bound, exec, i), (*k, *e, *b)),
            None => self.earliest != SimTime::NEVER && bound > self.limit(),
        }
    }

    /// Returns the latest data arrival that can still be chosen.
    fn limit(&self) -> SimTime {
        self.earliest + self.tolerance
    }

    fn add(&mut self, i: usize, fetch: Fetch, key: SimTime, exec: f64) {
        self.keys[i] = Known::Key(key);
        self.earliest = self.earliest.min(key);
        if self.tolerance > SimTime::ZERO {
            self.evaluated.push((i, fetch, key, exec));
        } else if self
            .best
            .as_ref()
            .is_none_or(|&(b, _, k, e)| better((key, exec, i), (k, e, b)))
        {
            self.best = Some((i, fetch, key, exec));
        }
    }

    /// Candidate `i`'s key is at least `bound`, which counts `counted` of its data.
    fn raise(&mut self, i: usize, bound: SimTime, counted: Counted) {
        self.keys[i] = Known::Bound(bound, counted);
    }

    /// Candidate `i`'s data land past the limit.
    fn late(&mut self, i: usize) {
        self.keys[i] = Known::Late;
    }

    /// Returns the choice: the best, or within the window the larger TExec, then the earlier
    /// key, then the lower index.
    fn choice(self) -> Option<Choice> {
        let window = self.limit();
        let (index, fetch) = match self.best {
            Some((i, fetch, ..)) => (i, fetch),
            None => self
                .evaluated
                .into_iter()
                .filter(|e| e.2 <= window)
                .min_by(|a, b| b.3.total_cmp(&a.3).then(a.2.cmp(&b.2)).then(a.0.cmp(&b.0)))
                .map(|(i, fetch, ..)| (i, fetch))?,
        };
        Some(Choice {
            index,
            fetch,
            window,
            keys: self.keys,
        })
    }
}
