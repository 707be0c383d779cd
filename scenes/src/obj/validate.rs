//! A line-by-line check of OBJ and MTL text, so that errors name the line at fault, and so
//! that `tobj` never sees what it would panic on.

use std::path::Path;

use crate::error::SceneError;

/// Checks that the text is UTF-8, that every `v` line holds finite coordinates and that every
/// face (and line) index refers to a vertex defined before it; so too every texture coordinate and normal
/// index, in a file that has any (where it has none, tobj ignores their indices).
pub(super) fn validate_obj(path: &Path, text: &[u8]) -> Result<(), SceneError> {
    let any = |key: &str| {
        text.split(|&b| b == b'\n').any(|raw| {
            std::str::from_utf8(raw).is_ok_and(|line| line.split_whitespace().next() == Some(key))
        })
    };
    let (has_texcoords, has_normals) = (any("vt"), any("vn"));
    let mut vertices: usize = 0;
    let mut texcoords: usize = 0;
    let mut normals: usize = 0;
    for (line_no, line) in text_lines(path, text) {
        let line = line?;
        let fail = |message: String| SceneError::Parse {
            path: path.to_owned(),
            line: line_no,
            message,
        };
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                let named = |axis: &str| format!("vertex {axis} coordinate");
                let missing = |axis: &str| format!("vertex without a {axis} coordinate");
                three_numbers(&mut words, ["x", "y", "z"], named, missing, true, fail)?;
                vertices += 1;
            }
            Some("vt") => texcoords += 1,
            Some("vn") => normals += 1,
            // tobj reads an `l` line as it reads a face (one of three corners or more is a
            // triangle), so its indices are checked alike.
            Some(key @ ("f" | "l")) => {
                let mut corners = 0;
                for word in words {
                    corners += 1;
                    let mut parts = word.split('/');
                    let first = parts.next().unwrap_or("");
                    let index: i64 = first
                        .parse()
                        .map_err(|_| fail(format!("face index `{word}` is not an integer")))?;
                    if !in_range(index, vertices) {
                        return Err(fail(format!(
                            "face index {index} is out of range: {vertices} vertices are defined before this line"
                        )));
                    }
                    // `v/vt/vn`: the texture coordinate and the normal may be left out
                    // (`v//vn`, `v/vt`), and past them there is nothing.
                    for (what, defined, checked) in [
                        ("texture coordinate", texcoords, has_texcoords),
                        ("normal", normals, has_normals),
                    ] {
                        let Some(part) = parts.next().filter(|p| !p.is_empty()) else {
                            continue;
                        };
                        let index: i64 = part.parse().map_err(|_| {
                            fail(format!(
                                "face {what} index `{part}` in `{word}` is not an integer"
                            ))
                        })?;
                        if checked && !in_range(index, defined) {
                            return Err(fail(format!(
                                "face {what} index {index} in `{word}` is out of range: {defined} \
                                 {what}s are defined before this line"
                            )));
                        }
                    }
                    if parts.next().is_some() {
                        return Err(fail(format!(
                            "face corner `{word}` has more than three indices (v/vt/vn)"
                        )));
                    }
                }
                if key == "f" && corners < 3 {
                    return Err(fail(format!(
                        "face with {corners} corners; a face needs at least 3"
                    )));
                }
            }
            _ => {}
        }
    }
    Ok(())
}

/// Checks that the text is UTF-8 and that every colour (`Ka`, `Kd`, `Ks`, `Ke`) has three
/// numbers, finite for the two the scenes read (`Kd`, `Ke`).
pub(super) fn validate_mtl(path: &Path, text: &[u8]) -> Result<(), SceneError> {
    for (line_no, line) in text_lines(path, text) {
        let line = line?;
        let fail = |message: String| SceneError::Parse {
            path: path.to_owned(),
            line: line_no,
            message,
        };
        let mut words = line.split_whitespace();
        let Some(key @ ("Ka" | "Kd" | "Ks" | "Ke")) = words.next() else {
            continue;
        };
        let named = |c: &str| format!("colour {key} {c} component");
        let missing = |c: &str| format!("colour {key} without a {c} component");
        let finite = matches!(key, "Kd" | "Ke");
        three_numbers(&mut words, ["r", "g", "b"], named, missing, finite, fail)?;
    }
    Ok(())
}

/// Reads the three numbers `names` from `words`: each must be there (`missing(name)` says
/// otherwise) and a number, and finite when `finite` (`named(name)` names it in the error).
fn three_numbers<'w>(
    words: &mut impl Iterator<Item = &'w str>,
    names: [&str; 3],
    named: impl Fn(&str) -> String,
    missing: impl Fn(&str) -> String,
    finite: bool,
    fail: impl Fn(String) -> SceneError,
) -> Result<(), SceneError> {
    for name in names {
        let word = words.next().ok_or_else(|| fail(missing(name)))?;
        let value: f32 = word
            .parse()
            .map_err(|_| fail(format!("{} `{word}` is not a number", named(name))))?;
        if finite && !value.is_finite() {
            return Err(fail(format!("{} `{word}` is not finite", named(name))));
        }
    }
    Ok(())
}

