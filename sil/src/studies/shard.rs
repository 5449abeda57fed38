//! Sweeps split into shards: which rows of a sweep shard K of N runs, the manifest a shard
//! writes beside its CSV, and the checks that let shards be merged into exactly the file of
//! the unsharded sweep.
//!
//! A sweep's *rows* are its (configuration, case) pairs, numbered configuration-major as the
//! CSV writes them: row `r = configuration × cases + case`. Shard K of N runs one contiguous
//! range of *cases* for every configuration (one range of rows per configuration), so that each
//! of its cases runs once for all configurations (the shared run of [`crate::engine::batch`]);
//! the ranges are cut so that every shard gets about the same *expected cost* (see
//! [`expected_slots`]), not the same number of cases. The plan depends only on the
//! configuration, so every machine computes the same ranges.

use crate::engine::batch::chunk_len;
use crate::engine::case::NoObserver;
use crate::engine::cohort::Shared;
use crate::engine::run_case;
use crate::engine::CaseResult;
use crate::link::error::HarnessError;
use crate::link::harness::Harness;
use crate::model::config::{OpponentKind, SimConfig, SystemConfig};
use crate::model::scenarios::Case;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::ops::Range;
use std::str::FromStr;

/// Shard `k` of `n` (1-based, `1 ≤ k ≤ n`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// Which shard (1…n).
    pub k: usize,
    /// Of how many.
    pub n: usize,
}

impl Shard {
    /// The whole sweep as one shard.
    pub const WHOLE: Shard = Shard { k: 1, n: 1 };
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl FromStr for Shard {
    type Err = String;

    /// `K/N`, e.g. `3/8`.
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("a shard is K/N with 1 ≤ K ≤ N (e.g. 3/8), not `{s}`");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: usize = k.trim().parse().map_err(|_| bad())?;
        let n: usize = n.trim().parse().map_err(|_| bad())?;
        if k == 0 || k > n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}

/// The expected cost of one case in controller slots, the same for every configuration.
///
/// A case runs from 0 s to the first contact (`world.contact_time_s`, where the paper places
/// every unbraked contact) or, when braking avoids it, until the opponent has crossed the
/// ego's path: about its own length at its speed later. What differs between the cases of a
/// sweep is therefore mostly that tail: 0.3 s for a car at 60 km/h, 1.3 s for a bicycle at
/// 5 km/h (measured over all 12 × 4175 cases of Table V: 1001…1196 slots, mean 1033; avoided
/// bicycles at 5 km/h 1131 on average, crashes at 60 km/h 1006). The configuration is left
/// out: its per-slot cost differs by about 10 % (measured, AEB vs 2-stage, one thread),
/// less than the spread of the tails, and whether a case crashes is not known before it runs.
/// Capped at the cut-off (`world.max_time_s`).
pub fn expected_slots(cfg: &SimConfig, case: &Case) -> u64 {
    let contact = cfg.slots(cfg.world.contact_time_s) as u64;
    let max = cfg.slots(cfg.world.max_time_s) as u64 + 1;
    let length = match case.scenario.opponent {
        OpponentKind::Car => cfg.vehicles.car.length_m,
        OpponentKind::Bicycle => cfg.vehicles.bicycle.length_m,
    };
    let speed = case.variation.opp_kph / 3.6;
    let tail = if speed > 0.0 {
        (length / speed / cfg.world.slot_s).ceil()
    } else {
        max as f64
    };
    (contact + 1).saturating_add(tail as u64).min(max)
}

/// The expected cost of every case of a sweep (the same for each configuration).
pub fn case_costs(cfg: &SimConfig, cases: &[Case]) -> Vec<u64> {
    cases.iter().map(|c| expected_slots(cfg, c)).collect()
}

/// The parts of each of `n` shards (cases, or anything with a cost): contiguous ranges that
/// cover `0..costs.len()` in order, shard k (0-based) ending at the first part where the
/// running cost reaches k+1 n-ths of the total. Every shard's cost is then within one part's
/// cost of total / n. Integer arithmetic
/// only, so every machine cuts at the same rows. A shard may be empty (more shards than rows).
pub fn plan(costs: &[u64], n: usize) -> Vec<Range<usize>> {
    let n = n.max(1);
    let total: u128 = costs.iter().map(|&c| u128::from(c)).sum();
    let mut ranges = Vec::with_capacity(n);
    let (mut start, mut row, mut acc) = (0usize, 0usize, 0u128);
    for k in 1..=n {
        // Shard k ends once the running cost reaches k/n of the total (the last takes the rest).
        let target = total * k as u128 / n as u128;
        if k == n {
            row = costs.len();
        } else {
            while row < costs.len() && acc < target {
                // Take the row that crosses the target only if that lands closer to it.
                let next = acc + u128::from(costs[row]);
                if next > target && next - target > target - acc && row > start {
                    break;
                }
                acc = next;
                row += 1;
            }
        }
        ranges.push(start..row);
        start = row;
    }
    ranges
}

/// The cases shard `shard` runs, for every configuration (`costs` from [`case_costs`]).
pub fn shard_cases(costs: &[u64], shard: Shard) -> Range<usize> {
    plan(costs, shard.n)
        .get(shard.k.saturating_sub(1))
        .cloned()
        .unwrap_or(0..0)
}

/// The rows of cases `cases` of each of `configurations` configurations in a sweep of
/// `n_cases` cases: one range per configuration, ascending (none when `cases` is empty).
///
/// ```
/// use sil::studies::shard::rows_of_cases;
/// assert_eq!(rows_of_cases(2..5, 3, 10), vec![2..5, 12..15, 22..25]);
/// assert!(rows_of_cases(4..4, 3, 10).is_empty());
/// ```
pub fn rows_of_cases(
    cases: Range<usize>,
    configurations: usize,
    n_cases: usize,
) -> Vec<Range<usize>> {
    let cases = cases.start.min(n_cases)..cases.end.min(n_cases);
    if cases.is_empty() {
        return Vec::new();
    }
    (0..configurations)
        .map(|c| c * n_cases + cases.start..c * n_cases + cases.end)
        .collect()
}

/// One row's result: its configuration (index into the sweep's configurations) and case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RowResult {
    /// Index of the configuration.
    pub config: usize,
    /// The case and its outcome.
    pub result: CaseResult,
}

