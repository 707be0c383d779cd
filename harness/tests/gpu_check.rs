//! `scripts/gpu-check.sh --small` on this machine's adapter (lavapipe in CI), with the harness
//! these tests built: every step passes and writes its CSVs and plots, and SUMMARY.md says so.

use std::path::Path;
use std::process::Command;

/// Returns whether a wgpu adapter is present; without one the test is skipped unless
/// `REQUIRE_WGPU=1`.
fn adapter_present() -> bool {
    match kernels::WgpuKernel::new() {
        Ok(_) => true,
        Err(e) if std::env::var("REQUIRE_WGPU").as_deref() != Ok("1") => {
            eprintln!("skipped: {e}");
            false
        }
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn the_small_gpu_check_passes_every_step() {
    if !adapter_present() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/gpu-check.sh");
    let o = Command::new("bash")
        .arg(&script)
        .args(["--small", "--out", out.to_str().unwrap()])
        .env("HARNESS", env!("CARGO_BIN_EXE_harness"))
        .output()
        .expect("bash runs");
    let summary = std::fs::read_to_string(out.join("SUMMARY.md")).unwrap_or_default();
    assert!(
        o.status.success(),
        "{}\n{}\n{summary}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    for step in ["machine", "kernel", "calibrate", "sim-vs-live"] {
        assert!(
            summary.contains(&format!("| {step} | ok |")),
            "{step}:\n{summary}"
        );
    }
    assert!(summary.contains("Adapter wgpu picked: "), "{summary}");
    for file in [
        "kernel.csv",
        "kernel.png",
        "calibrated.toml",
        "calibration-jobs.csv",
        "calibration-jobs.png",
        "sim-vs-live/sim-vs-live.csv",
        "sim-vs-live/sim-vs-live-gpu.png",
    ] {
        let bytes = out.join(file).metadata().map_or(0, |m| m.len());
        assert!(bytes > 0, "{file} missing or empty");
    }
    // Both ray kinds at each of the three toy sizes; the shares are shares.
    let kernel = std::fs::read_to_string(out.join("kernel.csv")).unwrap();
    assert_eq!(kernel.lines().count(), 1 + 2 * 3, "{kernel}");
    for line in kernel.lines().skip(1) {
        let shares: Vec<f64> = line
            .rsplit(',')
            .take(3)
            .map(|s| s.parse().unwrap())
            .collect();
        assert!(shares.iter().all(|s| (0.0..=1.0).contains(s)), "{line}");
    }
    // Every simulated configuration beside its live run: 3 compositions x 4 policies.
    let rows = summary
        .lines()
        .filter(|l| {
            ["| 1cpu |", "| 2cpu |", "| 2cpu+gpu |"]
                .iter()
                .any(|c| l.starts_with(c))
        })
        .count();
    assert_eq!(rows, 12, "{summary}");
}
