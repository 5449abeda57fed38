//! The reproduction of Table V that `sil reproduce` prints: every configuration over every
//! case, directly and optionally over CAN, and the report built from the runs.

use crate::engine::{run_all_over, run_harnesses, ConfigRun, Harness, HarnessError, Transport};
use crate::link::v2x_feed::V2xSource;
use crate::model::config::SimConfig;
use crate::model::scenarios::{cases, Case};
use crate::report::attribution::{two_stage, Attribution};
use crate::report::{CanComparison, Report};
use v2x::profile::Profile;

/// The runs of [`reproduce`] and the report built from them.
#[derive(Clone, Debug)]
pub struct Reproduction {
    /// What `sil reproduce` prints and writes (`can` set when run over CAN too).
    pub report: Report,
    /// The direct runs, one per configuration.
    pub direct: Vec<ConfigRun>,
    /// The runs over CAN (`can` only).
    pub can: Option<Vec<ConfigRun>>,
}

/// Runs every configuration of `cfg` over every case and builds the report, as
/// `sil reproduce` does; with `can`, runs them over CAN as well and adds the comparison.
/// `progress` is called with the number of cases of each finished unit of work.
pub fn reproduce(
    cfg: &SimConfig,
    can: bool,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Reproduction, HarnessError> {
    let all = cases(cfg);
    let (direct, wall) = timed_run(cfg, &all, Transport::Direct, progress)?;
    let mut report = Report::new(cfg, &direct, wall);
    let mut can_runs = None;
    if can {
        // The CAN pass only compares KPIs: timing its steps would cost ~10 % and show nothing.
        let mut untimed = cfg.clone();
        untimed.timing.enabled = false;
        let (runs, can_wall) = timed_run(&untimed, &all, Transport::Can, progress)?;
        report.can = Some(CanComparison::new(&report, &direct, &runs, can_wall));
        can_runs = Some(runs);
    }
    Ok(Reproduction {
        report,
        direct,
        can: can_runs,
    })
}

/// [`reproduce`] with the 2-stage rows' V2X from `profile` and, with `attribute`, every
/// 2-stage configuration run again without V2X and its cases classed (the twins share each
/// case's world with the runs until their brake requests differ). Direct only.
pub fn reproduce_v2x(
    cfg: &SimConfig,
    profile: &Profile,
    attribute: bool,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Reproduction, HarnessError> {
    let all = cases(cfg);
    let source = V2xSource::of(profile);
    let mut harnesses = cfg
        .configurations
        .iter()
        .map(|s| Harness::new(cfg, *s).map(|h| h.with_v2x(source.clone())))
        .collect::<Result<Vec<_>, _>>()?;
    let twins = if attribute {
        two_stage(&cfg.configurations)
    } else {
        Vec::new()
    };
    for s in &twins {
        harnesses.push(Harness::new(cfg, *s)?.with_v2x(V2xSource::Off));
    }
    let start = std::time::Instant::now();
    let mut runs = run_harnesses(&harnesses, &all, progress)?;
    let wall = start.elapsed().as_secs_f64();
    let without = runs.split_off(cfg.configurations.len());
    let mut report = Report::new(cfg, &runs, wall);
    report.v2x = Some(profile.name.clone());
    if attribute {
        report.attribution = Some(Attribution::new(&profile.name, &runs, &without));
    }
    Ok(Reproduction {
        report,
        direct: runs,
        can: None,
    })
}

/// All configurations of the config over `transport`, and the wall time (s).
fn timed_run(
    cfg: &SimConfig,
    all: &[Case],
    transport: Transport,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<(Vec<ConfigRun>, f64), HarnessError> {
    let start = std::time::Instant::now();
    let runs = run_all_over(cfg, &cfg.configurations, all, transport, progress)?;
    Ok((runs, start.elapsed().as_secs_f64()))
}
