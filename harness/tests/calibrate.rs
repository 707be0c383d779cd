//! `harness calibrate`: times this machine's devices and writes a platform file that the
//! simulator runs, with the same image as any other platform; bad arguments are refused.

use std::path::Path;
use std::process::{Command, Output};

fn harness(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .output()
        .expect("harness runs")
}

/// The adapter is measured where the tests must have one (CI's lavapipe).
fn gpu_flag() -> Option<&'static str> {
    (std::env::var("REQUIRE_WGPU").as_deref() != Ok("1")).then_some("--no-gpu")
}

/// Runs a small calibration into `dir`, with `overrides` replacing the defaults' values.
fn calibrate(dir: &Path, overrides: &[(&str, &str)]) -> Output {
    let out = dir.join("local-calibrated.toml");
    let summary = dir.join("calibration.json");
    let jobs = dir.join("jobs.csv");
    let defaults = [
        ("--scene", "cornell"),
        ("--blocks", "4"),
        ("--size", "16"),
        ("--samples", "2"),
        ("--sizes", "256,4096,16384"),
        ("--queues", "2"),
        ("--repeats", "3"),
        ("--scratch", dir.to_str().unwrap()),
        ("--out", out.to_str().unwrap()),
        ("--summary", summary.to_str().unwrap()),
        ("--jobs", jobs.to_str().unwrap()),
    ];
    let blocks = dir.join("blocks");
    let mut args = vec!["calibrate", "--block-dir", blocks.to_str().unwrap()];
    for (flag, value) in defaults {
        let value = overrides
            .iter()
            .find(|(f, _)| *f == flag)
            .map_or(value, |(_, v)| v);
        args.extend([flag, value]);
    }
    args.extend(gpu_flag());
    harness(&args)
}

fn image_hash(platform: &str, dir: &Path) -> String {
    let summary = dir.join(format!("{}.json", platform.len()));
    let out = harness(&[
        "run",
        "--scene",
        "cornell",
        "--platform",
        platform,
        "--blocks",
        "4",
        "--width",
        "16",
        "--height",
        "16",
        "--spp",
        "1",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(summary).unwrap()).unwrap();
    json["image_hash"].as_str().unwrap().to_owned()
}

#[test]
fn calibration_writes_a_platform_the_simulator_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = calibrate(dir.path(), &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let platform = dir.path().join("local-calibrated.toml");
    let loaded = schedulers::platform::Platform::load(platform.to_str().unwrap()).unwrap();
    let compositions = loaded.compositions();
    // One CPU device, two (local's), every core; the same with the GPU beside them.
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut expected = vec!["1cpu".to_owned()];
    if cores > 1 {
        expected.push("2cpu".into());
    }
    if gpu_flag().is_none() {
        expected.push(format!("{}cpu+gpu", cores.min(2)));
    }
    for name in &expected {
        assert!(
            compositions.contains(name),
            "{name} not in {compositions:?}"
        );
    }
    assert!(
        compositions.contains(&format!("{cores}cpu")),
        "{compositions:?}"
    );
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.path().join("calibration.json")).unwrap(),
    )
    .unwrap();
    for device in summary["devices"].as_array().unwrap() {
        let work = &device["work"];
        assert!(work["slope"].as_f64().unwrap() > 0.0, "{device}");
        let r2 = work["r2"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&r2), "{device}");
        // Every size of every queue, for each kind the queue has rays of.
        assert!(device["jobs"].as_array().unwrap().len() >= 3);
    }
    assert!(summary["disk"]["bandwidth_b_s"].as_f64().unwrap() > 0.0);
    // A row per job timed, and their plot beside the CSV.
    let jobs = std::fs::read_to_string(dir.path().join("jobs.csv")).unwrap();
    let timed: usize = summary["devices"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d["jobs"].as_array().unwrap().len())
        .sum();
    assert_eq!(jobs.lines().count(), 1 + timed);
    for plot in ["jobs.svg", "jobs.png"] {
        assert!(dir.path().join(plot).metadata().unwrap().len() > 0);
    }
    // The live frames measured the CPU devices' jobs and the block reads.
    let in_frame = &summary["in_frame"];
    assert!(in_frame["cpu"]["jobs"].as_u64().unwrap() > 0, "{in_frame}");
    assert!(
        in_frame["disk"]["samples"].as_u64().unwrap() > 0,
        "{in_frame}"
    );
    assert_eq!(
        in_frame["gpu"].is_null(),
        gpu_flag().is_some(),
        "the adapter is measured in a frame where it is measured alone"
    );
    // No probe file is left behind.
    let left: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| {
            e.file_name()
                .to_string_lossy()
                .starts_with(".harness-calibrate")
        })
        .collect();
    assert!(left.is_empty());
    assert_eq!(
        image_hash(platform.to_str().unwrap(), dir.path()),
        image_hash("workstation", dir.path()),
        "a measured platform renders the same image"
    );
}

#[test]
fn bad_calibration_arguments_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (flag, value, needle) in [
        ("--sizes", "0,64", "sizes"),
        ("--sizes", "64", "two sizes"),
        ("--out", "platform.txt", "does not end in .toml"),
        ("--scene", "kichen", "kitchen"),
        (
            "--jobs",
            "jobs.txt",
            "--jobs: jobs.txt does not end in .csv",
        ),
    ] {
        let out = calibrate(dir.path(), &[(flag, value)]);
        let args = (flag, value);
        let message = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(2), "{args:?}: {message}");
        assert!(message.contains(needle), "`{needle}` not in {message}");
        assert!(!message.contains("panicked"));
    }
}
