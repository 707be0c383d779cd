//! `harness list`: everything that can be chosen by name.

use std::collections::BTreeMap;
use std::io::Write;

use scenes::catalog::SCENES;
use schedulers::platform::{Platform, SHIPPED};
use schedulers::registry::POLICIES;

use crate::sweep::record::{FIGURE, MEASURES, PARAM, PARAMETERS};

/// Writes a heading and its rows, each name padded to the longest of the section, and each
/// row's further lines (parameters, compositions) indented under its text.
fn section(out: &mut impl Write, heading: &str, rows: &[(String, Vec<String>)]) {
    let _ = writeln!(out, "{heading}");
    let width = rows.iter().map(|(name, _)| name.len()).max().unwrap_or(0);
    for (name, lines) in rows {
        for (i, line) in lines.iter().enumerate() {
            let name = if i == 0 { name.as_str() } else { "" };
            let _ = writeln!(out, "  {name:<width$} {line}");
        }
    }
}

/// Returns a row of one line.
fn row(name: impl Into<String>, line: impl Into<String>) -> (String, Vec<String>) {
    (name.into(), vec![line.into()])
}

/// Prints the known names with a line each.
pub fn print(out: &mut impl Write) {
    let scenes: Vec<_> = SCENES.iter().map(|(n, d)| row(*n, *d)).collect();
    section(
        out,
        "scenes (or a path to a .obj, .obj.zst or .toml scene file):",
        &scenes,
    );
    let policies = policy_rows();
    section(
        out,
        "schedulers (parameters set as name(key=value, ...), e.g. 'budge2009(launch_share=1)'):",
        &policies,
    );
    let platforms: Vec<_> = SHIPPED
        .iter()
        .map(|(name, _)| {
            let platform = Platform::load(name).expect("shipped platforms parse");
            let compositions = format!("compositions: {}", platform.compositions().join(", "));
            (name.to_string(), vec![platform.description, compositions])
        })
        .collect();
    section(
        out,
        "platforms (or a path to a platform .toml file), with their compositions:",
        &platforms,
    );
    let disks: Vec<_> = schedulers::platform::disks::shipped()
        .iter()
        .map(|(name, disk)| {
            let line = format!(
                "{} MB/s, {} ms: {}",
                disk.bandwidth_mb_s, disk.latency_ms, disk.spec
            );
            row(name.as_str(), line)
        })
        .collect();
    section(out, "disks (--disk, `disks = [...]` in grids):", &disks);
    let presets: Vec<_> = crate::scale::presets::PRESETS
        .iter()
        .map(|p| {
            let line = format!(
                "{}: {} GB of blocks, memories sized for {} GB, disk {}",
                p.scene, p.scene_gb, p.memory_scene_gb, p.disk
            );
            row(p.name, line)
        })
        .collect();
    section(
        out,
        "regimes (--regime, `regimes = [...]` in grids; `none` in grids: no preset):",
        &presets,
    );
    let experiments: Vec<_> = crate::schema::experiment::SHIPPED
        .iter()
        .map(|(name, _)| {
            let experiment = crate::schema::experiment::Experiment::load(name)
                .expect("shipped experiments parse");
            row(*name, experiment.description)
        })
        .collect();
    section(
        out,
        "experiments (or a path to an experiment .toml file):",
        &experiments,
    );
    let columns = column_rows();
    section(
        out,
        "columns of a sweep's CSV (plots and their `where` name these):",
        &columns,
    );
    let subdivisions = [
        row(
            "kdtree",
            "kd-tree over triangle centroids, median splits of the largest block",
        ),
        row(
            "grid",
            "uniform grid over the scene bounds; empty cells dropped",
        ),
    ];
    section(out, "subdivisions:", &subdivisions);
}

/// Returns each policy's rows: its description, its parameters and its figures.
fn policy_rows() -> Vec<(String, Vec<String>)> {
    POLICIES
        .iter()
        .map(|p| {
            let mut lines = vec![p.description.to_owned()];
            lines.extend(p.params.iter().map(|param| {
                format!(
                    "  {} = {} ({}): {}",
                    param.name, param.default, param.accepts, param.doc
                )
            }));
            lines.extend(
                p.figures
                    .iter()
                    .map(|f| format!("  figure {}: {}", f.name, f.doc)),
            );
            (p.name.to_owned(), lines)
        })
        .collect()
}

/// Returns the rows of the CSV's columns: the declared ones, each policy's figures and the
/// parameter columns.
fn column_rows() -> Vec<(String, Vec<String>)> {
    let mut columns: Vec<_> = PARAMETERS
        .iter()
        .chain(&MEASURES)
        .map(|c| row(c.name, c.doc))
        .collect();
    let mut figures: BTreeMap<&str, (&str, Vec<&str>)> = BTreeMap::new();
    for p in POLICIES {
        for f in p.figures {
            figures
                .entry(f.name)
                .or_insert((f.doc, Vec::new()))
                .1
                .push(p.name);
        }
    }
    for (figure, (doc, policies)) in figures {
        let line = format!("{doc} (reported by {})", policies.join(", "));
        columns.push(row(format!("{FIGURE}{figure}"), line));
    }
    columns.push(row(
        format!("{PARAM}<name>"),
        "Each parameter of the policy a row ran, its value as set or its default (empty for a policy without it).",
    ));
    columns
}
