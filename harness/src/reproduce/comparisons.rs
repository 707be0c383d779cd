//! The comparisons claims make of an experiment's rows: the rows a claim selects, its groups
//! and series, and each comparison's figures, as the values its prose reads.
//!
//! Every claim's figures hold `paper` (its statement), `groups` (one per combination of its
//! `by` columns, in the order their values first appear, the first column outermost, or
//! sorted), `all` (every selected row as one group) and `flips` (how often the first of
//! `ranked` changes from group to group). A group holds its `by` values by column, `runs`
//! (its rows) and its comparison's figures:
//!
//! - `mean`, `last`, `max`, `min`: `values` (each column over the group), `series` (in the order they
//!   first appear, each with `name`, `runs`, `values` and `value`, its first column, and with
//!   `mean` `interval`, its 95% half-width), `of`
//!   (series by name), `ranked` (series by `value`, largest first) and `ratio`;
//! - `growth`: `first` and `last` (values of `along`), `series` (each with `steps`, its mean
//!   at each value of `along` over its mean at the first, `at` and `value`, and `value`, the
//!   last step's) and `ranked`;
//! - `fit`: `intercept`, `slope`, `r2`, `points`;
//! - `versus`: `series` (each with `a` and `b`, its means under the pair's two values, and
//!   `error`, the first column's |a - b| / b), `order_a` and `order_b` (series names, smallest
//!   first), `same_order`, `agree` (pairs of series in the same order) and `pairs`; beside
//!   the groups, `error` holds `mean`, `max`, `count`, `tolerance` and `within` (errors
//!   within it);
//! - `within`: `max_share` (the largest first column over second) and `kept` (every row has
//!   both, the first within the second);
//! - `constant`: `constant` (one value of the column), and beside the groups, `constant`
//!   (every group's is);
//! - `reach`: `steps` (each value of `along` in the rows' order, with `at` and `value`, the
//!   first column's largest value there), `value` (the last value of `along` up to which every
//!   step from the first is within `tolerance`; none when the first is not), `beyond` (the
//!   first step that is not; none when every one is) and `tolerance`.
//!
//! A run's rows are its successful runs unless a filter names `status`.

use std::collections::BTreeMap;

use minijinja::value::{Serde, Value};
use serde::Serialize;

use crate::schema::claims::{Claim, Comparison};
use crate::sweep::fit::fit;
use crate::sweep::plots::{Row, distinct, mean_and_interval};

/// Figures by name.
pub type Figures = BTreeMap<String, Value>;

/// Returns the figures of a claim over the rows of its table.
pub fn figures(claim: &Claim, rows: &[&dyn Row]) -> Figures {
    let rows = selected(claim, rows);
    let series = distinct(&rows, &claim.series);
    let groups: Vec<Figures> = groups(claim, &rows)
        .iter()
        .map(|(key, rows)| group(claim, key, rows, &series))
        .collect();
    let mut figures = Figures::new();
    figures.insert("paper".into(), Value::from(claim.paper.clone()));
    figures.insert("all".into(), Value::from(group(claim, &[], &rows, &series)));
    figures.insert("flips".into(), Value::from(flips(&groups)));
    match claim.kind {
        Comparison::Versus => {
            let errors = field_of_series(&groups, "error");
            figures.insert("error".into(), error_summary(&errors, claim));
        }
        Comparison::Constant => {
            let constant = groups.iter().all(|g| g["constant"].is_true());
            figures.insert("constant".into(), Value::from(constant));
        }
        _ => {}
    }
    figures.insert("groups".into(), Value::from(groups));
    figures
}

/// Returns a value of the figures made from serialisable data.
fn serde<T: Serialize>(data: T) -> Value {
    Value::from(Serde(data))
}

