//! The one registry of policies: name, one-line description, constructor. A policy registered
//! here is runnable by name and goes through the conformance suite with no other change.

use crate::policies;
use crate::scheduler::Scheduler;

/// A registered policy.
pub struct PolicyEntry {
    /// The name the command line and experiment files use.
    pub name: &'static str,
    /// One line saying what it does.
    pub description: &'static str,
    /// Builds a fresh instance for one run.
    pub build: fn() -> Box<dyn Scheduler>,
}

/// Every policy, in the order `harness list` shows them.
pub const POLICIES: &[PolicyEntry] = &[
    PolicyEntry {
        name: "work-queue",
        description: "one global FIFO; an idle device takes the oldest job; data fetched on demand over the statically fastest path",
        build: || Box::new(policies::work_queue::WorkQueue),
    },
    PolicyEntry {
        name: "greedy-locality",
        description: "an idle device takes the job whose block it holds, most rays first, else the largest; fetch on demand",
        build: || Box::new(policies::greedy_locality::GreedyLocality),
    },
    PolicyEntry {
        name: "budge2009",
        description: "Budge et al. 2009: priority from queue size and residency, GPUs wait for batches that pay their launch, next job's data prefetched",
        build: || Box::new(policies::budge2009::Budge2009),
    },
    PolicyEntry {
        name: "gmb",
        description: "Son and Yoon 2017, Algorithms 1-3: timelines to a horizon, the job whose data arrive soonest, Dijkstra fetch paths over channel timelines",
        build: || Box::new(policies::gmb::Gmb::default()),
    },
    PolicyEntry {
        name: "gmb-predict",
        description: "gmb plus job prediction: queues predicted from per-block outflow averages, their blocks prefetched ahead of time",
        build: || Box::new(policies::gmb_predict::GmbPredict::default()),
    },
    PolicyEntry {
        name: "dmda",
        description: "StarPU's dmda: each job, oldest first, to the device of least expected end (availability + transfers + execution)",
        build: || Box::new(policies::dmda::Dmda),
    },
];

/// Returns a new instance of the named policy, or an error that lists the known names.
pub fn build(name: &str) -> Result<Box<dyn Scheduler>, String> {
    POLICIES
        .iter()
        .find(|p| p.name == name)
        .map(|p| (p.build)())
        .ok_or_else(|| {
            format!(
                "unknown scheduler `{name}`; known schedulers: {}",
                POLICIES
                    .iter()
                    .map(|p| p.name)
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
}
