//! Property tests: the OBJ loader (plain and zstd-compressed, with its MTL files) and the
//! scene-file loader give a scene or a named error on any input, never a panic. Inputs are
//! arbitrary bytes, and near-valid files: OBJ lines with bad numbers, face indices that are
//! 0, negative, past the vertices or not integers, `mtllib` names that do not exist, MTL
//! colours with missing or non-finite components; compressed streams cut or corrupted; scene
//! files with fields deleted, repeated or given bad values.
//!
//! Each case writes its files into a fresh temporary directory, since the loaders take paths
//! (an OBJ names its MTL files relative to itself, a scene file its OBJ).
//!
//! `PROPTEST_CASES=N` sets the cases of each property (500 by default).

#[path = "../../schedulers/tests/support/mutate.rs"]
mod mutate;

use std::path::Path;

use mutate::config;
use proptest::prelude::*;
use scenes::SceneError;
use scenes::obj::load_obj;
use scenes::scene_file::load_scene_file;

const CASES: u32 = 500;

/// A valid MTL: the materials the generated OBJ lines name.
const MTL: &str = "newmtl white\nKd 0.8 0.8 0.8\n\nnewmtl Lamp\nKd 0.1 0.1 0.1\nKe 5 5 5\n";

/// A valid OBJ: one triangle of material `Lamp`.
const OBJ: &str = "mtllib m.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl Lamp\nf 1 2 3\n";

/// A valid scene file for `m.obj`, with every section.
const SCENE: &str = r#"obj = "m.obj"

[camera]
eye = [0.3, 0.3, 2.0]
look_at = [0.3, 0.3, 0.0]
up = [0.0, 1.0, 0.0]
vfov_deg = 60.0

[environment]
sky = [0.8, 0.9, 1.2]
sun = { direction = [0.3, 1.0, 0.2], irradiance = [8.0, 8.0, 7.0] }

[[emission]]
material = "Lamp"
radiance = [10.0, 10.0, 8.0]

[[emission]]
material = "white"
radiance = [0.0, 0.0, 0.0]
"#;

/// The keys and table headers of scene files.
const SCENE_KEYS: &[&str] = &[
    "obj",
    "eye",
    "look_at",
    "up",
    "vfov_deg",
    "sky",
    "sun",
    "direction",
    "irradiance",
    "material",
    "radiance",
    "camera.eye",
    "sun.direction",
    "[camera]",
    "[environment]",
    "[environment.sun]",
    "[[emission]]",
    "[sun]",
];

/// Values of scene-file fields: files and materials there and not, vectors along `up`.
const SCENE_VALUES: &[&str] = &[
    "\"m.obj\"",
    "\"m.obj.zst\"",
    "\"missing.obj\"",
    "\"m.mtl\"",
    "\"s.toml\"",
    "\"Lamp\"",
    "\"white\"",
    "\"missing\"",
    "[0.0, 1.0, 0.0]",
    "[0.3, 5.0, 0.0]",
    "[0.0, 0.0, 0.0]",
    "[1e38, 1e38, 1e38]",
    "[-1.0, 0.0, 0.0]",
    "{ direction = [0.0, 0.0, 0.0], irradiance = [1.0, 1.0, 1.0] }",
    "{ direction = [0.0, 1.0, 0.0] }",
];

/// Checks a loader's error: its message is not empty and a file error names the file.
fn named(error: &SceneError, dir: &Path) {
    let shown = error.to_string();
    assert!(!shown.trim().is_empty(), "empty message: {error:?}");
    match error {
        SceneError::Io { path, .. }
        | SceneError::Parse { path, .. }
        | SceneError::Malformed { path, .. }
        | SceneError::Field { path, .. } => {
            // The file at fault: one of the case's, or the one a file names (an absolute
            // name stays as it is written).
            let named = path.starts_with(dir) || path.is_absolute();
            assert!(
                named,
                "{error:?} names neither a file in {dir:?} nor one named"
            );
            assert!(shown.contains(&path.display().to_string()), "{shown}");
        }
        SceneError::NoTriangles { scene } | SceneError::Invalid { scene, .. } => {
            assert!(!scene.is_empty(), "{error:?} names no scene");
        }
        other => panic!("a loader returned {other:?}"),
    }
}

/// Writes `files` (name, bytes) into a fresh directory and loads `load` from it, checking the
/// error if any.
fn load_in_dir(files: &[(&str, &[u8])], load: &str) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    for (name, bytes) in files {
        std::fs::write(dir.path().join(name), bytes).expect("the file is written");
    }
    let path = dir.path().join(load);
    let result = if load.ends_with(".toml") {
        load_scene_file(&path)
    } else {
        load_obj(&path)
    };
    if let Err(e) = result {
        named(&e, dir.path());
    }
}

