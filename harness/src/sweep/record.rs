//! One tidy CSV row per run, and its columns, each declared once: [`PARAMETERS`] (what ran)
//! and [`MEASURES`] (what it measured), every column with its unit in its name, a line saying
//! what it holds and how to read it off the run (declared in `columns`). The runs' CSV, the parameter columns detail
//! tables repeat and the columns plots may name all come from these two tables.
//!
//! After the measures come the figures the runs' policies report (`Scheduler::figures`), each
//! a column `figure.<name>`: the CSV has the union of its runs' figures, sorted by name, and a
//! run without one of them leaves it empty.
//!
//! Wall-clock columns end in `wall_s`; in simulated rows every other column is the same when
//! an experiment is rerun with the same seeds. Live rows (`mode` = `live`) measure this
//! machine: their times change from run to run, their image hash does not.

use std::collections::BTreeSet;
use std::ops::Deref;

use schedulers::params::Shown;
use schedulers::registry::PolicySpec;

use super::cell::Cell;
pub use super::columns::{Column, MEASURES, PARAMETERS, Read};
use super::grid::RunSpec;
use crate::run::RunSummary;

/// One run of a sweep: what ran, and what it gave.
#[derive(Clone, Debug)]
pub struct RunRecord {
    /// The experiment's name.
    pub experiment: String,
    /// The run's parameters.
    pub spec: RunSpec,
    /// `ok`, or why the run failed.
    pub status: String,
    /// The run's summary, if it succeeded.
    pub summary: Option<RunSummary>,
    /// RMSE of the image against the experiment's reference (none without one).
    pub rmse: Option<f64>,
}

/// A record reads as its run's parameters (`record.scheduler`).
impl Deref for RunRecord {
    type Target = RunSpec;

    fn deref(&self) -> &RunSpec {
        &self.spec
    }
}

/// What a figure's column name starts with: `figure.<name>`.
pub const FIGURE: &str = "figure.";

/// What a policy parameter's column name starts with: `param.<name>`.
pub const PARAM: &str = "param.";

/// Returns the runs' columns: the parameters, the measures, a column for each of `figures`
/// (the figures' names), sorted by name, each once, then one for each of `params` (the
/// parameters of the runs' policies) likewise.
pub fn columns<'a, 'b>(
    figures: impl IntoIterator<Item = &'a str>,
    params: impl IntoIterator<Item = &'b str>,
) -> Vec<String> {
    let figures: BTreeSet<&str> = figures.into_iter().collect();
    let params: BTreeSet<&str> = params.into_iter().collect();
    PARAMETERS
        .iter()
        .chain(&MEASURES)
        .map(|c| c.name.to_owned())
        .chain(figures.into_iter().map(|f| format!("{FIGURE}{f}")))
        .chain(params.into_iter().map(|p| format!("{PARAM}{p}")))
        .collect()
}

/// Returns the CSV header of these runs: [`columns`] with the figures any of them reported
/// and the parameters of their policies.
pub fn header(records: &[RunRecord]) -> Vec<String> {
    columns(
        records.iter().flat_map(RunRecord::figures),
        records.iter().flat_map(RunRecord::params),
    )
}

/// Returns the names of the parameters the policy of scheduler text `text` declares (none
/// for a text that names no policy).
pub fn params_of(text: &str) -> impl Iterator<Item = &'static str> + use<> {
    PolicySpec::parse(text)
        .ok()
        .into_iter()
        .flat_map(|spec| spec.entry().params.iter().map(|p| p.name))
}

impl RunRecord {
    /// Returns the row of a run: its parameters, and its summary (with the image's RMSE
    /// against a reference, where there is one) or why it failed.
    pub fn new(
        experiment: &str,
        spec: &RunSpec,
        outcome: Result<&RunSummary, String>,
        rmse: Option<f64>,
    ) -> Self {
        let (status, summary) = match outcome {
            Ok(summary) => ("ok".to_owned(), Some(summary.clone())),
            Err(why) => (why, None),
        };
        Self {
            experiment: experiment.into(),
            spec: spec.clone(),
            status,
            summary,
            rmse,
        }
    }

    /// Returns the names of the figures the run's policy reported.
    pub fn figures(&self) -> impl Iterator<Item = &str> {
        self.summary
            .iter()
            .flat_map(|s| s.figures.keys().map(String::as_str))
    }

