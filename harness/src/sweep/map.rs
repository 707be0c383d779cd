//! Winner maps: an experiment's `[map]` places every policy's runs on a grid of points (a
//! value of each of two run parameters, x and y, in a panel per value of a third; a map per
//! platform). At a point, each policy's frame time is its mean over its runs there (over
//! whatever else varies, the seeds), the winner is the policy of the least (the first in the
//! runs' order on a tie), and every policy's frame time is set over the winner's.
//!
//! It writes the points table, `<experiment>-points.csv` (a row per platform, point and
//! policy, which claims read as table `points`), and two heat maps per platform: the winner
//! at each point, and one policy's frame time over another's. An axis value is labelled with
//! the regime it reached: the geometric mean of a measured column over its runs.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::cell::Cell;
use super::columns::{MEASURES, PARAMETERS};
use super::plots::{Row, distinct, mean_and_interval};
use super::write_rows;
use crate::error::HarnessError;
use crate::plot::{HeatCell, HeatMap, Marker, Panel, Shade, write_heat_map};
use crate::scale::paper_frame;
pub use crate::schema::map::{MapSpec, TABLE};

/// What prefixes the measured columns of the regime a run reached; the points table has
/// each of them.
const REGIME: &str = "regime_";

/// Checks the columns a map names: its axes' and panels' among the runs' parameters, their
/// measured labels among the runs' measures; returns the field at fault and why.
pub fn check_columns(spec: &MapSpec) -> Result<(), (&'static str, String)> {
    let names = |columns: &[super::columns::Column]| -> Vec<&'static str> {
        columns.iter().map(|c| c.name).collect()
    };
    let (parameters, measures) = (names(&PARAMETERS), names(&MEASURES));
    let wanted = [
        ("x", &spec.x, &parameters),
        ("y", &spec.y, &parameters),
        ("panel", &spec.panel, &parameters),
        ("x_reached", &spec.x_reached, &measures),
        ("y_reached", &spec.y_reached, &measures),
        ("panel_reached", &spec.panel_reached, &measures),
    ];
    for (field, column, known) in wanted {
        if !known.contains(&column.as_str()) {
            let message = format!("unknown column `{column}`; known: {}", known.join(", "));
            return Err((field, message));
        }
    }
    Ok(())
}

/// Returns the points table's columns: the platform, the panel's, x's and y's
/// parameters, the policy and its figures, then every regime column.
pub fn point_columns(spec: &MapSpec) -> Vec<String> {
    let own = [
        "platform",
        &spec.panel,
        &spec.x,
        &spec.y,
        "scheduler",
        "runs",
        "frame_time_s",
        "frame_time_over_best",
        "efficiency",
        "winner",
    ];
    let own = own.into_iter().map(str::to_owned);
    own.chain(regime_columns().map(str::to_owned)).collect()
}

/// Returns the names of the regime columns of the runs' CSV.
fn regime_columns() -> impl Iterator<Item = &'static str> {
    MEASURES
        .iter()
        .map(|c| c.name)
        .filter(|n| n.starts_with(REGIME))
}

