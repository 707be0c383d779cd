//! `harness sweep --shard K/N`: the K-th of N disjoint parts of an experiment's grid, for
//! sweeps spread over machines by an existing scheduler (a Slurm job array, GNU parallel).
//!
//! The parts are dealt from a fixed shuffle of the grid (the same on every machine): runs of
//! one scene, platform or sample count sit side by side in the grid's order, so contiguous
//! ranges, or every N-th run, would hand one part all the costly ones; dealt from a shuffle,
//! each part has a share of every corner of the grid and the parts' run counts differ by one
//! at most. A part writes its runs' rows as the unsharded sweep would (CSVs named
//! `<file>.part-K-of-N.csv`, for reading) and, last, `<name>.part-K-of-N.cbor`: its records
//! whole, which [`super::merge`] joins into the unsharded sweep's files.

use std::path::Path;

use super::part::{self, Shard};
use super::record::RunRecord;
use super::{SweepOptions, SweepOutcome, create_out, grid, run_specs, write_csvs};
use crate::error::HarnessError;
use crate::schema::TableKind;
use crate::schema::experiment::Experiment;

/// Runs the part of the experiment's grid and writes its files into `out`: its runs' CSV, its
/// runs' rows of each detail table of their own, then its records for the merge.
pub fn run(
    experiment: &Experiment,
    shard: Shard,
    out: &Path,
    options: SweepOptions,
) -> Result<SweepOutcome, HarnessError> {
    let specs = grid::runs(experiment)?;
    let indices = shard.runs(specs.len());
    let mine: Vec<_> = indices.iter().map(|&i| specs[i].clone()).collect();
    create_out(out)?;
    let ran = run_specs(experiment, &mine, options)?;
    let name = &experiment.name;
    let records: Vec<RunRecord> = ran.iter().map(|r| r.record.clone()).collect();
    let kinds = TableKind::of(experiment);
    let mut tables = std::collections::BTreeMap::new();
    for (k, kind) in kinds
        .iter()
        .enumerate()
        .filter(|(_, kind)| kind.of_each_run())
    {
        let rows: Vec<_> = ran.iter().flat_map(|r| r.details[k].clone()).collect();
        tables.insert(kind.name().to_owned(), rows);
    }
    let mut files = write_csvs(
        out,
        name,
        &records,
        (kinds.iter())
            .filter(|kind| kind.of_each_run())
            .map(|kind| (*kind, tables[kind.name()].as_slice())),
        |stem| shard.file(stem, "csv"),
    )?;
    let path = out.join(shard.file(name, part::EXTENSION));
    part::write(
        &path,
        experiment,
        &specs,
        shard,
        indices.into_iter().zip(ran),
    )?;
    files.push(path);
    Ok(SweepOutcome {
        records,
        tables,
        points: Vec::new(),
        files,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn k_of_n_reads_back_and_bad_ones_are_refused() {
        let shard: Shard = "2/3".parse().unwrap();
        assert_eq!(shard, Shard { index: 2, count: 3 });
        assert_eq!(shard.to_string(), "2/3");
        assert_eq!(shard.file("tiny-jobs", "csv"), "tiny-jobs.part-2-of-3.csv");
        // A part file holds it as its text, checked when read.
        let (mut good, mut zero) = (Vec::new(), Vec::new());
        ciborium::into_writer(&shard, &mut good).unwrap();
        ciborium::into_writer("0/3", &mut zero).unwrap();
        let read = |bytes: &Vec<u8>| ciborium::from_reader::<Shard, _>(bytes.as_slice());
        assert_eq!(read(&good).unwrap(), shard);
        assert!(
            read(&zero)
                .unwrap_err()
                .to_string()
                .contains("K counts from 1")
        );
        for (bad, needle) in [
            ("0/3", "K counts from 1 to N"),
            ("4/3", "K counts from 1 to N"),
            ("1/0", "at least 1"),
            ("a/b", "not K/N"),
            ("3", "not K/N"),
            ("-1/3", "not K/N"),
        ] {
            let message = bad.parse::<Shard>().unwrap_err();
            assert!(message.contains(needle), "{bad}: {message}");
        }
    }

    #[test]
    fn the_parts_are_disjoint_cover_the_grid_and_differ_by_one_run_at_most() {
        for (runs, count) in [(0, 3), (2, 3), (10, 3), (97, 4), (720, 8)] {
            let parts: Vec<Vec<usize>> = (1..=count)
                .map(|index| Shard { index, count }.runs(runs))
                .collect();
            let mut all: Vec<usize> = parts.concat();
            all.sort_unstable();
            assert_eq!(all, (0..runs).collect::<Vec<_>>(), "{runs} runs in {count}");
            let sizes: Vec<usize> = parts.iter().map(Vec::len).collect();
            let (lo, hi) = (sizes.iter().min().unwrap(), sizes.iter().max().unwrap());
            assert!(hi - lo <= 1, "{sizes:?}");
            assert!(parts.iter().all(|p| p.is_sorted()));
        }
        // Every N-th run would give one part every run of a parameter whose N values vary
        // fastest; the shuffle spreads them.
        let first: Vec<usize> = Shard { index: 1, count: 4 }.runs(400);
        let residues = (0..4).map(|r| first.iter().filter(|&&i| i % 4 == r).count());
        assert!(
            residues.clone().all(|n| n > 10),
            "{:?}",
            residues.collect::<Vec<_>>()
        );
    }
}