    /// Returns the names of the parameters the run's policy declares.
    pub fn params(&self) -> impl Iterator<Item = &'static str> + use<> {
        params_of(&self.scheduler)
    }

    /// Returns a column's value (empty for a figure the run's policy did not report, or a
    /// parameter it does not have), or `None` for an unknown column.
    pub fn cell(&self, column: &str) -> Option<Cell> {
        if let Some(name) = column.strip_prefix(PARAM) {
            let shown = PolicySpec::parse(&self.scheduler)
                .ok()
                .and_then(|spec| spec.values().shown(name));
            return Some(match shown {
                Some(Shown::Number(x)) => Cell::Real(x),
                Some(Shown::Count(n)) => Cell::Count(n),
                Some(Shown::Word(word)) => Cell::Text(word.to_owned()),
                None => Cell::Empty,
            });
        }
        if let Some(figure) = column.strip_prefix(FIGURE) {
            let summary = self.summary.as_ref();
            return Some(summary.and_then(|s| s.figures.get(figure).copied()).into());
        }
        let declared = PARAMETERS.iter().chain(&MEASURES);
        declared
            .into_iter()
            .find(|c| c.name == column)
            .map(|c| c.cell(self))
    }

    /// Returns a column's value as text (empty when absent), or `None` for an unknown column.
    pub fn text(&self, column: &str) -> Option<String> {
        self.cell(column).map(|c| c.text())
    }

    /// Returns a column's value as a number, if it is one.
    pub fn number(&self, column: &str) -> Option<f64> {
        self.cell(column)?.number()
    }

    /// Returns the record's CSV row under `header`.
    pub fn row(&self, header: &[String]) -> Vec<String> {
        header
            .iter()
            .map(|c| self.text(c).unwrap_or_default())
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mode::Mode;
    use crate::tracer::shading::RenderSettings;

    /// Returns a run's parameters: the Cornell box on the serial platform.
    fn spec() -> RunSpec {
        RunSpec {
            scene: "cornell".into(),
            platform: "serial".into(),
            composition: "all".into(),
            scheduler: "work-queue".into(),
            settings: RenderSettings {
                width: 4,
                height: 4,
                spp: 1,
                max_depth: 2,
                seed: 1,
            },
            blocks: 2,
            gpu_memory_blocks: Some(2.5),
            main_memory_blocks: None,
            lan_mb_s: None,
            noise: 0.0,
            faults: None,
            pages: false,
            progressive: false,
            mode: Mode::Simulate,
            paper_frame: None,
            knobs: Default::default(),
        }
    }

    #[test]
    fn a_failed_run_has_its_parameters_and_its_status_only() {
        let spec = spec();
        let record = RunRecord::new("test", &spec, Err("failed".into()), None);
        let header = header(std::slice::from_ref(&record));
        assert_eq!(
            header.len(),
            PARAMETERS.len() + MEASURES.len(),
            "no figures"
        );
        assert_eq!(header[PARAMETERS.len() - 1], "mode");
        assert_eq!(header[PARAMETERS.len()], "status");
        assert_eq!(record.text("status").as_deref(), Some("failed"));
        assert_eq!(record.text("frame_time_s").as_deref(), Some(""));
        assert_eq!(record.text("gpu_memory_blocks").as_deref(), Some("2.5"));
        assert_eq!(record.text("pages").as_deref(), Some("false"));
        assert_eq!(record.number("depth"), Some(2.0));
        assert_eq!(record.text("figure.anything").as_deref(), Some(""));
        assert_eq!(record.text("no-such-column"), None);
        let names: BTreeSet<&str> = header.iter().map(String::as_str).collect();
        assert_eq!(names.len(), header.len(), "every column once");
    }

    #[test]
    fn figure_and_parameter_columns_follow_the_measures_sorted_and_once() {
        let columns = columns(["b", "a", "b"], ["y", "x"]);
        let declared = PARAMETERS.len() + MEASURES.len();
        assert_eq!(columns[declared - 1], "scheduler_calls");
        assert_eq!(
            columns[declared..],
            ["figure.a", "figure.b", "param.x", "param.y"]
        );
    }

    #[test]
    fn a_parameter_column_holds_the_policy_s_value_as_set_or_its_default() {
        let spec = |scheduler: &str| RunSpec {
            scheduler: scheduler.into(),
            ..spec()
        };
        let record = |s: &str| RunRecord::new("test", &spec(s), Err("failed".into()), None);
        let set = record("gmb(horizon_ms=20, ties=within)");
        assert_eq!(set.number("param.horizon_ms"), Some(20.0));
        assert_eq!(set.text("param.ties").as_deref(), Some("within"));
        assert_eq!(record("gmb").number("param.horizon_ms"), Some(2.0));
        assert_eq!(
            record("work-queue").text("param.horizon_ms").as_deref(),
            Some("")
        );
        let header = header(&[set, record("budge2009")]);
        assert!(header.contains(&"param.launch_share".to_owned()));
        assert!(header.contains(&"param.tie_share".to_owned()));
    }
}