/// A number as OBJ and MTL files write them.
fn good_number() -> BoxedStrategy<String> {
    (-20i32..=20)
        .prop_map(|i| format!("{}", i as f32 / 4.0))
        .boxed()
}

/// A number as OBJ and MTL files write them, or not quite.
fn number() -> BoxedStrategy<String> {
    prop_oneof![
        30 => good_number(),
        3 => any::<f32>().prop_map(|x| x.to_string()),
        3 => prop::sample::select(
            &[
                "nan", "NaN", "inf", "-inf", "infinity", "1e39", "-1e39", "3.4e38", "1e-45",
                "0x1p3", "1,5", "abc", "1e", "+1", "-0", ".5", "5.", "", "١", "1e-40",
            ][..]
        )
        .prop_map(str::to_owned),
    ]
    .boxed()
}

/// An index of one of six elements defined before: 1 to 6, or -1 to -6.
fn good_index() -> BoxedStrategy<String> {
    prop_oneof![4 => 1i64..=6, 1 => -6i64..=-1]
        .prop_map(|i| i.to_string())
        .boxed()
}

/// A face, texture or normal index: mostly within six elements, else 0, past the end, far
/// off either way, or not an integer.
fn index() -> BoxedStrategy<String> {
    prop_oneof![
        25 => good_index(),
        3 => prop::sample::select(
            &[
                0,
                7,
                100,
                i64::MAX,
                i64::MIN,
                i64::MIN + 1,
                i64::MAX - 1,
                1 << 31,
                -(1 << 31),
                1 << 62,
                -(1 << 62),
            ][..]
        )
        .prop_map(|i| i.to_string()),
        1 => any::<i64>().prop_map(|i| i.to_string()),
        1 => prop::sample::select(&["", "x", "1.5", "+1", "--1", "١", "18446744073709551616"][..])
            .prop_map(str::to_owned),
    ]
    .boxed()
}

/// One corner of a face of `index`es: `v`, `v/vt`, `v//vn`, `v/vt/vn`, or (when `odd`) a
/// malformed one.
fn corner(index: fn() -> BoxedStrategy<String>, odd: bool) -> BoxedStrategy<String> {
    let forms = if odd { 10 } else { 8 };
    (index(), index(), index(), 0u8..forms)
        .prop_map(|(v, t, n, form)| match form {
            0..=3 => v,
            4 => format!("{v}/{t}"),
            5 => format!("{v}//{n}"),
            6 | 7 => format!("{v}/{t}/{n}"),
            8 => format!("{v}/"),
            _ => format!("{v}/{t}/{n}/{v}"),
        })
        .boxed()
}

/// Returns `head` and some of `word`, as a line.
fn words(
    head: &'static str,
    word: BoxedStrategy<String>,
    counts: std::ops::Range<usize>,
) -> BoxedStrategy<String> {
    prop::collection::vec(word, counts)
        .prop_map(move |w| format!("{head} {}", w.join(" ")))
        .boxed()
}

/// A valid OBJ line for a file that starts with six vertices (and maybe six texture
/// coordinates and normals): a vertex, a face, a material, a group.
fn good_obj_line() -> BoxedStrategy<String> {
    prop_oneof![
        6 => words("v", good_number(), 3..4),
        10 => words("f", corner(good_index, false), 3..6),
        2 => prop::sample::select(&["Lamp", "white", "missing"][..])
            .prop_map(|m| format!("usemtl {m}")),
        1 => Just("mtllib m.mtl".to_owned()),
        1 => prop::sample::select(&["o x", "g x", "o", "s 1", "s off", "# a comment", ""][..])
            .prop_map(str::to_owned),
    ]
    .boxed()
}