/// Runs rows `rows` of a sweep in parallel, results in row order (the same for any thread
/// count). Each case runs once for all the configurations it has rows for (the shared run of
/// [`crate::engine::batch`]; slot by slot and one configuration at a time with
/// `stepping.every_slot`). Work is cut into chunks of at most 25 cases, fewer for small ranges
/// so that both cores get work even for a few dozen rows. Step timing is off (a sweep does not
/// report it; results do not depend on it). `progress` is called once per chunk with its row
/// count.
pub fn run_rows(
    cfg: &SimConfig,
    systems: &[SystemConfig],
    cases: &[Case],
    rows: Range<usize>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<RowResult>, HarnessError> {
    run_rows_of_cases(cfg, systems, cases, rows, 0..cases.len(), progress)
}

/// [`run_rows`] for the rows of `rows` whose case lies in `case_block`: each of those cases
/// runs once for all its configurations, which is what makes a block of *cases* (rather than
/// of rows, which are configuration-major) cheap. Results in row order.
pub fn run_rows_of_cases(
    cfg: &SimConfig,
    systems: &[SystemConfig],
    cases: &[Case],
    rows: Range<usize>,
    case_block: Range<usize>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<RowResult>, HarnessError> {
    let harnesses: Vec<Harness> = systems
        .iter()
        .map(|s| Harness::new(cfg, *s))
        .collect::<Result<_, _>>()?;
    run_harness_rows_of_cases(&harnesses, cases, rows, case_block, progress)
}

/// [`run_rows_of_cases`] for configurations prepared by the caller (one column of rows per
/// harness: their V2X set, e.g. a sweep's V2X axes), which share one world configuration.
pub fn run_harness_rows_of_cases(
    all_harnesses: &[Harness],
    cases: &[Case],
    rows: Range<usize>,
    case_block: Range<usize>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<RowResult>, HarnessError> {
    let n_cases = cases.len();
    let total = all_harnesses.len() * n_cases;
    let rows = rows.start.min(total)..rows.end.min(total);
    let case_block = case_block.start.min(n_cases)..case_block.end.min(n_cases);
    if rows.is_empty() || case_block.is_empty() {
        return Ok(Vec::new());
    }
    let first = rows.start / n_cases;
    let last = (rows.end - 1) / n_cases;
    let harnesses = &all_harnesses[first..=last];
    if harnesses[0].cfg().stepping.every_slot {
        return run_rows_one_by_one(harnesses, first, cases, rows, case_block, progress);
    }
    // The configurations (of `harnesses`) case `i` has rows for: one contiguous range, and
    // at most three different ones (a partial first configuration, whole ones, a partial last).
    let span = |i: usize| -> Range<usize> {
        let has = |c: usize| rows.contains(&((first + c) * n_cases + i));
        let lo = (0..harnesses.len()).find(|&c| has(c)).unwrap_or(0);
        let hi = (lo..harnesses.len()).take_while(|&c| has(c)).count() + lo;
        lo..hi
    };
    let spans: Vec<(usize, Range<usize>)> = case_block
        .map(|i| (i, span(i)))
        .filter(|(_, r)| !r.is_empty())
        .collect();
    let mut distinct: Vec<Range<usize>> = spans.iter().map(|(_, r)| r.clone()).collect();
    distinct.sort_by_key(|r| (r.start, r.end));
    distinct.dedup();
    let shared: Vec<(Range<usize>, Shared<'_>)> = distinct
        .into_iter()
        .filter_map(|r| Shared::new(&harnesses[r.clone()]).map(|s| (r, s)))
        .collect();
    let chunk = chunk_len(spans.len());
    let done: Vec<Vec<(usize, RowResult)>> = spans
        .par_chunks(chunk)
        .map(|chunk| {
            let mut out = Vec::new();
            for (i, span) in chunk {
                let Some((_, runner)) = shared.iter().find(|(r, _)| r == span) else {
                    continue;
                };
                let outcomes = runner.run(&cases[*i], &mut [])?;
                for (j, outcome) in outcomes.into_iter().enumerate() {
                    let config = first + span.start + j;
                    let result = CaseResult {
                        case: cases[*i],
                        outcome,
                    };
                    out.push((config * n_cases + i, RowResult { config, result }));
                }
            }
            progress(out.len() as u64);
            Ok(out)
        })
        .collect::<Result<_, HarnessError>>()?;
    let mut all: Vec<(usize, RowResult)> = done.into_iter().flatten().collect();
    all.sort_by_key(|(row, _)| *row);
    Ok(all.into_iter().map(|(_, r)| r).collect())
}

/// [`run_rows_of_cases`] with every configuration running each case alone, slot by slot.
fn run_rows_one_by_one(
    harnesses: &[Harness],
    first: usize,
    cases: &[Case],
    rows: Range<usize>,
    case_block: Range<usize>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<RowResult>, HarnessError> {
    let n_cases = cases.len();
    // Per configuration, its rows within the block: computed, not filtered, so that a block
    // costs what it runs however large the sweep.
    let selected: Vec<usize> = (first..first + harnesses.len())
        .flat_map(|c| {
            let lo = (c * n_cases + case_block.start).max(rows.start);
            let hi = (c * n_cases + case_block.end).min(rows.end);
            lo..hi.max(lo)
        })
        .collect();
    let chunk = chunk_len(selected.len());
    let done: Vec<Vec<RowResult>> = selected
        .par_chunks(chunk)
        .map(|part| {
            let out = part
                .iter()
                .map(|&r| {
                    let (config, case) = (r / n_cases, &cases[r % n_cases]);
                    let outcome =
                        run_case(&harnesses[config - first], case, None, &mut NoObserver)?;
                    Ok(RowResult {
                        config,
                        result: CaseResult {
                            case: *case,
                            outcome,
                        },
                    })
                })
                .collect::<Result<Vec<_>, HarnessError>>()?;
            progress(out.len() as u64);
            Ok(out)
        })
        .collect::<Result<_, HarnessError>>()?;
    Ok(done.into_iter().flatten().collect())
}

/// FNV-1a, 128 bits, of `bytes`, as 32 hex digits. Defined in a few lines, so no dependency;
/// it guards against merging shards of different configurations by mistake, not against
/// anyone forging a configuration, so a cryptographic hash is not needed; 128 bits make an
/// accidental collision negligible.
pub fn fnv1a_128(bytes: &[u8]) -> String {
    const OFFSET: u128 = 0x6c62_272e_07bb_0142_62b8_2175_6295_c58d;
    const PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013b;
    let h = bytes
        .iter()
        .fold(OFFSET, |h, &b| (h ^ u128::from(b)).wrapping_mul(PRIME));
    format!("{h:032x}")
}

/// The hash of a configuration: FNV-1a 128 of its canonical TOML ([`crate::config::Config::to_toml`], the
/// parsed configuration written back with every default in force and the `[sweep]`
/// selection), so two files that mean the same configuration have the same hash.
pub fn config_hash(canonical_toml: &str) -> String {
    format!("fnv1a128:{}", fnv1a_128(canonical_toml.as_bytes()))
}

/// Rows `start..end` (end exclusive) of a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RowRange {
    /// First row.
    pub start: usize,
    /// One past the last row.
    pub end: usize,
}

impl RowRange {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.end.saturating_sub(self.start)
    }

    /// Whether it holds no row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl fmt::Display for RowRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "rows {}..{}", self.start, self.end)
    }
}

/// Cases `start..end` of one configuration (the human-readable form of a [`RowRange`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CaseRange {
    /// Index of the configuration in the sweep.
    pub configuration: usize,
    /// First case.
    pub start: usize,
    /// One past the last case.
    pub end: usize,
}

/// What a shard writes beside its CSV (`F.manifest.json` for the CSV `F`).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Version of this format (1).
    pub format: u32,
    /// The `sil` version that ran the shard.
    pub sil_version: String,
    /// [`config_hash`] of the configuration.
    pub config_hash: String,
    /// Which shard of how many.
    pub shard: Shard,
    /// Configurations in the sweep.
    pub configurations: usize,
    /// Cases per configuration.
    pub cases: usize,
    /// Rows of the whole sweep (`configurations × cases`).
    pub rows_total: usize,
    /// The rows this shard holds, in the order its CSV lists them (row = configuration ×
    /// cases + case).
    pub ranges: Vec<RowRange>,
    /// The same rows as cases of each configuration.
    pub case_ranges: Vec<CaseRange>,
    /// The seed range of these rows: `null` while cases carry no random seeds (all are
    /// deterministic today); a `[first, last]` pair once they do.
    pub seeds: Option<[u64; 2]>,
    /// Rows in the CSV (the sum of the ranges' lengths).
    pub rows: usize,
    /// Their expected cost ([`expected_slots`]).
    pub expected_slots: u64,
}

