//! `harness list`: everything that can be chosen by name.

use std::io::Write;

use scenes::catalog::SCENES;

/// Prints the known names with a line each.
pub fn print(out: &mut impl Write) {
    let _ = writeln!(
        out,
        "scenes (or a path to a .obj, .obj.zst or .toml scene file):"
    );
    for (name, description) in SCENES {
        let _ = writeln!(out, "  {name:<10} {description}");
    }
    let _ = writeln!(out, "subdivisions:");
    let _ = writeln!(
        out,
        "  {:<10} kd-tree over triangle centroids, median splits of the largest block",
        "kdtree"
    );
    let _ = writeln!(
        out,
        "  {:<10} uniform grid over the scene bounds; empty cells dropped",
        "grid"
    );
}