/// One row of the points table: a policy at a point of a platform's map.
#[derive(Clone, Debug, PartialEq)]
pub struct Point {
    /// The platform.
    pub platform: String,
    /// The panel's, x's and y's columns with their values, as the runs' CSV writes them.
    pub at: [(String, String); 3],
    /// The policy.
    pub scheduler: String,
    /// Its successful runs at the point.
    pub runs: usize,
    /// Its mean frame time over them, simulated seconds.
    pub frame_time_s: f64,
    /// That over the winner's (1 for the winner).
    pub over_best: f64,
    /// Its mean efficiency (lower bound over frame time).
    pub efficiency: Option<f64>,
    /// Whether it is the point's winner.
    pub winner: bool,
    /// Each regime column's mean over the point's runs (every policy's), by name.
    pub regime: Vec<(&'static str, Option<f64>)>,
}

impl Point {
    /// Returns a column's value, `None` for a column the table lacks.
    fn cell(&self, column: &str) -> Option<Cell> {
        Some(match column {
            "platform" => self.platform.as_str().into(),
            "scheduler" => self.scheduler.as_str().into(),
            "runs" => self.runs.into(),
            "frame_time_s" => self.frame_time_s.into(),
            "frame_time_over_best" => self.over_best.into(),
            "efficiency" => self.efficiency.into(),
            "winner" => u64::from(self.winner).into(),
            _ => match self.at.iter().find(|(c, _)| c == column) {
                Some((_, value)) => value.as_str().into(),
                None => self.regime.iter().find(|(c, _)| *c == column)?.1.into(),
            },
        })
    }
}

impl Row for Point {
    fn text(&self, column: &str) -> Option<String> {
        self.cell(column).map(|c| c.text())
    }
    fn number(&self, column: &str) -> Option<f64> {
        self.text(column)?.parse().ok()
    }
    fn succeeded(&self) -> bool {
        true
    }
}

/// Returns the mean of a column over the rows that have it.
fn mean(rows: &[&dyn Row], column: &str) -> Option<f64> {
    let values: Vec<f64> = rows.iter().filter_map(|r| r.number(column)).collect();
    (!values.is_empty()).then(|| mean_and_interval(&values).0)
}

/// Returns the geometric mean of a column over the rows where it is positive.
fn geometric_mean(rows: &[&dyn Row], column: &str) -> Option<f64> {
    let logs: Vec<f64> = (rows.iter())
        .filter_map(|r| r.number(column))
        .filter(|v| *v > 0.0 && v.is_finite())
        .map(f64::ln)
        .collect();
    (!logs.is_empty()).then(|| (logs.iter().sum::<f64>() / logs.len() as f64).exp())
}

/// Returns the rows of each combination of the columns' values, keyed by each value's
/// position among the column's values in row order (so the keys sort in that order).
fn grouped<'a>(rows: &[&'a dyn Row], columns: &[&str]) -> BTreeMap<Vec<usize>, Vec<&'a dyn Row>> {
    let orders: Vec<Vec<String>> = columns.iter().map(|c| distinct(rows, c)).collect();
    let mut groups: BTreeMap<Vec<usize>, Vec<&dyn Row>> = BTreeMap::new();
    for r in rows {
        let key = (columns.iter().zip(&orders))
            .map(|(c, order)| {
                let value = r.text(c).unwrap_or_default();
                order.iter().position(|v| *v == value).expect("listed")
            })
            .collect();
        groups.entry(key).or_default().push(*r);
    }
    groups
}

