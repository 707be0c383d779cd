//! The `harness` binary: outputs, and bad input refused with exit code 2, a message that names
//! the file, line or field, no panic, and nothing already written corrupted.

use std::path::Path;
use std::process::{Command, Output};

fn harness(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_harness"))
        .args(args)
        .output()
        .expect("harness runs")
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Asserts exit code 2, no panic, and every `needle` in the message.
fn assert_refused(output: &Output, needles: &[&str]) {
    let message = stderr(output);
    assert_eq!(
        output.status.code(),
        Some(2),
        "exit code; stderr:\n{message}"
    );
    assert!(!message.contains("panicked"), "panic:\n{message}");
    for needle in needles {
        assert!(message.contains(needle), "`{needle}` not in:\n{message}");
    }
}

fn render_obj(dir: &Path, name: &str, contents: &[u8]) -> Output {
    let obj = dir.join(name);
    std::fs::write(&obj, contents).unwrap();
    let out = dir.join("out.png");
    harness(&[
        "render",
        "--scene",
        obj.to_str().unwrap(),
        "--width",
        "8",
        "--height",
        "8",
        "--out",
        out.to_str().unwrap(),
    ])
}

#[test]
fn render_writes_png_pfm_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c.png");
    let summary = dir.path().join("c.json");
    let o = harness(&[
        "render",
        "--scene",
        "cornell",
        "--width",
        "16",
        "--height",
        "12",
        "--spp",
        "2",
        "--depth",
        "3",
        "--blocks",
        "4",
        "--out",
        out.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(image_size(&out) == (16, 12));
    assert!(out.with_extension("pfm").is_file());
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    for key in [
        "scene",
        "triangles",
        "blocks",
        "width",
        "height",
        "spp",
        "depth",
        "seed",
        "radiance_rays",
        "shadow_rays",
        "rays",
        "ray_block_intersections",
        "rays_created",
        "rays_finished",
        "wall_s",
        "image_hash",
    ] {
        assert!(json.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(json["blocks"], 4);
    assert_eq!(json["rays_created"], json["rays_finished"]);
}

fn image_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    // PNG IHDR: width and height are big-endian u32 at bytes 16..24.
    (
        u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
        u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
    )
}

#[test]
fn list_names_the_scenes() {
    let o = harness(&["list"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for name in [
        "cornell",
        "kitchen",
        "aircraft",
        "atrium",
        "kdtree",
        "grid",
        "throughput_rays_per_s",
        "figure.prediction_miss_rate",
    ] {
        assert!(text.contains(name), "{name} missing from:\n{text}");
    }
}

#[test]
fn a_missing_file_is_named() {
    assert_refused(
        &harness(&["render", "--scene", "/nonexistent/model.obj"]),
        &["/nonexistent/model.obj"],
    );
}

#[test]
fn an_unknown_scene_lists_the_known_ones() {
    assert_refused(
        &harness(&["render", "--scene", "teapot"]),
        &["teapot", "cornell", "kitchen"],
    );
}

#[test]
fn a_face_index_out_of_range_names_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let o = render_obj(
        dir.path(),
        "bad.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
    );
    assert_refused(&o, &["bad.obj:4", "out of range"]);
}

#[test]
fn a_nan_coordinate_names_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let o = render_obj(
        dir.path(),
        "nan.obj",
        b"v 0 0 0\nv NaN 0 0\nv 0 1 0\nf 1 2 3\n",
    );
    assert_refused(&o, &["nan.obj:2", "not finite"]);
}

#[test]
fn garbage_bytes_name_their_line() {
    let dir = tempfile::tempdir().unwrap();
    let o = render_obj(
        dir.path(),
        "garbage.obj",
        b"v 0 0 0\n\x00\xff\xfe\x89PNG garbage\n",
    );
    assert_refused(&o, &["garbage.obj:2"]);
}

#[test]
fn garbage_in_a_compressed_file_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let o = render_obj(dir.path(), "broken.obj.zst", b"this is not zstd");
    assert_refused(&o, &["broken.obj.zst", "zstd"]);
}

#[test]
fn an_obj_without_triangles_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let o = render_obj(
        dir.path(),
        "empty.obj",
        b"# only vertices\nv 0 0 0\nv 1 0 0\n",
    );
    assert_refused(&o, &["empty.obj", "no triangles"]);
}

#[test]
fn zero_and_negative_sizes_are_refused() {
    for arg in [
        "--width=0",
        "--height=-3",
        "--spp=0",
        "--depth=0",
        "--blocks=0",
        "--triangles=0",
        "--threads=-1",
    ] {
        let flag = arg.split('=').next().unwrap();
        assert_refused(&harness(&["render", arg]), &[flag]);
    }
}

#[test]
fn a_scene_file_field_error_names_the_field() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("tri.obj"),
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    let toml = dir.path().join("scene.toml");
    std::fs::write(
        &toml,
        "obj = \"tri.obj\"\n[camera]\neye = [0, 0, 3]\nlook_at = [0, 0, 0]\nvfov_deg = 200\n",
    )
    .unwrap();
    assert_refused(
        &harness(&["render", "--scene", toml.to_str().unwrap()]),
        &["scene.toml", "camera.vfov_deg"],
    );
    std::fs::write(&toml, "obj = \"tri.obj\"\n\n[camera\n").unwrap();
    assert_refused(
        &harness(&["render", "--scene", toml.to_str().unwrap()]),
        &["scene.toml:3"],
    );
}

