//! `REPORT.md`: each experiment's plots, and the paper's reported figures beside ours, with
//! each gap stated.

use std::fmt::Write as _;
use std::path::PathBuf;

use std::collections::BTreeMap;

use super::Finished;
use super::machine::Machine;
use crate::mode::Mode;
use crate::sweep::fit::{Fit, fit};
use crate::sweep::plots::mean_and_interval;
use crate::sweep::record::RunRecord;
use crate::sweep::tables::DetailRow;

/// Returns the report of the finished experiments.
pub fn write(
    finished: &[Finished],
    timelines: &[PathBuf],
    machine: &Machine,
    timelines_wall_s: f64,
    quick: bool,
) -> String {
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
    let _ = writeln!(
        md,
        "| experiment | runs | failed | wall (s) |\n|---|---|---|---|"
    );
    for f in finished {
        let failed = f.records.iter().filter(|r| r.status != "ok").count();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {:.0} |",
            f.experiment.name,
            f.records.len(),
            failed,
            f.wall_s
        );
    }
    let _ = writeln!(
        md,
        "| timelines | {} | 0 | {timelines_wall_s:.0} |\n",
        schedulers::registry::POLICIES.len()
    );
    for f in finished {
        section(&mut md, f);
    }
    policy_cost(&mut md, finished);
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
    md
}

/// The policies' own cost over every simulated run above: wall seconds per decision, and
/// their share of the runs' wall time, on every platform and on the clusters alone.
fn policy_cost(md: &mut String, finished: &[Finished]) {
    let rows: Vec<&RunRecord> = finished
        .iter()
        .flat_map(|f| &f.records)
        .filter(|r| r.status == "ok" && r.mode == Mode::Simulate)
        .collect();
    let _ = writeln!(
        md,
        "## The policies' own cost\n\nWall time inside each policy over every simulated run \
         above (runs share the machine's cores, so wall times are inflated alike): the \
         time of one decision (one call; a planning policy places several jobs per call) \
         and its share of the runs' wall time, over all platforms and over the clusters \
         (`cluster4a`, `cluster8h`) alone, where jobs are smallest.\n\n\
         | policy | decisions | jobs run | µs per decision | share of wall | share on clusters |\n\
         |---|---|---|---|---|---|"
    );
    let sum = |keep: &dyn Fn(&RunRecord) -> bool, column: &str| -> f64 {
        rows.iter()
            .filter(|r| keep(r))
            .filter_map(|r| r.number(column))
            .sum()
    };
    for p in distinct(&rows, "scheduler") {
        let all = |r: &RunRecord| r.scheduler == p;
        let clusters = |r: &RunRecord| r.scheduler == p && r.platform.starts_with("cluster");
        let calls = sum(&all, "scheduler_calls");
        let share = |keep: &dyn Fn(&RunRecord) -> bool| {
            let wall = sum(keep, "wall_s");
            if wall > 0.0 {
                format!("{:.1}%", 100.0 * sum(keep, "scheduler_wall_s") / wall)
            } else {
                "-".to_owned()
            }
        };
        let _ = writeln!(
            md,
            "| {p} | {calls:.0} | {:.0} | {:.1} | {} | {} |",
            sum(&all, "jobs"),
            sum(&all, "scheduler_wall_s") / calls.max(1.0) * 1e6,
            share(&all),
            share(&clusters),
        );
    }
    let _ = writeln!(md);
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

/// Writes one experiment's section: description, plots, and the paper beside ours.
fn section(md: &mut String, f: &Finished) {
    let e = &f.experiment;
    let _ = writeln!(md, "## {}\n\n{}\n", e.name, e.description);
    let csvs: Vec<String> = std::iter::once(format!("{}.csv", e.name))
        .chain(e.tables.iter().map(|t| format!("{}-{t}.csv", e.name)))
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
    for file in f
        .files
        .iter()
        .filter(|p| p.extension().is_some_and(|x| x == "png"))
    {
        let _ = writeln!(md, "![{}]({})\n", file.display(), file.display());
    }
    let ok: Vec<&RunRecord> = f.records.iter().filter(|r| r.status == "ok").collect();
    match e.name.as_str() {
        "fig1-workstation" => fig1(md, &ok),
        "cluster-scaling" => scaling(md, &ok),
        "bounces" => bounces(md, &ok, table(f, "bounces")),
        "prediction" => prediction(md, &ok),
        "stability" => stability(md, &ok),
        "latency-hiding" => latency(md, &ok),
        "efficiency" => efficiency(md, &ok),
        "calibration" => calibration(md, table(f, "jobs")),
        "speed-accuracy" => speed_accuracy(md, &ok, table(f, "passes")),
        "sim-vs-live" => sim_vs_live(md, &ok, &f.records),
        _ => {}
    }
}

/// Returns an experiment's rows of a detail table (none if it wrote no such table).
fn table<'a>(f: &'a Finished, name: &str) -> &'a [DetailRow] {
    f.tables.get(name).map_or(&[], Vec::as_slice)
}

