//! REPORT.md's tables of what the simulator itself cost this machine, over every simulated
//! run of the report: each policy's decisions, and each policy's wall time per ray by frame
//! size, split into policy, kernels, routing and engine.

use std::fmt::Write as _;

use super::Finished;
use crate::cost::{RunCost, WallSplit};
use crate::mode::Mode;
use crate::sweep::plots::{Row, distinct};
use crate::sweep::record::RunRecord;

/// Frame sizes the by-size table groups runs into: paths below each bound, with its label.
const SIZES: [(f64, &str); 5] = [
    (16_384.0, "below 16 Ki"),
    (65_536.0, "16 to 64 Ki"),
    (262_144.0, "64 to 256 Ki"),
    (1_048_576.0, "256 Ki to 1 Mi"),
    (f64::INFINITY, "1 Mi and more"),
];

/// Writes both tables.
pub(super) fn tables(md: &mut String, finished: &[Finished]) {
    let rows: Vec<&RunRecord> = finished
        .iter()
        .flat_map(|f| &f.records)
        .filter(|r| r.succeeded() && r.text("mode").as_deref() == Some(Mode::Simulate.label()))
        .collect();
    let as_rows: Vec<&dyn Row> = rows.iter().map(|r| *r as &dyn Row).collect();
    let policies = distinct(&as_rows, "scheduler");
    decisions(md, &rows, &policies);
    by_size(md, &rows, &policies);
}

/// Returns the sum of a column over the rows `keep` keeps.
fn sum(rows: &[&RunRecord], keep: &dyn Fn(&RunRecord) -> bool, column: &str) -> f64 {
    rows.iter()
        .filter(|r| keep(r))
        .filter_map(|r| r.number(column))
        .sum()
}

/// Returns a column's text in a row (empty when absent).
fn text(r: &RunRecord, column: &str) -> String {
    r.text(column).unwrap_or_default()
}

/// The policies' own cost: wall seconds per decision, and their share of the runs' wall
/// time, on every platform and on the clusters alone.
fn decisions(md: &mut String, rows: &[&RunRecord], policies: &[String]) {
    let _ = writeln!(
        md,
        "## The policies' own cost\n\nWall time inside each policy (its calls, and what it does \
         with the news of finished jobs between them) over every simulated run above (runs \
         share the machine's cores, so wall times are inflated alike): the time of one \
         decision (one call; a planning policy places several jobs per call) and its share of \
         the runs' wall time, over all platforms and over the clusters (`cluster4a`, \
         `cluster8h`) alone, where jobs are smallest.\n\n\
         | policy | decisions | jobs run | µs per decision | share of wall | share on clusters |\n\
         |---|---|---|---|---|---|"
    );
    for p in policies {
        let all = |r: &RunRecord| text(r, "scheduler") == *p;
        let clusters = |r: &RunRecord| all(r) && text(r, "platform").starts_with("cluster");
        let calls = sum(rows, &all, "scheduler_calls");
        let share = |keep: &dyn Fn(&RunRecord) -> bool| {
            let wall = sum(rows, keep, "wall_s");
            if wall > 0.0 {
                format!("{:.1}%", 100.0 * sum(rows, keep, "scheduler_wall_s") / wall)
            } else {
                "-".to_owned()
            }
        };
        let _ = writeln!(
            md,
            "| {p} | {calls:.0} | {:.0} | {:.1} | {} | {} |",
            sum(rows, &all, "jobs"),
            sum(rows, &all, "scheduler_wall_s") / calls.max(1.0) * 1e6,
            share(&all),
            share(&clusters),
        );
    }
    let _ = writeln!(md);
}

/// Returns a run's paths: pixels times samples.
fn paths(r: &RunRecord) -> f64 {
    ["width_px", "height_px", "spp"]
        .iter()
        .map(|c| r.number(c).unwrap_or(0.0))
        .product()
}

/// The simulator's own cost by policy and frame size: wall microseconds per traced ray, and
/// the shares of the runs' wall time in the policy, the kernels, routing (the jobs' time
/// outside the kernels) and the engine (the rest).
fn by_size(md: &mut String, rows: &[&RunRecord], policies: &[String]) {
    let _ = writeln!(
        md,
        "## The simulator's own cost\n\nWall time of the same runs per ray traced, by policy \
         and frame size (paths: pixels times samples), and where it went: inside the policy, \
         inside the kernels, in routing (the jobs' time outside the kernels: shading, finding \
         each ray's next block, queueing it) and in the engine (the rest: events, transfers, \
         bookkeeping). A run's summary has the same figures under `cost`.\n\n\
         | policy | paths | runs | µs per ray | policy | kernels | routing | engine |\n\
         |---|---|---|---|---|---|---|---|"
    );
    for p in policies {
        let mut below = 0.0;
        for (bound, label) in SIZES {
            let from = std::mem::replace(&mut below, bound);
            let keep =
                |r: &RunRecord| text(r, "scheduler") == *p && (from..bound).contains(&paths(r));
            let runs = rows.iter().filter(|r| keep(r)).count();
            let wall = sum(rows, &keep, "wall_s");
            if runs == 0 || wall <= 0.0 {
                continue;
            }
            let split = WallSplit {
                wall_s: wall,
                scheduler_wall_s: sum(rows, &keep, "scheduler_wall_s"),
                job_wall_s: sum(rows, &keep, "job_wall_s"),
                kernel_wall_s: sum(rows, &keep, "kernel_wall_s"),
            };
            let cost = RunCost::new(split, (sum(rows, &keep, "rays") as u64, 0), None);
            let percent = |share: f64| format!("{:.0}%", 100.0 * share);
            let _ = writeln!(
                md,
                "| {p} | {label} | {runs} | {:.2} | {} | {} | {} | {} |",
                cost.per_ray_wall_s * 1e6,
                percent(cost.policy_share),
                percent(cost.kernel_share),
                percent(cost.routing_share),
                percent(cost.engine_share),
            );
        }
    }
    let _ = writeln!(md);
}