#[test]
fn a_failed_run_leaves_earlier_outputs_intact() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("keep.png");
    std::fs::write(&out, b"earlier").unwrap();
    let o = harness(&[
        "render",
        "--scene",
        "/nonexistent.obj",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read(&out).unwrap(), b"earlier");
}

fn run_on(platform: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        "--scene",
        "cornell",
        "--width",
        "8",
        "--height",
        "8",
        "--spp",
        "1",
        "--blocks",
        "4",
        "--platform",
        platform,
    ];
    args.extend_from_slice(extra);
    harness(&args)
}

#[test]
fn run_writes_summary_trace_and_image() {
    let dir = tempfile::tempdir().unwrap();
    let (summary, trace, image) = (
        dir.path().join("s.json"),
        dir.path().join("t.json"),
        dir.path().join("i.png"),
    );
    let o = run_on(
        "workstation",
        &[
            "--composition",
            "2cpu+2gpu",
            "--summary",
            summary.to_str().unwrap(),
            "--trace",
            trace.to_str().unwrap(),
            "--image-out",
            image.to_str().unwrap(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&summary).unwrap()).unwrap();
    for key in [
        "scene",
        "platform",
        "composition",
        "scheduler",
        "seed",
        "spp",
        "depth",
        "blocks",
        "frame_time_s",
        "wall_s",
        "radiance_rays",
        "shadow_rays",
        "rays",
        "ray_block_intersections",
        "throughput_rays_per_s",
        "rays_created",
        "rays_finished",
        "image_hash",
        "bytes_moved",
        "bytes_moved_by_kind",
        "fetch_stall_s",
        "utilisation",
        "scheduler_wall_s",
        "kernel_wall_s",
        "cost",
    ] {
        assert!(json.get(key).is_some(), "summary lacks {key}");
    }
    assert_eq!(json["utilisation"].as_object().unwrap().len(), 4);
    // The run is alone in its process: it measures its peak memory where the system says.
    let cost = &json["cost"];
    let shares: f64 = [
        "policy_share",
        "kernel_share",
        "routing_share",
        "engine_share",
    ]
    .iter()
    .map(|k| cost[k].as_f64().unwrap())
    .sum();
    assert!((shares - 1.0).abs() < 1e-9, "{cost}");
    if std::fs::write("/proc/self/clear_refs", "5").is_ok() {
        let peak = cost["peak_rss_bytes"].as_u64().unwrap();
        assert!(peak > 1 << 20, "{cost}");
        let per_path = peak as f64
            / (json["width"].as_f64().unwrap()
                * json["height"].as_f64().unwrap()
                * json["spp"].as_f64().unwrap());
        assert_eq!(cost["bytes_per_path"].as_f64().unwrap(), per_path);
    }
    let trace: serde_json::Value = serde_json::from_slice(&std::fs::read(&trace).unwrap()).unwrap();
    let events = trace["traceEvents"].as_array().unwrap();
    assert!(
        events
            .iter()
            .any(|e| e["ph"] == "X" && e["cat"] == "RayIntersect")
    );
    assert!(
        events
            .iter()
            .any(|e| e["ph"] == "M" && e["args"]["name"] == "ws/gtx285")
    );
    assert_eq!(image_size(&image), (8, 8));
}

fn platform_file(dir: &Path, body: &str) -> String {
    let path = dir.join("p.toml");
    std::fs::write(&path, body).unwrap();
    path.to_str().unwrap().to_owned()
}

const NODE: &str = "description = \"t\"\n[[node]]\nname = \"n\"\nmain_memory = { gb = 1.0 }\n";

#[test]
fn platforms_that_cannot_work_are_refused_before_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            format!("{NODE}disk = {{ bandwidth_mb_s = 0.0 }}\n"),
            "node[0].disk.bandwidth_mb_s",
        ),
        (
            format!(
                "{NODE}disk = {{ bandwidth_mb_s = 100.0 }}\n[[node.cpu]]\nname = \"c\"\nmodel = \"z80\"\n"
            ),
            "unknown device model `z80`",
        ),
        (
            format!(
                "{NODE}disk = {{ bandwidth_mb_s = 100.0 }}\n[[node.cpu]]\nname = \"c\"\nmodel = \"i7-4770k\"\n[[node.gpu]]\nname = \"g\"\nmodel = \"gtx-580\"\nmemory = {{ gb = 1e-9 }}\n"
            ),
            "node[0].gpu[0].memory",
        ),
        (
            format!("{NODE}[[node.cpu]]\nname = \"c\"\nmodel = \"i7-4770k\"\n"),
            "no path to any disk",
        ),
        ("description = \"t\"\n[[node]\n".to_owned(), "p.toml:2"),
    ];
    for (body, needle) in cases {
        assert_refused(&run_on(&platform_file(dir.path(), &body), &[]), &[needle]);
    }
}

