//! Whole configurations: every case of every configuration in parallel, results combined
//! in a fixed order so they are the same for any thread count.
//!
//! A direct run takes each case once for all configurations (the cohorts of [`crate::engine`]'s
//! `shared` module) and spreads chunks of cases over the threads (rayon's work stealing);
//! over CAN, or with `stepping.every_slot`, each configuration runs each case on its own,
//! slot by slot. Both give the same results to the last bit.

use crate::engine::case::{NoObserver, Outcome};
use crate::engine::cohort::run_case;
use crate::engine::cohort::Shared;
use crate::link::ecu::BusStats;
use crate::link::error::HarnessError;
use crate::link::harness::Harness;
use crate::link::harness::Transport;
use crate::link::timing::Histogram;
use crate::model::config::{SimConfig, SystemConfig};
use crate::model::scenarios::Case;
use rayon::prelude::*;
use serde::Serialize;

/// One case's result as the batch keeps it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CaseResult {
    /// The case.
    pub case: Case,
    /// Its outcome.
    pub outcome: Outcome,
}

/// The results of one configuration, in case order, and its step timing.
#[derive(Clone, Debug)]
pub struct ConfigRun {
    /// The configuration.
    pub sys: SystemConfig,
    /// Per case, in the order of the input.
    pub results: Vec<CaseResult>,
    /// Step durations.
    pub timing: Histogram,
}

impl ConfigRun {
    /// The bus counters summed over all cases (`None` for a direct run).
    pub fn bus(&self) -> Option<BusStats> {
        self.results
            .iter()
            .filter_map(|r| r.outcome.bus)
            .reduce(std::ops::Add::add)
    }

    /// Controller steps simulated over all cases.
    pub fn steps(&self) -> u64 {
        self.results
            .iter()
            .map(|r| u64::from(r.outcome.steps))
            .sum()
    }
}

/// Cases per unit of parallel work at most: large enough that merging histograms is cheap.
pub const CHUNK: usize = 25;

/// Items (cases, rows) per unit of parallel work for `cases` items: [`CHUNK`], or fewer when
/// that would leave a core without work (a small sweep); at least 1. The one chunk rule of
/// every parallel run of the SIL (batches, shards, back to back); the results do not depend
/// on it.
pub fn chunk_len(cases: usize) -> usize {
    let units_wanted = 8 * rayon::current_num_threads().max(1);
    cases.div_ceil(units_wanted).clamp(1, CHUNK)
}