/// The current format of [`Manifest`].
pub const MANIFEST_FORMAT: u32 = 1;

impl Manifest {
    /// The manifest of shard `shard` of a sweep of `configurations × cases` rows, holding
    /// rows `rows` (ascending, in the order its CSV lists them) of cost `expected_slots`.
    pub fn new(
        config_hash: String,
        shard: Shard,
        configurations: usize,
        cases: usize,
        rows: &[Range<usize>],
        expected_slots: u64,
    ) -> Manifest {
        let ranges: Vec<RowRange> = rows
            .iter()
            .filter(|r| !r.is_empty())
            .map(|r| RowRange {
                start: r.start,
                end: r.end,
            })
            .collect();
        Manifest {
            format: MANIFEST_FORMAT,
            sil_version: env!("CARGO_PKG_VERSION").to_owned(),
            config_hash,
            shard,
            configurations,
            cases,
            rows_total: configurations * cases,
            case_ranges: ranges.iter().flat_map(|r| case_ranges(*r, cases)).collect(),
            rows: ranges.iter().map(RowRange::len).sum(),
            ranges,
            seeds: None,
            expected_slots,
        }
    }
}

/// `r` as ranges of cases, one per configuration it touches.
pub fn case_ranges(r: RowRange, cases: usize) -> Vec<CaseRange> {
    let mut out = Vec::new();
    let mut s = r.start;
    while s < r.end && cases > 0 {
        let configuration = s / cases;
        let end = r.end.min((configuration + 1) * cases);
        out.push(CaseRange {
            configuration,
            start: s - configuration * cases,
            end: end - configuration * cases,
        });
        s = end;
    }
    out
}