/// Returns a detail row's column as text.
fn cell(row: &DetailRow, column: &str) -> String {
    row.text(column).unwrap_or_default()
}

/// Returns a detail row's column as a number (NaN when it is not one).
fn value(row: &DetailRow, column: &str) -> f64 {
    row.number(column).unwrap_or(f64::NAN)
}

/// Returns the mean of a column over the rows that `keep` selects, if any has a value.
fn mean(rows: &[&RunRecord], keep: impl Fn(&RunRecord) -> bool, column: &str) -> Option<f64> {
    let values: Vec<f64> = rows
        .iter()
        .filter(|r| keep(r))
        .filter_map(|r| r.number(column))
        .collect();
    (!values.is_empty()).then(|| mean_and_interval(&values).0)
}

/// Returns the distinct values of a column, in row order.
fn distinct(rows: &[&RunRecord], column: &str) -> Vec<String> {
    let mut values: Vec<String> = Vec::new();
    for r in rows {
        let v = r.text(column).unwrap_or_default();
        if !values.contains(&v) {
            values.push(v);
        }
    }
    values
}

/// Returns the policies ranked by mean throughput over the selected rows.
fn ranking(rows: &[&RunRecord], keep: impl Fn(&RunRecord) -> bool) -> Vec<(String, f64)> {
    let mut ranked: Vec<(String, f64)> = distinct(rows, "scheduler")
        .into_iter()
        .filter_map(|p| {
            mean(
                rows,
                |r| keep(r) && r.scheduler == p,
                "throughput_rays_per_s",
            )
            .map(|t| (p, t))
        })
        .collect();
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1));
    ranked
}

/// Writes a ranking as a sentence.
fn ranked_list(ranked: &[(String, f64)]) -> String {
    ranked
        .iter()
        .map(|(p, t)| format!("{p} {:.3}", t / 1e6))
        .collect::<Vec<_>>()
        .join(" > ")
}

/// Returns `a` against `b` as a signed percentage.
fn percent(a: f64, b: f64) -> String {
    format!("{:+.1}%", (a / b - 1.0) * 100.0)
}

fn fig1(md: &mut String, rows: &[&RunRecord]) {
    let _ = writeln!(
        md,
        "**Paper (Fig. 1):** throughput grows as GPUs are added; gmb is ahead of every other \
         method, up to 8% ahead of budge2009 with all four GPUs.\n\n**Ours** (M rays/s, with \
         all four GPUs):\n"
    );
    for scene in distinct(rows, "scene") {
        for pages in distinct(rows, "pages") {
            let keep = |r: &RunRecord| {
                r.scene == scene && r.composition == "2cpu+4gpu" && r.pages.to_string() == pages
            };
            let ranked = ranking(rows, keep);
            let of = |p: &str| ranked.iter().find(|(n, _)| n == p).map(|(_, t)| *t);
            let gap = match (of("gmb"), of("budge2009")) {
                (Some(g), Some(b)) => format!("gmb against budge2009: {}", percent(g, b)),
                _ => String::new(),
            };
            let _ = writeln!(
                md,
                "- {scene}{}: {}. {gap}.",
                if pages == "true" {
                    " (fixed-size pages)"
                } else {
                    ""
                },
                ranked_list(&ranked)
            );
        }
    }
    let _ = writeln!(md);
}

