//! A line-by-line check of OBJ text, so that errors name the line at fault.

use std::path::Path;

use crate::error::SceneError;

/// Checks that the text is UTF-8, that every `v` line holds finite coordinates and that every
/// face index refers to a vertex defined before it.
pub(super) fn validate_obj(path: &Path, text: &[u8]) -> Result<(), SceneError> {
    let mut vertices: usize = 0;
    for (index, raw) in text.split(|&b| b == b'\n').enumerate() {
        let line_no = index + 1;
        let fail = |message: String| SceneError::Parse {
            path: path.to_owned(),
            line: line_no,
            message,
        };
        let line = std::str::from_utf8(raw)
            .map_err(|_| fail("not text: the line holds bytes that are not UTF-8".into()))?;
        if line.bytes().any(|b| b < 0x20 && b != b'\t' && b != b'\r') {
            return Err(fail("not text: the line holds control characters".into()));
        }
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => {
                for axis in ["x", "y", "z"] {
                    let word = words
                        .next()
                        .ok_or_else(|| fail(format!("vertex without a {axis} coordinate")))?;
                    let value: f32 = word.parse().map_err(|_| {
                        fail(format!("vertex {axis} coordinate `{word}` is not a number"))
                    })?;
                    if !value.is_finite() {
                        return Err(fail(format!(
                            "vertex {axis} coordinate `{word}` is not finite"
                        )));
                    }
                }
                vertices += 1;
            }
            Some("f") => {
                let mut corners = 0;
                for word in words {
                    corners += 1;
                    let first = word.split('/').next().unwrap_or("");
                    let index: i64 = first
                        .parse()
                        .map_err(|_| fail(format!("face index `{word}` is not an integer")))?;
                    let valid = match index {
                        0 => false,
                        i if i > 0 => i as usize <= vertices,
                        i => i.unsigned_abs() as usize <= vertices,
                    };
                    if !valid {
                        return Err(fail(format!(
                            "face index {index} is out of range: {vertices} vertices are defined before this line"
                        )));
                    }
                }
                if corners < 3 {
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
    fn names_the_line_of_garbage_bytes() {
        let err = validate_obj(Path::new("t.obj"), b"v 0 0 0\n\xff\xfe\x00garbage\n").unwrap_err();
        assert!(matches!(err, SceneError::Parse { line: 2, .. }), "{err}");
    }
}
