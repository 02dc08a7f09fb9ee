//! Shards: a deterministic share of a study's cases, for running one study as many
//! independent processes (e.g. the tasks of a Slurm array job).
//!
//! **Rule: case `k` (its index in the study's case list) belongs to shard `k mod N`**
//! (round robin). Round robin rather than contiguous blocks because the cost of a case
//! often varies along an axis of the grid (solid sleepers cost more than rigid ones, a
//! finer mesh more than a coarse one): dealing the cases out like cards gives every shard
//! a similar mix. The rule depends only on the case list, so every process that reads the
//! same manifest agrees on it without talking to the others.
//!
//! A sharded run writes only files no other shard writes: the case parts under `parts/`
//! (one file per case, as an unsharded run) and, under `shards/`, its own
//! `shards/<table>/shard-I-of-N.parquet` for every result table and for the cases table
//! (`shards/cases/`), `shards/provenance/shard-I-of-N.json` and the resolved manifest it
//! ran, `shards/manifest/shard-I-of-N.toml`. The top-level tables, `manifest.toml` and
//! `provenance.json` belong to unsharded runs and to `ballast merge`.

use std::collections::BTreeSet;
use std::fmt;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// Shard `index` of `count` (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// This shard's number, `0 <= index < count`.
    pub index: usize,
    /// How many shards the study is split into.
    pub count: usize,
}

impl Shard {
    /// Whether case number `k` of the study belongs to this shard.
    pub fn contains(&self, k: usize) -> bool {
        k % self.count == self.index
    }

    /// The case indices of this shard among `n` cases.
    pub fn case_indices(&self, n: usize) -> impl Iterator<Item = usize> + use<> {
        (self.index..n).step_by(self.count)
    }

    /// File stem of this shard's files: `shard-I-of-N`, `I` zero-padded to the width of
    /// `N - 1` so that a sorted listing (or a glob) is in shard order.
    pub fn stem(&self) -> String {
        let width = (self.count - 1).max(1).to_string().len();
        format!("shard-{:0width$}-of-{}", self.index, self.count)
    }

    /// `out/shards/<table>/shard-I-of-N.<ext>`.
    pub fn file(&self, out: &Path, table: &str, ext: &str) -> PathBuf {
        out.join("shards")
            .join(table)
            .join(format!("{}.{ext}", self.stem()))
    }
}

/// The shard counts of the shard tables in `out/shards/cases/` (`shard-I-of-N.parquet`):
/// one count when the study was split once, several when it was split differently (whose
/// shard files would then mix in a glob).
pub fn existing_counts(out: &Path) -> BTreeSet<usize> {
    let Ok(dir) = std::fs::read_dir(out.join("shards").join("cases")) else {
        return BTreeSet::new();
    };
    dir.filter_map(Result::ok)
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            let stem = name.strip_prefix("shard-")?.strip_suffix(".parquet")?;
            stem.split_once("-of-")?.1.parse().ok()
        })
        .collect()
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl FromStr for Shard {
    type Err = String;

    /// Parses `I/N`; accepted: integers with `N >= 1` and `0 <= I < N`.
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let form = "expected I/N with 0 <= I < N, e.g. 0/4 (shards are numbered from 0)";
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| format!("{s:?} is not of the form I/N; {form}"))?;
        let num = |t: &str, what: &str| {
            t.trim()
                .parse::<usize>()
                .map_err(|_| format!("{what} {t:?} is not a non-negative integer; {form}"))
        };
        let (index, count) = (num(i, "shard index")?, num(n, "shard count")?);
        if count == 0 {
            return Err(format!("the shard count must be at least 1; {form}"));
        }
        if index >= count {
            return Err(format!(
                "shard index {index} is not below the shard count {count}; {form}"
            ));
        }
        Ok(Shard { index, count })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_and_rejects() {
        assert_eq!("2/5".parse(), Ok(Shard { index: 2, count: 5 }));
        for bad in ["5/5", "1/0", "-1/3", "a/3", "3", "1/2/3", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn round_robin_partitions() {
        let n = 11;
        let mut seen = vec![0; n];
        for i in 0..4 {
            let s = Shard { index: i, count: 4 };
            for k in s.case_indices(n) {
                assert!(s.contains(k));
                seen[k] += 1;
            }
        }
        assert!(seen.iter().all(|&c| c == 1));
    }

    #[test]
    fn stems_sort_in_shard_order() {
        let s = |i| {
            Shard {
                index: i,
                count: 12,
            }
            .stem()
        };
        assert_eq!(s(3), "shard-03-of-12");
        assert!(s(2) < s(10));
        assert_eq!(Shard { index: 0, count: 1 }.stem(), "shard-0-of-1");
    }
}