/// Why shards cannot be merged. Every message names the file and the rows concerned.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum MergeError {
    /// No shard was given.
    NoShards,
    /// A manifest of another format version.
    Format {
        /// The shard.
        file: String,
        /// Its format.
        format: u32,
    },
    /// A shard of another configuration (or sweep size, or `sil` version) than the first.
    Config {
        /// The shard.
        file: String,
        /// What differs, with both values.
        what: String,
        /// The first shard, which the others are compared with.
        first: String,
    },
    /// A manifest whose ranges do not fit its own sweep or row count.
    BadManifest {
        /// The shard.
        file: String,
        /// What is wrong.
        what: String,
    },
    /// Rows that no shard holds.
    Missing {
        /// The rows.
        range: RowRange,
        /// Cases per configuration (to name them as cases).
        cases: usize,
    },
    /// Rows that two shards (or one shard twice) hold.
    Overlap {
        /// The shard met first.
        a: String,
        /// Its range.
        a_range: RowRange,
        /// The other shard.
        b: String,
        /// Its range.
        b_range: RowRange,
    },
    /// A CSV with another number of rows than its manifest says.
    RowCount {
        /// The shard.
        file: String,
        /// Rows the manifest names.
        manifest: usize,
        /// Rows in the CSV.
        csv: usize,
    },
    /// A CSV whose header differs from the first shard's.
    Header {
        /// The shard.
        file: String,
        /// The first shard with rows.
        first: String,
    },
}