/// Returns the points of the rows (of runs that succeeded), platform by platform, then
/// panel, x, y and policy, each in the order its values first appear.
pub fn points(spec: &MapSpec, rows: &[&dyn Row]) -> Vec<Point> {
    let axes = ["platform", &spec.panel, &spec.x, &spec.y];
    let policies = distinct(rows, "scheduler");
    let mut points = Vec::new();
    for at in grouped(rows, &axes).values() {
        let value = |column: &str| at[0].text(column).unwrap_or_default();
        let regime: Vec<(&'static str, Option<f64>)> =
            regime_columns().map(|c| (c, mean(at, c))).collect();
        let mut of_point: Vec<Point> = (policies.iter())
            .filter_map(|policy| {
                let runs = with(at, "scheduler", policy);
                Some(Point {
                    platform: value("platform"),
                    at: [&spec.panel, &spec.x, &spec.y].map(|c| (c.clone(), value(c))),
                    scheduler: policy.clone(),
                    runs: runs.len(),
                    frame_time_s: mean(&runs, "frame_time_s")?,
                    over_best: 1.0,
                    efficiency: mean(&runs, "efficiency"),
                    winner: false,
                    regime: regime.clone(),
                })
            })
            .collect();
        let best = (of_point.iter().enumerate())
            .min_by(|a, b| a.1.frame_time_s.total_cmp(&b.1.frame_time_s))
            .map(|(i, p)| (i, p.frame_time_s));
        if let Some((winner, best)) = best {
            for (i, p) in of_point.iter_mut().enumerate() {
                p.over_best = p.frame_time_s / best;
                p.winner = i == winner;
            }
        }
        points.append(&mut of_point);
    }
    points
}

/// Computes the points of the runs' rows, writes the points table as `<name>-points.csv`
/// and each platform's heat maps into `out`; returns the points and the files written.
pub fn write(
    spec: &MapSpec,
    name: &str,
    rows: &[&dyn Row],
    out: &Path,
) -> Result<(Vec<Point>, Vec<PathBuf>), HarnessError> {
    let rows: Vec<&dyn Row> = rows.iter().copied().filter(|r| r.succeeded()).collect();
    let points = points(spec, &rows);
    let path = out.join(format!("{name}-{TABLE}.csv"));
    let columns = point_columns(spec);
    write_rows(&path, |writer| {
        writer.write_record(&columns)?;
        points.iter().try_for_each(|p| {
            writer.write_record(columns.iter().map(|c| p.text(c).unwrap_or_default()))
        })
    })?;
    let mut files = vec![path];
    files.extend(heat_maps(spec, name, &rows, &points, out)?);
    Ok((points, files))
}

/// Writes each platform's two heat maps into `out` (`<name>-winner-<platform>` and
/// `<name>-<a>-over-<b>-<platform>`, for the pair a, b); returns the files.
fn heat_maps(
    spec: &MapSpec,
    name: &str,
    rows: &[&dyn Row],
    points: &[Point],
    out: &Path,
) -> Result<Vec<PathBuf>, HarnessError> {
    // Every platform's map gives a policy the same colour.
    let as_rows: Vec<&dyn Row> = points.iter().map(|p| p as &dyn Row).collect();
    let policies = distinct(&as_rows, "scheduler");
    let [a, b] = &spec.pair;
    let mut files = Vec::new();
    for platform in distinct(rows, "platform") {
        let runs = with(rows, "platform", &platform);
        let mine: Vec<&Point> = points.iter().filter(|p| p.platform == platform).collect();
        let winners = HeatMap {
            title: format!(
                "{platform}: the winner at each point (in a cell: the runner-up's frame time over the winner's)"
            ),
            x_label: spec.x_label.clone(),
            y_label: spec.y_label.clone(),
            panels: panels(spec, &runs, &mine, |at| winner_cell(at, &policies)),
            shade: Shade::Categories(policies.clone()),
        };
        let stem = format!("{name}-winner-{}", slug(&platform));
        files.extend(write_heat_map(&winners, &out.join(stem))?);
        let pair = HeatMap {
            title: format!("{platform}: {a}'s frame time over {b}'s (below 1: {a} is faster)"),
            shade: Shade::Diverging { centre: 1.0 },
            panels: panels(spec, &runs, &mine, |at| pair_cell(at, &spec.pair)),
            ..winners
        };
        let stem = format!("{name}-{}-over-{}-{}", slug(a), slug(b), slug(&platform));
        files.extend(write_heat_map(&pair, &out.join(stem))?);
    }
    Ok(files)
}

/// Returns the winner's cell of a point's policies: its index among `policies`, and the
/// runner-up's frame time over the winner's (nothing when one policy ran).
fn winner_cell(at: &[&Point], policies: &[String]) -> Option<(f64, String)> {
    let winner = at.iter().find(|p| p.winner)?;
    let index = policies.iter().position(|p| *p == winner.scheduler)?;
    let runner_up = (at.iter().filter(|p| !p.winner))
        .map(|p| p.over_best)
        .min_by(f64::total_cmp);
    Some((
        index as f64,
        runner_up.map_or(String::new(), |r| format!("{r:.2}")),
    ))
}

/// Returns the pair's cell of a point's policies: the first's frame time over the second's.
fn pair_cell(at: &[&Point], [a, b]: &[String; 2]) -> Option<(f64, String)> {
    let time = |name: &str| Some(at.iter().find(|p| p.scheduler == name)?.frame_time_s);
    let ratio = time(a)? / time(b)?;
    Some((ratio, format!("{ratio:.2}")))
}

/// Returns a platform's panels: one per value of the panel's column, each with its x and y
/// values labelled by what their runs reached, and a cell per point that `cell` gives one.
fn panels(
    spec: &MapSpec,
    runs: &[&dyn Row],
    points: &[&Point],
    cell: impl Fn(&[&Point]) -> Option<(f64, String)>,
) -> Vec<Panel> {
    let panels = reached(runs, &spec.panel, &spec.panel_reached);
    let marked = paper_panel(spec, runs, &panels);
    (panels.into_iter())
        .enumerate()
        .map(|(i, (panel, panel_reached))| {
            let runs = with(runs, &spec.panel, &panel);
            let xs = reached(&runs, &spec.x, &spec.x_reached);
            let ys = reached(&runs, &spec.y, &spec.y_reached);
            let mut cells = Vec::new();
            for (x, (x_value, _)) in xs.iter().enumerate() {
                for (y, (y_value, _)) in ys.iter().enumerate() {
                    let want = [&panel, x_value, y_value];
                    let here: Vec<&Point> = (points.iter().copied())
                        .filter(|p| p.at.iter().zip(want).all(|((_, v), w)| v == w))
                        .collect();
                    if let Some((value, text)) = cell(&here) {
                        cells.push(HeatCell { x, y, value, text });
                    }
                }
            }
            let named = |values: &[(String, String)], gap: &str| -> Vec<String> {
                (values.iter())
                    .map(|(value, reached)| format!("{}{gap}({reached})", plain(value)))
                    .collect()
            };
            let marker = (marked == Some(i))
                .then(|| paper_marker(spec, &runs, &xs, &ys))
                .flatten();
            Panel {
                title: format!("{} {} ({panel_reached})", spec.panel_label, plain(&panel)),
                x_names: named(&xs, "\n"),
                y_names: named(&ys, " "),
                cells,
                marker,
            }
        })
        .collect()
}

/// Returns the panel nearest (in log) to where the paper's frame falls on the panels'
/// measured column, if the assumptions imply a value of it.
fn paper_panel(spec: &MapSpec, runs: &[&dyn Row], panels: &[(String, String)]) -> Option<usize> {
    let paper = paper_frame::implied_for(&spec.panel_reached)?;
    (panels.iter().enumerate())
        .filter_map(|(i, (value, _))| {
            let at = geometric_mean(&with(runs, &spec.panel, value), &spec.panel_reached)?;
            Some((i, (at / paper).ln().abs()))
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(i, _)| i)
}

/// Returns the marker of the paper's frame on a panel: its place between the columns and rows
/// whose measured ratios bracket the paper's (in log; beyond the edge where none does), if
/// the assumptions imply both axes' ratios.
fn paper_marker(
    spec: &MapSpec,
    runs: &[&dyn Row],
    xs: &[(String, String)],
    ys: &[(String, String)],
) -> Option<Marker> {
    let x_paper = paper_frame::implied_for(&spec.x_reached)?;
    let y_paper = paper_frame::implied_for(&spec.y_reached)?;
    let at = |values: &[(String, String)], column: &str, reached: &str| -> Vec<f64> {
        (values.iter())
            .filter_map(|(v, _)| geometric_mean(&with(runs, column, v), reached))
            .collect()
    };
    let x = place(&at(xs, &spec.x, &spec.x_reached), x_paper)?;
    let y = place(&at(ys, &spec.y, &spec.y_reached), y_paper)?;
    Some(Marker {
        x,
        y,
        label: format!(
            "the paper's frame ({}, {})",
            significant(x_paper),
            significant(y_paper)
        ),
    })
}

/// Returns where `value` falls among increasing `steps` (at index i, between i and i + 1
/// by log interpolation, and beyond the ends by the last step's slope).
fn place(steps: &[f64], value: f64) -> Option<f64> {
    let logs: Vec<f64> = steps.iter().map(|s| s.ln()).collect();
    let v = value.ln();
    match logs.as_slice() {
        [] => None,
        [only] => Some(if v > *only {
            1.0
        } else if v < *only {
            -1.0
        } else {
            0.0
        }),
        _ => {
            let k = logs
                .windows(2)
                .position(|w| v <= w[1])
                .unwrap_or(logs.len() - 2);
            let (a, b) = (logs[k], logs[k + 1]);
            Some(k as f64 + if b == a { 0.0 } else { (v - a) / (b - a) })
        }
    }
}

/// Returns the rows whose column has the value.
fn with<'a>(rows: &[&'a dyn Row], column: &str, value: &str) -> Vec<&'a dyn Row> {
    (rows.iter().copied())
        .filter(|r| r.text(column).as_deref() == Some(value))
        .collect()
}

