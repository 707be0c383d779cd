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
    for name in ["cornell", "kitchen", "aircraft", "atrium", "kdtree", "grid"] {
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