impl fmt::Display for MergeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            MergeError::NoShards => f.write_str("no shards to merge"),
            MergeError::Format { file, format } => write!(
                f,
                "{file}: manifest format {format}, this sil reads format {MANIFEST_FORMAT}"
            ),
            MergeError::Config { file, what, first } => {
                write!(f, "{file} is not a shard of the same sweep as {first}: {what}")
            }
            MergeError::BadManifest { file, what } => write!(f, "{file}: {what}"),
            MergeError::Missing { range, cases } => {
                write!(f, "{range} are in no shard (")?;
                for (i, c) in case_ranges(*range, *cases).iter().enumerate() {
                    let sep = if i > 0 { ", " } else { "" };
                    write!(
                        f,
                        "{sep}configuration {} cases {}..{}",
                        c.configuration, c.start, c.end
                    )?;
                }
                f.write_str(")")
            }
            MergeError::Overlap {
                a,
                a_range,
                b,
                b_range,
            } => write!(
                f,
                "{b_range} of {b} overlap {a_range} of {a}: a shard is given twice or the shards are of different plans"
            ),
            MergeError::RowCount {
                file,
                manifest,
                csv,
            } => write!(
                f,
                "{file} holds {csv} rows, its manifest {manifest}: the shard is incomplete or was changed"
            ),
            MergeError::Header { file, first } => {
                write!(f, "{file} has another CSV header than {first}")
            }
        }
    }
}

impl std::error::Error for MergeError {}