/// Returns each value of `column` among the runs, in row order, with the geometric mean of
/// `reached` over its runs, written short (`-` when none has it).
fn reached(runs: &[&dyn Row], column: &str, reached: &str) -> Vec<(String, String)> {
    (distinct(runs, column).into_iter())
        .map(|value| {
            let mean = geometric_mean(&with(runs, column, &value), reached);
            (value, mean.map_or("-".into(), significant))
        })
        .collect()
}

/// Returns a parameter's value as a reader writes it: a number without a trailing `.0`.
fn plain(value: &str) -> String {
    value
        .parse::<f64>()
        .map_or_else(|_| value.to_owned(), |v| v.to_string())
}

/// Returns a positive number with three significant digits (all of its integer digits).
fn significant(value: f64) -> String {
    let digits = (2 - value.abs().log10().floor() as i32).max(0) as usize;
    format!("{value:.digits$}")
}

/// Returns a name fit for a file name: letters, digits and `-`, anything else a `-`.
fn slug(name: &str) -> String {
    name.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '-' })
        .collect()
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::sweep::plots::Cells;

    /// The map of the regime-map experiment's axes.
    fn spec() -> MapSpec {
        let text = r#"
x = "block_scale"
x_reached = "regime_disk_fetch_over_job"
x_label = "block-byte scale (disk fetch / job)"
y = "spp"
y_reached = "regime_rays_per_job"
y_label = "samples per pixel (rays / job)"
panel = "main_memory_blocks"
panel_reached = "regime_main_over_scene"
panel_label = "main memory, blocks"
pair = ["gmb", "budge2009"]
"#;
        toml::from_str(text).unwrap()
    }

    /// Returns a run's row: its platform, point, policy and frame time.
    fn run(platform: &str, (scale, spp): (f64, u32), scheduler: &str, time: f64) -> Cells {
        Cells(vec![
            ("status", "ok".into()),
            ("platform", platform.into()),
            ("main_memory_blocks", "4.0".into()),
            ("block_scale", format!("{scale:?}")),
            ("spp", spp.to_string()),
            ("scheduler", scheduler.into()),
            ("frame_time_s", time.to_string()),
            ("efficiency", "0.5".into()),
            (
                "regime_disk_fetch_over_job",
                (scale / f64::from(spp)).to_string(),
            ),
            ("regime_upload_fetch_over_job", (scale / 10.0).to_string()),
            ("regime_rays_per_job", (100 * spp).to_string()),
            ("regime_main_over_scene", "0.25".into()),
        ])
    }

    /// Returns the runs of two platforms' maps (1 or 10 block scale, 1 or 2 spp, one main
    /// memory), two seeds each, of three policies: budge2009 wins two points, work-queue
    /// and gmb one each (gmb at the 10, 2 spp).
    pub(crate) fn runs() -> Vec<Cells> {
        let mut rows = Vec::new();
        for platform in ["ws", "cluster"] {
            for (point, [gmb, budge, queue]) in [
                ((1.0, 1), [2.0, 1.0, 3.0]),
                ((10.0, 1), [2.0, 1.5, 3.0]),
                ((1.0, 2), [4.0, 4.5, 3.5]),
                ((10.0, 2), [2.0, 2.5, 3.0]),
            ] {
                // The mean decides: gmb's 0.5 and 3.5 at (10, 1) average 2, so budge2009's
                // 1.5 wins.
                let spread = if point == (10.0, 1) { 1.5 } else { 0.0 };
                for (policy, time) in [("gmb", gmb), ("budge2009", budge), ("work-queue", queue)] {
                    let offset = if policy == "gmb" { spread } else { 0.0 };
                    rows.push(run(platform, point, policy, time - offset));
                    rows.push(run(platform, point, policy, time + offset));
                }
            }
        }
        rows
    }

    #[test]
    fn the_winner_has_the_least_mean_frame_time_and_the_maps_are_drawn() {
        let rows = runs();
        let rows: Vec<&dyn Row> = rows.iter().map(|r| r as &dyn Row).collect();
        let dir = tempfile::tempdir().unwrap();
        let (points, files) = write(&spec(), "map", &rows, dir.path()).unwrap();
        assert_eq!(points.len(), 2 * 4 * 3);
        let winners: Vec<(&str, &str, &str)> = (points.iter())
            .filter(|p| p.winner)
            .map(|p| (p.at[1].1.as_str(), p.at[2].1.as_str(), p.scheduler.as_str()))
            .collect();
        let expected = [
            ("1.0", "1", "budge2009"),
            ("1.0", "2", "work-queue"),
            ("10.0", "1", "budge2009"),
            ("10.0", "2", "gmb"),
        ];
        assert_eq!(winners[..4], expected, "x by x, then y, in the rows' order");
        let gmb = &points[3];
        assert_eq!((gmb.scheduler.as_str(), gmb.runs), ("gmb", 2));
        assert_eq!(gmb.over_best, 4.0 / 3.5);
        assert_eq!(gmb.number("winner"), Some(0.0));
        assert_eq!(gmb.number("regime_rays_per_job"), Some(200.0));
        assert_eq!(gmb.text("main_memory_blocks").as_deref(), Some("4.0"));
        let csv = std::fs::read_to_string(dir.path().join("map-points.csv")).unwrap();
        assert_eq!(csv.lines().count(), 1 + points.len());
        assert!(csv.starts_with("platform,main_memory_blocks,block_scale,spp,scheduler,runs,"));
        let names: Vec<String> = (files.iter())
            .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        for stem in ["map-winner-ws", "map-gmb-over-budge2009-cluster"] {
            for suffix in ["svg", "png"] {
                assert!(names.contains(&format!("{stem}.{suffix}")), "{names:?}");
            }
        }
        assert!(files.iter().all(|f| f.metadata().unwrap().len() > 0));
        // The winner map's cells: the winner's colour and the runner-up over it (2.0 / 1.0).
        let svg = std::fs::read_to_string(dir.path().join("map-winner-ws.svg")).unwrap();
        let texts: Vec<&str> = svg.lines().map(str::trim).collect();
        assert!(texts.contains(&"2.00"), "{svg}");
        assert!(texts.contains(&"main memory, blocks 4 (0.250)"), "{svg}");
    }

    #[test]
    fn the_paper_s_frame_is_placed_between_the_steps_that_bracket_it_or_beyond_them() {
        let steps = [1.0, 10.0, 100.0];
        assert_eq!(place(&steps, 10.0), Some(1.0));
        assert!((place(&steps, 31.622_776_601_683_793).unwrap() - 1.5).abs() < 1e-9);
        assert!(
            (place(&steps, 1000.0).unwrap() - 3.0).abs() < 1e-9,
            "beyond the last"
        );
        assert!(
            (place(&steps, 0.1).unwrap() + 1.0).abs() < 1e-9,
            "before the first"
        );
        assert_eq!(place(&[], 3.0), None);
        assert_eq!(place(&[5.0], 50.0), Some(1.0));
    }

    #[test]
    fn a_map_naming_unknown_columns_or_policies_is_refused() {
        let mut bad = spec();
        bad.y = "samples".into();
        assert_eq!(check_columns(&bad).unwrap_err().0, "y");
        let mut bad = spec();
        bad.x_reached = "block_scale".into();
        assert_eq!(
            check_columns(&bad).unwrap_err().0,
            "x_reached",
            "a parameter, not a measure"
        );
        let mut bad = spec();
        bad.pair[1] = "nobody".into();
        assert_eq!(bad.check().unwrap_err().0, "pair");
        assert_eq!(spec().check(), Ok(()));
        assert_eq!(check_columns(&spec()), Ok(()));
    }
}