fn scaling(md: &mut String, rows: &[&RunRecord]) {
    let _ = writeln!(
        md,
        "**Paper:** throughput scales with nodes on both clusters (the excerpt gives no \
         number for this figure).\n\n**Ours:** throughput on the largest composition over \
         one node:\n"
    );
    for platform in distinct(rows, "platform") {
        let compositions = distinct(
            &rows
                .iter()
                .copied()
                .filter(|r| r.platform == platform)
                .collect::<Vec<_>>(),
            "composition",
        );
        let (Some(first), Some(last)) = (compositions.first(), compositions.last()) else {
            continue;
        };
        let speedups: Vec<String> = distinct(rows, "scheduler")
            .into_iter()
            .filter_map(|p| {
                let at = |c: &str| {
                    mean(
                        rows,
                        |r| r.platform == platform && r.composition == c && r.scheduler == p,
                        "throughput_rays_per_s",
                    )
                };
                Some(format!("{p} {:.2}x", at(last)? / at(first)?))
            })
            .collect();
        let _ = writeln!(
            md,
            "- {platform} ({last} over {first}): {}.",
            speedups.join(", ")
        );
    }
    let _ = writeln!(md);
}

fn bounces(md: &mut String, rows: &[&RunRecord], per_bounce: &[DetailRow]) {
    let _ = writeln!(
        md,
        "**Paper (Fig. 4):** throughput falls as paths grow longer and rays less coherent; \
         gmb degrades gracefully, the prior methods faster.\n\n**Ours:** throughput at the \
         longest path length over the shortest:\n"
    );
    let depths = distinct(rows, "depth");
    let (Some(first), Some(last)) = (depths.first(), depths.last()) else {
        return;
    };
    let mut kept: Vec<(String, f64)> = distinct(rows, "scheduler")
        .into_iter()
        .filter_map(|p| {
            let at = |d: &str| {
                mean(
                    rows,
                    |r| r.scheduler == p && r.text("depth").as_deref() == Some(d),
                    "throughput_rays_per_s",
                )
            };
            Some((p.clone(), at(last)? / at(first)?))
        })
        .collect();
    kept.sort_by(|a, b| b.1.total_cmp(&a.1));
    let list: Vec<String> = kept
        .iter()
        .map(|(p, k)| format!("{p} {:.0}%", k * 100.0))
        .collect();
    let _ = writeln!(
        md,
        "- depth {last} over depth {first}: {}.",
        list.join(", ")
    );
    // Per bounce, at the longest path length: rays created at each bounce, as a share of the
    // camera rays (the same for every policy: the same rays).
    let policy = per_bounce.first().map(|r| cell(r, "scheduler"));
    let longest: Vec<&DetailRow> = per_bounce
        .iter()
        .filter(|r| cell(r, "depth") == *last && Some(cell(r, "scheduler")) == policy)
        .collect();
    if let Some(camera) = longest.first().map(|r| value(r, "rays")) {
        let shares: Vec<String> = longest
            .iter()
            .map(|r| {
                format!(
                    "{} {:.0}%",
                    cell(r, "bounce"),
                    100.0 * value(r, "rays") / camera
                )
            })
            .collect();
        let _ = writeln!(
            md,
            "- rays (radiance and shadow) created at each bounce at depth {last}, against bounce 0: {}. \
             Throughput per bounce is each bounce's rays over the frame time \
             ([`bounces-bounces.csv`](bounces-bounces.csv)).",
            shares.join(", ")
        );
    }
    let _ = writeln!(md);
}