/// Returns the rows that pass the claim's filters (successful runs only, unless a filter
/// names `status`).
fn selected<'a>(claim: &Claim, rows: &[&'a dyn Row]) -> Vec<&'a dyn Row> {
    let filters = [&claim.equal, &claim.unless, &claim.containing];
    let any_status = filters.iter().any(|f| f.contains_key("status"));
    rows.iter()
        .copied()
        .filter(|r| any_status || r.text("status").is_none_or(|s| s == "ok"))
        .filter(|r| claim.equal.iter().all(|(c, v)| text(*r, c) == *v))
        .filter(|r| claim.unless.iter().all(|(c, v)| text(*r, c) != *v))
        .filter(|r| {
            claim
                .containing
                .iter()
                .all(|(c, v)| text(*r, c).contains(v))
        })
        .collect()
}

/// Returns a row's column as text (empty when absent).
fn text(row: &dyn Row, column: &str) -> String {
    row.text(column).unwrap_or_default()
}

/// Returns the rows whose column has the value.
fn rows_at<'a>(rows: &[&'a dyn Row], column: &str, value: &str) -> Vec<&'a dyn Row> {
    rows.iter()
        .copied()
        .filter(|r| text(*r, column) == value)
        .collect()
}

/// Returns the rows of each combination of the `by` columns' values that some row has.
fn groups<'a>(claim: &Claim, rows: &[&'a dyn Row]) -> Vec<(Vec<String>, Vec<&'a dyn Row>)> {
    let mut groups: Vec<(Vec<String>, Vec<&dyn Row>)> = Vec::new();
    for r in rows {
        let key: Vec<String> = claim.by.iter().map(|c| text(*r, c)).collect();
        match groups.iter_mut().find(|(k, _)| *k == key) {
            Some((_, members)) => members.push(*r),
            None => groups.push((key, vec![*r])),
        }
    }
    if claim.sort {
        groups.sort_by(|a, b| a.0.cmp(&b.0));
    } else {
        let orders: Vec<Vec<String>> = claim.by.iter().map(|c| distinct(rows, c)).collect();
        groups.sort_by_key(|(key, _)| {
            key.iter()
                .zip(&orders)
                .map(|(v, order)| order.iter().position(|o| o == v))
                .collect::<Vec<_>>()
        });
    }
    groups
}

/// Returns one group's figures: its `by` values, its runs, and its comparison's.
fn group(claim: &Claim, key: &[String], rows: &[&dyn Row], series: &[String]) -> Figures {
    let members: Vec<(String, Vec<&dyn Row>)> = series
        .iter()
        .map(|name| {
            let rows = rows
                .iter()
                .copied()
                .filter(|r| text(*r, &claim.series) == *name);
            (name.clone(), rows.collect::<Vec<_>>())
        })
        .filter(|(_, rows)| !rows.is_empty())
        .collect();
    let mut figures = match claim.kind {
        Comparison::Mean | Comparison::Last | Comparison::Max | Comparison::Min => {
            aggregates(claim, rows, &members)
        }
        Comparison::Growth => growth(claim, rows, &members),
        Comparison::Fit => line(claim, rows),
        Comparison::Versus => versus(claim, &members),
        Comparison::Within => within(claim, rows),
        Comparison::Constant => {
            let constant = distinct(rows, &claim.columns[0]).len() <= 1;
            Figures::from([("constant".into(), Value::from(constant))])
        }
        Comparison::Reach => {
            let along = claim.along.as_deref().expect("checked when read");
            let reached = reach(rows, along, &claim.columns[0], claim.tolerance);
            Figures::from([
                ("value".into(), serde(reached.value)),
                ("beyond".into(), serde(reached.beyond)),
                ("steps".into(), serde(reached.steps)),
                ("tolerance".into(), Value::from(claim.tolerance)),
            ])
        }
    };
    for (column, value) in claim.by.iter().zip(key) {
        figures.insert(column.clone(), Value::from(value.clone()));
    }
    figures.insert("runs".into(), Value::from(rows.len()));
    figures
}

/// A series of an aggregating comparison.
#[derive(Clone, Serialize)]
struct Aggregated {
    name: String,
    runs: usize,
    value: Option<f64>,
    /// `mean`: the 95% interval's half-width of the first column over the series' rows
    /// (none below two rows).
    interval: Option<f64>,
    values: BTreeMap<String, Option<f64>>,
}

