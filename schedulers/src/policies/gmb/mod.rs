//! `gmb`: Algorithms 1-3 of Son and Yoon 2017, without job prediction.
//!
//! - **Schedule** (Algorithm 1) fills per-device and per-channel timelines: while some compute
//!   device's timeline ends before the horizon k and jobs are left, the device whose timeline
//!   ends first gets the job NextJob picks; the job's T-jobs are merged onto the channel
//!   timelines and the job starts when the last of them lands (or when the device is free).
//! - **NextJob** (Algorithm 2) takes the job whose required data (its block and its ray chunks)
//!   can all be on the device's memory soonest; ties go to the larger TExec/TSetup ratio. In
//!   our timing model TSetup depends on the device alone, so on one device that is the larger
//!   TExec; remaining ties go to the older job.
//! - **FindPath** (Algorithm 3) is a Dijkstra search from a super source S: the edge from S to
//!   a memory costs 0 (now) if the block is there, its arrival if a load of it is in flight or
//!   on the timelines, and infinity otherwise; an edge u -> v costs max(arrival at u, end of
//!   the channel's timeline) + TTrans.
//!
//! Schedules are kept: each call places the pending jobs after the plans of earlier calls,
//! which the engine keeps (rays that arrive for a planned job's block join it). The devices'
//! and channels' timelines start where the view places that planned work (with its waits for
//! data), the loads it will make count as "Load(w) found in p", and the engine calls again
//! once a device's planned work ends within half the horizon.
//!
//! The paper's components are parameters ([`PARAMS`]), so each can be ablated: the horizon
//! in time (`horizon_ms`) or in the regime's unit (`horizon_fetches`: mean block fetch
//! times), prefetching, FindPath over timelines or static paths, how arrivals tie, and
//! prediction. The defaults read the paper: FindPath (Algorithm 3), prefetching (the key
//! component on the workstation), prediction off (`gmb-predict` turns it on), and ties by
//! start. Algorithm 2 ties jobs whose arrivals are equal (`=`), and the text calls them jobs
//! "with the same fetching overhead": the overhead a job's data put on the device is how long
//! it waits for them, nothing when they arrive before the device is free, so `ties=start`
//! compares max(arrival, the device's end) for equality and the larger TExec wins among jobs
//! whose data are there in time. Two other readings are parameters, measured by the
//! `ablation` experiment: `ties=literal` (the arrival itself, equality as written) and
//! `ties=within` (overheads within `tie_share` of a mean block fetch time are "the same":
//! the reading that does not hang on float ties between blocks a few percent apart in bytes).
//!
//! The search is exact but pruned: a cheap lower bound on each job's data arrival orders the
//! jobs (for each datum not there: the least latency and seconds per byte of any way to the
//! device's memory, leaving once a channel out of the datum's memory is free on the
//! timelines, the fastest hop into the device's memory once a channel into it is free, and
//! the bytes moved on every medium each way must cross, such as the NIC of the node they
//! leave, once it is free; rays with only one way to the device's memory, their arrival
//! along it; each bound raised in steps as the job comes to the front: first the hop into
//! the device's memory every block not there pays, then the block from every memory it is
//! on or will be, then its rays), FindPath runs once per block per decision, rays with only
//! one way to the device's memory take it without a search (the search would find it), and
//! jobs whose bound exceeds the best arrival found are not searched. That changes the cost,
//! not the choice (a test checks the choices and the bounds against the plain search over
//! every job, on one node and on a cluster).
//!
//! The planner's pieces are shared with `gmb-predict`, which adds predicted jobs through
//! `Prediction`.

use crate::DeviceId;
use crate::dcg::MemoryId;
use crate::job::{BlockId, JobId, JobKind};
use crate::params::{Accepts, Param, Values};
use crate::scheduler::{Calls, DevicePlan, PendingJob, RayChunk, Reads, Scheduler, SchedulerView};
use crate::time::SimTime;

mod bounds;
mod fetch_unit;
mod order;
mod planner;
mod routes;
mod tables;

pub(crate) use planner::{Choice, Placed, Planner};
pub(crate) use tables::Tables;

/// The horizon k, in milliseconds after now.
const HORIZON: Param = Param {
    name: "horizon_ms",
    accepts: Accepts::Millis {
        min: 1e-3,
        max: 1e6,
    },
    default: "2",
    doc: "the horizon k in milliseconds: timelines are filled until now + k, and gmb asks to be called again once its first timeline ends within k/2",
};