fn calibration(md: &mut String, jobs: &[DetailRow]) {
    let _ = writeln!(
        md,
        "**Paper (Fig. 2):** job time grows linearly with the size of the ray queue, which fits \
         its timing model. **Ours:** every job's simulated time against its rays, and the \
         least-squares line per device model and job kind:\n"
    );
    let mut points: BTreeMap<(String, String), Vec<(f64, f64)>> = BTreeMap::new();
    for row in jobs {
        points
            .entry((cell(row, "model"), cell(row, "kind")))
            .or_default()
            .push((value(row, "rays"), value(row, "seconds")));
    }
    let _ = writeln!(
        md,
        "| device model | job kind | TSetup (us) | per ray (ns) | R2 | jobs |\n|---|---|---|---|---|---|"
    );
    for ((model, kind), points) in &points {
        let Fit {
            intercept,
            slope,
            r2,
            points,
        } = fit(points);
        let _ = writeln!(
            md,
            "| {model} | {kind} | {:.1} | {:.2} | {r2:.3} | {points} |",
            intercept * 1e6,
            slope * 1e9
        );
    }
    let _ = writeln!(
        md,
        "\nIn simulate mode a job's time is its device model's cost of the kernel's work \
         (nodes and triangles), so the scatter is how far rays stand in for work.\n"
    );
}

fn speed_accuracy(md: &mut String, rows: &[&RunRecord], passes: &[DetailRow]) {
    let _ = writeln!(
        md,
        "**Paper:** not measured there. **Ours:** with progressive passes every policy renders \
         the same samples, so each pass has the same RMSE under every policy; the policies \
         differ in when they reach it. Simulated time to finish the last pass, with its RMSE \
         against the reference:\n"
    );
    let mut last: Vec<(String, f64, f64)> = Vec::new();
    for row in passes.iter().filter(|r| cell(r, "seed") == "1") {
        let (policy, t, e) = (
            cell(row, "scheduler"),
            value(row, "time_s"),
            value(row, "rmse"),
        );
        match last.iter_mut().find(|(p, _, _)| *p == policy) {
            Some(entry) => *entry = (policy, t, e),
            None => last.push((policy, t, e)),
        }
    }
    last.sort_by(|a, b| a.1.total_cmp(&b.1));
    let list: Vec<String> = last
        .iter()
        .map(|(p, t, e)| format!("{p} {t:.3} s (RMSE {e:.4})"))
        .collect();
    let _ = writeln!(md, "- {}.\n", list.join(", "));
    let _ = writeln!(
        md,
        "Throughput as noise on job durations grows: the timing model's mean relative error \
         (over the policies' runs) and each policy's throughput, mean over seeds. A noisy \
         duration is clamped at 5% of the exact one, so at high noise a few jobs that run far \
         faster than predicted weigh heavily in the mean relative error:\n"
    );
    let fixed: Vec<&RunRecord> = rows.iter().copied().filter(|r| !r.progressive).collect();
    for noise in distinct(&fixed, "noise") {
        let at = |r: &RunRecord| r.text("noise").as_deref() == Some(noise.as_str());
        let error = mean(&fixed, at, "timing_model_error").unwrap_or(f64::NAN);
        let _ = writeln!(
            md,
            "- noise {noise} (model error {:.0}%): {}",
            error * 100.0,
            ranked_list(&ranking(&fixed, at))
        );
    }
    let _ = writeln!(md);
}