/// Returns the column's aggregate over the rows that have it (mean, last or largest).
fn aggregate(kind: Comparison, rows: &[&dyn Row], column: &str) -> Option<f64> {
    let values: Vec<f64> = rows.iter().filter_map(|r| r.number(column)).collect();
    if values.is_empty() {
        return None;
    }
    Some(match kind {
        Comparison::Last => values[values.len() - 1],
        Comparison::Max => values.iter().copied().fold(f64::MIN, f64::max),
        Comparison::Min => values.iter().copied().fold(f64::MAX, f64::min),
        _ => mean_and_interval(&values).0,
    })
}

/// Returns the half-width of the 95% interval of a column's mean over the rows that have it.
fn half_width(rows: &[&dyn Row], column: &str) -> Option<f64> {
    let values: Vec<f64> = rows.iter().filter_map(|r| r.number(column)).collect();
    mean_and_interval(&values)
        .1
        .map(|(low, high)| (high - low) / 2.0)
}

/// Returns each column's aggregate over the rows.
fn aggregates_of(claim: &Claim, rows: &[&dyn Row]) -> BTreeMap<String, Option<f64>> {
    claim
        .columns
        .iter()
        .map(|c| (c.clone(), aggregate(claim.kind, rows, c)))
        .collect()
}

/// `mean`, `last`, `max`: the group's and each series' aggregates, ranked, and the ratio.
fn aggregates(claim: &Claim, rows: &[&dyn Row], members: &[(String, Vec<&dyn Row>)]) -> Figures {
    let series: Vec<Aggregated> = members
        .iter()
        .map(|(name, rows)| {
            let values = aggregates_of(claim, rows);
            Aggregated {
                name: name.clone(),
                runs: rows.len(),
                value: claim.columns.first().and_then(|c| values[c]),
                interval: claim
                    .columns
                    .first()
                    .filter(|_| claim.kind == Comparison::Mean)
                    .and_then(|c| half_width(rows, c)),
                values,
            }
        })
        .collect();
    let value_of = |name: &str| series.iter().find(|s| s.name == name).and_then(|s| s.value);
    let ratio = claim.ratio.as_ref().and_then(|ratio| {
        let below: Vec<f64> = ratio.against.iter().filter_map(|p| value_of(p)).collect();
        let below = (!below.is_empty()).then(|| below.iter().sum::<f64>() / below.len() as f64);
        Some(value_of(&ratio.of)? / below?)
    });
    let of: BTreeMap<String, Aggregated> =
        series.iter().map(|s| (s.name.clone(), s.clone())).collect();
    Figures::from([
        ("values".into(), serde(aggregates_of(claim, rows))),
        ("ranked".into(), serde(ranked(&series, |s| s.value))),
        ("of".into(), serde(of)),
        ("series".into(), serde(&series)),
        ("ratio".into(), serde(ratio)),
    ])
}

/// Returns the items that have a value, largest first.
fn ranked<T: Clone>(items: &[T], value: impl Fn(&T) -> Option<f64>) -> Vec<T> {
    let mut ranked: Vec<(f64, T)> = items
        .iter()
        .filter_map(|i| Some((value(i)?, i.clone())))
        .collect();
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
    ranked.into_iter().map(|(_, i)| i).collect()
}

/// Returns how often the first of each group's `ranked` changes from group to group.
fn flips(groups: &[Figures]) -> usize {
    let leaders: Vec<Value> = groups
        .iter()
        .filter_map(|g| g.get("ranked")?.get_item_by_index(0).ok())
        .filter(|leader| !leader.is_undefined())
        .collect();
    leaders
        .windows(2)
        .filter(|w| w[0].get_attr("name").ok() != w[1].get_attr("name").ok())
        .count()
}

/// A step along a growth: a value of `along` and the mean there over the first's.
#[derive(Clone, Serialize)]
struct Step {
    at: String,
    value: f64,
}

/// A series of `growth`.
#[derive(Clone, Serialize)]
struct Grown {
    name: String,
    runs: usize,
    steps: Vec<Step>,
    value: f64,
}

