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

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::experiment::Experiment;
use super::record::RunRecord;
use super::tables::TableKind;
use super::{SweepOptions, SweepOutcome, create_out, grid, part, run_specs, write_csvs};
use crate::error::HarnessError;

/// The K-th of N parts of a grid; K counts from 1. Stored as its text, `K/N`, and checked
/// when read.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "String")]
pub struct Shard {
    /// K, from 1 to N.
    pub index: u32,
    /// N, the number of parts.
    pub count: u32,
}

impl FromStr for Shard {
    type Err = String;

    /// Reads `K/N`: K from 1 to N, N at least 1.
    fn from_str(text: &str) -> Result<Self, String> {
        let whole = |part: &str| part.trim().parse::<u32>().ok();
        let Some((Some(index), Some(count))) =
            text.split_once('/').map(|(k, n)| (whole(k), whole(n)))
        else {
            return Err(format!(
                "`{text}` is not K/N with whole numbers K and N (e.g. 2/3: the second of three parts)"
            ));
        };
        if count == 0 {
            return Err(format!(
                "`{text}`: N, the number of parts, must be at least 1"
            ));
        }
        if !(1..=count).contains(&index) {
            return Err(format!(
                "`{text}`: K counts from 1 to N (1/{count} to {count}/{count})"
            ));
        }
        Ok(Self { index, count })
    }
}

impl TryFrom<String> for Shard {
    type Error = String;

    fn try_from(text: String) -> Result<Self, String> {
        text.parse()
    }
}

impl From<Shard> for String {
    fn from(shard: Shard) -> Self {
        shard.to_string()
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// Returns the grid indices of the part's runs among `runs`, in the grid's order: the
    /// grid shuffled by a fixed hash of each index, then dealt to the parts in turn.
    pub fn runs(self, runs: usize) -> Vec<usize> {
        let mut shuffled: Vec<usize> = (0..runs).collect();
        shuffled.sort_by_key(|&i| (schedulers::synthetic::mix(i as u64), i));
        let mut mine: Vec<usize> = (shuffled.into_iter())
            .skip(self.index as usize - 1)
            .step_by(self.count as usize)
            .collect();
        mine.sort_unstable();
        mine
    }

    /// Returns the name of the part's file for the unsharded sweep's `<stem>.<extension>`:
    /// `<stem>.part-K-of-N.<extension>`.
    pub fn file(self, stem: &str, extension: &str) -> String {
        format!("{stem}.part-{}-of-{}.{extension}", self.index, self.count)
    }
}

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