#[test]
fn unknown_names_list_the_known_ones() {
    assert_refused(
        &run_on("workstation", &["--scheduler", "magic"]),
        &["magic", "work-queue"],
    );
    assert_refused(
        &run_on("workstation", &["--composition", "9gpu"]),
        &["9gpu", "2cpu+4gpu"],
    );
    assert_refused(
        &run_on("mainframe", &[]),
        &["mainframe", "workstation", "cluster8h"],
    );
}

#[test]
fn wgpu_without_an_adapter_is_refused_naming_the_option() {
    // Pointing the Vulkan loader at no driver hides every adapter (wgpu here has no other backend on Linux).
    let out = tempfile::tempdir().unwrap();
    let png = out.path().join("x.png");
    let o = Command::new(env!("CARGO_BIN_EXE_harness"))
        .args([
            "render",
            "--kernel",
            "wgpu",
            "--width",
            "8",
            "--height",
            "8",
            "--out",
            png.to_str().unwrap(),
        ])
        .env("VK_ICD_FILENAMES", "/nonexistent.json")
        .output()
        .unwrap();
    assert_refused(&o, &["--kernel", "no wgpu adapter"]);
}

#[test]
fn bad_kernel_bench_arguments_are_refused_naming_them() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("kernel.csv");
    let csv = csv.to_str().unwrap();
    let cases: [(&[&str], &[&str]); 5] = [
        (&["--sizes", "0,64"], &["--sizes", "0: a batch has 1 to"]),
        (&["--sizes", "99999999"], &["--sizes", "99999999"]),
        (&["--min-seconds=-1"], &["--min-seconds", "-1"]),
        (&["--min-seconds", "NaN"], &["--min-seconds", "NaN"]),
        (&["--out", "kernel.txt"], &["--out", "does not end in .csv"]),
    ];
    for (args, needles) in cases {
        let mut line = vec!["kernel-bench"];
        line.extend(args);
        if !args.contains(&"--out") {
            line.extend(["--out", csv]);
        }
        assert_refused(&harness(&line), needles);
    }
    assert!(!dir.path().join("kernel.csv").exists(), "nothing written");
}