/// `growth`: each series' mean at each value of `along` over its mean at the first value.
fn growth(claim: &Claim, rows: &[&dyn Row], members: &[(String, Vec<&dyn Row>)]) -> Figures {
    let along = claim.along.as_deref().expect("checked when read");
    let points = distinct(rows, along);
    let series: Vec<Grown> = members
        .iter()
        .filter_map(|(name, rows)| {
            let at = |v: &str| {
                aggregate(
                    Comparison::Mean,
                    &rows_at(rows, along, v),
                    &claim.columns[0],
                )
            };
            let base = at(points.first()?)?;
            let steps: Vec<Step> = points
                .iter()
                .filter_map(|v| {
                    let value = at(v)? / base;
                    Some(Step {
                        at: v.clone(),
                        value,
                    })
                })
                .collect();
            let value = at(points.last()?)? / base;
            Some(Grown {
                name: name.clone(),
                runs: rows.len(),
                steps,
                value,
            })
        })
        .collect();
    Figures::from([
        ("first".into(), serde(points.first())),
        ("last".into(), serde(points.last())),
        ("ranked".into(), serde(ranked(&series, |s| Some(s.value)))),
        ("series".into(), serde(&series)),
    ])
}

/// `fit`: the least-squares line of the second column against the first.
fn line(claim: &Claim, rows: &[&dyn Row]) -> Figures {
    let (x, y) = (&claim.columns[0], &claim.columns[1]);
    let points: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| Some((r.number(x)?, r.number(y)?)))
        .collect();
    let line = fit(&points);
    Figures::from([
        ("intercept".into(), Value::from(line.intercept)),
        ("slope".into(), Value::from(line.slope)),
        ("r2".into(), Value::from(line.r2)),
        ("points".into(), Value::from(line.points)),
    ])
}

/// A series of `versus`.
#[derive(Clone, Serialize)]
struct Paired {
    name: String,
    a: BTreeMap<String, Option<f64>>,
    b: BTreeMap<String, Option<f64>>,
    error: f64,
}

/// `versus`: each series' means under the pair's two values, their error and their orders.
fn versus(claim: &Claim, members: &[(String, Vec<&dyn Row>)]) -> Figures {
    let between = claim.between.as_deref().expect("checked when read");
    let first = &claim.columns[0];
    let under =
        |rows: &[&dyn Row], value: &str| aggregates_of(claim, &rows_at(rows, between, value));
    let series: Vec<Paired> = members
        .iter()
        .filter_map(|(name, rows)| {
            let (a, b) = (under(rows, &claim.pair[0]), under(rows, &claim.pair[1]));
            let error = (a[first]? - b[first]?).abs() / b[first]?;
            Some(Paired {
                name: name.clone(),
                a,
                b,
                error,
            })
        })
        .collect();
    let order = |side: fn(&Paired) -> &BTreeMap<String, Option<f64>>| {
        let mut sorted: Vec<&Paired> = series.iter().collect();
        let key = |p: &Paired| side(p)[first].unwrap_or(f64::NAN);
        sorted.sort_by(|p, q| key(p).total_cmp(&key(q)));
        sorted.iter().map(|p| p.name.clone()).collect::<Vec<_>>()
    };
    let (order_a, order_b) = (order(|p| &p.a), order(|p| &p.b));
    let (mut agree, mut pairs) = (0, 0);
    for (i, p) in series.iter().enumerate() {
        for q in &series[i + 1..] {
            pairs += 1;
            agree += usize::from((p.a[first] < q.a[first]) == (p.b[first] < q.b[first]));
        }
    }
    Figures::from([
        ("same_order".into(), Value::from(order_a == order_b)),
        ("order_a".into(), serde(order_a)),
        ("order_b".into(), serde(order_b)),
        ("agree".into(), Value::from(agree)),
        ("pairs".into(), Value::from(pairs)),
        ("series".into(), serde(&series)),
    ])
}

/// Returns a field of every series of every group, as numbers.
fn field_of_series(groups: &[Figures], field: &str) -> Vec<f64> {
    groups
        .iter()
        .filter_map(|g| g.get("series")?.try_iter().ok())
        .flatten()
        .filter_map(|s| f64::try_from(s.get_attr(field).ok()?).ok())
        .collect()
}

