//! `REPORT.md`: each experiment's plots, and the paper's reported figures beside ours, with
//! each gap stated, as the claims of its `[report]` state them; then the policies' own cost,
//! the timelines and this machine.

use std::fmt::Write as _;
use std::path::PathBuf;

use minijinja::value::Value;

use super::Finished;
use super::comparisons::{self, Figures};
use super::machine::Machine;
use crate::error::HarnessError;
use crate::scale::paper_frame;
use crate::scale::similar::{SIMILAR_BOUND, SIMILAR_TOLERANCE};
use crate::scale::{RAY_WEIGHT_BOUND, RAY_WEIGHT_TOLERANCE};
use crate::schema::TableKind;
use crate::schema::prose;
use crate::sweep::map;
use crate::sweep::plots::{Row, at_paper_frame, in_paper_regime};

/// Returns the report of the finished experiments.
pub fn write(
    finished: &[Finished],
    timelines: &[PathBuf],
    machine: &Machine,
    timelines_wall_s: f64,
    quick: bool,
) -> Result<String, HarnessError> {
    let mut md = String::new();
    let total: f64 = finished.iter().map(|f| f.wall_s).sum::<f64>() + timelines_wall_s;
    let _ = writeln!(md, "# Results\n");
    let _ = writeln!(
        md,
        "Written by `harness reproduce{}` in {:.0} s of wall time. Every number below is \
         simulated time on the shipped platforms (device models from published \
         specifications), with the real path tracer and kernels producing the real rays; \
         throughput is rays shot per simulated second. The exceptions are measured on this \
         machine, by the wall clock: the live runs of sim-vs-live and the section on this \
         machine. Our scenes are tens of megabytes, \
         not the paper's tens of gigabytes, so memories are the paper's share of its scene \
         and ray queues are far smaller than the paper's.\n",
        if quick { " --quick" } else { "" },
        total
    );
    let share = |wall_s: f64| 100.0 * wall_s / total.max(f64::MIN_POSITIVE);
    let mut heaviest: Vec<(&str, f64)> = finished
        .iter()
        .map(|f| (f.experiment.name.as_str(), f.wall_s))
        .chain([("timelines", timelines_wall_s)])
        .collect();
    heaviest.sort_by(|a, b| b.1.total_cmp(&a.1));
    let heaviest: Vec<String> = heaviest
        .iter()
        .take(3)
        .map(|(name, wall_s)| format!("{name} ({:.0}%)", share(*wall_s)))
        .collect();
    let _ = writeln!(
        md,
        "Most of the wall time went to {}.\n\n\
         | experiment | runs | failed | wall (s) | share of wall |\n|---|---|---|---|---|",
        heaviest.join(", ")
    );
    for f in finished {
        let failed = f.records.iter().filter(|r| !r.succeeded()).count();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.0} | {:.0}% |",
            f.experiment.name,
            f.records.len(),
            failed,
            f.wall_s,
            share(f.wall_s)
        );
    }
    let _ = writeln!(
        md,
        "| timelines | {} | 0 | {timelines_wall_s:.0} | {:.0}% |\n",
        schedulers::registry::POLICIES.len(),
        share(timelines_wall_s)
    );
    let mut sections = String::new();
    let mut claims = Vec::new();
    for f in finished {
        claims.extend(section(&mut sections, f)?);
    }
    claims_table(&mut md, &claims);
    paper_frame_section(&mut md);
    md.push_str(&sections);
    super::cost::tables(&mut md, finished);
    let _ = writeln!(md, "## Timelines\n");
    let _ = writeln!(
        md,
        "One run of each policy: the kitchen on the workstation with every GPU, 64 blocks, \
         GPU memories of 1/16 of the scene. Rows are devices and channels; colours are job \
         and transfer kinds (`dummy` marks a GPU busy with a copy it cannot overlap).\n"
    );
    for file in timelines
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "png"))
    {
        let _ = writeln!(md, "![{}]({})\n", file.display(), file.display());
    }
    this_machine(&mut md, machine);
    Ok(md)
}