/// Any OBJ line, valid or not: bad numbers and indices, too few or many of them, `mtllib`
/// names that are missing, elsewhere or not MTLs, odd materials, arbitrary text.
fn obj_line() -> BoxedStrategy<String> {
    let mtllib = prop::sample::select(
        &[
            "m.mtl",
            "missing.mtl",
            "../m.mtl",
            "sub/m.mtl",
            "",
            "m.mtl other.mtl",
            "/nonexistent/m.mtl",
            "m.obj",
            ".",
            "bad.mtl",
            "bytes.mtl",
        ][..],
    );
    let material = prop::sample::select(&["Lamp", "white", "missing", "", " ", "Lamp x"][..]);
    prop_oneof![
        12 => prop_oneof![
            8 => words("v", number(), 3..4),
            1 => words("v", number(), 0..8),
        ],
        2 => words("vt", number(), 1..4),
        2 => words("vn", number(), 2..4),
        10 => prop_oneof![
            8 => words("f", corner(index, true), 3..5),
            1 => words("f", corner(index, true), 0..8),
        ],
        1 => words("l", corner(index, true), 0..4),
        1 => words("p", corner(index, true), 0..2),
        2 => material.prop_map(|m| format!("usemtl {m}")),
        2 => mtllib.prop_map(|m| format!("mtllib {m}")),
        1 => prop::sample::select(
            &["o x", "g x", "o", "g", "s 1", "s off", "# a comment", "", " ", "\t", "\r", "v", "f"][..]
        )
        .prop_map(str::to_owned),
        1 => "[^\n]{0,20}",
    ]
    .boxed()
}

/// Near-valid OBJ text: mostly six vertices first (with six texture coordinates and normals,
/// or none), then valid lines with none to a few of any OBJ lines among them, joined by `\n`
/// or `\r\n`.
fn obj_text() -> BoxedStrategy<String> {
    (
        0u8..5,
        prop::collection::vec(good_obj_line(), 0..16),
        prop::collection::vec((any::<prop::sample::Index>(), obj_line()), 0..4),
        prop::bool::weighted(0.2),
        prop::bool::weighted(0.9),
    )
        .prop_map(|(start, good, any, crlf, last_newline)| {
            let mut all: Vec<String> = Vec::new();
            if start > 0 {
                all.push("mtllib m.mtl".into());
                all.extend((0..6).map(|i| format!("v {} {} {}", i % 2, i / 2, i % 3)));
            }
            if start > 2 {
                all.extend((0..6).map(|i| format!("vt {} {}", i % 2, i / 2)));
                all.extend((0..6).map(|i| format!("vn 0 {} 1", i % 2)));
            }
            all.extend(good);
            for (at, line) in any {
                all.insert(at.index(all.len() + 1), line);
            }
            let mut text = all.join(if crlf { "\r\n" } else { "\n" });
            if last_newline {
                text.push('\n');
            }
            text
        })
        .boxed()
}

/// One MTL line.
fn mtl_line() -> BoxedStrategy<String> {
    let colour = prop_oneof![
        8 => prop::collection::vec(number(), 3..4),
        1 => prop::collection::vec(number(), 0..6),
    ];
    let key = prop::sample::select(&["Kd", "Ke", "Ka", "Ks", "Tf", "Kd", "Ke"][..]);
    let scalar = prop::sample::select(&["Ns", "Ni", "d", "Tr", "illum"][..]);
    let texture = prop::sample::select(
        &[
            "map_Kd", "map_Ka", "map_Ks", "map_Bump", "map_bump", "bump", "map_d", "map_Ns",
        ][..],
    );
    prop_oneof![
        3 => prop::sample::select(&["white", "Lamp", "", "x y"][..])
            .prop_map(|n| format!("newmtl {n}")),
        8 => (key, colour).prop_map(|(k, c)| format!("{k} {}", c.join(" "))),
        2 => (scalar, prop::option::of(number()))
            .prop_map(|(k, v)| format!("{k} {}", v.unwrap_or_default())),
        1 => (texture, prop::sample::select(&["", "t.png", " "][..]))
            .prop_map(|(k, t)| format!("{k} {t}")),
        1 => prop::sample::select(&["# c", "", "\tKd 1 1 1", "newmtl", "Kd", "Ke"][..])
            .prop_map(str::to_owned),
        1 => "[^\n]{0,20}",
    ]
    .boxed()
}

/// Near-valid MTL text: the valid one mutated, or generated lines.
fn mtl_text() -> BoxedStrategy<String> {
    prop_oneof![
        (prop::collection::vec(mtl_line(), 0..12), prop::bool::ANY).prop_map(|(lines, lamp)| {
            let mut text = if lamp { MTL.to_owned() } else { String::new() };
            text += &lines.join("\n");
            text
        }),
        Just(MTL.to_owned()),
    ]
    .boxed()
}

/// Bytes of a zstd frame of near-valid OBJ text: whole, cut short, or with bytes replaced.
fn obj_zst() -> BoxedStrategy<Vec<u8>> {
    (
        obj_text(),
        prop::bool::ANY,
        0u8..4,
        prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..4),
        any::<prop::sample::Index>(),
    )
        .prop_map(|(text, fast, damage, flips, cut)| {
            let level = if fast {
                ruzstd::encoding::CompressionLevel::Fastest
            } else {
                ruzstd::encoding::CompressionLevel::Uncompressed
            };
            let mut bytes = ruzstd::encoding::compress_to_vec(text.as_bytes(), level);
            match damage {
                0 => {}
                1 => bytes.truncate(cut.index(bytes.len() + 1)),
                _ => {
                    for (at, byte) in flips {
                        let at = at.index(bytes.len());
                        bytes[at] = byte;
                    }
                }
            }
            bytes
        })
        .boxed()
}

