//! `harness sweep --shard K/N` and `--merge`: a grid run in three parts and merged writes the
//! files one unsharded sweep writes, the same but for the wall-clock columns; bad shards and
//! bad sets of parts are refused with exit code 2, nothing written.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{assert_ok, assert_same_sweep, experiment, names, sweep};

/// The columns this machine measures, as a merge sets them aside (`harness::cost::
/// measured_column` says which they are; this list is what the test expects of it): the only
/// cells a merge may hold differently from the unsharded sweep (the shards measured their own
/// runs). Runs' CSV: `wall_s`, `scheduler_wall_s`, `job_wall_s`, `kernel_wall_s`,
/// `peak_rss_bytes`; table `weights`: `wall_s`, `truth_wall_s`, `wall_saved`.
const WALL_CLOCK: [&str; 7] = [
    "wall_s",
    "scheduler_wall_s",
    "job_wall_s",
    "kernel_wall_s",
    "peak_rss_bytes",
    "truth_wall_s",
    "wall_saved",
];

/// Every kind of output: each detail table (`weights` derived from every run), a map, plots of
/// the runs and of a table, failed runs (every device lost: the frame cannot finish) and
/// progressive passes.
const GRID: &str = r#"
description = "shards"
tables = ["jobs", "passes", "bounces", "weights"]
render = { width = 8, height = 8, spp = 1, blocks = 4, reference_spp = 2 }
grid = [
    { scenes = ["cornell"], platforms = ["workstation"], compositions = ["2cpu", "2cpu+1gpu"],
      schedulers = ["work-queue", "gmb", "budge2009"], depths = [3], seeds = [1, 2],
      main_memory_blocks = [2.0], spp_scale = [1, 2], ray_weight = [1, 2],
      block_scale = [1.0, 10.0] },
    { scenes = ["cornell"], platforms = ["workstation"], compositions = ["2cpu+1gpu"],
      schedulers = ["gmb", "budge2009"], depths = [3], seeds = [3],
      gpu_memory_blocks = [2.0], progressive = [true],
      faults = ["device ws/gtx285 @ 50%", "device ws/cpu0 @ 0s; device ws/cpu1 @ 0s; device ws/gtx285 @ 0s"] },
]
plot = [
    { file = "shards-frame", title = "Frame time", x = "composition", x_label = "devices",
      y = "frame_time_s", y_label = "frame time (s)" },
    { file = "shards-rmse", title = "RMSE", table = "passes", kind = "curve", x = "time_s",
      x_label = "simulated time (s)", y = "rmse", y_label = "RMSE" },
]
map = { x = "block_scale", x_reached = "regime_disk_fetch_over_job", x_label = "block scale",
        y = "spp", y_reached = "regime_rays_per_job", y_label = "samples per pixel",
        panel = "main_memory_blocks", panel_reached = "regime_main_over_scene",
        panel_label = "main memory, blocks", pair = ["gmb", "budge2009"] }
"#;

/// A grid of four runs, for the refusals.
const SMALL: &str = r#"
description = "small"
render = { width = 4, height = 4, spp = 1, blocks = 2 }
grid = [{ scenes = ["cornell"], platforms = ["serial"], schedulers = ["work-queue"], depths = [2], seeds = [1, 2, 3, 4] }]
"#;

#[test]
fn three_shards_merged_are_the_unsharded_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let file = experiment(dir, "shards", GRID);
    let whole = dir.join("whole");
    assert_ok(&sweep(&file, &whole, &[]));
    // Two shards share a directory, the third has its own.
    let parts = [dir.join("parts"), dir.join("parts"), dir.join("third")];
    for (k, out) in parts.iter().enumerate() {
        assert_ok(&sweep(&file, out, &["--shard", &format!("{}/3", k + 1)]));
    }
    let merged = dir.join("merged");
    let (a, b) = (parts[0].to_str().unwrap(), parts[2].to_str().unwrap());
    assert_ok(&sweep(&file, &merged, &["--merge", a, b]));

    // No plot here draws a wall-clock column: plots are the same to the byte.
    let wall_clock = assert_same_sweep(&whole, &merged);
    let files = names(&whole);
    for table in ["jobs", "passes", "bounces", "weights", "points"] {
        assert!(files.contains(&format!("shards-{table}.csv")), "{files:?}");
    }
    assert!(
        files.iter().any(|f| f.starts_with("shards-winner-")),
        "{files:?}"
    );
    assert_eq!(
        wall_clock,
        WALL_CLOCK.map(str::to_owned).into(),
        "the columns set aside"
    );
    let runs = std::fs::read_to_string(whole.join("shards.csv")).unwrap();
    assert!(
        runs.lines().skip(1).any(|l| !l.contains(",ok,")),
        "a failed run is merged"
    );
    // The parts' own rows: each shard a third of the grid, in `<file>.part-K-of-3.csv`.
    let part_rows: usize = (1..=3)
        .map(|k| {
            let dir = &parts[k - 1];
            let csv = std::fs::read_to_string(dir.join(format!("shards.part-{k}-of-3.csv")));
            assert!(dir.join(format!("shards-jobs.part-{k}-of-3.csv")).exists());
            assert!(
                !dir.join(format!("shards-weights.part-{k}-of-3.csv"))
                    .exists()
            );
            csv.unwrap().lines().count() - 1
        })
        .sum();
    assert_eq!(part_rows, runs.lines().count() - 1);
}

