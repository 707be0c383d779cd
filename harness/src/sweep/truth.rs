//! Runs set against their truths: what a shortcut (a ray weight, a similar frame) costs in
//! accuracy. A shortcut's run is paired with the run it stands for, the same configuration
//! and policy done the long way; the derived tables ([`super::weights`],
//! [`super::similarity`]) read the pairs.
//!
//! A configuration is every parameter but those a table names as not making one (the policy,
//! the shortcut's factor, what the factor changes).

use super::record::{PARAMETERS, RunRecord};

/// The policy every policy's figure is set against.
pub const REFERENCE_POLICY: &str = "budge2009";

/// A successful run, keyed for pairing.
pub struct Keyed<'a> {
    /// Its record.
    pub record: &'a RunRecord,
    /// Its configuration: every parameter that makes one, as text.
    pub configuration: Vec<String>,
    /// The shortcut's factor (1: none).
    pub factor: u64,
    /// The figure the pairs compare (frame time, or throughput).
    pub figure: f64,
    /// Its wall seconds.
    pub wall_s: f64,
}

impl<'a> Keyed<'a> {
    /// Returns the run keyed by the parameters not in `not_configuration`, if it succeeded.
    pub fn of(
        record: &'a RunRecord,
        not_configuration: &[&str],
        factor: u64,
        figure: f64,
    ) -> Option<Self> {
        let summary = record.summary.as_ref()?;
        let configuration = PARAMETERS
            .iter()
            .filter(|c| !not_configuration.contains(&c.name))
            .map(|c| c.cell(record).text())
            .collect();
        Some(Self {
            record,
            configuration,
            factor,
            figure,
            wall_s: summary.wall_s,
        })
    }

    /// Returns true when `other` is of the same configuration and policy.
    pub fn alike(&self, other: &Keyed) -> bool {
        other.configuration == self.configuration && other.record.scheduler == self.record.scheduler
    }
}

/// A shortcut's run and its truth.
pub struct Pair<'a> {
    /// The shortcut's run.
    pub scaled: &'a Keyed<'a>,
    /// The run it stands for.
    pub truth: &'a Keyed<'a>,
}

impl Pair<'_> {
    /// Returns whether the other pair is of the same configuration and factor.
    pub fn beside(&self, other: &Pair) -> bool {
        other.scaled.configuration == self.scaled.configuration
            && other.scaled.factor == self.scaled.factor
    }

    /// Returns the shortcut's figure and the truth's over the reference policy's among
    /// `beside` (the pairs of the same configuration and factor), and the error of the
    /// first against the second; `None` without a reference run.
    pub fn ratios(&self, beside: &[&Pair]) -> Option<(f64, f64, f64)> {
        let r = beside
            .iter()
            .find(|q| q.scaled.record.scheduler == REFERENCE_POLICY)?;
        let scaled = self.scaled.figure / r.scaled.figure;
        let truth = self.truth.figure / r.truth.figure;
        Some((scaled, truth, error(scaled, truth)))
    }

    /// Returns the shortcut run's `column` over its truth's (`None` where either lacks it or
    /// the truth's is zero).
    pub fn over_truth(&self, column: &str) -> Option<f64> {
        let (s, t) = (
            self.scaled.record.number(column),
            self.truth.record.number(column),
        );
        s.zip(t.filter(|&t| t > 0.0)).map(|(s, t)| s / t)
    }

    /// Returns the cells every table of a shortcut against its truth opens with: the two
    /// figures and their error, the two ratios over the reference policy's and their error,
    /// the pairs swapped among the pairs of `pairs` beside this one, and whether none is.
    pub fn compared_cells(&self, pairs: &[Pair]) -> Vec<String> {
        let beside: Vec<&Pair> = pairs.iter().filter(|q| self.beside(q)).collect();
        let ratios = self.ratios(&beside);
        let swapped = swapped_pairs(&beside);
        let ratio = |pick: fn((f64, f64, f64)) -> f64| text(ratios.map(pick));
        vec![
            self.scaled.figure.to_string(),
            self.truth.figure.to_string(),
            error(self.scaled.figure, self.truth.figure).to_string(),
            ratio(|r| r.0),
            ratio(|r| r.1),
            ratio(|r| r.2),
            swapped.to_string(),
            u8::from(swapped == 0).to_string(),
        ]
    }

    /// Returns the cells of the shortcut run's jobs and disk bytes over its truth's.
    pub fn over_truth_cells(&self) -> [String; 2] {
        [
            text(self.over_truth("jobs")),
            text(self.over_truth("disk_bytes")),
        ]
    }

    /// Returns the cells of the two runs' wall seconds and the truth's over the shortcut's.
    pub fn wall_cells(&self) -> [String; 3] {
        let (scaled, truth) = (self.scaled.wall_s, self.truth.wall_s);
        [
            scaled.to_string(),
            truth.to_string(),
            (truth / scaled).to_string(),
        ]
    }
}

/// Returns a cell of `x`: empty where it is `None`.
pub fn text(x: Option<f64>) -> String {
    x.map(|x| x.to_string()).unwrap_or_default()
}

/// Returns the pairs of `keyed` runs: each run that `wanted` picks, with the first run that
/// `is_truth` says it stands for, in the runs' order.
pub fn pairs<'a>(
    keyed: &'a [Keyed<'a>],
    wanted: impl Fn(&Keyed) -> bool,
    is_truth: impl Fn(&Keyed, &Keyed) -> bool,
) -> Vec<Pair<'a>> {
    keyed
        .iter()
        .filter(|s| wanted(s))
        .filter_map(|s| {
            let truth = keyed.iter().find(|t| is_truth(s, t))?;
            Some(Pair { scaled: s, truth })
        })
        .collect()
}

/// Returns |a - b| / b.
pub fn error(a: f64, b: f64) -> f64 {
    (a - b).abs() / b
}

/// Returns how many pairs of policies are strictly ordered one way by the figure under the
/// shortcut and strictly the other way in the truth.
pub fn swapped_pairs(pairs: &[&Pair]) -> usize {
    let mut swapped = 0;
    for (i, p) in pairs.iter().enumerate() {
        for q in &pairs[i + 1..] {
            let scaled = p.scaled.figure - q.scaled.figure;
            let truth = p.truth.figure - q.truth.figure;
            swapped += usize::from(scaled * truth < 0.0);
        }
    }
    swapped
}
