//! `harness sweep`: a grid of runs as a tidy CSV and plots; the same seeds give the same CSV
//! (wall-clock columns aside); a file naming something unknown is refused before any run.

use std::path::Path;
use std::process::{Command, Output};

fn harness(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .output()
        .expect("harness runs")
}

/// A small experiment: cornell on two platforms, two schedulers, two seeds, one plot.
const TINY: &str = r#"
description = "tiny"

[render]
width = 8
height = 8
spp = 1
blocks = 4

[[grid]]
scenes = ["cornell"]
platforms = ["workstation"]
compositions = ["2cpu", "2cpu+1gpu"]
schedulers = ["work-queue", "gmb"]
depths = [3]
seeds = [1, 2]

[[grid]]
scenes = ["cornell"]
platforms = ["cluster4a"]
compositions = ["2node"]
schedulers = ["budge2009"]
depths = [3]
seeds = [1]
lan_mb_s = [10.0, 100.0]

[[plot]]
file = "tiny-throughput"
title = "Tiny"
x = "composition"
x_label = "compute devices"
y = "throughput_rays_per_s"
scale = 1e-6
y_label = "throughput (M rays per simulated s)"
where = { platform = "workstation" }
"#;

fn sweep(dir: &Path, body: &str, out: &str) -> Output {
    let file = dir.join("tiny.toml");
    std::fs::write(&file, body).unwrap();
    harness(&[
        "sweep",
        file.to_str().unwrap(),
        "--out",
        dir.join(out).to_str().unwrap(),
        "--quiet",
    ])
}

/// Returns the CSV without the columns this machine measures.
fn without_wall_columns(csv: &str) -> Vec<Vec<String>> {
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let keep: Vec<usize> = (0..rows[0].len())
        .filter(|&i| !harness::cost::measured_column(rows[0][i]))
        .collect();
    rows.iter()
        .map(|r| keep.iter().map(|&i| r[i].to_owned()).collect())
        .collect()
}

#[test]
fn a_sweep_writes_one_row_per_run_and_repeats_itself() {
    let dir = tempfile::tempdir().unwrap();
    let first = sweep(dir.path(), TINY, "a");
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );
    let second = sweep(dir.path(), TINY, "b");
    assert!(second.status.success());
    let a = std::fs::read_to_string(dir.path().join("a/tiny.csv")).unwrap();
    let b = std::fs::read_to_string(dir.path().join("b/tiny.csv")).unwrap();
    let rows = without_wall_columns(&a);
    assert_eq!(rows.len(), 1 + 2 * 2 * 2 + 2, "header and one row per run");
    assert_eq!(rows, without_wall_columns(&b));
    let header = &rows[0];
    let column = |name: &str| header.iter().position(|c| c == name).unwrap();
    for row in &rows[1..] {
        assert_eq!(row[column("status")], "ok");
    }
    // Every scheduler and platform renders the image of its seed.
    let hashes: Vec<(&str, &str)> = rows[1..]
        .iter()
        .map(|r| (r[column("seed")].as_str(), r[column("image_hash")].as_str()))
        .collect();
    for (seed, hash) in &hashes {
        assert!(hashes.iter().all(|(s, h)| s != seed || h == hash));
    }
    for plot in ["tiny-throughput.svg", "tiny-throughput.png"] {
        assert!(dir.path().join("a").join(plot).metadata().unwrap().len() > 0);
    }
}

/// Asserts exit code 2, no panic, every needle in the message, and no output written.
fn assert_refused(dir: &Path, body: &str, needles: &[&str]) {
    let output = sweep(dir, body, "refused");
    let message = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(2), "{message}");
    assert!(!message.contains("panicked"), "{message}");
    for needle in needles {
        assert!(message.contains(needle), "`{needle}` not in:\n{message}");
    }
    assert!(
        !dir.join("refused").exists(),
        "nothing runs before the file is checked"
    );
}