/// The horizon k in units of the regime: mean block fetch times.
const HORIZON_FETCHES: Param = Param {
    name: "horizon_fetches",
    accepts: Accepts::Number { min: 0.0, max: 1e6 },
    default: "0",
    doc: "above 0: the horizon k is this many mean block fetch times (a block of the mean bytes from its disks to a device's memory over the fastest path, averaged over the devices), in place of horizon_ms",
};

/// Prefetching on or off.
const PREFETCH: Param = Param {
    name: "prefetch",
    accepts: Accepts::Switch,
    default: "on",
    doc: "on: a planned job's data leave as soon as their channel allows; off: only once it is its device's next job and the device is free",
};

/// Fetch paths over the timelines, or statically fastest.
const PATHS: Param = Param {
    name: "paths",
    accepts: Accepts::Choice(&["timeline", "static"]),
    default: "timeline",
    doc: "timeline: FindPath, Dijkstra over the channels' timelines; static: the path of least latency + bytes / bandwidth, ignoring queues",
};

/// How data arrivals tie in NextJob.
const TIES: Param = Param {
    name: "ties",
    accepts: Accepts::Choice(&["start", "literal", "within"]),
    default: "start",
    doc: "start: jobs compare by max(data arrival, the device's end), so all whose data are there in time tie and the larger TExec wins; literal: by the exact arrival; within: as start, and every job whose key is within tie_share mean block fetch times of the earliest ties",
};

/// How close arrivals tie under `ties=within`.
const TIE_SHARE: Param = Param {
    name: "tie_share",
    accepts: Accepts::Number {
        min: 0.0,
        max: 100.0,
    },
    default: "0.5",
    doc: "ties=within: jobs whose keys are within this share of a mean block fetch time of the earliest have the same fetching overhead, and the larger TExec wins among them",
};

/// gmb's parameters: the paper's components, each switchable for ablation (prediction is
/// `gmb-predict`, which takes the same).
pub const PARAMS: &[Param] = &[HORIZON, HORIZON_FETCHES, PREFETCH, PATHS, TIES, TIE_SHARE];

/// How FindPath routes data.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Paths {
    /// Dijkstra over the channels' timelines (Algorithm 3).
    Timeline,
    /// The statically fastest path, timed on the timelines.
    Static,
}

/// What NextJob compares first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Ties {
    /// max(data arrival, EndTime(p_d)): a job whose data are there before the device is free
    /// ties with one whose data are there already.
    Start,
    /// The data arrival itself (Algorithm 2 to the letter).
    Literal,
    /// As `Start`, and every job whose key is within this share of a mean block fetch time of
    /// the earliest key has the same fetching overhead.
    Within(f64),
}

/// How far ahead Schedule fills the timelines.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Horizon {
    /// k - now in seconds.
    Seconds(f64),
    /// k - now in mean block fetch times ([`fetch_unit::mean_block_fetch_s`]).
    Fetches(f64),
}

/// What a call of Schedule is set to do.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Settings {
    /// The horizon k - now.
    pub horizon: Horizon,
    /// Whether planned jobs' data leave ahead (prefetching).
    pub prefetch: bool,
    /// How data are routed.
    pub paths: Paths,
    /// What NextJob compares first.
    pub ties: Ties,
}

impl Settings {
    /// Returns the settings of `values` (of [`PARAMS`]).
    pub fn new(values: &Values) -> Self {
        let fetches = values.number("horizon_fetches");
        Self {
            horizon: if fetches > 0.0 {
                Horizon::Fetches(fetches)
            } else {
                Horizon::Seconds(values.number("horizon_ms") * 1e-3)
            },
            prefetch: values.switch("prefetch"),
            paths: match values.choice("paths") {
                "static" => Paths::Static,
                _ => Paths::Timeline,
            },
            ties: match values.choice("ties") {
                "literal" => Ties::Literal,
                "within" => Ties::Within(values.number("tie_share")),
                _ => Ties::Start,
            },
        }
    }

    /// Returns true when a call needs the mean block fetch time: a horizon or ties measured
    /// in it.
    pub fn needs_fetch_unit(&self) -> bool {
        matches!(self.horizon, Horizon::Fetches(_)) || matches!(self.ties, Ties::Within(_))
    }

