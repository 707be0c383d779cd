//! Detail tables of `harness sweep`: per-job, per-pass and per-bounce rows beside the runs'
//! CSV, consistent with the runs they come from, the same on a rerun; and progressive passes,
//! which render the image of the frame rendered at once.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output};

/// Cornell, two policies, progressive or not, with every table and a reference.
const DETAILED: &str = r#"
description = "detailed"
tables = ["jobs", "passes", "bounces"]

[render]
width = 8
height = 8
spp = 3
blocks = 4
reference_spp = 8

[[grid]]
scenes = ["cornell"]
platforms = ["workstation"]
compositions = ["2cpu+1gpu"]
schedulers = ["work-queue", "gmb"]
depths = [3]
seeds = [1]
progressive = [true, false]

[[plot]]
file = "detailed-rmse"
title = "RMSE"
table = "passes"
kind = "curve"
x = "time_s"
x_label = "simulated time (s)"
y = "rmse"
y_label = "RMSE"

[[plot]]
file = "detailed-jobs"
title = "Jobs"
table = "jobs"
kind = "points"
fit = true
x = "rays"
x_label = "rays"
y = "seconds"
y_label = "seconds"
series = "model"
"#;

fn sweep(dir: &Path, body: &str, out: &str) -> Output {
    let file = dir.join("detailed.toml");
    std::fs::write(&file, body).unwrap();
    Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(["sweep", file.to_str().unwrap(), "--out"])
        .arg(dir.join(out))
        .arg("--quiet")
        .output()
        .expect("harness runs")
}

/// A CSV as rows of named cells.
fn read(path: &Path) -> Vec<BTreeMap<String, String>> {
    let mut reader = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = reader.headers().unwrap().iter().map(String::from).collect();
    reader
        .records()
        .map(|r| {
            header
                .iter()
                .cloned()
                .zip(r.unwrap().iter().map(String::from))
                .collect()
        })
        .collect()
}

fn number(row: &BTreeMap<String, String>, column: &str) -> f64 {
    row[column]
        .parse()
        .unwrap_or_else(|_| panic!("{column}: {}", row[column]))
}

/// The rows of `table` that belong to `run` (same parameters).
fn of_run<'a>(
    table: &'a [BTreeMap<String, String>],
    run: &BTreeMap<String, String>,
) -> Vec<&'a BTreeMap<String, String>> {
    table
        .iter()
        .filter(|r| {
            ["scheduler", "progressive", "seed"]
                .iter()
                .all(|c| r[*c] == run[*c])
        })
        .collect()
}

#[test]
fn detail_tables_agree_with_their_runs_and_repeat_themselves() {
    let dir = tempfile::tempdir().unwrap();
    let out = sweep(dir.path(), DETAILED, "a");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let a = dir.path().join("a");
    let runs = read(&a.join("detailed.csv"));
    let jobs = read(&a.join("detailed-jobs.csv"));
    let passes = read(&a.join("detailed-passes.csv"));
    let bounces = read(&a.join("detailed-bounces.csv"));
    assert_eq!(runs.len(), 4);
    let hash = &runs[0]["image_hash"];
    for run in &runs {
        assert_eq!(run["status"], "ok");
        assert_eq!(
            &run["image_hash"], hash,
            "progressive passes render the same image"
        );
        assert_eq!(of_run(&jobs, run).len() as f64, number(run, "jobs"));
        let rays: f64 = of_run(&bounces, run)
            .iter()
            .map(|r| number(r, "rays"))
            .sum();
        assert_eq!(rays, number(run, "rays"), "every ray counted at its bounce");
        let mine = of_run(&passes, run);
        if run["progressive"] == "false" {
            assert!(mine.is_empty());
            continue;
        }
        let samples: Vec<f64> = mine.iter().map(|r| number(r, "samples")).collect();
        assert_eq!(samples, [1.0, 2.0, 3.0]);
        let times: Vec<f64> = mine.iter().map(|r| number(r, "time_s")).collect();
        assert!(times.windows(2).all(|w| w[0] < w[1]), "{times:?}");
        assert!(*times.last().unwrap() <= number(run, "frame_time_s"));
        let last = mine.last().unwrap();
        assert_eq!(
            number(last, "rmse"),
            number(run, "rmse"),
            "the last pass is the image"
        );
        assert!(
            number(mine[0], "rmse") > number(last, "rmse"),
            "more samples, less error"
        );
    }
    for plot in ["detailed-rmse.svg", "detailed-jobs.png"] {
        assert!(a.join(plot).metadata().unwrap().len() > 0);
    }
    assert!(sweep(dir.path(), DETAILED, "b").status.success());
    for table in ["jobs", "passes", "bounces"] {
        let file = format!("detailed-{table}.csv");
        assert_eq!(
            std::fs::read_to_string(a.join(&file)).unwrap(),
            std::fs::read_to_string(dir.path().join("b").join(&file)).unwrap(),
            "{file} is the same on a rerun"
        );
    }
}

#[test]
fn unknown_tables_and_their_columns_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            DETAILED.replacen("\"bounces\"]", "\"bounce\"]", 1),
            vec!["tables[2]", "bounce", "jobs, passes, bounces"],
        ),
        (
            DETAILED.replacen("tables = [\"jobs\", ", "tables = [", 1),
            vec!["plot[1].table", "jobs"],
        ),
        (
            DETAILED.replacen("y = \"rmse\"", "y = \"rmse_px\"", 1),
            vec!["plot[0].y", "rmse_px", "time_s"],
        ),
        (
            DETAILED.replacen("kind = \"curve\"", "kind = \"curve\"\nfit = true", 1),
            vec!["plot[0].fit", "points"],
        ),
    ];
    for (body, needles) in cases {
        let output = sweep(dir.path(), &body, "refused");
        let message = String::from_utf8_lossy(&output.stderr).into_owned();
        assert_eq!(output.status.code(), Some(2), "{message}");
        for needle in needles {
            assert!(message.contains(needle), "`{needle}` not in:\n{message}");
        }
        assert!(!dir.path().join("refused").exists());
    }
}