/// The errors of `versus` over every group.
#[derive(Serialize)]
struct ErrorSummary {
    mean: Option<f64>,
    max: Option<f64>,
    count: usize,
    within: usize,
    tolerance: f64,
}

fn error_summary(errors: &[f64], claim: &Claim) -> Value {
    let count = errors.len();
    serde(ErrorSummary {
        mean: (count > 0).then(|| errors.iter().sum::<f64>() / count as f64),
        max: (count > 0).then(|| errors.iter().copied().fold(0.0, f64::max)),
        count,
        within: errors.iter().filter(|&&e| e <= claim.tolerance).count(),
        tolerance: claim.tolerance,
    })
}

/// `within`: whether every row's first column is within its second, and the largest share.
fn within(claim: &Claim, rows: &[&dyn Row]) -> Figures {
    let (part, whole) = (&claim.columns[0], &claim.columns[1]);
    let pairs: Vec<Option<(f64, f64)>> = rows
        .iter()
        .map(|r| Some((r.number(part)?, r.number(whole)?)))
        .collect();
    let kept = pairs.iter().all(|p| p.is_some_and(|(a, b)| a <= b));
    let max_share = pairs
        .iter()
        .flatten()
        .map(|(a, b)| a / b)
        .fold(None, |m: Option<f64>, s| Some(m.map_or(s, |m| m.max(s))));
    Figures::from([
        ("kept".into(), Value::from(kept)),
        ("max_share".into(), serde(max_share)),
    ])
}

/// How far a column stays within a tolerance along another column's values.
pub struct Reached {
    /// The last value of `along` up to which every step from the first is within.
    pub value: Option<String>,
    /// The first value of `along` whose step is not.
    pub beyond: Option<String>,
    /// The column's largest value at each value of `along`, in the rows' order.
    steps: Vec<Step>,
}