/// The paper's Fig. 2 on this machine's real devices, and the measured platform.
fn this_machine(md: &mut String, machine: &Machine) {
    let c = &machine.calibration;
    let _ = writeln!(md, "## This machine (`harness calibrate`)\n");
    let _ = writeln!(
        md,
        "**Paper (Fig. 2):** job time grows linearly with the ray queue. **Ours, measured:** \
         real RayIntersect and ShadowRayIntersect jobs of 256 to 16384 rays from the kitchen, \
         timed by the wall clock on one CPU core and on the wgpu adapter, with each line \
         fitted; the platform file [`local-calibrated.toml`](local-calibrated.toml) holds the \
         measured models, CSV: [`machine-jobs.csv`](machine-jobs.csv). Wall-clock figures: a \
         rerun gives other numbers.\n"
    );
    for file in machine
        .files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "png"))
    {
        let _ = writeln!(md, "![{}]({})\n", file.display(), file.display());
    }
    let _ = writeln!(
        md,
        "| device | job kind | TSetup (us) | per ray (ns) | R2 | jobs |\n|---|---|---|---|---|---|"
    );
    for d in &c.devices {
        for (kind, l) in &d.per_ray {
            let _ = writeln!(
                md,
                "| {} | {kind} | {:.1} | {:.1} | {:.3} | {} |",
                d.device,
                l.setup_s * 1e6,
                l.slope * 1e9,
                l.r2,
                l.jobs
            );
        }
    }
    let catalog = schedulers::platform::catalog::Catalog::shipped();
    let _ = writeln!(md);
    for (d, assumed) in c.devices.iter().zip(["local-core", "lavapipe"]) {
        let model = catalog.get(assumed).expect("shipped models");
        let _ = writeln!(
            md,
            "- {}: {:.2} GFLOPS of weighted work measured (R2 {:.3}), against the {:.2} that \
             the catalog's `{assumed}` assumes.",
            d.device,
            d.gflops(),
            d.work.r2,
            model.gflops * model.efficiency
        );
    }
    let _ = writeln!(
        md,
        "- disk reads: {:.0} MB/s, latency {:.2} ms (R2 {:.3}{}).",
        c.disk.bandwidth_b_s / 1e6,
        c.disk.latency_s * 1e3,
        c.disk.r2,
        if c.disk.trusted {
            ""
        } else {
            "; from the page cache"
        }
    );
    if let Some(u) = &c.upload {
        let _ = writeln!(
            md,
            "- uploads to the adapter (1 to 64 MiB): {:.0} MB/s, latency {:.0} us (R2 {:.3}).",
            u.bandwidth_b_s / 1e6,
            u.latency_s * 1e6,
            u.r2
        );
    }
    if let Some(f) = &c.in_frame {
        let _ = writeln!(
            md,
            "\n**Inside live frames** (the kitchen in 16 blocks, work-queue, main memory 4 \
             blocks, GPU memory 2; the CPU devices alone, then every device), what the platform \
             file's models take: jobs handed to device threads while the other devices work, \
             blocks read from their files and uploaded while jobs run.\n"
        );
        for (kind, line) in [("CPU device", Some(f.cpu)), ("GPU device", f.gpu)] {
            if let Some(l) = line {
                let _ = writeln!(
                    md,
                    "- {kind} jobs: setup {:.0} us and {:.2} GFLOPS of weighted work (R2 {:.3}, {} jobs).",
                    l.setup_s * 1e6,
                    1e-9 / l.slope,
                    l.r2,
                    l.jobs
                );
            }
        }
        let _ = writeln!(
            md,
            "- block reads: {:.2} ms each beyond the probe's bandwidth ({} reads).",
            f.disk.latency_s * 1e3,
            f.disk.samples
        );
        if let Some(u) = &f.upload {
            let _ = writeln!(
                md,
                "- block uploads: {:.2} ms each beyond the probe's bandwidth ({} uploads).",
                u.latency_s * 1e3,
                u.samples
            );
        }
    }
    let _ = writeln!(md);
}