#[test]
fn bad_scale_knobs_are_refused_naming_them() {
    let base = [
        "run", "--scene", "cornell", "--width", "8", "--height", "8", "--spp", "1",
    ];
    let cases: [(&[&str], &[&str]); 6] = [
        (&["--ray-weight", "0"], &["--ray-weight", "at least 1"]),
        (&["--block-scale", "0"], &["--block-scale", "positive"]),
        (&["--setup-scale", "nan"], &["--setup-scale", "positive"]),
        (&["--regime", "paper"], &["--regime", "paper-boeing777"]),
        (&["--placement", "scattered"], &["--placement", "spread"]),
        (
            &["--mode", "live", "--block-scale", "2"],
            &["--mode", "simulated runs only"],
        ),
    ];
    for (extra, needles) in cases {
        let args: Vec<&str> = base.iter().chain(extra.iter()).copied().collect();
        assert_refused(&harness(&args), needles);
    }
}

/// The arguments of a small simulated run of the Cornell box.
const SMALL_RUN: [&str; 13] = [
    "run",
    "--scene",
    "cornell",
    "--platform",
    "workstation",
    "--width",
    "16",
    "--height",
    "16",
    "--spp",
    "4",
    "--depth",
    "3",
];

/// Runs the small run with `extra` arguments and a summary in `dir`; returns the output and
/// the summary's path.
fn small_run(dir: &Path, name: &str, extra: &[&str]) -> (Output, std::path::PathBuf) {
    let summary = dir.join(format!("{name}.json"));
    let mut args: Vec<&str> = SMALL_RUN.to_vec();
    args.extend(extra);
    args.extend(["--summary", summary.to_str().unwrap()]);
    (harness(&args), summary)
}

/// Returns a summary without what this machine measures.
fn without_wall(path: &Path) -> serde_json::Value {
    let mut value: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    if let serde_json::Value::Object(map) = &mut value {
        map.retain(|k, _| !harness::cost::measured_here(k));
    }
    value
}

#[test]
fn a_similar_frame_of_l_1_is_the_run_itself_and_a_bad_l_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let (plain, plain_summary) = small_run(dir.path(), "plain", &[]);
    assert!(plain.status.success(), "{}", stderr(&plain));
    let (one, one_summary) = small_run(dir.path(), "one", &["--similar", "1"]);
    assert!(one.status.success(), "{}", stderr(&one));
    assert_eq!(without_wall(&plain_summary), without_wall(&one_summary));
    // The result line is on stdout.
    assert!(String::from_utf8_lossy(&one.stdout).contains("rays/s"));
    let (four, four_summary) = small_run(dir.path(), "four", &["--similar", "4"]);
    assert!(four.status.success(), "{}", stderr(&four));
    let four = without_wall(&four_summary);
    assert_eq!(four["spp"], 1, "the frame cut in samples");
    assert_eq!(four["similar"]["spp"], 4, "standing for the frame given");
    for (value, needle) in [
        ("0", "--similar"),
        ("x", "--similar"),
        ("3", "--similar: 3 cannot cut"),
    ] {
        let (o, _) = small_run(dir.path(), "bad", &["--similar", value]);
        assert_refused(&o, &[needle]);
    }
    let (missing, _) = small_run(dir.path(), "bad", &["--similar"]);
    assert_refused(&missing, &["--similar"]);
}
