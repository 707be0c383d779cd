//! The one registry of policies: name, one-line description, parameters, constructor. A
//! policy registered here is runnable by name, with its parameters set as `name(key=value,
//! ...)`, and goes through the conformance suite with no other change.

use crate::params::{self, Figure, Param, Values};
use crate::policies;
use crate::scheduler::Scheduler;

/// A registered policy.
pub struct PolicyEntry {
    /// The name the command line and experiment files use.
    pub name: &'static str,
    /// One line saying what it does.
    pub description: &'static str,
    /// Its parameters (none for most).
    pub params: &'static [Param],
    /// Settings besides the defaults that the conformance suite also runs, as `key=value, ...`.
    pub tested: &'static [&'static str],
    /// The figures it reports of itself (none for most): each declared here, with a line.
    pub figures: &'static [Figure],
    /// Builds a fresh instance for one run, set by its parameters' values.
    pub build: fn(&Values) -> Box<dyn Scheduler>,
}

/// Every policy, in the order `harness list` shows them.
pub const POLICIES: &[PolicyEntry] = &[
    PolicyEntry {
        name: "work-queue",
        description: "one global FIFO; an idle device takes the oldest job; data fetched on demand over the statically fastest path",
        params: &[],
        tested: &[],
        figures: &[],
        build: |_| Box::new(policies::work_queue::WorkQueue),
    },
    PolicyEntry {
        name: "greedy-locality",
        description: "an idle device takes the job whose block it holds, most rays first, else the largest; fetch on demand",
        params: &[],
        tested: &[],
        figures: &[],
        build: |_| Box::new(policies::greedy_locality::GreedyLocality),
    },
    PolicyEntry {
        name: "budge2009",
        description: "Budge et al. 2009: priority from queue size and residency, GPUs wait for batches that pay their launch, next job's data prefetched",
        params: policies::budge2009::PARAMS,
        tested: &["launch_share=1", "resident_weight=1, depth=4"],
        figures: &[],
        build: |values| Box::new(policies::budge2009::Budge2009::new(values)),
    },
    PolicyEntry {
        name: "gmb",
        description: "Son and Yoon 2017, Algorithms 1-3: timelines to a horizon, the job whose data arrive soonest, Dijkstra fetch paths over channel timelines",
        params: policies::gmb::PARAMS,
        tested: &[
            "horizon_ms=0.05",
            "prefetch=off",
            "paths=static",
            "ties=literal",
            "ties=within",
            "ties=within, tie_share=0.05, horizon_fetches=2",
            "horizon_fetches=0.5",
        ],
        figures: &[],
        build: |values| Box::new(policies::gmb::Gmb::new(values)),
    },
    PolicyEntry {
        name: "gmb-predict",
        description: "gmb plus job prediction: queues predicted from per-block outflow averages, their blocks prefetched ahead of time",
        params: policies::gmb::PARAMS,
        tested: &[
            "horizon_ms=20",
            "prefetch=off, ties=literal",
            "horizon_ms=20, paths=static",
            "ties=within, horizon_fetches=1",
        ],
        figures: policies::gmb_predict::FIGURES,
        build: |values| Box::new(policies::gmb_predict::GmbPredict::new(values)),
    },
    PolicyEntry {
        name: "dmda",
        description: "StarPU's dmda: each job, oldest first, to the device of least expected end (availability + transfers + execution)",
        params: &[],
        tested: &[],
        figures: &[],
        build: |_| Box::new(policies::dmda::Dmda),
    },
];

/// A policy as a run names it, read and checked once: its text, its registry entry and its
/// parameters' values. Two specs are equal when their texts are.
#[derive(Clone)]
pub struct PolicySpec {
    text: String,
    entry: &'static PolicyEntry,
    values: Values,
}

impl PolicySpec {
    /// Reads `name` or `name(key=value, ...)`, or returns the error that names what is wrong:
    /// an unknown name (listing the known ones), a parameter it does not have (listing its
    /// own), or a value it does not accept (saying what it accepts).
    pub fn parse(text: &str) -> Result<Self, String> {
        let (entry, values) = resolve(text)?;
        Ok(Self {
            text: text.to_owned(),
            entry,
            values,
        })
    }

    /// Returns the text as given.
    pub fn text(&self) -> &str {
        &self.text
    }

    /// Returns its registry entry: name, parameters, figures.
    pub fn entry(&self) -> &'static PolicyEntry {
        self.entry
    }

    /// Returns its parameters' values (the defaults for those not given).
    pub fn values(&self) -> &Values {
        &self.values
    }

    /// Returns a new instance for one run, with every time parameter multiplied by
    /// `time_scale` (1: as given): the policy of a similar frame, whose clock runs
    /// `time_scale` times the frame it stands for.
    pub fn build(&self, time_scale: f64) -> Box<dyn Scheduler> {
        (self.entry.build)(&self.values.clone().times_scaled(time_scale))
    }
}

impl std::fmt::Debug for PolicySpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "PolicySpec({:?})", self.text)
    }
}

/// A spec shows as its text.
impl std::fmt::Display for PolicySpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.text)
    }
}

impl PartialEq for PolicySpec {
    fn eq(&self, other: &Self) -> bool {
        self.text == other.text
    }
}

/// Returns a new instance of the policy `text` names, `name` or `name(key=value, ...)`, or
/// the error [`PolicySpec::parse`] names.
pub fn build(text: &str) -> Result<Box<dyn Scheduler>, String> {
    Ok(PolicySpec::parse(text)?.build(1.0))
}

/// Returns a new instance of the policy `text` names, as [`build`] does, with every time
/// parameter multiplied by `time_scale` ([`PolicySpec::build`]).
pub fn build_scaled(text: &str, time_scale: f64) -> Result<Box<dyn Scheduler>, String> {
    Ok(PolicySpec::parse(text)?.build(time_scale))
}

/// Returns the registered policy `text` names and its parameters' values.
pub fn resolve(text: &str) -> Result<(&'static PolicyEntry, Values), String> {
    let (name, given) = params::split(text).map_err(|e| format!("scheduler {e}"))?;
    let entry = POLICIES.iter().find(|p| p.name == name).ok_or_else(|| {
        format!(
            "unknown scheduler `{name}`; known schedulers: {}",
            POLICIES
                .iter()
                .map(|p| p.name)
                .collect::<Vec<_>>()
                .join(", ")
        )
    })?;
    let values =
        Values::new(entry.params, &given).map_err(|e| format!("scheduler `{text}`: {e}"))?;
    Ok((entry, values))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_policy_builds_at_its_defaults_and_at_each_tested_setting() {
        for entry in POLICIES {
            assert!(build(entry.name).is_ok(), "{}", entry.name);
            for setting in entry.tested {
                let text = format!("{}({setting})", entry.name);
                assert!(build(&text).is_ok(), "{text}");
            }
            for param in entry.params {
                assert!(!param.doc.is_empty() && !param.default.is_empty());
            }
        }
    }

    #[test]
    fn a_bad_scheduler_text_is_named() {
        let error = |text: &str| build(text).err().unwrap();
        assert!(error("fifo").contains("known schedulers: work-queue"));
        assert!(error("gmb(horizon=2)").contains("`horizon` is not one of horizon_ms"));
        assert!(error("budge2009(launch_share=0)").contains("a number from"));
        assert!(error("work-queue(x=1)").contains("no parameters"));
        assert!(error("gmb(horizon_ms=2").contains("closed by"));
    }
}