/// A row of the table of claims: the experiment, the paper's statement, and the claim's
/// `cell` over our rows at our size, over the paper-regime rows at our frame (`None`: no such
/// rows), and over the rows of each paper frame that ran (its name and cell).
struct ClaimRow {
    experiment: String,
    paper: String,
    small: String,
    regime: Option<String>,
    frames: Vec<(&'static str, String)>,
}

/// The table of claims: per claim of the paper, its figure, ours at our size, ours with the
/// paper's bytes at our queues (the runs under a `regimes` preset at the experiment's frame),
/// and ours at the paper's frame (a preset at the frames the paper is assumed to render).
fn claims_table(md: &mut String, rows: &[ClaimRow]) {
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        md,
        "## The paper's claims at our size, with the paper's bytes, and at the paper's frame\n\n\
         Each claim as the paper states it; our figure at the experiment's own size; our \
         figure with the paper's bytes and our queues (the same runs under a preset of the \
         paper's scene bytes, memories and disks: `regime` column); and our figure at the \
         paper's frame (a preset and the frame the paper is assumed to render, at the ends \
         and middle of its assumed paths: `paper_frame` column; the assumptions are in the \
         section \"The paper's frame\"). Intervals are 95% over seeds where an experiment \
         has several. The sections below give each claim in full.\n\n\
         | experiment | the paper | ours | the paper's bytes, our queues | the paper's frame \
         |\n|---|---|---|---|---|"
    );
    let cell = |t: &str| t.trim().replace('|', "/").replace('\n', " ");
    for r in rows {
        let frames: Vec<String> = r
            .frames
            .iter()
            .map(|(frame, text)| format!("**{}**: {}", frame_label(frame), cell(text)))
            .collect();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} |",
            r.experiment,
            cell(&r.paper),
            cell(&r.small),
            r.regime.as_deref().map_or("not run".into(), cell),
            if frames.is_empty() {
                "not run".into()
            } else {
                frames.join("; ")
            }
        );
    }
    md.push('\n');
}

/// The paper's frame and scene as assumed, and the ratios they imply on the paper's
/// workstation.
fn paper_frame_section(md: &mut String) {
    let _ = writeln!(
        md,
        "## The paper's frame\n\n\
         The excerpt gives the paper's hardware but not its frame or its scene's bytes; these \
         are assumed (`harness/src/scale/paper_frame.rs`). The \"paper's frame\" column \
         above renders the frames `{}` under the `paper-boeing777` preset. Below them, the \
         ratios the assumptions imply on the paper's workstation, nominal and over every \
         end of the ranges. A similar frame would stand for the paper's frame with fewer \
         paths traced only within `SIMILAR_BOUND` = {} (section \"similarity\").\n",
        paper_frame::frame_names()
            .iter()
            .map(|n| frame_label(n))
            .collect::<Vec<_>>()
            .join(", "),
        SIMILAR_BOUND
    );
    let _ = writeln!(md, "{}", paper_frame::markdown());
}

/// Returns a paper frame's name with its size.
fn frame_label(name: &str) -> String {
    match paper_frame::frame(name) {
        Some((w, h, spp)) => format!(
            "{name} ({w}x{h} x {spp} spp, {:.2} M paths)",
            f64::from(w) * f64::from(h) * f64::from(spp) / 1e6
        ),
        None => name.to_owned(),
    }
}

/// Renders a claim's template over figures, naming the field at fault.
fn render(
    e: &crate::schema::experiment::Experiment,
    i: usize,
    field: &str,
    template: &str,
    figures: Figures,
) -> Result<String, HarnessError> {
    prose::render(template, Value::from(figures)).map_err(|message| HarnessError::Experiment {
        experiment: e.name.clone(),
        message: format!("field `report.claim[{i}].{field}`: {message}"),
    })
}

