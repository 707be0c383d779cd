//! Paths through the graph, and the statically fastest one (Dijkstra on latency + bytes /
//! bandwidth, ignoring what else is on the channels).

use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::Mutex;

use super::{ChannelId, Dcg, MemoryId};

/// A path: the channels a datum takes, in order (empty when it is already there).
pub type Path = Vec<ChannelId>;

/// The answers [`Dcg::fastest_path`] has given, by sources (as a set of memory ids below 128),
/// target and bytes: the graph does not change (a fault makes a new one), so an answer stays
/// true. A clone starts empty; the memo is cleared when it grows past [`MEMO_ENTRIES`].
#[derive(Default)]
pub(super) struct PathMemo(Mutex<MemoMap>);

/// The memo's answers by question, Fx-hashed (SipHash would cost more than many of the
/// searches it saves).
type MemoMap = rustc_hash::FxHashMap<MemoKey, Option<(Path, f64)>>;

/// The relative room a bounded static search leaves for the rounding of sums.
const SLACK: f64 = 1e-9;

/// Answers kept at most before the memo starts again.
const MEMO_ENTRIES: usize = 1 << 16;

/// Sources (bit `m` for memory `m`), target and bytes of a fastest-path query.
type MemoKey = (u128, u32, u64);

impl Clone for PathMemo {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl std::fmt::Debug for PathMemo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("PathMemo")
    }
}

thread_local! {
    /// The room of this thread's searches by static cost.
    static STATIC_ROOM: std::cell::RefCell<SearchRoom<Ordered>> =
        std::cell::RefCell::new(SearchRoom::default());
}

/// The room a search works in: kept by a caller from one search to the next, so that
/// searches allocate nothing.
#[derive(Clone, Debug)]
pub struct SearchRoom<K> {
    /// By memory: the best key found.
    best: Vec<Option<K>>,
    /// By memory: the channel the best key came over.
    previous: Vec<Option<ChannelId>>,
    /// Memories to visit, by key.
    heap: BinaryHeap<Reverse<(K, u32)>>,
}

impl<K: Ord> Default for SearchRoom<K> {
    fn default() -> Self {
        Self {
            best: Vec::new(),
            previous: Vec::new(),
            heap: BinaryHeap::new(),
        }
    }
}

impl Dcg {
    /// Forgets the fastest paths and the bounds on transfer times found so far: a channel was
    /// changed in place.
    pub fn forget_paths(&mut self) {
        self.paths = PathMemo::default();
        self.reach = self.reach.clone();
        self.inbound = self.inbound.clone();
        self.crossings = self.crossings.clone();
        self.only_paths = self.only_paths.clone();
    }

    /// Returns the path of least static transfer time for `bytes` from any of `sources` to
    /// `target`, with its time in seconds; `None` when no source reaches the target. Ties go to
    /// the lower channel id, so the answer is deterministic. Answers are kept: the same
    /// question (the same set of sources) is answered again without a search.
    pub fn fastest_path(
        &self,
        sources: &[MemoryId],
        target: MemoryId,
        bytes: u64,
    ) -> Option<(Path, f64)> {
        self.with_fastest_path(sources.iter().copied(), target, bytes, |answer| {
            answer.map(|(path, seconds)| (path.to_vec(), seconds))
        })
    }

    /// Returns the seconds of [`Dcg::fastest_path`]'s path, without the path.
    pub fn fastest_time(&self, sources: &[MemoryId], target: MemoryId, bytes: u64) -> Option<f64> {
        self.with_fastest_path(sources.iter().copied(), target, bytes, |answer| {
            answer.map(|(_, seconds)| seconds)
        })
    }

