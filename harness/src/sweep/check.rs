//! The checks of an experiment against its expanded grid: the detail tables it names, the
//! columns its plots name (a detail table's, or the runs': the declared columns and the
//! figures its grid's policies report), and the values its plots' filters pick, so that no
//! plot comes out empty for a typo. [`load`] reads an experiment and checks it before any run.

use std::collections::BTreeSet;

use super::grid;
use super::map;
use super::record::{self, PARAMETERS, RunRecord};
use crate::error::HarnessError;
use crate::schema::experiment::bad;
use crate::schema::{Claim, Experiment, PlotSpec, TableKind};

/// Loads a shipped experiment by name, or an experiment file, and checks it against its grid.
pub fn load(name: &str) -> Result<Experiment, HarnessError> {
    let experiment = Experiment::load(name)?;
    check(&experiment, name)?;
    Ok(experiment)
}

/// Checks the experiment's tables, its plots' columns and their filters' values; `source`
/// names it in errors.
pub fn check(experiment: &Experiment, source: &str) -> Result<(), HarnessError> {
    for (i, table) in experiment.tables.iter().enumerate() {
        if TableKind::parse(table).is_none() {
            let known: Vec<&str> = TableKind::ALL.iter().map(|k| k.name()).collect();
            return Err(bad(
                source,
                format!(
                    "field `tables[{i}]`: unknown table `{table}`; tables: {}",
                    known.join(", ")
                ),
            ));
        }
    }
    let runs: Vec<RunRecord> = grid::runs(experiment)?
        .iter()
        .map(|spec| RunRecord::new(&experiment.name, spec, Err(String::new()), None))
        .collect();
    if let Some(map) = &experiment.map {
        map::check_columns(map)
            .map_err(|(f, message)| bad(source, format!("field `map.{f}`: {message}")))?;
    }
    let params: BTreeSet<&str> = runs.iter().flat_map(RunRecord::params).collect();
    let run_columns = record::columns(figures(&runs).iter().copied(), params.iter().copied());
    for (i, plot) in experiment.plots.iter().enumerate() {
        let field =
            |f: &str, message: String| bad(source, format!("field `plot[{i}].{f}`: {message}"));
        let columns: Vec<&str> = if plot.table == "runs" {
            run_columns.iter().map(String::as_str).collect()
        } else {
            match TableKind::parse(&plot.table) {
                Some(kind) if experiment.tables.contains(&plot.table) => kind.columns(),
                _ => return Err(field("table", not_a_table(&plot.table, experiment))),
            }
        };
        check_columns(plot, &columns).map_err(|(what, message)| field(what, message))?;
        check_filters(plot, &runs).map_err(|message| field("where", message))?;
        if plot.table == "runs" {
            check_parameter_x(plot, &runs).map_err(|message| field("x", message))?;
        }
    }
    for (i, claim) in experiment.report.claims.iter().enumerate() {
        // A figure is a column only of the grids whose policies report it.
        let missing = claim.columns.iter().find(|c| {
            claim.table == "runs" && c.starts_with(record::FIGURE) && !run_columns.contains(c)
        });
        let claim_field = |f: &str, message: String| {
            bad(source, format!("field `report.claim[{i}].{f}`: {message}"))
        };
        if let Some(column) = missing {
            let message = format!("no policy of the grid reports `{column}`");
            return Err(claim_field("columns", message));
        }
        let known = claim_columns(claim, experiment).map_err(|m| claim_field("table", m))?;
        claim
            .unknown_column(&known)
            .map_err(|(f, message)| claim_field(f, message))?;
    }
    if let Some(map) = &experiment.map {
        let policies: BTreeSet<&str> = runs.iter().map(|r| r.scheduler.as_str()).collect();
        if let Some(missing) = map.pair.iter().find(|p| !policies.contains(p.as_str())) {
            return Err(bad(
                source,
                format!("field `map.pair`: no grid runs `{missing}`"),
            ));
        }
    }
    Ok(())
}

/// Returns the columns of the table a claim reads: a run's (with the figures and parameters
/// of any registered policy), the map's points table's, or a detail table's the experiment
/// writes; or why its table is none of them.
fn claim_columns(claim: &Claim, experiment: &Experiment) -> Result<Vec<String>, String> {
    if claim.table == "runs" {
        let policies = schedulers::registry::POLICIES.iter();
        let figures = policies
            .clone()
            .flat_map(|p| p.figures.iter().map(|f| f.name));
        let params = policies.flat_map(|p| p.params.iter().map(|p| p.name));
        return Ok(record::columns(figures, params));
    }
    if claim.table == map::TABLE {
        return match &experiment.map {
            Some(map) => Ok(map::point_columns(map)),
            None => Err(format!("`{}` needs a [map]", map::TABLE)),
        };
    }
    match TableKind::parse(&claim.table) {
        None => {
            let kinds: Vec<&str> = TableKind::ALL.iter().map(|k| k.name()).collect();
            Err(format!(
                "`{}` is not `runs`, `{}` or a table ({})",
                claim.table,
                map::TABLE,
                kinds.join(", ")
            ))
        }
        Some(_) if !experiment.tables.contains(&claim.table) => {
            Err(not_a_table(&claim.table, experiment))
        }
        Some(kind) => Ok(kind.columns().into_iter().map(str::to_owned).collect()),
    }
}