/// Writes an experiment's section: its plots and its claims' prose over the rows at its own
/// size (rows under a paper-regime preset are left to the table of claims). Returns its rows
/// of the table of claims.
fn section(md: &mut String, f: &Finished) -> Result<Vec<ClaimRow>, HarnessError> {
    let e = &f.experiment;
    let _ = writeln!(md, "## {}\n\n{}\n", e.name, e.description);
    let points = e.map.as_ref().map(|_| map::TABLE.to_owned());
    let csvs: Vec<String> = std::iter::once(format!("{}.csv", e.name))
        .chain(
            e.tables
                .iter()
                .chain(&points)
                .map(|t| format!("{}-{t}.csv", e.name)),
        )
        .map(|c| format!("[`{c}`]({c})"))
        .collect();
    let _ = writeln!(
        md,
        "Frame {}x{}, {} spp, {} blocks; CSV: {}.\n",
        e.render.width,
        e.render.height,
        e.render.spp,
        e.render.blocks,
        csvs.join(", ")
    );
    for s in &SHORTCUTS {
        if let Some(line) = shortcut_bound(f, s, s.bound) {
            let _ = writeln!(md, "{line}\n");
        }
    }
    for file in f
        .files
        .iter()
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
    {
        let _ = writeln!(md, "![{}]({})\n", file.display(), file.display());
    }
    // Each claim's prose sees its own figures, and those of the named claims before it.
    let mut named = Figures::new();
    let mut table = Vec::new();
    for (i, claim) in e.report.claims.iter().enumerate() {
        let rows: Vec<&dyn Row> = match f.tables.get(&claim.table) {
            Some(rows) => rows.iter().map(|r| r as &dyn Row).collect(),
            None if claim.table == "runs" => f.records.iter().map(|r| r as &dyn Row).collect(),
            None if claim.table == map::TABLE => f.points.iter().map(|r| r as &dyn Row).collect(),
            None => Vec::new(),
        };
        let (framed, rows): (Vec<&dyn Row>, Vec<&dyn Row>) =
            rows.into_iter().partition(|r| at_paper_frame(*r));
        let (paper, small): (Vec<&dyn Row>, Vec<&dyn Row>) =
            rows.into_iter().partition(|r| in_paper_regime(*r));
        let figures = comparisons::figures(claim, &small);
        let with_named = |figures: &Figures| {
            let mut context = named.clone();
            context.extend(figures.clone());
            context
        };
        if !claim.text.is_empty() {
            let text = render(e, i, "text", &claim.text, with_named(&figures))?;
            let _ = writeln!(md, "{}\n", text.trim_end());
        }
        if !claim.cell.is_empty() {
            let regime = if paper.is_empty() {
                None
            } else {
                let figures = comparisons::figures(claim, &paper);
                Some(render(e, i, "cell", &claim.cell, with_named(&figures))?)
            };
            let mut frames = Vec::new();
            for name in paper_frame::frame_names() {
                let rows: Vec<&dyn Row> = framed
                    .iter()
                    .copied()
                    .filter(|r| r.text("paper_frame").as_deref() == Some(name))
                    .collect();
                if !rows.is_empty() {
                    let figures = comparisons::figures(claim, &rows);
                    frames.push((
                        name,
                        render(e, i, "cell", &claim.cell, with_named(&figures))?,
                    ));
                }
            }
            table.push(ClaimRow {
                experiment: e.name.clone(),
                paper: claim.paper.clone(),
                small: render(e, i, "cell", &claim.cell, with_named(&figures))?,
                regime,
                frames,
            });
        }
        if !claim.name.is_empty() {
            named.insert(claim.name.clone(), Value::from(figures));
        }
    }
    Ok(table)
}

/// A shortcut whose reach an experiment measures against the truth, and the bound every
/// other shipped experiment keeps to.
struct Shortcut {
    /// The table the measuring experiment writes.
    table: TableKind,
    /// Its factor's column.
    along: &'static str,
    /// Its factor's symbol in prose.
    symbol: &'static str,
    /// The error column held within the tolerance, and its words.
    column: &'static str,
    error: &'static str,
    tolerance: f64,
    /// What the bound limits, and where it is set.
    held: &'static str,
    bound: u64,
    constant: &'static str,
    file: &'static str,
}