fn prediction(md: &mut String, rows: &[&RunRecord]) {
    let _ = writeln!(
        md,
        "**Paper (Table 2, 4 homogeneous nodes, 50 runs):** Boeing 777: mis-ordering 11.4%, \
         mis-fetching 21.5%, total 32.9%, improvement over no prediction 68.1%; Sponza \
         museum: 10.8%, 13.1%, 24.0%, 84.5%.\n\n**Ours** (mean over the seeds):\n"
    );
    let _ = writeln!(
        md,
        "| scene | mis-ordering | mis-fetching | total | gmb-predict over gmb | runs |\n|---|---|---|---|---|---|"
    );
    for scene in distinct(rows, "scene") {
        let predict = |r: &RunRecord| r.scene == scene && r.scheduler == "gmb-predict";
        let rate =
            |c: &str| mean(rows, predict, c).map_or("-".into(), |v| format!("{:.1}%", v * 100.0));
        let throughput = |p: &str| {
            mean(
                rows,
                |r| r.scene == scene && r.scheduler == p,
                "throughput_rays_per_s",
            )
        };
        let improvement = match (throughput("gmb-predict"), throughput("gmb")) {
            (Some(a), Some(b)) => percent(a, b),
            _ => "-".into(),
        };
        let runs = rows.iter().filter(|r| predict(r)).count();
        let _ = writeln!(
            md,
            "| {scene} | {} | {} | {} | {improvement} | {runs} |",
            rate("figure.mis_ordering_rate"),
            rate("figure.mis_fetching_rate"),
            rate("figure.prediction_miss_rate")
        );
    }
    let _ = writeln!(md);
}