/// Runs every case of every configuration in parallel; results come back in input order,
/// so they are the same for any thread count. `progress` is called once per finished chunk
/// with the number of cases in it.
pub fn run_all(
    cfg: &SimConfig,
    systems: &[SystemConfig],
    cases: &[Case],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<ConfigRun>, HarnessError> {
    run_all_over(cfg, systems, cases, Transport::Direct, progress)
}

/// [`run_all`], connected by `transport`.
pub fn run_all_over(
    cfg: &SimConfig,
    systems: &[SystemConfig],
    cases: &[Case],
    transport: Transport,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<ConfigRun>, HarnessError> {
    let harnesses: Vec<Harness> = systems
        .iter()
        .map(|s| Harness::new(cfg, *s).map(|h| h.over(transport)))
        .collect::<Result<_, _>>()?;
    run_harnesses(&harnesses, cases, progress)
}

/// [`run_all`] for configurations prepared by the caller (their V2X, transport or
/// parameters set), which must share one world configuration; runs in their order.
pub fn run_harnesses(
    harnesses: &[Harness],
    cases: &[Case],
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<ConfigRun>, HarnessError> {
    let Some(first) = harnesses.first() else {
        return Ok(Vec::new());
    };
    let cfg = first.cfg();
    let systems: Vec<SystemConfig> = harnesses.iter().map(|h| *h.sys()).collect();
    let direct = harnesses.iter().all(|h| h.transport() == Transport::Direct);
    if direct && !cfg.stepping.every_slot {
        if let Some(shared) = Shared::new(harnesses) {
            return run_shared(cfg, &systems, cases, &shared, progress);
        }
    }
    let units: Vec<(usize, &[Case])> = (0..harnesses.len())
        .flat_map(|i| cases.chunks(chunk_len(cases.len())).map(move |c| (i, c)))
        .collect();
    let done: Vec<(usize, Vec<CaseResult>, Histogram)> = units
        .par_iter()
        .map(|&(i, chunk)| {
            let (results, hist) = run_chunk(&harnesses[i], chunk)?;
            progress(chunk.len() as u64);
            Ok((i, results, hist))
        })
        .collect::<Result<_, HarnessError>>()?;
    Ok(combine(cfg, &systems, cases.len(), done))
}

/// Every configuration over `cases`, each case run once for all of them
/// ([`Shared`]); chunks of cases in parallel, combined in input order.
fn run_shared(
    cfg: &SimConfig,
    systems: &[SystemConfig],
    cases: &[Case],
    shared: &Shared<'_>,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Vec<ConfigRun>, HarnessError> {
    let timing = &cfg.timing;
    let done: Vec<Vec<(Vec<CaseResult>, Histogram)>> = cases
        .par_chunks(chunk_len(cases.len()))
        .map(|chunk| {
            let mut per: Vec<(Vec<CaseResult>, Histogram)> = systems
                .iter()
                .map(|_| {
                    let hist = Histogram::sampling(timing.budget_ns, timing.sample_every);
                    (Vec::with_capacity(chunk.len()), hist)
                })
                .collect();
            for case in chunk {
                let mut timers: Vec<Option<&mut Histogram>> = per
                    .iter_mut()
                    .map(|(_, h)| timing.enabled.then_some(h))
                    .collect();
                let outcomes = shared.run(case, &mut timers)?;
                for ((results, _), outcome) in per.iter_mut().zip(outcomes) {
                    results.push(CaseResult {
                        case: *case,
                        outcome,
                    });
                }
            }
            progress((chunk.len() * systems.len()) as u64);
            Ok(per)
        })
        .collect::<Result<_, HarnessError>>()?;
    let units = done
        .into_iter()
        .flat_map(|per| per.into_iter().enumerate())
        .map(|(i, (results, hist))| (i, results, hist));
    Ok(combine(cfg, systems, cases.len(), units.collect()))
}

/// One unit of parallel work: some cases of one configuration, and their step timing.
fn run_chunk(h: &Harness, chunk: &[Case]) -> Result<(Vec<CaseResult>, Histogram), HarnessError> {
    let timing = &h.cfg().timing;
    let mut hist = Histogram::sampling(timing.budget_ns, timing.sample_every);
    let results = chunk
        .iter()
        .map(|case| {
            let timer = timing.enabled.then_some(&mut hist);
            let outcome = run_case(h, case, timer, &mut NoObserver)?;
            Ok(CaseResult {
                case: *case,
                outcome,
            })
        })
        .collect::<Result<_, HarnessError>>()?;
    Ok((results, hist))
}

/// The finished units, in their (input) order, as one run per configuration.
fn combine(
    cfg: &SimConfig,
    systems: &[SystemConfig],
    cases: usize,
    done: Vec<(usize, Vec<CaseResult>, Histogram)>,
) -> Vec<ConfigRun> {
    let (budget, every) = (cfg.timing.budget_ns, cfg.timing.sample_every);
    let mut runs: Vec<ConfigRun> = systems
        .iter()
        .map(|s| ConfigRun {
            sys: *s,
            results: Vec::with_capacity(cases),
            timing: Histogram::sampling(budget, every),
        })
        .collect();
    for (i, results, hist) in done {
        runs[i].results.extend(results);
        runs[i].timing.merge(&hist);
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Config;
    use crate::config::{system_config, SensorSet, System};
    use crate::model::scenarios::cases;

    #[test]
    fn small_batches_are_cut_finer_and_large_ones_in_chunks_of_25() {
        let threads = rayon::current_num_threads();
        assert_eq!(chunk_len(0), 1);
        assert_eq!(chunk_len(1), 1);
        assert_eq!(chunk_len(50_100), CHUNK);
        assert!(
            chunk_len(8 * threads) <= 1,
            "a unit per case when that is all there is"
        );
    }

    #[test]
    fn results_are_the_same_for_any_chunking_and_in_input_order() {
        let cfg = Config::default();
        let few: Vec<Case> = cases(&cfg).into_iter().step_by(997).collect();
        let systems = [
            system_config(SensorSet::Min, System::Aeb, None),
            system_config(SensorSet::Mid, System::TwoStage, Some(1.25)),
        ];
        let runs = run_all(&cfg, &systems, &few, &|_| {}).unwrap();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let alone = one.install(|| run_all(&cfg, &systems, &few, &|_| {}).unwrap());
        for (a, b) in runs.iter().zip(&alone) {
            let order: Vec<Case> = a.results.iter().map(|r| r.case).collect();
            assert_eq!(order, few);
            assert_eq!(a.results, b.results);
        }
    }
}