    /// Returns k - now in seconds, for a mean block fetch of `fetch_s` (`None`: not known,
    /// and a horizon in fetches falls back to `horizon_ms`'s default).
    pub fn horizon_s(&self, fetch_s: Option<f64>) -> f64 {
        match (self.horizon, fetch_s) {
            (Horizon::Seconds(s), _) => s,
            (Horizon::Fetches(k), Some(f)) => k * f,
            (Horizon::Fetches(_), None) => Settings::default_horizon_s(),
        }
    }

    /// Returns the default horizon, in seconds.
    fn default_horizon_s() -> f64 {
        HORIZON.default.parse::<f64>().expect("a number") * 1e-3
    }

    /// Returns when the engine calls the policy: as a planner, from [`Settings::recall`]
    /// after every call; the lead here (half a horizon in seconds, or half the default one
    /// for a horizon in fetches) counts only before the first.
    pub fn calls(&self) -> Calls {
        Calls::Ahead {
            lead_s: self.horizon_s(None) / 2.0,
        }
    }

    /// Returns when to call again after a call whose first timeline ends at `first_end`
    /// (its predicted jobs' reservations included) and whose horizon was `horizon_s`: once
    /// it ends within half the horizon, so that a call adds about half a horizon of work to
    /// each device.
    pub fn recall(first_end: SimTime, horizon_s: f64) -> SimTime {
        SimTime::from_secs((first_end.secs() - horizon_s / 2.0).max(0.0))
    }
}

impl Default for Settings {
    fn default() -> Self {
        Self::new(&Values::new(PARAMS, &[]).expect("the defaults are accepted"))
    }
}

/// A job GMB may place: one that waits, or (gmb-predict) one that a placed job is expected to
/// produce.
#[derive(Clone, Debug)]
pub(crate) struct Candidate<'v> {
    /// RayIntersect or ShadowRayIntersect.
    pub kind: JobKind,
    /// The block it needs.
    pub block: BlockId,
    /// Its rays (predicted ones: the expected count).
    pub rays: u64,
    /// When it can start at the earliest: now for a waiting job; a predicted job's rays exist
    /// once the job that produces them ends.
    pub ready: SimTime,
    /// Where it comes from.
    pub origin: Origin<'v>,
    /// Where its rays lie (they can leave once it is `ready`).
    pub rays_from: RaysFrom<'v>,
}

impl<'v> Candidate<'v> {
    /// Returns the candidate of a job that waits.
    pub fn waiting(job: &'v PendingJob, now: SimTime) -> Self {
        Self {
            kind: job.kind,
            block: job.block,
            rays: job.rays,
            ready: now,
            origin: Origin::Waiting(job),
            rays_from: RaysFrom::Chunks(&job.chunks),
        }
    }
}

/// Where a candidate's rays lie ([`Candidate::rays_from`]).
#[derive(Clone, Copy, Debug)]
pub(crate) enum RaysFrom<'v> {
    /// A waiting job's chunks (a memory may hold several).
    Chunks(&'v [RayChunk]),
    /// A predicted job's rays: their bytes, on one memory.
    On(MemoryId, u64),
}

impl<'v> RaysFrom<'v> {
    /// Returns every transfer: its memory and bytes. For readers whose answer for a memory
    /// grows with the bytes (arrival along a given way, the bounds): the latest over all is
    /// then that of each memory's largest.
    pub(crate) fn iter(self) -> impl Iterator<Item = (MemoryId, u64)> + 'v {
        let (chunks, one) = self.parts();
        (chunks.iter().map(|c| (c.memory, c.bytes))).chain(one)
    }

    /// Returns, per memory, the bytes of its largest transfer from there, in the order the
    /// memories first come: the one that can hold the job back, for readers that choose a
    /// way by the bytes (a static path is the fastest for them: a smaller transfer's could
    /// be another, and land later).
    pub(crate) fn largest(self) -> impl Iterator<Item = (MemoryId, u64)> + 'v {
        let (chunks, one) = self.parts();
        let largest = (chunks.iter().enumerate()).filter_map(|(i, c)| {
            let on = |other: &RayChunk| other.memory == c.memory;
            if chunks[..i].iter().any(on) {
                return None;
            }
            let bytes = (chunks[i..].iter().filter(|l| on(l))).fold(0, |b, l| b.max(l.bytes));
            Some((c.memory, bytes))
        });
        largest.chain(one)
    }

    /// Returns the chunks, or the predicted job's one transfer.
    fn parts(self) -> (&'v [RayChunk], Option<(MemoryId, u64)>) {
        match self {
            RaysFrom::Chunks(chunks) => (chunks, None),
            RaysFrom::On(memory, bytes) => (&[], Some((memory, bytes))),
        }
    }
}