/// Returns whether a one-based OBJ index (negative: counted back from the last) refers to
/// one of `defined` elements.
fn in_range(index: i64, defined: usize) -> bool {
    match index {
        0 => false,
        i if i > 0 => i as u64 <= defined as u64,
        i => i.unsigned_abs() <= defined as u64,
    }
}

/// Returns the text's lines with their one-based numbers; a line that is not UTF-8 or holds
/// control characters comes as the error naming it.
fn text_lines<'t>(
    path: &'t Path,
    text: &'t [u8],
) -> impl Iterator<Item = (usize, Result<&'t str, SceneError>)> + 't {
    text.split(|&b| b == b'\n')
        .enumerate()
        .map(move |(index, raw)| {
            let line_no = index + 1;
            let fail = |message: &str| SceneError::Parse {
                path: path.to_owned(),
                line: line_no,
                message: message.into(),
            };
            let line = std::str::from_utf8(raw)
                .map_err(|_| fail("not text: the line holds bytes that are not UTF-8"))
                .and_then(|line| {
                    if line.bytes().any(|b| b < 0x20 && b != b'\t' && b != b'\r') {
                        Err(fail("not text: the line holds control characters"))
                    } else {
                        Ok(line)
                    }
                });
            (line_no, line)
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(text: &str) -> Result<(), SceneError> {
        validate_obj(Path::new("t.obj"), text.as_bytes())
    }

    #[test]
    fn accepts_a_triangle_with_relative_indices() {
        check("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nf 1/1/1 2/2/2 3/3/3\n").unwrap();
    }

    #[test]
    fn names_the_line_of_an_out_of_range_index() {
        let err = check("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n").unwrap_err();
        assert!(matches!(err, SceneError::Parse { line: 4, .. }), "{err}");
    }

    #[test]
    fn names_the_line_of_a_nan_coordinate() {
        let err = check("v 0 0 0\nv nan 0 0\n").unwrap_err();
        assert!(matches!(err, SceneError::Parse { line: 2, .. }), "{err}");
    }

    #[test]
    fn names_the_line_of_an_out_of_range_texture_or_normal_index() {
        // tobj multiplied this texture index by 2 past usize::MAX (a panic in debug builds,
        // a wrapped index into the texture coordinates in release ones).
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/-9223372036854775806 2/1 3/1\n";
        let err = check(text).unwrap_err();
        assert!(matches!(err, SceneError::Parse { line: 5, .. }), "{err}");
        assert!(
            err.to_string().contains("texture coordinate index"),
            "{err}"
        );
        let err = check("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//2 3//1\n").unwrap_err();
        assert!(err.to_string().contains("normal index 2"), "{err}");
        // Nor in an `l` line, which tobj reads as a face.
        let text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 1 1//-2\nvn 0 0 1\n";
        let err = check(text).unwrap_err();
        assert!(matches!(err, SceneError::Parse { line: 4, .. }), "{err}");
        let err = check("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/1/1/1 2 3\n").unwrap_err();
        assert!(err.to_string().contains("more than three indices"), "{err}");
        check("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2//-1 3/-1\n").unwrap();
    }

    #[test]
    fn names_the_line_of_a_colour_short_of_three_numbers() {
        // tobj unwrapped a colour of fewer than three numbers: "Kd" alone panicked.
        let mtl = |text: &str| validate_mtl(Path::new("t.mtl"), text.as_bytes());
        for (text, line) in [
            ("Kd", 1),
            ("newmtl a\nKd 1 2\n", 2),
            ("newmtl a\n  Ka 1\n", 2),
            ("newmtl a\nKe 1 x 1\n", 2),
            ("newmtl a\nKd 1 1 1\nKe inf 0 0\n", 3),
        ] {
            let err = mtl(text).unwrap_err();
            assert!(
                matches!(err, SceneError::Parse { line: l, .. } if l == line),
                "{text}: {err}"
            );
        }
        mtl("newmtl a\n\tKd 1 1 1\nKs 1 1 1 1\nKa nan nan nan\nNs 10\n").unwrap();
    }

    #[test]
    fn names_the_line_of_garbage_bytes() {
        let err = validate_obj(Path::new("t.obj"), b"v 0 0 0\n\xff\xfe\x00garbage\n").unwrap_err();
        assert!(matches!(err, SceneError::Parse { line: 2, .. }), "{err}");
    }
}