#[test]
fn unknown_names_are_refused_before_any_run() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let cases: [(&str, &str, &[&str]); 14] = [
        (
            "\"cornell\"",
            "\"kichen\"",
            &["grid[0].scenes", "kichen", "kitchen"],
        ),
        (
            "\"workstation\"",
            "\"workstatoin\"",
            &["grid[0].platforms", "workstatoin", "workstation"],
        ),
        (
            "\"2cpu+1gpu\"",
            "\"2cpu+9gpu\"",
            &["grid[0].compositions", "2cpu+9gpu", "2cpu+4gpu"],
        ),
        (
            "\"gmb\"",
            "\"gbm\"",
            &["grid[0].schedulers", "gbm", "gmb-predict"],
        ),
        (
            "depths = [3]",
            "depths = [3]\nbandwith = [1.0]",
            &["line 16", "bandwith", "lan_mb_s"],
        ),
        (
            "y = \"throughput_rays_per_s\"",
            "y = \"throughput\"",
            &["plot[0].y", "throughput", "throughput_rays_per_s"],
        ),
        (
            "y = \"throughput_rays_per_s\"",
            "y = \"figure.mis_ordering_rate\"",
            &["plot[0].y", "`figure.mis_ordering_rate`", "scheduler_calls"],
        ),
        (
            "where = { platform = \"workstation\" }",
            "where = { depth = \"3.0\" }",
            &["plot[0].where", "depth = \"3.0\"", "its values: 3"],
        ),
        (
            "depths = [3]",
            "depths = [3]\nmodes = [\"live\"]\nnoise = [0.1]",
            &["grid[0].noise", "live", "clock"],
        ),
        (
            "depths = [3]",
            "depths = [3]\nblock_scale = [-2.0]",
            &["grid[0].block_scale", "positive"],
        ),
        (
            "depths = [3]",
            "depths = [3]\nray_weight = [0]",
            &["grid[0].ray_weight", "at least 1"],
        ),
        (
            "depths = [3]",
            "depths = [3]\nregimes = [\"none\", \"paper-boeing\"]",
            &["grid[0].regimes", "paper-boeing", "paper-boeing777"],
        ),
        (
            "depths = [3]",
            "depths = [3]\ndisks = [\"floppy\"]",
            &["grid[0].disks", "floppy", "hdd-2013"],
        ),
        (
            "depths = [3]",
            "depths = [3]\nmodes = [\"live\"]\nsetup_scale = [2.0]",
            &["grid[0].modes", "scale knobs"],
        ),
    ];
    for (from, to, needles) in cases {
        assert_refused(dir, &TINY.replacen(from, to, 1), needles);
    }
}

/// A `calibrated = true` experiment with a `[full]` size.
const CALIBRATED: &str = r#"
description = "calibrated"
calibrated = true

[render]
width = 8
height = 8
spp = 1
blocks = 4

[full]
width = 12

[[grid]]
scenes = ["cornell"]
platforms = ["local"]
compositions = ["2cpu"]
schedulers = ["work-queue"]
depths = [3]
seeds = [1]
"#;

/// Returns a copy of the shipped platform `name`'s file in `dir`, as a calibration would write.
fn platform_copy(dir: &Path, name: &str, copy: &str) -> String {
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../schedulers/platforms")
        .join(format!("{name}.toml"));
    let path = dir.join(copy);
    std::fs::copy(shipped, &path).unwrap();
    path.to_str().unwrap().to_owned()
}

/// `--calibrated FILE` puts the file in place of `local` (at `--full` the `[full]` size); a
/// file that is not .toml or lacks a composition of the grid, and an experiment that is not
/// calibrated, are refused naming the option, before any run.
#[test]
fn a_calibrated_sweep_runs_on_the_platform_file() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let experiment = dir.join("cal.toml");
    std::fs::write(&experiment, CALIBRATED).unwrap();
    let measured = platform_copy(dir, "local", "measured.toml");
    let run = |experiment: &Path, calibrated: &str, out: &str| {
        harness(&[
            "sweep",
            experiment.to_str().unwrap(),
            "--full",
            "--calibrated",
            calibrated,
            "--out",
            dir.join(out).to_str().unwrap(),
            "--quiet",
        ])
    };
    let o = run(&experiment, &measured, "out");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.join("out/cal.csv")).unwrap();
    let rows: Vec<Vec<&str>> = csv.lines().map(|l| l.split(',').collect()).collect();
    let column = |name: &str| rows[0].iter().position(|c| *c == name).unwrap();
    assert_eq!(rows.len(), 2, "{csv}");
    assert_eq!(rows[1][column("platform")], measured);
    assert_eq!(rows[1][column("width_px")], "12");
    assert_eq!(rows[1][column("status")], "ok");
    let tiny = dir.join("tiny.toml");
    std::fs::write(&tiny, TINY).unwrap();
    let one_cpu = platform_copy(dir, "serial", "one-cpu.toml");
    for (experiment, calibrated, needles) in [
        (
            &experiment,
            "measured.txt",
            &["--calibrated", "does not end in .toml"][..],
        ),
        (
            &experiment,
            one_cpu.as_str(),
            &["--calibrated", "no composition `2cpu`"],
        ),
        (
            &tiny,
            measured.as_str(),
            &["--calibrated", "field `calibrated`"],
        ),
    ] {
        let o = run(experiment, calibrated, "refused");
        let message = String::from_utf8_lossy(&o.stderr).into_owned();
        assert_eq!(o.status.code(), Some(2), "{message}");
        for needle in needles {
            assert!(message.contains(needle), "`{needle}` not in:\n{message}");
        }
        assert!(!dir.join("refused").exists(), "nothing runs");
    }
}