    /// Returns what `read` makes of [`Dcg::fastest_path`]'s answer (the path and its
    /// seconds) for `sources`, without copying the path.
    pub fn with_fastest_path<R>(
        &self,
        sources: impl Iterator<Item = MemoryId> + Clone,
        target: MemoryId,
        bytes: u64,
        read: impl FnOnce(Option<(&[ChannelId], f64)>) -> R,
    ) -> R {
        let Some(set) = sources
            .clone()
            .try_fold(0u128, |set, m| Some(set | 1u128.checked_shl(m.0)?))
        else {
            let sources: Vec<MemoryId> = sources.collect();
            return read(view(&self.search_fastest(&sources, target, bytes)));
        };
        let key = (set, target.0, bytes);
        if let Some(answer) = self.memo().get(&key) {
            return read(view(answer));
        }
        let sources: Vec<MemoryId> = sources.collect();
        let answer = self.search_fastest(&sources, target, bytes);
        let read = read(view(&answer));
        let mut memo = self.memo();
        if memo.len() >= MEMO_ENTRIES {
            memo.clear();
        }
        memo.insert(key, answer);
        read
    }

    /// Returns the memo of fastest paths, locked.
    fn memo(&self) -> std::sync::MutexGuard<'_, MemoMap> {
        self.paths.0.lock().expect("the memo is never poisoned")
    }

    /// Searches the path [`Dcg::fastest_path`] answers. The ways of least latency from each
    /// source (themselves remembered) bound the search for any other number of bytes: the
    /// time of the best of them for these bytes is a time the answer beats; memories from which the
    /// bounds of [`Dcg::reach`] say the target cannot be reached within its time are not
    /// searched from, which changes nothing but the cost (the bounds are shrunk, and the time
    /// stretched, by far more than the rounding of the sums).
    fn search_fastest(
        &self,
        sources: &[MemoryId],
        target: MemoryId,
        bytes: u64,
    ) -> Option<(Path, f64)> {
        let cost = |c: ChannelId| self.channel(c).transfer_time(bytes);
        if bytes == 0 {
            return self.shortest_path(sources, target, cost);
        }
        let bound = sources
            .iter()
            .filter_map(|&s| {
                self.with_fastest_path(std::iter::once(s), target, 0, |answer| {
                    answer.map(|(path, _)| path.iter().fold(0.0, |t, &c| t + cost(c)))
                })
            })
            .min_by(f64::total_cmp)?;
        let limit = bound * (1.0 + SLACK);
        let starts: Vec<_> = sources.iter().map(|&s| (s, Ordered(0.0))).collect();
        let relax = |c, Ordered(t)| Ordered(t + cost(c));
        let hopeful = |m, Ordered(t): Ordered| {
            let (latency, per_byte) = self.reach(m, target);
            t + (latency + bytes as f64 * per_byte) * (1.0 - SLACK) <= limit
        };
        let limit = Some(Ordered(limit));
        STATIC_ROOM
            .with_borrow_mut(|room| {
                self.earliest_path_within(room, &starts, target, limit, relax, hopeful)
            })
            .map(|(path, Ordered(t))| (path, t))
    }

    /// Dijkstra from every source (each at cost 0) with the given channel cost.
    pub fn shortest_path(
        &self,
        sources: &[MemoryId],
        target: MemoryId,
        cost: impl Fn(ChannelId) -> f64,
    ) -> Option<(Path, f64)> {
        let starts: Vec<_> = sources.iter().map(|&s| (s, Ordered(0.0))).collect();
        let relax = |c, Ordered(t)| Ordered(t + cost(c));
        STATIC_ROOM
            .with_borrow_mut(|room| {
                self.earliest_path_within(room, &starts, target, None, relax, |_, _| true)
            })
            .map(|(path, Ordered(t))| (path, t))
    }

    /// Dijkstra from sources that each hold the datum from a given key on (a time, or a cost),
    /// where `relax(c, k)` is the key at the end of channel `c` for a datum at its start at
    /// `k`. `relax` must not decrease keys, and a later start must not arrive earlier (FIFO
    /// channels), which makes the answer the earliest arrival. Ties go to the lower channel id.
    pub fn earliest_path<K: Ord + Copy>(
        &self,
        sources: &[(MemoryId, K)],
        target: MemoryId,
        relax: impl Fn(ChannelId, K) -> K,
    ) -> Option<(Path, K)> {
        let mut room = SearchRoom::default();
        self.earliest_path_within(&mut room, sources, target, None, relax, |_, _| true)
    }

    /// [`Dcg::earliest_path`], giving up (`None`) as soon as every key left exceeds `limit`:
    /// the target cannot be reached by then. `hopeful(m, k)` may say that a datum on memory
    /// `m` at key `k` cannot reach the target by `limit` at all (a lower bound on the rest of
    /// its way says so); such memories are not searched from. A true bound changes nothing
    /// but the cost: the path of a datum that makes the limit never passes through them.
    /// The search works in `room`, which a caller keeps so that searches allocate nothing.
    pub fn earliest_path_within<K: Ord + Copy>(
        &self,
        room: &mut SearchRoom<K>,
        sources: &[(MemoryId, K)],
        target: MemoryId,
        limit: Option<K>,
        relax: impl Fn(ChannelId, K) -> K,
        hopeful: impl Fn(MemoryId, K) -> bool,
    ) -> Option<(Path, K)> {
        let n = self.memories.len();
        let SearchRoom {
            best,
            previous,
            heap,
        } = room;
        best.clear();
        best.resize(n, None);
        previous.clear();
        previous.resize(n, None);
        heap.clear();
        for &(s, k) in sources {
            if best[s.0 as usize].is_none_or(|b| k < b) && hopeful(s, k) {
                best[s.0 as usize] = Some(k);
                heap.push(Reverse((k, s.0)));
            }
        }
        while let Some(Reverse((k, m))) = heap.pop() {
            if best[m as usize].is_some_and(|b| k > b) {
                continue;
            }
            if limit.is_some_and(|l| k > l) {
                return None;
            }
            if m == target.0 {
                let mut path = Vec::new();
                let mut at = target;
                while let Some(c) = previous[at.0 as usize] {
                    path.push(c);
                    at = self.channel(c).from;
                }
                path.reverse();
                return Some((path, k));
            }
            for &c in self.outgoing(MemoryId(m)) {
                let next = self.channel(c).to.0 as usize;
                let arrival = relax(c, k);
                if best[next].is_none_or(|b| arrival < b) && hopeful(MemoryId(next as u32), arrival)
                {
                    best[next] = Some(arrival);
                    previous[next] = Some(c);
                    heap.push(Reverse((arrival, next as u32)));
                }
            }
        }
        None
    }

    /// Returns, for every memory, the least total `cost` of a path from it to `target`
    /// (infinite where none leads there): Dijkstra backwards from the target.
    pub fn costs_to(&self, target: MemoryId, cost: impl Fn(ChannelId) -> f64) -> Vec<f64> {
        let n = self.memories.len();
        let mut incoming: Vec<Vec<ChannelId>> = vec![Vec::new(); n];
        for c in &self.channels {
            incoming[c.to.0 as usize].push(c.id);
        }
        let mut best = vec![f64::INFINITY; n];
        let mut heap = BinaryHeap::new();
        best[target.0 as usize] = 0.0;
        heap.push(Reverse((Ordered(0.0), target.0)));
        while let Some(Reverse((Ordered(k), m))) = heap.pop() {
            if k > best[m as usize] {
                continue;
            }
            for &c in &incoming[m as usize] {
                let from = self.channel(c).from.0 as usize;
                let through = k + cost(c);
                if through < best[from] {
                    best[from] = through;
                    heap.push(Reverse((Ordered(through), from as u32)));
                }
            }
        }
        best
    }

    /// Returns true when `path` is a chain of channels from `from` to `to`.
    pub fn is_path(&self, path: &[ChannelId], from: MemoryId, to: MemoryId) -> bool {
        let mut at = from;
        for &c in path {
            if c.0 as usize >= self.channels.len()
                || self.channel(c).from != at
                || self.channel_lost(c)
            {
                return false;
            }
            at = self.channel(c).to;
        }
        at == to
    }
}

/// A total order on non-NaN floats, for the heap.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Ordered(f64);

impl Eq for Ordered {}

impl PartialOrd for Ordered {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Ordered {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Returns an answer of [`Dcg::fastest_path`] as a borrowed path and its seconds.
fn view(answer: &Option<(Path, f64)>) -> Option<(&[ChannelId], f64)> {
    answer.as_ref().map(|(p, s)| (&p[..], *s))
}
