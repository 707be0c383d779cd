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
pub const POLICIES: &[PolicyEntry] = &[PolicyEntry {
    name: "work-queue",
    description: "one global FIFO; an idle device takes the oldest job; data fetched on demand over the statically fastest path",
    build: || Box::new(policies::work_queue::WorkQueue),
}];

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