/// Any bytes, or any printable ASCII in lines (text that gets past the UTF-8 check).
fn any_bytes(most: usize) -> BoxedStrategy<Vec<u8>> {
    prop_oneof![
        prop::collection::vec(any::<u8>(), 0..most),
        prop::collection::vec(prop_oneof![9 => 0x20u8..0x7f, 1 => Just(b'\n')], 0..most),
    ]
    .boxed()
}

/// The zstd magic number, then any bytes.
fn zst_garbage() -> BoxedStrategy<Vec<u8>> {
    prop::collection::vec(any::<u8>(), 0..400)
        .prop_map(|tail| [&[0x28, 0xb5, 0x2f, 0xfd][..], &tail].concat())
        .boxed()
}

/// A scene file near valid: the full one with lines mutated, or a generated one whose
/// vectors and numbers may be bad and whose `obj` may name files that are not OBJs.
fn scene_text() -> BoxedStrategy<String> {
    let three = |number: fn() -> BoxedStrategy<String>| {
        (number(), number(), number())
            .prop_map(|(a, b, c)| [a, b, c].map(|x| toml_number(&x)))
            .prop_map(|v| format!("[{}]", v.join(", ")))
    };
    let vector = prop_oneof![
        30 => three(good_number),
        3 => Just("[0.0, 0.0, 0.0]".to_owned()),
        3 => Just("[0.3, 0.3, 0.0]".to_owned()),
        3 => three(number),
        1 => mutate::bad_value(),
    ];
    let scalar = prop_oneof![
        12 => good_number().prop_map(|x| toml_number(&x)),
        2 => number().prop_map(|x| toml_number(&x)),
        2 => prop::sample::select(&["0.0", "180.0", "179.9999", "1e-30"][..]).prop_map(str::to_owned),
        1 => mutate::bad_value(),
    ];
    let obj = prop::sample::select(
        &[
            "m.obj",
            "m.obj",
            "m.obj",
            "m.obj",
            "m.obj",
            "m.obj",
            "m.obj.zst",
            "m.obj.zst",
            "missing.obj",
            "",
            ".",
            "m.mtl",
            "s.toml",
            "/nonexistent/x.obj",
            "../m.obj",
            "bytes.mtl",
        ][..],
    );
    let material = prop::sample::select(&["Lamp", "white", "missing", ""][..]);
    let generated = (
        obj,
        prop::option::of((
            vector.clone(),
            vector.clone(),
            prop::option::of(vector.clone()),
            prop::option::of(scalar),
        )),
        prop::option::of((
            prop::option::of(vector.clone()),
            prop::option::of((vector.clone(), vector.clone())),
        )),
        prop::collection::vec((material, vector), 0..3),
    )
        .prop_map(|(obj, camera, environment, emission)| {
            let mut text = format!("obj = {obj:?}\n");
            if let Some((eye, look_at, up, vfov)) = camera {
                text += &format!("[camera]\neye = {eye}\nlook_at = {look_at}\n");
                if let Some(up) = up {
                    text += &format!("up = {up}\n");
                }
                if let Some(vfov) = vfov {
                    text += &format!("vfov_deg = {vfov}\n");
                }
            }
            if let Some((sky, sun)) = environment {
                text += "[environment]\n";
                if let Some(sky) = sky {
                    text += &format!("sky = {sky}\n");
                }
                if let Some((direction, irradiance)) = sun {
                    text += &format!(
                        "sun = {{ direction = {direction}, irradiance = {irradiance} }}\n"
                    );
                }
            }
            for (material, radiance) in emission {
                text += &format!("[[emission]]\nmaterial = {material:?}\nradiance = {radiance}\n");
            }
            text
        });
    prop_oneof![
        2 => mutate::mutated(vec![SCENE.to_owned()], SCENE_KEYS, SCENE_VALUES, 3),
        2 => generated,
    ]
    .boxed()
}

/// Writes an OBJ-style number as a TOML one (`nan`, `inf`, `1e0`); what is no number stays
/// as it is, and so is no TOML value.
fn toml_number(x: &str) -> String {
    x.parse::<f64>().map_or(x.to_owned(), mutate::toml_float)
}