/// Returns why `table` is not one the experiment's rows can be read from.
fn not_a_table(table: &str, experiment: &Experiment) -> String {
    format!(
        "`{table}` is not `runs` or a table of `tables` ({})",
        experiment.tables.join(", ")
    )
}

/// Returns the names of the figures the runs' policies declare.
fn figures(runs: &[RunRecord]) -> BTreeSet<&'static str> {
    let policies: BTreeSet<&str> = runs.iter().map(|r| r.scheduler.as_str()).collect();
    policies
        .into_iter()
        .filter_map(|text| schedulers::registry::PolicySpec::parse(text).ok())
        .flat_map(|spec| spec.entry().figures.iter().map(|f| f.name))
        .collect()
}

/// Checks that a plot whose x is a policy's parameter draws only rows whose policy has it
/// (a line through policies that do not share the parameter would join unrelated points);
/// returns the message otherwise.
fn check_parameter_x(plot: &PlotSpec, runs: &[RunRecord]) -> Result<(), String> {
    let Some(name) = plot.x.strip_prefix(record::PARAM) else {
        return Ok(());
    };
    let drawn = runs.iter().filter(|r| {
        plot.filter.iter().all(|(column, value)| {
            r.text(column)
                .is_none_or(|v| v == *value || !PARAMETERS.iter().any(|c| c.name == column))
        })
    });
    let lacking: BTreeSet<&str> = drawn
        .filter(|r| !r.params().any(|p| p == name))
        .map(|r| r.scheduler.as_str())
        .collect();
    if lacking.is_empty() {
        return Ok(());
    }
    Err(format!(
        "x = `{}`: {} have no parameter `{name}`; plot only policies that do (a `where` on \
         `scheduler`, or a grid of those policies)",
        plot.x,
        lacking.into_iter().collect::<Vec<_>>().join(", ")
    ))
}

/// Checks that every column the plot names is one of `columns`; returns the field and the
/// message otherwise.
fn check_columns(plot: &PlotSpec, columns: &[&str]) -> Result<(), (&'static str, String)> {
    let named = [("x", &plot.x), ("y", &plot.y), ("series", &plot.series)];
    let filtered = plot.filter.keys().map(|c| ("where", c));
    for (what, column) in named.into_iter().chain(filtered) {
        if !columns.contains(&column.as_str()) {
            return Err((
                what,
                format!(
                    "unknown column `{column}` of table `{}`; its columns: {}",
                    plot.table,
                    columns.join(", ")
                ),
            ));
        }
    }
    Ok(())
}

