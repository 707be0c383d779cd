//! Helpers of the sweep tests that run `harness sweep` and compare a merged sweep with an
//! unsharded one.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::{Command, Output};

/// Runs the harness binary with `args`.
pub fn harness(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .output()
        .expect("harness runs")
}

/// Writes `body` as `dir/<name>.toml` and returns its path.
pub fn experiment(dir: &Path, name: &str, body: &str) -> String {
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, body).unwrap();
    file.to_str().unwrap().to_owned()
}

/// Runs `harness sweep EXPERIMENT --out OUT --quiet ARGS...`.
pub fn sweep(experiment: &str, out: &Path, args: &[&str]) -> Output {
    let out = out.to_str().unwrap();
    let mut all = vec!["sweep", experiment, "--out", out, "--quiet"];
    all.extend(args);
    harness(&all)
}

pub fn assert_ok(output: &Output) {
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Returns the names of the files in a directory.
pub fn names(dir: &Path) -> BTreeSet<String> {
    (std::fs::read_dir(dir).unwrap())
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

/// Returns a CSV's rows without its wall-clock columns, and the wall-clock columns it had.
fn simulated(path: &Path) -> (Vec<Vec<String>>, Vec<String>) {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_path(path)
        .unwrap();
    let rows: Vec<Vec<String>> = (reader.records())
        .map(|r| r.unwrap().iter().map(str::to_owned).collect())
        .collect();
    let wall = |c: &String| harness::cost::measured_column(c);
    let keep: Vec<usize> = (0..rows[0].len()).filter(|&i| !wall(&rows[0][i])).collect();
    let dropped = rows[0].iter().filter(|c| wall(c)).cloned().collect();
    let kept = (rows.iter())
        .map(|r| keep.iter().map(|&i| r[i].clone()).collect())
        .collect();
    (kept, dropped)
}

/// Returns the names of the plain files in a directory.
fn files(dir: &Path) -> BTreeSet<String> {
    let file = |name: &String| dir.join(name).is_file();
    names(dir).into_iter().filter(file).collect()
}

/// Asserts that `merged` holds the files of the unsharded sweep in `whole`: the same names,
/// every CSV the same (and with rows) but for its wall-clock columns, every other file (the
/// plots) the same to the byte; directories aside (the Slurm script keeps its parts in the
/// merge's). Returns the wall-clock columns set aside.
pub fn assert_same_sweep(whole: &Path, merged: &Path) -> BTreeSet<String> {
    let sweep = files(whole);
    assert_eq!(sweep, files(merged), "the same files");
    let mut wall_clock = BTreeSet::new();
    for name in &sweep {
        let (a, b) = (whole.join(name), merged.join(name));
        if name.ends_with(".csv") {
            let (rows, dropped) = simulated(&a);
            assert_eq!(rows, simulated(&b).0, "{name}: simulated columns");
            assert!(rows.len() > 1, "{name} has rows");
            wall_clock.extend(dropped);
        } else {
            assert!(
                std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
                "{name}"
            );
        }
    }
    wall_clock
}