/// The ray weight and the similar frame.
const SHORTCUTS: [Shortcut; 2] = [
    Shortcut {
        table: TableKind::Weights,
        along: "ray_weight",
        symbol: "W",
        column: "frame_time_error",
        error: "frame-time error",
        tolerance: RAY_WEIGHT_TOLERANCE,
        held: "weigh rays",
        bound: RAY_WEIGHT_BOUND,
        constant: "RAY_WEIGHT_BOUND",
        file: "harness/src/scale/mod.rs",
    },
    Shortcut {
        table: TableKind::Similarity,
        along: "similar",
        symbol: "L",
        column: "throughput_error",
        error: "throughput error",
        tolerance: SIMILAR_TOLERANCE,
        held: "cut frames",
        bound: SIMILAR_BOUND,
        constant: "SIMILAR_BOUND",
        file: "harness/src/scale/similar.rs",
    },
];

/// Returns, for an experiment that writes a shortcut's table, how far its rows keep every
/// error within the shortcut's tolerance against `bound` (the shipped experiments' bound):
/// a warning when this run measured less.
fn shortcut_bound(f: &Finished, s: &Shortcut, bound: u64) -> Option<String> {
    let rows = f.tables.get(s.table.name())?;
    let rows: Vec<&dyn Row> = rows.iter().map(|r| r as &dyn Row).collect();
    let reached = comparisons::reach(&rows, s.along, s.column, s.tolerance);
    let measured = reached.value.as_deref().and_then(|v| v.parse::<u64>().ok());
    let symbol = s.symbol;
    let beyond = (reached.beyond).map_or(String::new(), |b| format!(" ({symbol} = {b} is not)"));
    let within = format!(
        "every {} stays within {:.0}% of its truth",
        s.error,
        s.tolerance * 100.0
    );
    let held = format!(
        "the shipped experiments {} at most `{}` = {bound} ({})",
        s.held, s.constant, s.file
    );
    Some(match measured {
        Some(w) if w >= bound => {
            format!("At this size {within} up to {symbol} = {w}{beyond}; {held}.")
        }
        _ => format!(
            "> **Warning:** at this size {within} only up to {symbol} = {}{beyond}, below the \
             bound: {held}. Lower the bound, or measure at the size the experiments run.",
            measured.map_or("none".into(), |w| w.to_string())
        ),
    })
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::*;
    use crate::schema::experiment::Experiment;
    use crate::sweep::{SweepOptions, SweepOutcome, run_experiment};

    /// An experiment file no code knows of, with a claim of its own.
    const TOY: &str = r#"
description = "a toy: two policies on the Cornell box"

[render]
width = 8
height = 8
spp = 1
blocks = 4

[[grid]]
scenes = ["cornell"]
platforms = ["serial"]
schedulers = ["work-queue", "greedy-locality"]
depths = [2]
seeds = [1, 2]

[[report.claim]]
paper = "the policies differ."
kind = "mean"
by = ["scene"]
columns = ["frame_time_s", "rays"]
ratio = { of = "greedy-locality", against = ["work-queue"] }
text = '''
**Paper:** {{ paper }}

{% for g in groups %}
- {{ g.scene }}: {{ g.ranked|ranked(4, 1000) }}; {{ g.runs }} runs of {{ g.values.rays|fixed(0) }} rays; greedy-locality against work-queue {{ g.ratio|change(1) }}.
{% endfor %}
'''
"#;

    /// Returns an experiment's outcome as finished (no files, no wall time).
    fn finished(experiment: Experiment, outcome: SweepOutcome) -> Finished {
        Finished {
            experiment,
            records: outcome.records,
            tables: outcome.tables,
            points: outcome.points,
            files: Vec::new(),
            wall_s: 0.0,
        }
    }

    #[test]
    fn a_measured_ray_weight_below_the_bound_is_a_warning() {
        let out = tempfile::tempdir().unwrap();
        let (experiment, outcome) = crate::sweep::weights::tests::weighed(out.path());
        let errors: Vec<f64> = outcome.tables["weights"]
            .iter()
            .map(|r| r.number("frame_time_error").unwrap())
            .collect();
        let within = errors.iter().all(|&e| e <= RAY_WEIGHT_TOLERANCE);
        let finished = finished(experiment, outcome);
        let line = |bound| shortcut_bound(&finished, &SHORTCUTS[0], bound).unwrap();
        assert!(line(3).starts_with("> **Warning:**"), "{}", line(3));
        assert!(line(3).contains("`RAY_WEIGHT_BOUND` = 3"), "{}", line(3));
        assert_eq!(
            line(2).starts_with("> **Warning:**"),
            !within,
            "{}",
            line(2)
        );
        assert!(line(1).starts_with("At this size every"), "{}", line(1));
        let mut md = String::new();
        section(&mut md, &finished).unwrap();
        assert!(md.contains(&line(RAY_WEIGHT_BOUND)), "{md}");
        let runs = Finished {
            tables: BTreeMap::new(),
            ..finished
        };
        assert_eq!(
            shortcut_bound(&runs, &SHORTCUTS[0], 1),
            None,
            "no weights table"
        );
    }

    #[test]
    fn the_regime_map_s_claims_count_cells_from_the_points() {
        let experiment = Experiment::load("regime-map").unwrap();
        let runs = map::tests::runs();
        let rows: Vec<&dyn Row> = runs.iter().map(|r| r as &dyn Row).collect();
        let points = map::points(experiment.map.as_ref().unwrap(), &rows);
        let finished = Finished {
            experiment,
            records: Vec::new(),
            tables: Default::default(),
            points,
            files: Vec::new(),
            wall_s: 0.0,
        };
        let mut md = String::new();
        section(&mut md, &finished).unwrap();
        for expected in [
            "[`regime-map-points.csv`](regime-map-points.csv)",
            "**ws**, 4 cells. Cells won: budge2009 2, gmb 1, work-queue 1; budge2009 wins the most.",
            "gmb is faster in 2 of 4 cells; its frame time over budge2009's ranges from 0.80 to 2.00.",
            "  - block scale 1.0 (a block's upload to a GPU 0.1 to 0.1 jobs, its read off the \
             disk 0.5 to 0.5): 2 spp with 4.0 blocks of main memory (200 rays / job; 0.889).\n  \
             - block scale 10.0",
        ] {
            assert!(md.contains(expected), "{expected:?} is not in\n{md}");
        }
    }

    #[test]
    fn an_experiment_file_s_claim_renders_in_its_section() {
        let experiment = Experiment::parse("toy", TOY).unwrap();
        let out = tempfile::tempdir().unwrap();
        let options = SweepOptions {
            threads: Some(1),
            progress: false,
        };
        let outcome = run_experiment(&experiment, out.path(), options).unwrap();
        let mean = |policy: Option<&str>, column: &str| {
            let values: Vec<f64> = (outcome.records.iter())
                .filter(|r| policy.is_none() || r.text("scheduler").as_deref() == policy)
                .filter_map(|r| r.number(column))
                .collect();
            values.iter().sum::<f64>() / values.len() as f64
        };
        let (wq, gl) = (
            mean(Some("work-queue"), "frame_time_s"),
            mean(Some("greedy-locality"), "frame_time_s"),
        );
        let ranked = if gl > wq {
            format!(
                "greedy-locality {:.4} > work-queue {:.4}",
                gl * 1e3,
                wq * 1e3
            )
        } else {
            format!(
                "work-queue {:.4} > greedy-locality {:.4}",
                wq * 1e3,
                gl * 1e3
            )
        };
        let expected = format!(
            "**Paper:** the policies differ.\n\n- cornell: {ranked}; 4 runs of {:.0} rays; \
             greedy-locality against work-queue {:+.1}%.\n\n",
            mean(None, "rays"),
            (gl / wq - 1.0) * 100.0
        );
        let finished = finished(experiment, outcome);
        let mut md = String::new();
        section(&mut md, &finished).unwrap();
        assert!(
            md.ends_with(&expected),
            "{md}\nexpected the end:\n{expected}"
        );
    }
}