/// Checks that every `where` of the plot on a parameter column names a value some run has
/// (values are matched as the CSV writes them: `2.0`, not `2`); returns the message otherwise.
fn check_filters(plot: &PlotSpec, runs: &[RunRecord]) -> Result<(), String> {
    for (column, value) in &plot.filter {
        if !PARAMETERS.iter().any(|c| c.name == column) {
            continue;
        }
        let mut values: Vec<String> = runs.iter().filter_map(|r| r.text(column)).collect();
        if values.contains(value) {
            continue;
        }
        values.sort();
        values.dedup();
        return Err(format!(
            "no run has {column} = \"{value}\"; its values: {}",
            values.join(", ")
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema::claims::tests::calibration_with_claim;

    /// Returns the error of the calibration experiment with `claim` as its one claim, read
    /// and checked against its runs.
    fn refused(claim: &str) -> String {
        let text = calibration_with_claim(claim);
        let experiment = Experiment::parse("bad.toml", &text).unwrap();
        check(&experiment, "bad.toml").unwrap_err().to_string()
    }

    #[test]
    fn a_claim_naming_a_column_its_table_lacks_is_refused_naming_the_field() {
        let error = refused("kind = \"mean\"\ncolumns = [\"throughput\"]\n");
        assert!(error.starts_with("bad.toml: "), "{error}");
        assert!(error.contains("field `report.claim[0].columns`"), "{error}");
        assert!(
            error.contains("unknown column `throughput` of table `runs`"),
            "{error}"
        );
        let error = refused(
            "kind = \"fit\"\ntable = \"jobs\"\nby = [\"modell\"]\ncolumns = [\"rays\", \"seconds\"]\n",
        );
        assert!(error.contains("field `report.claim[0].by`"), "{error}");
        let error = refused("kind = \"mean\"\ntable = \"nothing\"\ncolumns = [\"rays\"]\n");
        assert!(error.contains("field `report.claim[0].table`"), "{error}");
        assert!(
            error.contains("is not `runs`, `points` or a table"),
            "{error}"
        );
    }
    use crate::schema::experiment::SHIPPED;

    #[test]
    fn shipped_experiments_pass_and_grow_at_full_size() {
        for (name, _) in SHIPPED {
            let quick = load(name).unwrap();
            let full = quick.at_full_size();
            let runs = |e: &Experiment| grid::runs(e).unwrap().len();
            assert!(runs(&quick) > 0, "{name}");
            assert!(runs(&full) >= runs(&quick), "{name}");
            assert!(
                full.render.width * full.render.height * full.render.spp
                    > quick.render.width * quick.render.height * quick.render.spp,
                "{name}: the full size is larger"
            );
        }
    }

    /// An experiment of gmb-predict on the workstation plotting `y`.
    fn plotting(y: &str) -> String {
        format!(
            r#"
description = "figures"
[render]
width = 4
height = 4
spp = 1
blocks = 2
[[grid]]
scenes = ["cornell"]
platforms = ["workstation"]
compositions = ["2cpu"]
schedulers = ["gmb-predict"]
depths = [2]
seeds = [1]
[[plot]]
file = "f"
title = "f"
x = "seed"
x_label = "seed"
y = "{y}"
y_label = "y"
"#
        )
    }

    #[test]
    fn plots_name_the_figures_of_the_grids_policies_only() {
        let check_y = |y: &str| {
            let experiment = Experiment::parse("figures.toml", &plotting(y)).unwrap();
            check(&experiment, "figures.toml").map_err(|e| e.to_string())
        };
        assert_eq!(check_y("figure.prediction_miss_rate"), Ok(()));
        let refused = check_y("figure.no_such_figure").unwrap_err();
        for needle in [
            "figures.toml",
            "plot[0].y",
            "`figure.no_such_figure`",
            "figure.mis_ordering_rate",
        ] {
            assert!(refused.contains(needle), "`{needle}` not in {refused}");
        }
    }

    #[test]
    fn a_claim_reads_a_table_the_experiment_writes() {
        let claim = "[[report.claim]]\nkind = \"mean\"\ntable = \"jobs\"\nby = [\"model\"]\n\
                     columns = [\"rays\"]\n";
        let text = format!("{}{claim}", plotting("frame_time_s"));
        let experiment = Experiment::parse("claims.toml", &text).unwrap();
        let error = check(&experiment, "claims.toml").unwrap_err().to_string();
        assert!(error.contains("report.claim[0].table"), "{error}");
        let figure = "[[report.claim]]\nkind = \"mean\"\ncolumns = [\"figure.predicted_jobs\"]\n";
        let grid_of = |policy: &str| {
            let text = format!("{}{figure}", plotting("frame_time_s"));
            Experiment::parse("claims.toml", &text.replace("gmb-predict", policy)).unwrap()
        };
        assert!(check(&grid_of("gmb-predict"), "claims.toml").is_ok());
        let error = check(&grid_of("gmb"), "claims.toml")
            .unwrap_err()
            .to_string();
        assert!(
            error.contains("no policy of the grid reports `figure.predicted_jobs`"),
            "{error}"
        );
        let written = text.replace("[render]", "tables = [\"jobs\"]\n[render]");
        let experiment = Experiment::parse("claims.toml", &written).unwrap();
        assert!(check(&experiment, "claims.toml").is_ok());
    }

    #[test]
    fn a_map_s_pair_must_run_and_its_points_need_a_map() {
        let map = "[map]\nx = \"seed\"\nx_reached = \"regime_rays_per_job\"\nx_label = \"x\"\n\
                   y = \"depth\"\ny_reached = \"regime_rays_per_job\"\ny_label = \"y\"\n\
                   panel = \"spp\"\npanel_reached = \"regime_main_over_scene\"\n\
                   panel_label = \"p\"\npair = [\"gmb\", \"budge2009\"]\n";
        let claim =
            "[[report.claim]]\nkind = \"mean\"\ntable = \"points\"\ncolumns = [\"winner\"]\n";
        let refused = |parts: &[&str]| {
            let text = format!("{}{}", plotting("frame_time_s"), parts.concat());
            let experiment = Experiment::parse("map.toml", &text).unwrap();
            check(&experiment, "map.toml").unwrap_err().to_string()
        };
        let error = refused(&[claim]);
        assert!(error.contains("`points` needs a [map]"), "{error}");
        let error = refused(&[map]);
        assert!(
            error.contains("field `map.pair`: no grid runs `gmb`"),
            "{error}"
        );
        let error = refused(&[map, &claim.replace("winner", "rays")]);
        assert!(
            error.contains("report.claim[0].columns`: unknown column `rays` of table `points`"),
            "{error}"
        );
    }
}
