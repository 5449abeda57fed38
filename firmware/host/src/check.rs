//! The back-to-back check: the host run of the trace against the target's results, the
//! budgets, and the summary the PIL writes.

use crate::elf::Sizes;
use controller::io::{BrakeRequest, Outputs};
use controller::Controller;
use pil_trace::{CycleResult, Record, TargetReport};
use serde::{Deserialize, Serialize};

/// Limits from `ci/budgets.toml`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Budgets {
    /// The targets: the limits may never be looser.
    pub targets: Limits,
    /// The limits enforced, set from measurements with a margin.
    pub limits: Limits,
}

/// One set of limits.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Instructions of the worst replayed step.
    pub instructions_per_step_replayed: u64,
    /// Instructions of the worst full-capacity step.
    pub instructions_per_step_full_load: u64,
    /// Flash: code, read-only data, initial values of .data (bytes).
    pub flash_bytes: u64,
    /// Static RAM plus the stack high-water mark (bytes).
    pub ram_bytes: u64,
}

/// `target/pil/summary.json`.
#[derive(Clone, Debug, Default, Serialize, PartialEq, Eq)]
pub struct Summary {
    /// Cases replayed.
    pub cases: u64,
    /// Cycles compared host against target.
    pub cycles_compared: u64,
    /// Cycles whose brake request differs in any bit.
    pub mismatches: u64,
    /// Worst replayed step (instructions).
    pub max_instructions_per_step_replayed: u64,
    /// Worst full-capacity step (instructions).
    pub max_instructions_per_step_full_load: u64,
    /// Flash use (bytes).
    pub flash_bytes: u64,
    /// Static RAM, .data + .bss (bytes).
    pub static_ram_bytes: u64,
    /// Stack high-water mark (bytes).
    pub stack_bytes: u64,
}

/// What the comparison found besides the summary figures.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Comparison {
    /// Cases in the trace.
    pub cases: u64,
    /// Cycles compared.
    pub cycles: u64,
    /// Cycles whose request differs.
    pub request_mismatches: u64,
    /// Cycles whose other outputs (diagnostics) differ in any bit.
    pub diagnostics_mismatches: u64,
    /// Worst instructions of a replayed step.
    pub max_instructions: u64,
    /// The first mismatching cycles, as (case, cycle).
    pub first_mismatches: Vec<(u32, u32)>,
    /// The target reported a different number of cycles than the trace has.
    pub missing: u64,
}

/// Replays the trace on the host and compares each cycle with the target's result.
pub fn compare(trace: &[u8], target: &[u8]) -> Result<Comparison, String> {
    let host = host_run(trace)?;
    let results = pil_trace::Frames::new(target)
        .map(|f| f.and_then(pil_trace::decode::<CycleResult>))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| format!("outputs.bin: {e:?}"))?;
    let mut c = Comparison {
        cases: host.cases,
        missing: host.cycles.len().abs_diff(results.len()) as u64,
        ..Comparison::default()
    };
    for ((case, cycle, expected), got) in host.cycles.iter().zip(results.iter()) {
        c.cycles += 1;
        c.max_instructions = c.max_instructions.max(u64::from(got.instructions));
        let wrong_place = (got.case, got.cycle) != (*case, *cycle);
        let request = wrong_place || !same_request(&expected.request, &got.outputs.request);
        let diagnostics = !same_bits(expected, &got.outputs);
        if request {
            c.request_mismatches += 1;
        }
        if diagnostics {
            c.diagnostics_mismatches += 1;
        }
        if (request || diagnostics) && c.first_mismatches.len() < 10 {
            c.first_mismatches.push((*case, *cycle));
        }
    }
    Ok(c)
}

/// The host's outputs for every cycle of the trace, tagged (case, cycle).
struct HostRun {
    cases: u64,
    cycles: Vec<(u32, u32, Outputs)>,
}

fn host_run(trace: &[u8]) -> Result<HostRun, String> {
    let mut run = HostRun {
        cases: 0,
        cycles: Vec::new(),
    };
    let mut current: Option<(u32, u32, Controller)> = None;
    for body in pil_trace::after_magic(trace).map_err(|e| format!("traces.bin: {e:?}"))? {
        let body = body.map_err(|e| format!("traces.bin: {e:?}"))?;
        match pil_trace::decode::<Record>(body).map_err(|e| format!("traces.bin: {e:?}"))? {
            Record::Case(h) => {
                let params = h
                    .params
                    .validate()
                    .map_err(|e| format!("case {}: {e:?}", h.id))?;
                current = Some((h.id, 0, Controller::new(params)));
                run.cases += 1;
            }
            Record::Cycle(cy) => {
                let (case, k, ctl) = current.as_mut().ok_or("a cycle before any case")?;
                run.cycles.push((*case, *k, ctl.step(cy.now, &cy.inputs)));
                *k += 1;
            }
            Record::End => break,
        }
    }
    Ok(run)
}