proptest! {
    #![proptest_config(config(CASES))]

    #[test]
    fn obj_of_any_bytes_returns(bytes in any_bytes(600)) {
        load_in_dir(&[("m.obj", &bytes), ("m.mtl", MTL.as_bytes())], "m.obj");
    }

    #[test]
    fn obj_of_obj_like_characters_returns(text in "[vtnfmlusec/ 0-9.\\-+\n]{0,300}") {
        load_in_dir(&[("m.obj", text.as_bytes()), ("m.mtl", MTL.as_bytes())], "m.obj");
    }

    #[test]
    fn obj_of_near_valid_lines_returns(obj in obj_text(), mtl in mtl_text()) {
        load_in_dir(
            &[
                ("m.obj", obj.as_bytes()),
                ("m.mtl", mtl.as_bytes()),
                ("bad.mtl", b"newmtl x\nKd 1\n"),
                ("bytes.mtl", b"newmtl x\nKd \xff\xfe 1 1\n"),
            ],
            "m.obj",
        );
    }

    #[test]
    fn mtl_of_any_bytes_returns(bytes in any_bytes(400)) {
        load_in_dir(&[("m.obj", OBJ.as_bytes()), ("m.mtl", &bytes)], "m.obj");
    }

    #[test]
    fn mtl_of_near_valid_lines_returns(mtl in mtl_text()) {
        load_in_dir(&[("m.obj", OBJ.as_bytes()), ("m.mtl", mtl.as_bytes())], "m.obj");
    }

    #[test]
    fn obj_zst_of_a_damaged_stream_returns(bytes in obj_zst()) {
        load_in_dir(&[("m.obj.zst", &bytes), ("m.mtl", MTL.as_bytes())], "m.obj.zst");
    }

    #[test]
    fn obj_zst_of_any_bytes_returns(bytes in zst_garbage()) {
        load_in_dir(&[("m.obj.zst", &bytes)], "m.obj.zst");
    }

    #[test]
    fn scene_file_of_any_bytes_returns(bytes in any_bytes(400)) {
        load_in_dir(&[("s.toml", &bytes), ("m.obj", OBJ.as_bytes()), ("m.mtl", MTL.as_bytes())], "s.toml");
    }

    #[test]
    fn scene_file_of_near_valid_text_returns(text in scene_text()) {
        let zst = ruzstd::encoding::compress_to_vec(OBJ.as_bytes(), ruzstd::encoding::CompressionLevel::Fastest);
        load_in_dir(
            &[
                ("s.toml", text.as_bytes()),
                ("m.obj", OBJ.as_bytes()),
                ("m.obj.zst", &zst),
                ("m.mtl", MTL.as_bytes()),
                ("bytes.mtl", b"\xff\xfe"),
            ],
            "s.toml",
        );
    }
}

/// The valid files the generators start from load.
#[test]
fn the_valid_files_load() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("m.obj"), OBJ).unwrap();
    std::fs::write(dir.path().join("m.mtl"), MTL).unwrap();
    std::fs::write(dir.path().join("s.toml"), SCENE).unwrap();
    let scene = load_scene_file(&dir.path().join("s.toml")).unwrap();
    assert_eq!(scene.triangles.len(), 1);
    assert!(scene.environment.sun.is_some());
}

/// Files the property tests found that once panicked, each now refused naming its line.
#[test]
fn files_the_property_tests_found_are_refused_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let load = |obj: &str, mtl: &str| {
        std::fs::write(dir.path().join("m.obj"), obj).unwrap();
        std::fs::write(dir.path().join("m.mtl"), mtl).unwrap();
        load_obj(&dir.path().join("m.obj")).unwrap_err().to_string()
    };
    // tobj unwrapped the three numbers of a colour: `Kd` alone panicked.
    let error = load(OBJ, "Kd");
    assert!(
        error.ends_with("m.mtl:1: colour Kd without a r component"),
        "{error}"
    );
    let error = load(OBJ, "newmtl Lamp\nKd 1 1 1\nKe 1e39 0 0\n");
    assert!(
        error.ends_with("m.mtl:3: colour Ke r component `1e39` is not finite"),
        "{error}"
    );
    // tobj multiplied a texture index wrapped past usize::MAX by 2: overflow.
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/-9223372036854775806 2/1 3/1\n";
    let error = load(obj, MTL);
    assert!(
        error.contains("m.obj:5: face texture coordinate index"),
        "{error}"
    );
    // And so did one of an `l` line, which tobj reads as a face.
    let obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nl 1/-9223372036854775808/1 1 1\n";
    let error = load(obj, MTL);
    assert!(
        error.contains("m.obj:5: face texture coordinate index"),
        "{error}"
    );
}