/// The simulator against live runs: each configuration's frame-time error, the policies'
/// order in both modes, and the live runs' budgets and images.
fn sim_vs_live(md: &mut String, rows: &[&RunRecord], all: &[RunRecord]) {
    let failed = all.iter().filter(|r| r.status != "ok").count();
    let _ = writeln!(
        md,
        "**Goal:** a frame-time error |sim - live| / live of 10% or less on this machine, and \
         the policies ranked alike. **Ours:** the platform this run's calibration step \
         measured (jobs, block reads and uploads timed inside live frames), simulated, against \
         live runs on the same devices; means over the seeds. Live figures are wall-clock \
         times on a shared machine: a rerun gives other numbers.\n"
    );
    let _ = writeln!(
        md,
        "| composition | policy | simulated (s) | live (s) | error | jobs sim / live | evictions sim / live |\n|---|---|---|---|---|---|---|"
    );
    let mut errors = Vec::new();
    let mut orders = Vec::new();
    for composition in distinct(rows, "composition") {
        let mut pairs = Vec::new();
        for policy in distinct(rows, "scheduler") {
            let of = |mode: Mode, column: &str| {
                mean(
                    rows,
                    |r| r.composition == composition && r.scheduler == policy && r.mode == mode,
                    column,
                )
            };
            let (Some(sim), Some(live)) = (
                of(Mode::Simulate, "frame_time_s"),
                of(Mode::Live, "frame_time_s"),
            ) else {
                continue;
            };
            let error = (sim - live).abs() / live;
            errors.push(error);
            pairs.push((policy.clone(), sim, live));
            let count = |mode, column| of(mode, column).map_or("-".into(), |v| format!("{v:.0}"));
            let _ = writeln!(
                md,
                "| {composition} | {policy} | {sim:.3} | {live:.3} | {:.1}% | {} / {} | {} / {} |",
                error * 100.0,
                count(Mode::Simulate, "jobs"),
                count(Mode::Live, "jobs"),
                count(Mode::Simulate, "evictions"),
                count(Mode::Live, "evictions"),
            );
        }
        orders.push((composition, pairs));
    }
    let _ = writeln!(md);
    if !errors.is_empty() {
        let within = errors.iter().filter(|&&e| e <= 0.10).count();
        let _ = writeln!(
            md,
            "- Frame-time error: mean {:.1}%, largest {:.1}%; {within} of {} configurations within 10%.",
            errors.iter().sum::<f64>() / errors.len() as f64 * 100.0,
            errors.iter().copied().fold(0.0, f64::max) * 100.0,
            errors.len()
        );
    }
    for (composition, pairs) in &orders {
        let order = |i: usize| {
            let mut sorted: Vec<&(String, f64, f64)> = pairs.iter().collect();
            sorted.sort_by(|a, b| [a.1, a.2][i].total_cmp(&[b.1, b.2][i]));
            sorted.iter().map(|p| p.0.as_str()).collect::<Vec<_>>()
        };
        let (sim, live) = (order(0), order(1));
        let (mut agree, mut total) = (0, 0);
        for (i, a) in pairs.iter().enumerate() {
            for b in &pairs[i + 1..] {
                total += 1;
                agree += usize::from((a.1 < b.1) == (a.2 < b.2));
            }
        }
        let _ = writeln!(
            md,
            "- {composition}: fastest first, simulated {}; live {}. {} ({agree} of {total} pairs in the same order).",
            sim.join(" < "),
            live.join(" < "),
            if sim == live {
                "The same order"
            } else {
                "The order differs"
            }
        );
    }
    let live: Vec<&&RunRecord> = rows.iter().filter(|r| r.mode == Mode::Live).collect();
    // A live run whose cache or adapter went over its budget fails, naming the budget.
    let over = all
        .iter()
        .filter(|r| r.mode == Mode::Live && r.status.contains("budget"))
        .count();
    let kept = over == 0
        && live.iter().all(|r| {
            matches!(
                (r.number("measured_main_peak_bytes"), r.number("main_memory_budget_bytes")),
                (Some(peak), Some(budget)) if peak <= budget
            )
        });
    let peak = live
        .iter()
        .filter_map(|r| {
            Some(r.number("measured_main_peak_bytes")? / r.number("main_memory_budget_bytes")?)
        })
        .fold(0.0, f64::max);
    let gpu_peak = live
        .iter()
        .filter_map(|r| r.number("measured_gpu_peak_bytes"))
        .fold(0.0, f64::max);
    let same_images = rows.iter().all(|r| {
        rows.iter()
            .filter(|o| {
                ["scene", "seed", "depth"]
                    .iter()
                    .all(|c| o.text(c) == r.text(c))
            })
            .all(|o| o.text("image_hash") == r.text("image_hash"))
    });
    let _ = writeln!(
        md,
        "- Budgets: main memory holds {} of the scene's {} blocks (in largest blocks), GPU memory \
         {}. {} live runs; {}: the cache's measured peak reached {:.1}% of the budget at most, \
         the adapter held {:.2} MB of blocks at most.\n\
         - Images: {}.{}\n",
        live.first()
            .and_then(|r| r.main_memory_blocks)
            .map_or("-".into(), |b| format!("{b}")),
        live.first().map_or(0, |r| r.blocks),
        live.first()
            .and_then(|r| r.gpu_memory_blocks)
            .map_or("-".into(), |b| format!("{b}")),
        live.len(),
        if live.is_empty() {
            "none ran"
        } else if kept {
            "every one kept its budget"
        } else {
            "SOME WENT OVER THEIR BUDGET"
        },
        peak * 100.0,
        gpu_peak / 1e6,
        if same_images {
            "every run, simulated or live, rendered the same image (one hash per seed)"
        } else {
            "IMAGES DIFFER between runs"
        },
        if failed > 0 {
            format!(" {failed} runs failed (see the CSV's status column).")
        } else {
            String::new()
        }
    );
}

