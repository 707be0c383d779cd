//! `REPORT.md`: each experiment's plots, and the paper's reported figures beside ours, with
//! each gap stated.

use std::fmt::Write as _;
use std::path::PathBuf;

use super::Finished;
use super::calibration::Calibration;
use crate::sweep::plots::mean_and_interval;
use crate::sweep::record::RunRecord;

/// Returns the report of the finished experiments.
pub fn write(
    finished: &[Finished],
    timelines: &[PathBuf],
    calibration: &Calibration,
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
         throughput is rays shot per simulated second. Our scenes are tens of megabytes, \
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
        "| timelines and calibration | {} | 0 | {timelines_wall_s:.0} |\n",
        schedulers::registry::POLICIES.len() + 1
    );
    for f in finished {
        section(&mut md, f);
    }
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
    let _ = writeln!(md, "## calibration\n");
    let _ = writeln!(
        md,
        "**Paper (Fig. 2):** job time grows linearly with the size of the ray queue, which fits \
         its timing model. **Ours:** every job of one run (work-queue, kitchen on the \
         workstation with every GPU, 128x128, 2 spp), its simulated time against its rays, and \
         the least-squares line per device model; CSV: [`calibration.csv`](calibration.csv).\n"
    );
    for file in calibration
        .files
        .iter()
        .filter(|f| f.extension().is_some_and(|e| e == "png"))
    {
        let _ = writeln!(md, "![{}]({})\n", file.display(), file.display());
    }
    let _ = writeln!(
        md,
        "| device model | job kind | TSetup (us) | per ray (ns) | R2 | jobs |\n|---|---|---|---|---|---|"
    );
    for (model, kind, f) in &calibration.fits {
        let _ = writeln!(
            md,
            "| {model} | {} | {:.1} | {:.2} | {:.3} | {} |",
            kind.label(),
            f.setup_s * 1e6,
            f.per_ray_s * 1e9,
            f.r2,
            f.jobs
        );
    }
    let _ = writeln!(md);
    let _ = writeln!(md, "## Not measured yet\n");
    let _ = writeln!(
        md,
        "Speed against accuracy (image error against simulated time from progressive \
         passes, and throughput against the timing model's prediction error) has no \
         experiment in this version, and calibration on this machine's real devices waits for \
         live mode; they are stated here rather than left out."
    );
    md
}

/// Writes one experiment's section: description, plots, and the paper beside ours.
fn section(md: &mut String, f: &Finished) {
    let e = &f.experiment;
    let _ = writeln!(md, "## {}\n\n{}\n", e.name, e.description);
    let _ = writeln!(
        md,
        "Frame {}x{}, {} spp, {} blocks; CSV: [`{}.csv`]({}.csv).\n",
        e.render.width, e.render.height, e.render.spp, e.render.blocks, e.name, e.name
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
        "bounces" => bounces(md, &ok),
        "prediction" => prediction(md, &ok),
        "stability" => stability(md, &ok),
        "latency-hiding" => latency(md, &ok),
        "efficiency" => efficiency(md, &ok),
        _ => {}
    }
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

fn bounces(md: &mut String, rows: &[&RunRecord]) {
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
                    |r| r.scheduler == p && r.depth.to_string() == d,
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
        "- depth {last} over depth {first}: {}.\n",
        list.join(", ")
    );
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
            rate("mis_ordering_rate"),
            rate("mis_fetching_rate"),
            rate("prediction_miss_rate")
        );
    }
    let _ = writeln!(md);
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