/// Where a candidate comes from.
#[derive(Clone, Debug)]
pub(crate) enum Origin<'v> {
    /// A pending job, or a planned one that has not started.
    Waiting(&'v PendingJob),
    /// Rays a placed job is expected to produce (on the memory of its device).
    Predicted {
        /// The job expected to produce them.
        source: JobId,
    },
}

/// Extra candidates and bookkeeping around Schedule; `gmb` has none.
pub(crate) trait Prediction<'v> {
    /// Told of each choice NextJob made among `candidates` on `device`, before the chosen
    /// candidate is placed; [`Planner::tied`] names the candidates tied with it.
    fn chose(
        &mut self,
        _planner: &Planner<'v>,
        _device: DeviceId,
        _candidates: &[Candidate<'v>],
        _choice: &Choice,
    ) {
    }

    /// Told of each placed candidate; returns the jobs it is expected to produce.
    fn placed(
        &mut self,
        _candidate: &Candidate<'v>,
        _device: DeviceId,
        _placed: Placed,
    ) -> Vec<Candidate<'v>> {
        Vec::new()
    }
}

/// No prediction.
struct NoPrediction;

impl Prediction<'_> for NoPrediction {}

/// Returns the jobs that wait for a device (pending: planned ones keep their place), oldest
/// first.
pub(crate) fn waiting<'v>(view: &'v SchedulerView<'v>) -> Vec<Candidate<'v>> {
    let mut jobs: Vec<&PendingJob> = view.pending.iter().collect();
    // Unstable is the same order: no two jobs share an id.
    jobs.sort_unstable_by_key(|j| (j.created, j.id));
    jobs.into_iter()
        .map(|job| Candidate::waiting(job, view.now))
        .collect()
}

/// Schedule (Algorithm 1) over `candidates`, with `prediction`'s extra candidates; `tables`
/// are kept from call to call (the graph does not change; the arrival rows that still hold
/// and the rooms are reused).
pub(crate) fn schedule<'v>(
    view: &'v SchedulerView<'v>,
    mut candidates: Vec<Candidate<'v>>,
    prediction: &mut impl Prediction<'v>,
    tables: &mut Tables,
    settings: &Settings,
) -> (Vec<DevicePlan>, SimTime) {
    let mut planner = Planner::new(view, &candidates, std::mem::take(tables), settings);
    while !candidates.is_empty() {
        let Some(device) = planner.next_device() else {
            break;
        };
        let Some(choice) = planner.next_job(device, &candidates) else {
            break;
        };
        prediction.chose(&planner, device, &candidates, &choice);
        let chosen = candidates.remove(choice.index);
        let placed = planner.place(device, &chosen, choice.fetch);
        let predicted = prediction.placed(&chosen, device, placed);
        planner.consider(&predicted);
        candidates.extend(predicted);
    }
    let recall = planner.recall();
    let (plans, kept) = planner.into_plans();
    *tables = kept;
    (plans, recall)
}

/// The gmb policy. The engine keeps its schedules; it keeps only its search tables and when
/// it asked to be called again.
#[derive(Clone, Debug, Default)]
pub struct Gmb {
    tables: Tables,
    settings: Settings,
    recall: Option<SimTime>,
}

impl Gmb {
    /// Returns gmb set by `values` (of [`PARAMS`]).
    pub fn new(values: &Values) -> Self {
        Self {
            tables: Tables::default(),
            settings: Settings::new(values),
            recall: None,
        }
    }
}

impl Scheduler for Gmb {
    fn calls(&self) -> Calls {
        self.settings.calls()
    }

    fn reads(&self) -> Reads {
        Reads::PLANNED
    }

    fn recall_at(&self) -> Option<SimTime> {
        self.recall
    }

    fn schedule(&mut self, view: &SchedulerView) -> Vec<DevicePlan> {
        let (plans, recall) = schedule(
            view,
            waiting(view),
            &mut NoPrediction,
            &mut self.tables,
            &self.settings,
        );
        self.recall = Some(recall);
        plans
    }
}

/// Returns the mean bytes per ray of a job's chunks (what a predicted ray weighs).
pub(crate) fn bytes_per_ray(chunks: &[RayChunk]) -> f64 {
    let rays: u64 = chunks.iter().map(|c| c.rays).sum();
    let bytes: u64 = chunks.iter().map(|c| c.bytes).sum();
    bytes as f64 / rays.max(1) as f64
}

#[cfg(test)]
mod tests;