fn latency(md: &mut String, rows: &[&RunRecord]) {
    let _ = writeln!(
        md,
        "**Paper:** with all GPUs, gmb hides 27% (Boeing 777) and 23% (Sponza museum) more \
         fetch latency than prior methods, and reaches up to 8% more throughput than \
         budge2009.\n\n**Ours** (mean over the seeds; hidden: the share of job transfer time during which the device \
         that needed the transfer was computing):\n"
    );
    let _ = writeln!(
        md,
        "| scene | policy | fetch stall (s) | transfer time (s) | hidden | throughput (M rays/s) |\n|---|---|---|---|---|---|"
    );
    for scene in distinct(rows, "scene") {
        for policy in distinct(rows, "scheduler") {
            let keep = |r: &RunRecord| r.scene == scene && r.scheduler == policy;
            let value = |c: &str| mean(rows, keep, c).unwrap_or(f64::NAN);
            let _ = writeln!(
                md,
                "| {scene} | {policy} | {:.3} | {:.3} | {:.0}% | {:.3} |",
                value("fetch_stall_s"),
                value("job_transfer_s"),
                value("hidden_transfer_share") * 100.0,
                value("throughput_rays_per_s") / 1e6
            );
        }
    }
    let _ = writeln!(md);
    for scene in distinct(rows, "scene") {
        let stall = |p: &str| {
            mean(
                rows,
                |r| r.scene == scene && r.scheduler == p,
                "fetch_stall_s",
            )
        };
        let prior: Vec<f64> = ["work-queue", "greedy-locality", "budge2009"]
            .iter()
            .filter_map(|p| stall(p))
            .collect();
        if let (Some(gmb), false) = (stall("gmb"), prior.is_empty()) {
            let prior = prior.iter().sum::<f64>() / prior.len() as f64;
            let _ = writeln!(
                md,
                "- {scene}: gmb's fetch stall is {} against the prior methods' mean (the paper: 27% / 23% less).",
                percent(gmb, prior)
            );
        }
    }
    let _ = writeln!(md);
}

fn efficiency(md: &mut String, rows: &[&RunRecord]) {
    let _ = writeln!(
        md,
        "**Paper:** no such bound. **Ours:** lower bound / frame time per policy:\n"
    );
    for platform in distinct(rows, "platform") {
        let list: Vec<String> = distinct(rows, "scheduler")
            .into_iter()
            .filter_map(|p| {
                let keep = |r: &RunRecord| r.platform == platform && r.scheduler == p;
                let e = mean(rows, keep, "efficiency")?;
                let b = mean(rows, keep, "lower_bound_s")?;
                Some(format!("{p} {:.1}% (bound {:.4} s)", e * 100.0, b))
            })
            .collect();
        let _ = writeln!(md, "- {platform}: {}.", list.join(", "));
    }
    let _ = writeln!(md);
}

/// A stability axis: its column, its label, and which rows lie on it.
type Axis = (&'static str, &'static str, fn(&RunRecord) -> bool);

fn stability(md: &mut String, rows: &[&RunRecord]) {
    let _ = writeln!(
        md,
        "**Paper:** not measured there. **Ours:** the ranking of the policies at each \
         point (mean over the seeds); a change of leader is a flip.\n"
    );
    let axes: [Axis; 3] = [
        ("noise", "timing-model noise", |r| {
            r.gpu_memory_blocks.is_none() && r.lan_mb_s.is_none()
        }),
        ("gpu_memory_blocks", "GPU memory (blocks)", |r| {
            r.gpu_memory_blocks.is_some()
        }),
        ("lan_mb_s", "LAN (MB/s)", |r| r.lan_mb_s.is_some()),
    ];
    for (column, label, on_axis) in axes {
        let axis: Vec<&RunRecord> = rows.iter().copied().filter(|r| on_axis(r)).collect();
        let mut leaders = Vec::new();
        for value in distinct(&axis, column) {
            let ranked = ranking(&axis, |r| r.text(column).as_deref() == Some(value.as_str()));
            if let Some((leader, _)) = ranked.first() {
                leaders.push(leader.clone());
            }
            let _ = writeln!(md, "- {label} {value}: {}", ranked_list(&ranked));
        }
        let flips = leaders.windows(2).filter(|w| w[0] != w[1]).count();
        let _ = writeln!(md, "- {label}: the leader changes {flips} times.\n");
    }
}