/// Asserts exit code 2, no panic, and every needle in the message.
fn assert_refused(output: &Output, needles: &[&str]) {
    let message = String::from_utf8_lossy(&output.stderr).into_owned();
    assert_eq!(output.status.code(), Some(2), "{message}");
    assert!(!message.contains("panicked"), "{message}");
    for needle in needles {
        assert!(message.contains(needle), "`{needle}` not in:\n{message}");
    }
}

/// Runs shards of `file` into `out`, `k/n` each.
fn shards(file: &str, out: &Path, shards: &[&str]) {
    for shard in shards {
        assert_ok(&sweep(file, out, &["--shard", shard]));
    }
}

#[test]
fn bad_shards_and_bad_sets_of_parts_are_refused_writing_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let dir = dir.path();
    let file = experiment(dir, "small", SMALL);
    let never = dir.join("never");
    for (shard, needle) in [
        ("0/3", "K counts from 1 to N"),
        ("4/3", "K counts from 1 to N"),
        ("a/b", "not K/N"),
        ("1/0", "at least 1"),
    ] {
        let output = sweep(&file, &never, &["--shard", shard]);
        assert_refused(&output, &["--shard", shard, needle]);
        assert!(!never.exists(), "nothing runs for a bad --shard");
    }

    let parts = dir.join("parts");
    shards(&file, &parts, &["1/3", "3/3"]);
    // The merge's output directory already holds a sweep's CSV; a refused merge keeps it.
    let out = dir.join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("small.csv"), "kept").unwrap();
    let merge = |sources: &[&PathBuf]| {
        let mut args = vec!["--merge"];
        args.extend(sources.iter().map(|s| s.to_str().unwrap()));
        sweep(&file, &out, &args)
    };
    assert_refused(
        &merge(&[&parts]),
        &["--merge", "shard 2/3 of `small` missing", "found 1/3, 3/3"],
    );

    // A part of the same name from another grid.
    let other_dir = dir.join("other");
    std::fs::create_dir(&other_dir).unwrap();
    let other = experiment(&other_dir, "small", &SMALL.replace("3, 4]", "3]"));
    shards(&other, &other_dir, &["2/3"]);
    assert_refused(
        &merge(&[&parts, &other_dir]),
        &[
            "small.part-2-of-3.cbor",
            "another grid of `small`",
            "3 runs; this one has 4",
        ],
    );

    // A part of another experiment, renamed.
    let renamed = dir.join("renamed");
    let tiny = experiment(dir, "tiny", SMALL);
    shards(&tiny, &renamed, &["2/3"]);
    std::fs::rename(
        renamed.join("tiny.part-2-of-3.cbor"),
        renamed.join("small.part-2-of-3.cbor"),
    )
    .unwrap();
    assert_refused(
        &merge(&[&parts, &renamed]),
        &["a part of experiment `tiny`, not `small`"],
    );

    // Overlapping parts: shard 1/3 twice.
    let again = dir.join("again");
    shards(&file, &again, &["1/3", "2/3"]);
    assert_refused(
        &merge(&[&parts, &again]),
        &["shard 1/3 again", "parts overlap"],
    );

    // Parts of two shardings.
    let halves = dir.join("halves");
    shards(&file, &halves, &["1/2"]);
    assert_refused(&merge(&[&parts, &halves]), &["another sharding"]);

    // A damaged part.
    let damaged = dir.join("damaged");
    std::fs::create_dir(&damaged).unwrap();
    std::fs::write(damaged.join("small.part-2-of-3.cbor"), b"garbage").unwrap();
    assert_refused(
        &merge(&[&parts, &damaged]),
        &["not a part file of `harness sweep --shard`"],
    );

    // No parts at all, and a directory that is not there.
    assert_refused(
        &merge(&[&never]),
        &["--merge", "never", "not a directory of parts"],
    );
    let empty = dir.join("empty");
    std::fs::create_dir(&empty).unwrap();
    assert_refused(
        &merge(&[&empty]),
        &["no part of `small` (small.part-K-of-N.cbor)"],
    );
    assert_refused(&merge(&[&halves]), &["shard 2/2 of `small` missing"]);
    let both = sweep(
        &file,
        &out,
        &["--shard", "1/3", "--merge", parts.to_str().unwrap()],
    );
    assert_refused(&both, &["--shard", "--merge", "cannot be used with"]);

    assert_eq!(
        std::fs::read_to_string(out.join("small.csv")).unwrap(),
        "kept"
    );
    assert_eq!(names(&out).len(), 1, "a refused merge writes nothing");

    // The good set merges.
    let good = dir.join("good");
    std::fs::create_dir(&good).unwrap();
    std::fs::copy(
        again.join("small.part-2-of-3.cbor"),
        good.join("small.part-2-of-3.cbor"),
    )
    .unwrap();
    assert_ok(&merge(&[&parts, &good]));
    let merged = std::fs::read_to_string(out.join("small.csv")).unwrap();
    assert_eq!(merged.lines().count(), 1 + 4);
}