/// Returns how far `column`'s largest value stays within `tolerance` along the values of
/// `along`, in the order the rows give them (a value none of whose rows has the column is
/// no step).
pub fn reach(rows: &[&dyn Row], along: &str, column: &str, tolerance: f64) -> Reached {
    let steps: Vec<Step> = distinct(rows, along)
        .into_iter()
        .filter_map(|at| {
            let value = aggregate(Comparison::Max, &rows_at(rows, along, &at), column)?;
            Some(Step { at, value })
        })
        .collect();
    let over = steps
        .iter()
        .position(|s| s.value.is_nan() || s.value > tolerance);
    let within = &steps[..over.unwrap_or(steps.len())];
    Reached {
        value: within.last().map(|s| s.at.clone()),
        beyond: over.map(|i| steps[i].at.clone()),
        steps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::schema::claims::ReportSpec;
    use crate::sweep::plots::Cells;

    /// Returns a run's row: its policy, platform, composition, mode and frame time.
    fn run(scheduler: &str, platform: &str, composition: &str, mode: &str, time: f64) -> Cells {
        Cells(vec![
            ("status", "ok".into()),
            ("scheduler", scheduler.into()),
            ("platform", platform.into()),
            ("composition", composition.into()),
            ("mode", mode.into()),
            ("frame_time_s", time.to_string()),
        ])
    }

    /// Returns the figures of the one claim written in TOML.
    fn figures_of(claim: &str, rows: &[Cells]) -> Value {
        let spec: ReportSpec = toml::from_str(&format!("[[claim]]\n{claim}")).unwrap();
        let rows: Vec<&dyn Row> = rows.iter().map(|r| r as &dyn Row).collect();
        Value::from(figures(&spec.claims[0], &rows))
    }

    fn number(v: Value) -> f64 {
        f64::try_from(v).unwrap()
    }

    /// Returns the figure at a path of names and indices (`groups.0.ranked`).
    fn at(figures: &Value, path: &str) -> Value {
        path.split('.')
            .fold(figures.clone(), |v, step| match step.parse() {
                Ok(i) => v.get_item_by_index(i).unwrap(),
                Err(_) => v.get_attr(step).unwrap(),
            })
    }

    #[test]
    fn growth_is_each_step_over_the_first_and_groups_nest_in_row_order() {
        let rows = [
            run("a", "small", "1node", "simulate", 4.0),
            run("a", "big", "1node", "simulate", 4.0),
            run("b", "small", "1node", "simulate", 2.0),
            run("a", "small", "2node", "simulate", 2.0),
            run("b", "small", "2node", "simulate", 0.5),
            run("a", "big", "2node", "simulate", 8.0),
        ];
        let claim = "kind = \"growth\"\nby = [\"platform\"]\nalong = \"composition\"\n\
                     columns = [\"frame_time_s\"]\n";
        let f = figures_of(claim, &rows);
        let small = at(&f, "groups.0");
        assert_eq!(small.get_attr("platform").unwrap().to_string(), "small");
        assert_eq!(small.get_attr("last").unwrap().to_string(), "2node");
        let growth = |g: &Value, i: usize| number(at(g, &format!("ranked.{i}.value")));
        assert_eq!(at(&small, "ranked.0.name").to_string(), "a");
        assert_eq!((growth(&small, 0), growth(&small, 1)), (0.5, 0.25));
        assert_eq!(growth(&at(&f, "groups.1"), 0), 2.0);
        assert_eq!(f.get_attr("flips").unwrap().as_usize(), Some(0));
    }

    #[test]
    fn versus_sets_two_modes_against_each_other() {
        let rows = [
            run("a", "p", "1cpu", "simulate", 1.0),
            run("a", "p", "1cpu", "live", 1.25),
            run("b", "p", "1cpu", "simulate", 2.0),
            run("b", "p", "1cpu", "live", 1.0),
            run("c", "p", "1cpu", "simulate", 3.0),
        ];
        let claim = "kind = \"versus\"\nby = [\"composition\"]\nbetween = \"mode\"\n\
                     pair = [\"simulate\", \"live\"]\ncolumns = [\"frame_time_s\"]\n";
        let f = figures_of(claim, &rows);
        let g = at(&f, "groups.0");
        assert_eq!(
            g.get_attr("pairs").unwrap().as_usize(),
            Some(1),
            "c ran in one mode"
        );
        assert_eq!(g.get_attr("agree").unwrap().as_usize(), Some(0));
        assert_eq!(g.get_attr("order_b").unwrap().to_string(), "['b', 'a']");
        assert_eq!(number(at(&g, "series.1.error")), 1.0);
        assert_eq!(number(at(&f, "error.max")), 1.0);
        assert_eq!(at(&f, "error.within").as_usize(), Some(0));
    }

    #[test]
    fn reach_is_the_last_step_of_the_prefix_within_the_tolerance() {
        let weighted = |weight: &str, error: f64| {
            Cells(vec![
                ("ray_weight", weight.into()),
                ("frame_time_error", error.to_string()),
            ])
        };
        let rows = [
            weighted("1", 0.0),
            weighted("2", 0.03),
            weighted("2", 0.01),
            weighted("4", 0.2),
            weighted("8", 0.04),
        ];
        let claim = |tolerance: f64| {
            format!(
                "kind = \"reach\"\ntable = \"weights\"\nalong = \"ray_weight\"\n\
                 tolerance = {tolerance}\n\
                 columns = [\"frame_time_error\"]\n"
            )
        };
        let f = figures_of(&claim(0.05), &rows);
        assert_eq!(at(&f, "all.value").to_string(), "2", "8 is within, after 4");
        assert_eq!(at(&f, "all.beyond").to_string(), "4");
        assert_eq!(
            number(at(&f, "all.steps.1.value")),
            0.03,
            "the largest at 2"
        );
        let f = figures_of(&claim(0.5), &rows);
        assert_eq!(at(&f, "all.value").to_string(), "8");
        assert!(at(&f, "all.beyond").is_none());
        let f = figures_of(&claim(0.0), &rows[1..]);
        assert!(at(&f, "all.value").is_none(), "the first step is over");
    }
}
