//! `harness sweep EXPERIMENT --merge DIR...`: the parts `--shard K/N` wrote, joined into the
//! files one unsharded sweep of the experiment writes, its plots drawn.
//!
//! Every part is read and checked before anything is written: each is of this experiment and
//! grid ([`super::part::fingerprint`]), all of one N, each K once and none missing. The runs are then
//! put back in the grid's order, each with the grid's parameters at its index and what it
//! gave, and handed to the writers the unsharded sweep calls: the same records in the same
//! order through the same code, so the files are the unsharded sweep's (wall-clock columns
//! aside: they are the shards' own).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::part::Shard;
use super::part::{EXTENSION, Part, refused};
use super::{Ran, SweepOutcome, create_out, grid, write_outcome};
use crate::error::HarnessError;
use crate::schema::experiment::Experiment;

/// Reads the experiment's parts under `sources` (directories of part files, or part files)
/// and writes the unsharded sweep's files into `out`.
pub fn merge(
    experiment: &Experiment,
    sources: &[PathBuf],
    out: &Path,
) -> Result<SweepOutcome, HarnessError> {
    let specs = grid::runs(experiment)?;
    let mut parts = Vec::new();
    for path in part_files(experiment, sources)? {
        let part = Part::read(&path, experiment, &specs)?;
        parts.push((path, part));
    }
    check_one_each(&parts, experiment, sources)?;
    let mut slots: Vec<Option<Ran>> = (0..specs.len()).map(|_| None).collect();
    for (_, part) in parts {
        for (index, ran) in part.into_runs(experiment, &specs) {
            slots[index] = Some(ran);
        }
    }
    let ran = (slots.into_iter())
        .map(|r| r.expect("the N parts of a grid cover it"))
        .collect();
    create_out(out)?;
    write_outcome(experiment, ran, out)
}

/// Returns the experiment's part files under the sources (each once, in name order).
fn part_files(experiment: &Experiment, sources: &[PathBuf]) -> Result<Vec<PathBuf>, HarnessError> {
    let mut files = Vec::new();
    for source in sources {
        if source.is_file() {
            files.push(source.clone());
            continue;
        }
        let entries = std::fs::read_dir(source).map_err(|e| {
            refused(
                source,
                format!("not a directory of parts or a part file ({e})"),
            )
        })?;
        for entry in entries {
            let path = entry.map_err(|e| refused(source, e))?.path();
            let name = path
                .file_name()
                .and_then(|n| n.to_str())
                .unwrap_or_default();
            if is_part_name(name, &experiment.name) {
                files.push(path);
            }
        }
    }
    let mut canonical: Vec<PathBuf> = (files.into_iter())
        .map(|f| f.canonicalize().map_err(|e| refused(&f, e)))
        .collect::<Result<_, _>>()?;
    canonical.sort();
    canonical.dedup();
    if canonical.is_empty() {
        return Err(HarnessError::Argument {
            name: "merge".into(),
            message: format!(
                "no part of `{name}` ({name}.part-K-of-N.{EXTENSION}) in {}",
                shown(sources),
                name = experiment.name
            ),
        });
    }
    Ok(canonical)
}

/// Returns whether a file name is that of a part of the experiment: `<name>.part-K-of-N.cbor`.
fn is_part_name(file: &str, name: &str) -> bool {
    let Some(middle) = (file.strip_prefix(name))
        .and_then(|rest| rest.strip_prefix(".part-"))
        .and_then(|rest| rest.strip_suffix(&format!(".{EXTENSION}")))
    else {
        return false;
    };
    let shard = middle.replacen("-of-", "/", 1).parse::<Shard>();
    shard.is_ok_and(|s| s.file(name, EXTENSION) == file)
}

/// Checks that the parts are the N parts of one sharding, each once.
fn check_one_each(
    parts: &[(PathBuf, Part)],
    experiment: &Experiment,
    sources: &[PathBuf],
) -> Result<(), HarnessError> {
    let (first_path, first) = &parts[0];
    let count = first.shard.count;
    let mut by_index: BTreeMap<u32, &Path> = BTreeMap::new();
    for (path, part) in parts {
        if part.shard.count != count {
            return Err(refused(
                path,
                format!(
                    "shard {} of another sharding than {} (shard {}): merge the parts of one",
                    part.shard,
                    first_path.display(),
                    first.shard
                ),
            ));
        }
        if let Some(earlier) = by_index.insert(part.shard.index, path) {
            return Err(refused(
                path,
                format!(
                    "shard {} again, as in {}: parts overlap; merge one of them",
                    part.shard,
                    earlier.display()
                ),
            ));
        }
    }
    let missing: Vec<String> = (1..=count)
        .filter(|k| !by_index.contains_key(k))
        .map(|index| Shard { index, count }.to_string())
        .collect();
    if missing.is_empty() {
        return Ok(());
    }
    let found: Vec<String> = parts.iter().map(|(_, p)| p.shard.to_string()).collect();
    Err(HarnessError::Argument {
        name: "merge".into(),
        message: format!(
            "shard {} of `{}` missing in {} (found {}): run it, or name its directory",
            missing.join(", "),
            experiment.name,
            shown(sources),
            found.join(", ")
        ),
    })
}

/// Returns the sources as a list for a message.
fn shown(sources: &[PathBuf]) -> String {
    let names: Vec<String> = sources.iter().map(|s| s.display().to_string()).collect();
    names.join(", ")
}