/// Level and the exact bit patterns of deceleration and jerk.
fn same_request(a: &BrakeRequest, b: &BrakeRequest) -> bool {
    a.level == b.level
        && a.target_decel.to_bits() == b.target_decel.to_bits()
        && a.jerk.to_bits() == b.jerk.to_bits()
}

/// Every field bit for bit (NaN patterns too), by their serialized form.
fn same_bits(a: &Outputs, b: &Outputs) -> bool {
    postcard::to_allocvec(a).ok() == postcard::to_allocvec(b).ok()
}

/// The summary figures from the comparison, the target's report and the ELF.
pub fn summary(c: &Comparison, report: &TargetReport, sizes: Sizes) -> Summary {
    Summary {
        cases: c.cases,
        cycles_compared: c.cycles,
        mismatches: c.request_mismatches,
        max_instructions_per_step_replayed: c.max_instructions,
        max_instructions_per_step_full_load: u64::from(
            report
                .full_load_instructions
                .iter()
                .copied()
                .max()
                .unwrap_or(0),
        ),
        flash_bytes: sizes.flash,
        static_ram_bytes: sizes.static_ram,
        stack_bytes: u64::from(report.stack_bytes),
    }
}

/// Every reason the run fails: budgets exceeded, limits looser than targets, mismatches, an
/// instruction counter that misreads its calibration block, missed deadlines.
pub fn failures(s: &Summary, c: &Comparison, r: &TargetReport, b: &Budgets) -> Vec<String> {
    let mut f = Vec::new();
    if r.calibration_nops != pil_trace::CALIBRATION_NOPS {
        f.push(format!(
            "instruction counter reads {} for {} nops: check -icount shift against the firmware",
            r.calibration_nops,
            pil_trace::CALIBRATION_NOPS
        ));
    }
    if r.deadline_misses > 0 {
        f.push(format!(
            "{} cycles missed their deadline",
            r.deadline_misses
        ));
    }
    let l = &b.limits;
    let t = &b.targets;
    let checks = [
        (
            "instructions per step (replayed)",
            s.max_instructions_per_step_replayed,
            l.instructions_per_step_replayed,
            t.instructions_per_step_replayed,
        ),
        (
            "instructions per step (full load)",
            s.max_instructions_per_step_full_load,
            l.instructions_per_step_full_load,
            t.instructions_per_step_full_load,
        ),
        ("flash bytes", s.flash_bytes, l.flash_bytes, t.flash_bytes),
        (
            "RAM bytes (static + stack)",
            s.static_ram_bytes + s.stack_bytes,
            l.ram_bytes,
            t.ram_bytes,
        ),
    ];
    for (what, measured, limit, target) in checks {
        if limit > target {
            f.push(format!(
                "{what}: limit {limit} is looser than the target {target}"
            ));
        }
        if measured > limit {
            f.push(format!(
                "{what}: measured {measured} exceeds the limit {limit}"
            ));
        }
    }
    if c.request_mismatches > 0 || c.diagnostics_mismatches > 0 || c.missing > 0 {
        f.push(format!(
            "target differs from host: {} request and {} diagnostics mismatches, {} cycles missing; first at (case, cycle) {:?}",
            c.request_mismatches, c.diagnostics_mismatches, c.missing, c.first_mismatches
        ));
    }
    if c.cycles == 0 {
        f.push("no cycle compared".into());
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(n: u64) -> Limits {
        Limits {
            instructions_per_step_replayed: n,
            instructions_per_step_full_load: n,
            flash_bytes: n,
            ram_bytes: n,
        }
    }

    fn summary_at(n: u64) -> Summary {
        Summary {
            cases: 1,
            cycles_compared: 1,
            max_instructions_per_step_replayed: n,
            max_instructions_per_step_full_load: n,
            flash_bytes: n,
            static_ram_bytes: n / 2,
            stack_bytes: n / 2,
            ..Summary::default()
        }
    }

    fn report() -> TargetReport {
        TargetReport {
            calibration_nops: pil_trace::CALIBRATION_NOPS,
            ..TargetReport::default()
        }
    }

    fn compared() -> Comparison {
        Comparison {
            cycles: 1,
            ..Comparison::default()
        }
    }

    #[test]
    fn within_limits_passes() {
        let b = Budgets {
            targets: limits(100),
            limits: limits(90),
        };
        assert!(failures(&summary_at(90), &compared(), &report(), &b).is_empty());
    }

    #[test]
    fn each_exceeded_budget_is_reported() {
        let b = Budgets {
            targets: limits(100),
            limits: limits(90),
        };
        assert_eq!(
            failures(&summary_at(92), &compared(), &report(), &b).len(),
            4
        );
    }

    #[test]
    fn a_limit_looser_than_its_target_is_refused() {
        let b = Budgets {
            targets: limits(100),
            limits: limits(101),
        };
        assert_eq!(
            failures(&summary_at(10), &compared(), &report(), &b).len(),
            4
        );
    }

    #[test]
    fn a_misreading_counter_or_a_missed_deadline_fails_the_run() {
        let b = Budgets {
            targets: limits(100),
            limits: limits(90),
        };
        let r = TargetReport {
            calibration_nops: pil_trace::CALIBRATION_NOPS + 1,
            deadline_misses: 2,
            ..TargetReport::default()
        };
        assert_eq!(failures(&summary_at(10), &compared(), &r, &b).len(), 2);
    }

    #[test]
    fn a_mismatch_fails_the_run() {
        let b = Budgets {
            targets: limits(100),
            limits: limits(90),
        };
        let c = Comparison {
            request_mismatches: 1,
            ..compared()
        };
        assert_eq!(failures(&summary_at(10), &c, &report(), &b).len(), 1);
    }
}

#[cfg(test)]
mod compare_tests {
    use super::*;
    use crate::cases;

    /// A two-case trace and the host's own results for it, as the target would write them.
    fn trace_and_results() -> (Vec<u8>, Vec<CycleResult>) {
        let recorded: Vec<_> = cases::case_set()[..2].iter().map(cases::record).collect();
        let mut trace = pil_trace::MAGIC.to_vec();
        let mut results = Vec::new();
        for r in &recorded {
            pil_trace::write_frame(&mut trace, &Record::Case(cases::header(r))).unwrap();
            let mut ctl = Controller::new(cases::params(r.spec.system).validate().unwrap());
            for (k, c) in r.cycles.iter().enumerate() {
                pil_trace::write_frame(&mut trace, &Record::Cycle(c.clone())).unwrap();
                let outputs = ctl.step(c.now, &c.inputs);
                results.push(CycleResult {
                    case: r.spec.id,
                    cycle: k as u32,
                    instructions: 1000 + k as u32,
                    outputs,
                });
            }
        }
        pil_trace::write_frame(&mut trace, &Record::End).unwrap();
        (trace, results)
    }

    fn encode(results: &[CycleResult]) -> Vec<u8> {
        let mut out = Vec::new();
        for r in results {
            pil_trace::write_frame(&mut out, r).unwrap();
        }
        out
    }

    #[test]
    fn identical_results_compare_clean_and_the_worst_step_is_found() {
        let (trace, results) = trace_and_results();
        let c = compare(&trace, &encode(&results)).unwrap();
        assert_eq!((c.cases, c.cycles as usize), (2, results.len()));
        assert_eq!(
            (c.request_mismatches, c.diagnostics_mismatches, c.missing),
            (0, 0, 0)
        );
        let longest = results.iter().map(|r| r.cycle).max().unwrap();
        assert_eq!(c.max_instructions, 1000 + u64::from(longest));
    }

    #[test]
    fn one_bit_of_one_deceleration_is_a_mismatch() {
        let (trace, mut results) = trace_and_results();
        let i = results
            .iter()
            .position(|r| r.outputs.request.target_decel > 0.0)
            .expect("a case brakes");
        let d = &mut results[i].outputs.request.target_decel;
        *d = f32::from_bits(d.to_bits() ^ 1);
        let c = compare(&trace, &encode(&results)).unwrap();
        assert_eq!((c.request_mismatches, c.diagnostics_mismatches), (1, 1));
        assert_eq!(
            c.first_mismatches,
            vec![(results[i].case, results[i].cycle)]
        );
    }

    #[test]
    fn a_missing_cycle_is_reported() {
        let (trace, results) = trace_and_results();
        let c = compare(&trace, &encode(&results[..results.len() - 1])).unwrap();
        assert_eq!(c.missing, 1);
    }
}