/// Checks that `shards` (file name, manifest) are of one sweep and cover each of its rows
/// exactly once; gives every range in row order as (shard index, range, offset of its first
/// row in that shard's CSV). A shard's ranges must be ascending, so that its CSV is read
/// front to back.
pub fn merge_order(
    shards: &[(String, Manifest)],
) -> Result<Vec<(usize, RowRange, usize)>, MergeError> {
    let (first_file, first) = shards.first().ok_or(MergeError::NoShards)?;
    for (file, m) in shards {
        if m.format != MANIFEST_FORMAT {
            return Err(MergeError::Format {
                file: file.clone(),
                format: m.format,
            });
        }
        let differs = |what: &str, a: &dyn fmt::Display, b: &dyn fmt::Display| MergeError::Config {
            file: file.clone(),
            what: format!("{what} {a}, not {b}"),
            first: first_file.clone(),
        };
        if m.config_hash != first.config_hash {
            return Err(differs(
                "configuration hash",
                &m.config_hash,
                &first.config_hash,
            ));
        }
        if m.sil_version != first.sil_version {
            return Err(differs("sil version", &m.sil_version, &first.sil_version));
        }
        if (m.configurations, m.cases, m.rows_total)
            != (first.configurations, first.cases, first.rows_total)
        {
            let size = |m: &Manifest| {
                format!(
                    "{} configurations × {} cases = {} rows",
                    m.configurations, m.cases, m.rows_total
                )
            };
            return Err(differs("size", &size(m), &size(first)));
        }
        let bad = |what: String| MergeError::BadManifest {
            file: file.clone(),
            what,
        };
        if m.rows_total != m.configurations * m.cases {
            return Err(bad(format!(
                "rows_total {} is not {} configurations × {} cases",
                m.rows_total, m.configurations, m.cases
            )));
        }
        if let Some(r) = m
            .ranges
            .iter()
            .find(|r| r.start > r.end || r.end > m.rows_total)
        {
            return Err(bad(format!(
                "{r} do not lie within the sweep's {} rows",
                m.rows_total
            )));
        }
        if m.ranges.windows(2).any(|w| w[1].start < w[0].end) {
            return Err(bad("its ranges are not in ascending order".to_owned()));
        }
        let held: usize = m.ranges.iter().map(RowRange::len).sum();
        if held != m.rows {
            return Err(bad(format!(
                "its ranges hold {held} rows, its row count is {}",
                m.rows
            )));
        }
    }
    let mut all: Vec<(usize, RowRange, usize)> = Vec::new();
    for (i, (_, m)) in shards.iter().enumerate() {
        let mut offset = 0;
        for r in m.ranges.iter().filter(|r| !r.is_empty()) {
            all.push((i, *r, offset));
            offset += r.len();
        }
    }
    all.sort_by_key(|&(i, r, _)| (r.start, r.end, i));
    let mut next = 0usize;
    let mut last: Option<(usize, RowRange)> = None;
    for &(i, r, _) in &all {
        if r.start > next {
            return Err(MergeError::Missing {
                range: RowRange {
                    start: next,
                    end: r.start,
                },
                cases: first.cases,
            });
        }
        if r.start < next {
            let (a, a_range) = last.unwrap_or((i, r));
            return Err(MergeError::Overlap {
                a: shards[a].0.clone(),
                a_range,
                b: shards[i].0.clone(),
                b_range: r,
            });
        }
        next = r.end;
        last = Some((i, r));
    }
    if next < first.rows_total {
        return Err(MergeError::Missing {
            range: RowRange {
                start: next,
                end: first.rows_total,
            },
            cases: first.cases,
        });
    }
    Ok(all)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;

    fn cost(costs: &[u64], r: &Range<usize>) -> u64 {
        costs[r.clone()].iter().sum()
    }

    #[test]
    fn shards_parse_as_k_of_n() {
        assert_eq!("3/8".parse::<Shard>(), Ok(Shard { k: 3, n: 8 }));
        assert_eq!(Shard { k: 3, n: 8 }.to_string(), "3/8");
        for bad in ["0/8", "9/8", "3", "a/8", "3/0", "-1/2", ""] {
            assert!(bad.parse::<Shard>().is_err(), "{bad}");
        }
    }

    #[test]
    fn the_expected_cost_is_contact_time_plus_the_opponents_crossing() {
        let cfg = Config::default();
        let cases = crate::model::scenarios::cases(&cfg);
        let car60 = cases
            .iter()
            .find(|c| c.scenario.opponent == OpponentKind::Car && c.variation.opp_kph == 60.0)
            .unwrap();
        let bike5 = cases
            .iter()
            .find(|c| c.scenario.opponent == OpponentKind::Bicycle && c.variation.opp_kph == 5.0)
            .unwrap();
        // 1000 slots to contact, one more for slot 0, then length / speed: 4.6 m at 16.7 m/s
        // is 28 slots, 1.8 m at 1.39 m/s 130 slots.
        assert_eq!(expected_slots(&cfg, car60), 1001 + 28);
        assert_eq!(expected_slots(&cfg, bike5), 1001 + 130);
    }

    #[test]
    fn every_row_is_in_exactly_one_shard_for_any_shard_count() {
        let cfg = Config::default();
        let systems = &cfg.configurations[..3];
        let costs = case_costs(&cfg, &cfg.sweep_or_all().cases(&cfg));
        assert_eq!(costs.len(), 4175);
        for n in 1..=16 {
            let p = plan(&costs, n);
            assert_eq!(p.len(), n);
            assert_eq!(p[0].start, 0);
            assert_eq!(p[n - 1].end, costs.len());
            for w in p.windows(2) {
                assert_eq!(w[0].end, w[1].start, "n = {n}: contiguous, in order");
            }
            let mut seen = vec![0u8; systems.len() * costs.len()];
            for k in 1..=n {
                let cases = shard_cases(&costs, Shard { k, n });
                for r in rows_of_cases(cases, systems.len(), costs.len()) {
                    r.for_each(|row| seen[row] += 1);
                }
            }
            assert!(seen.iter().all(|&s| s == 1), "n = {n}");
        }
        // Fewer rows than shards: the extra shards are empty, the rows still covered once.
        let p = plan(&[5, 5, 5], 5);
        assert_eq!(p.iter().map(|r| r.len()).sum::<usize>(), 3);
        assert!(p.iter().all(|r| r.len() <= 1));
        assert_eq!(plan(&[], 3), vec![0..0, 0..0, 0..0]);
    }

    #[test]
    fn shards_are_balanced_by_cost_within_one_row() {
        let cfg = Config::default();
        let costs = case_costs(&cfg, &cfg.sweep_or_all().cases(&cfg));
        let total: u64 = costs.iter().sum();
        let max = *costs.iter().max().unwrap();
        for n in 1..=16 {
            for r in plan(&costs, n) {
                let c = cost(&costs, &r) as f64;
                let ideal = total as f64 / n as f64;
                assert!((c - ideal).abs() <= max as f64, "n = {n}: {c} vs {ideal}");
            }
        }
        // Skewed costs: half the rows cost 10 times the other half. Equal counts would give
        // shard 1 of 2 the cheap half (cost 100 of 1100); by cost both get 550 ± 10.
        let skewed: Vec<u64> = (0..200).map(|i| if i < 100 { 1 } else { 10 }).collect();
        let p = plan(&skewed, 2);
        assert_eq!(cost(&skewed, &p[0]), 550);
        assert_eq!(cost(&skewed, &p[1]), 550);
        assert_eq!(p[0], 0..145);
    }

    #[test]
    fn running_a_range_gives_the_rows_of_the_whole_sweep_for_any_thread_count() {
        let text = "[sweep]\nscenarios = [2, 31]\nego_kph = [60.0]\n";
        let cfg = Config::from_toml(text).unwrap();
        let systems = &cfg.configurations[..2];
        let cases = cfg.sweep_or_all().cases(&cfg);
        let whole = run_rows(&cfg, systems, &cases, 0..2 * cases.len(), &|_| {}).unwrap();
        assert_eq!(whole.len(), 2 * cases.len());
        // The batch runner's results, configuration-major.
        let batch = crate::engine::run_all(&cfg, systems, &cases, &|_| {}).unwrap();
        let flat: Vec<RowResult> = batch
            .iter()
            .enumerate()
            .flat_map(|(i, run)| {
                run.results.iter().map(move |r| RowResult {
                    config: i,
                    result: *r,
                })
            })
            .collect();
        assert_eq!(whole, flat);
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let again = pool.install(|| run_rows(&cfg, systems, &cases, 0..whole.len(), &|_| {}));
            assert_eq!(again.unwrap(), whole, "{threads} threads");
        }
        let part = run_rows(&cfg, systems, &cases, 30..50, &|_| {}).unwrap();
        assert_eq!(part, whole[30..50]);
        assert!(run_rows(&cfg, systems, &cases, 7..7, &|_| {})
            .unwrap()
            .is_empty());
    }

    #[test]
    fn blocks_of_cases_give_the_rows_of_the_range_fast_and_slot_by_slot() {
        let text = "[sweep]\nscenarios = [2, 31]\nego_kph = [40.0, 60.0]\n";
        let fast = Config::from_toml(text).unwrap();
        for cfg in [fast.clone(), fast.every_slot()] {
            let systems = &cfg.configurations[..3];
            let n = cfg.sweep_or_all().cases(&cfg).len();
            let cases = cfg.sweep_or_all().cases(&cfg);
            // From inside configuration 0 to inside configuration 2.
            let rows = n / 3..2 * n + n / 2;
            let whole = run_rows(&cfg, systems, &cases, rows.clone(), &|_| {}).unwrap();
            assert_eq!(whole.len(), rows.len());
            let mut by_config: Vec<Vec<RowResult>> = vec![Vec::new(); 3];
            for start in (0..n).step_by(7) {
                let block = start..(start + 7).min(n);
                let part =
                    run_rows_of_cases(&cfg, systems, &cases, rows.clone(), block, &|_| {}).unwrap();
                assert!(part.windows(2).all(|w| w[0].config <= w[1].config));
                for r in part {
                    by_config[r.config].push(r);
                }
            }
            let joined: Vec<RowResult> = by_config.into_iter().flatten().collect();
            assert_eq!(joined, whole, "every_slot = {}", cfg.stepping.every_slot);
        }
    }

    #[test]
    fn fnv1a_128_gives_the_published_values() {
        // The reference values of the FNV specification (draft-eastlake-fnv).
        assert_eq!(fnv1a_128(b""), "6c62272e07bb014262b821756295c58d");
        assert_eq!(fnv1a_128(b"a"), "d228cb696f1a8caf78912b704e4a8964");
        assert_eq!(fnv1a_128(b"foobar"), "343e1662793c64bf6f0d3597ba446f18");
    }

    #[test]
    fn the_config_hash_follows_the_meaning_not_the_text() {
        let a = Config::from_toml("[sweep]\nscenarios = [2]\n").unwrap();
        let b = Config::from_toml("# same\n[sweep]\nscenarios = [ 2 ]\n[world]\nslot_s = 0.01\n")
            .unwrap();
        let c = Config::from_toml("[sweep]\nscenarios = [3]\n").unwrap();
        assert_eq!(a.hash().unwrap(), b.hash().unwrap());
        assert_ne!(a.hash().unwrap(), c.hash().unwrap());
        assert!(a.hash().unwrap().starts_with("fnv1a128:"));
    }

    fn manifests(cfg: &Config, n: usize) -> Vec<(String, Manifest)> {
        let costs = vec![10; 2 * 50];
        plan(&costs, n)
            .into_iter()
            .enumerate()
            .map(|(i, r)| {
                let c = cost(&costs, &r);
                let m = Manifest::new(cfg.hash().unwrap(), Shard { k: i + 1, n }, 2, 50, &[r], c);
                (format!("s{}.csv", i + 1), m)
            })
            .collect()
    }

    #[test]
    fn complete_shards_merge_in_row_order_whatever_order_they_come_in() {
        let cfg = Config::default();
        let mut s = manifests(&cfg, 4);
        s.reverse();
        let order = merge_order(&s).unwrap();
        let starts: Vec<usize> = order.iter().map(|o| o.1.start).collect();
        assert_eq!(starts, vec![0, 25, 50, 75]);
        assert_eq!(
            order[0].0, 3,
            "the first rows are those of s1.csv, given last"
        );
        assert_eq!(s[3].1.case_ranges.len(), 1);
        let json = serde_json::to_string(&s[0].1).unwrap();
        assert!(json.contains("\"seeds\":null"), "{json}");
        assert_eq!(serde_json::from_str::<Manifest>(&json).unwrap(), s[0].1);
    }

    #[test]
    fn shards_of_cases_interleave_by_configuration_when_merged() {
        let cfg = Config::default();
        let costs = vec![10; 50];
        let s: Vec<(String, Manifest)> = plan(&costs, 3)
            .into_iter()
            .enumerate()
            .map(|(i, c)| {
                let rows = rows_of_cases(c.clone(), 2, 50);
                let m = Manifest::new(
                    cfg.hash().unwrap(),
                    Shard { k: i + 1, n: 3 },
                    2,
                    50,
                    &rows,
                    0,
                );
                (format!("s{}.csv", i + 1), m)
            })
            .collect();
        assert_eq!(s[1].1.ranges.len(), 2);
        assert_eq!(s[1].1.rows, 2 * s[1].1.ranges[0].len());
        let order = merge_order(&s).unwrap();
        // Configuration 0 from shards 1, 2, 3, then configuration 1 from each, read on.
        let files: Vec<usize> = order.iter().map(|o| o.0).collect();
        assert_eq!(files, vec![0, 1, 2, 0, 1, 2]);
        assert_eq!(order[3].2, s[0].1.ranges[0].len());
        assert_eq!(order[5].1.end, 100);
    }

    #[test]
    fn merge_refuses_other_configurations_gaps_duplicates_and_bad_counts() {
        let cfg = Config::default();
        let s = manifests(&cfg, 4);
        assert_eq!(merge_order(&[]), Err(MergeError::NoShards));

        let mut other = s.clone();
        other[2].1.config_hash = Config::from_toml("[sweep]\nscenarios = [3]\n")
            .unwrap()
            .hash()
            .unwrap();
        let e = merge_order(&other).unwrap_err();
        assert!(
            matches!(&e, MergeError::Config { file, .. } if file == "s3.csv"),
            "{e}"
        );
        let text = e.to_string();
        assert!(
            text.starts_with(
                "s3.csv is not a shard of the same sweep as s1.csv: configuration hash"
            ),
            "{text}"
        );

        let missing: Vec<_> = s.iter().filter(|(f, _)| f != "s2.csv").cloned().collect();
        let e = merge_order(&missing).unwrap_err();
        assert_eq!(
            e.to_string(),
            "rows 25..50 are in no shard (configuration 0 cases 25..50)"
        );
        let e = merge_order(&s[..3]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "rows 75..100 are in no shard (configuration 1 cases 25..50)"
        );

        let mut twice = s.clone();
        twice.push(s[1].clone());
        let e = merge_order(&twice).unwrap_err();
        assert_eq!(
            e.to_string(),
            "rows 25..50 of s2.csv overlap rows 25..50 of s2.csv: a shard is given twice or the shards are of different plans"
        );
        // Shards of different plans that overlap: 1/2 and 2/4 both hold rows 25..50.
        let mut mixed = manifests(&cfg, 2);
        mixed.truncate(1);
        mixed.extend(manifests(&cfg, 4).into_iter().skip(1));
        mixed[1].0 = "q2.csv".into();
        let e = merge_order(&mixed).unwrap_err();
        assert!(
            e.to_string()
                .starts_with("rows 25..50 of q2.csv overlap rows 0..50 of s1.csv"),
            "{e}"
        );

        let mut lying = s.clone();
        lying[0].1.rows = 24;
        let e = merge_order(&lying).unwrap_err();
        assert_eq!(
            e.to_string(),
            "s1.csv: its ranges hold 25 rows, its row count is 24"
        );
        let mut outside = s.clone();
        outside[3].1.ranges[0].end = 101;
        outside[3].1.rows = 26;
        let e = merge_order(&outside).unwrap_err();
        assert_eq!(
            e.to_string(),
            "s4.csv: rows 75..101 do not lie within the sweep's 100 rows"
        );
        let mut bigger = s.clone();
        bigger[1].1.cases = 51;
        bigger[1].1.rows_total = 102;
        let e = merge_order(&bigger).unwrap_err();
        assert!(e.to_string().contains("size 2 configurations × 51 cases = 102 rows, not 2 configurations × 50 cases = 100 rows"), "{e}");
        let mut newer = s;
        newer[0].1.format = 2;
        assert!(matches!(
            merge_order(&newer),
            Err(MergeError::Format { format: 2, .. })
        ));
    }
}
