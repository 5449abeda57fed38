//! The back-to-back check: the target's transmitted frames against the SIL's (recorded in the
//! target's scalar), its outputs and frames against the host's run of the same trace through
//! the same code (`fw_app::can_io::can_cycle` over a `pil_trace::TraceBus`), the budgets, and
//! the summary the PIL writes.

use crate::elf::Sizes;
use crate::error::Error;
use crate::sil::OUTPUT_IDS;
use brake_can_bridge::{AdapterConfig, CanFrame};
use controller::io::Outputs;
use controller::scalar::Fixed;
use core::convert::Infallible;
use embedded_can::Frame as _;
use fw_app::can_io::{can_cycle, DbcCodec};
use fw_app::{Scalar, Task};
use pil_trace::{Cycle, CycleResult, RawFrame, Record, TargetReport, TraceBus};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};

/// `ci/budgets.toml`: one table of [`Budgets`] per target image (`m4f-f32`, `m3-f32`,
/// `m3-fixed`, `m0-fixed`, …: core and scalar).
pub type BudgetFile = BTreeMap<String, Budgets>;

/// The scalar part of a target image's name (its second `-`-separated part: `m3-fixed`
/// computes in `fixed`, `m4f-f32-improved` in `f32`; a third part names a build variant), as
/// one of the app's scalars names itself ([`fw_app::Scalar::NAME`]).
pub fn scalar_of(target: &str) -> Option<&'static str> {
    let part = target.split('-').nth(1)?;
    [<f32 as Scalar>::NAME, <Fixed as Scalar>::NAME]
        .into_iter()
        .find(|name| *name == part)
}

/// Limits of one target image (a table of `ci/budgets.toml`).
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Budgets {
    /// The targets: the limits may never be looser.
    pub targets: Limits,
    /// The limits enforced, set from measurements with a margin.
    pub limits: Limits,
    /// Cycles that may finish after their absolute deadline (default 0). Only for an image
    /// whose measured worst case exceeds the 10 ms period of the PIL's virtual core: its
    /// frames are checked all the same (a late cycle computes the same result).
    #[serde(default)]
    pub deadline_misses: u32,
    /// How far the counter's reading of the calibration block may be from its exact length
    /// (default 0: exact). The Cortex-M0's code around the two readings differs by an
    /// instruction or two between the empty and the calibration measurement.
    #[serde(default)]
    pub counter_tolerance: u32,
}

/// One set of limits.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(deny_unknown_fields)]
pub struct Limits {
    /// Instructions of the worst replayed cycle: decode + step + encode.
    pub instructions_per_cycle_replayed: u64,
    /// Instructions of the worst replayed step alone.
    pub instructions_per_step_replayed: u64,
    /// Instructions of the worst full-capacity cycle over frames: decode + step + encode.
    pub instructions_per_cycle_full_load: u64,
    /// Instructions of the worst full-capacity step alone.
    pub instructions_per_step_full_load: u64,
    /// Flash: code, read-only data, initial values of .data (bytes).
    pub flash_bytes: u64,
    /// Static RAM plus the stack high-water mark (bytes).
    pub ram_bytes: u64,
}

/// `target/pil/<target>/summary.json` (and `target/pil/summary.json` for `m4f-f32`).
#[derive(Clone, Debug, Default, Serialize, PartialEq, Eq)]
pub struct Summary {
    /// The target image: core and scalar (`m4f-f32`, `m3-fixed`, …).
    pub target: String,
    /// What `cycles_compared`, `mismatches` and `status_mismatches` compare with: `sil` (the
    /// SIL's recorded frames, `f32`) or `sil_fixed` (the SIL's frames recorded with
    /// `--scalar fixed`, for a fixed-point image).
    pub compared_with: &'static str,
    /// Cases replayed (SIL cases and full-load cases).
    pub cases: u64,
    /// Cases recorded by the SIL.
    pub sil_cases: u64,
    /// Cycles whose transmitted frames were compared with the SIL's.
    pub cycles_compared: u64,
    /// Cycles whose `BrakeRequest` frame differs from the SIL's in any bit.
    pub mismatches: u64,
    /// Cycles whose `ControllerStatus` frame differs from the SIL's in any bit.
    pub status_mismatches: u64,
    /// Worst replayed SIL cycle, decode + step + encode (instructions).
    pub max_instructions_per_cycle_replayed: u64,
    /// Worst replayed SIL step alone (instructions).
    pub max_instructions_per_step_replayed: u64,
    /// Worst full-capacity cycle over frames (instructions).
    pub max_instructions_per_cycle_full_load: u64,
    /// Worst full-capacity step alone, synthetic inputs (instructions).
    pub max_instructions_per_step_full_load: u64,
    /// Flash use (bytes).
    pub flash_bytes: u64,
    /// Static RAM, .data + .bss (bytes).
    pub static_ram_bytes: u64,
    /// Stack high-water mark (bytes).
    pub stack_bytes: u64,
    /// Fixed point only: cycles whose `BrakeRequest` frame differs from an `f32` run of the
    /// same code over the same received frames (the format's effect, for information; not a
    /// failure).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f32_request_differences: Option<u64>,
    /// Fixed point only: the same for `ControllerStatus`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub f32_status_differences: Option<u64>,
}

/// The SIL controller's frames of one slot (`reference.bin`, one per SIL cycle).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// Case.
    pub case: u32,
    /// Cycle within the case.
    pub cycle: u32,
    /// `BrakeRequest` and `ControllerStatus`, in order.
    pub frames: Vec<RawFrame>,
}

/// Cases from this id on are the full-load cases `pil-host` adds (no SIL reference).
pub const FULL_LOAD_CASES: u32 = 1000;

/// What the comparison found besides the summary figures.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Comparison {
    /// Cases in the trace.
    pub cases: u64,
    /// Cycles the target reported.
    pub cycles: u64,
    /// Cycles compared with the SIL's frames.
    pub sil_cycles: u64,
    /// Cycles whose `BrakeRequest` frame differs from the SIL's (recorded in the target's
    /// scalar).
    pub request_mismatches: u64,
    /// Cycles whose `ControllerStatus` frame differs from the SIL's.
    pub status_mismatches: u64,
    /// Fixed point: cycles whose `BrakeRequest` frame differs from an `f32` host run over
    /// the same frames (0 for `f32`).
    pub f32_request_differences: u64,
    /// The same for `ControllerStatus`.
    pub f32_status_differences: u64,
    /// The target's scalar ([`fw_app::Scalar::NAME`]); empty before a comparison.
    pub scalar: &'static str,
    /// Cycles whose outputs, frames or rejected-frame count differ from the host's run of
    /// the same firmware code.
    pub host_mismatches: u64,
    /// Frames the target's decoder rejected.
    pub rejected: u64,
    /// Worst (cycle, step) of the SIL cases and of the full-load cases.
    pub max_replayed: (u64, u64),
    /// See `max_replayed`.
    pub max_full_load: (u64, u64),
    /// Worst (receive, transmit) phases of the SIL cases and of the full-load cases.
    pub phases_replayed: (u64, u64),
    /// See `phases_replayed`.
    pub phases_full_load: (u64, u64),
    /// The first mismatching cycles, as (case, cycle).
    pub first_mismatches: Vec<(u32, u32)>,
    /// Cycles the target and the trace (or the SIL) disagree on the number of.
    pub missing: u64,
}

/// Compares the target's results, computed in `S`, with the SIL's frames (`reference`,
/// recorded by the SIL in `S` too: `sil run --scalar S::NAME`) and with the host's run of the
/// same code over the trace (`fw_app::can_io::can_cycle`, in `S`): both bit for bit. For a
/// fixed-point `S` the frames' difference from an `f32` host run is counted (information).
pub fn compare<S: Scalar>(
    trace: &[u8],
    reference: &[u8],
    target: &[u8],
) -> Result<Comparison, Error> {
    let host = host_run::<S>(trace)?;
    let host_f32 = if S::NAME == <f32 as Scalar>::NAME {
        None
    } else {
        Some(host_run::<f32>(trace)?)
    };
    let results: Vec<CycleResult> = frames_of(target, "outputs.bin")?;
    let sil: Vec<Reference> = frames_of(reference, "reference.bin")?;
    let mut c = Comparison {
        cases: host.cases,
        missing: host.cycles.len().abs_diff(results.len()) as u64,
        scalar: S::NAME,
        ..Comparison::default()
    };
    let mut sil_by_cycle: HashMap<(u32, u32), &Reference> =
        sil.iter().map(|r| ((r.case, r.cycle), r)).collect();
    for (i, (h, got)) in host.cycles.iter().zip(results.iter()).enumerate() {
        c.cycles += 1;
        c.rejected += u64::from(got.rejected);
        let cost = (u64::from(got.cost.total()), u64::from(got.cost.step));
        let phases = (u64::from(got.cost.receive), u64::from(got.cost.transmit));
        let (max, ph) = if h.case >= FULL_LOAD_CASES {
            (&mut c.max_full_load, &mut c.phases_full_load)
        } else {
            (&mut c.max_replayed, &mut c.phases_replayed)
        };
        *max = (max.0.max(cost.0), max.1.max(cost.1));
        *ph = (ph.0.max(phases.0), ph.1.max(phases.1));
        let mut bad = (got.case, got.cycle) != (h.case, h.cycle)
            || !same_bits(&h.outputs, &got.outputs)
            || h.frames != got.frames.as_slice()
            || h.rejected != got.rejected;
        c.host_mismatches += u64::from(bad);
        if let Some(f32_run) = host_f32.as_ref().and_then(|r| r.cycles.get(i)) {
            let (req, status) = frame_mismatches(&f32_run.frames, &got.frames);
            c.f32_request_differences += u64::from(req);
            c.f32_status_differences += u64::from(status);
        }
        if let Some(r) = sil_by_cycle.remove(&(got.case, got.cycle)) {
            c.sil_cycles += 1;
            let (req, status) = frame_mismatches(&r.frames, &got.frames);
            c.request_mismatches += u64::from(req);
            c.status_mismatches += u64::from(status);
            bad |= req || status;
        } else if got.case < FULL_LOAD_CASES {
            c.missing += 1;
        }
        if bad && c.first_mismatches.len() < 10 {
            c.first_mismatches.push((got.case, got.cycle));
        }
    }
    c.missing += sil_by_cycle.len() as u64;
    Ok(c)
}

/// Whether the target's `BrakeRequest` and `ControllerStatus` differ from the reference's
/// (`sil`: the SIL's, or the host run's).
fn frame_mismatches(sil: &[RawFrame], target: &[RawFrame]) -> (bool, bool) {
    let by_id = |fs: &[RawFrame], id| fs.iter().find(|f| f.id == id).copied();
    let differs = |id| by_id(sil, id).is_none() || by_id(sil, id) != by_id(target, id);
    (
        differs(OUTPUT_IDS[0]),
        differs(OUTPUT_IDS[1]) || sil.len() != target.len(),
    )
}

/// Every frame of `bytes` (the PIL file `file`) as a `T`.
pub fn frames_of<T: serde::de::DeserializeOwned>(
    bytes: &[u8],
    file: &'static str,
) -> Result<Vec<T>, Error> {
    pil_trace::Frames::new(bytes)
        .map(|body| decode(body.map_err(|source| Error::Frame { file, source })?, file))
        .collect()
}

/// One frame body as a `T` (postcard, as `pil_trace::decode`, keeping postcard's error).
fn decode<T: serde::de::DeserializeOwned>(body: &[u8], file: &'static str) -> Result<T, Error> {
    postcard::from_bytes(body).map_err(|source| Error::Postcard { file, source })
}

/// The host's result of one cycle.
struct HostCycle {
    case: u32,
    cycle: u32,
    outputs: Outputs,
    frames: Vec<RawFrame>,
    rejected: u16,
}

/// The host's run of the trace: the firmware's own task, codec and CAN cycle.
struct HostRun {
    cases: u64,
    cycles: Vec<HostCycle>,
}

/// An output line of the host's task: driven, never failing (the target's lines are not
/// part of what it reports).
struct HostLine;

impl embedded_hal::digital::ErrorType for HostLine {
    type Error = Infallible;
}

impl embedded_hal::digital::OutputPin for HostLine {
    fn set_low(&mut self) -> Result<(), Infallible> {
        Ok(())
    }
    fn set_high(&mut self) -> Result<(), Infallible> {
        Ok(())
    }
}

/// The task as the host runs it.
type HostTask<S> = Task<HostLine, HostLine, S>;

/// The board's replay on the host: per case a task in its initial state and a fresh codec
/// (the board restarts and resets them), per cycle [`host_cycle`].
fn host_run<S: Scalar>(trace: &[u8]) -> Result<HostRun, Error> {
    let mut run = HostRun {
        cases: 0,
        cycles: Vec::new(),
    };
    let mut current: Option<(u32, u32, HostTask<S>, DbcCodec)> = None;
    const FILE: &str = "traces.bin";
    let framing = |source| Error::Frame { file: FILE, source };
    for body in pil_trace::after_magic(trace).map_err(framing)? {
        match decode::<Record>(body.map_err(framing)?, FILE)? {
            Record::Case(h) => {
                let params = h
                    .params
                    .validate::<S>()
                    .map_err(|source| Error::Params { case: h.id, source })?;
                let task = Task::with_scalar(params, HostLine, HostLine);
                let codec = DbcCodec::new(AdapterConfig::default());
                current = Some((h.id, 0, task, codec));
                run.cases += 1;
            }
            Record::Cycle(cy) => {
                let (case, k, task, codec) = current.as_mut().ok_or(Error::CycleBeforeCase)?;
                let (outputs, frames, rejected) = host_cycle(task, codec, &cy)?;
                run.cycles.push(HostCycle {
                    case: *case,
                    cycle: *k,
                    outputs,
                    frames,
                    rejected,
                });
                *k += 1;
            }
            Record::End => break,
        }
    }
    Ok(run)
}

/// One cycle of the trace as the board replays it: its frames through a [`TraceBus`] into
/// `fw_app::can_io::can_cycle` (decode, step in `S`, encode, transmit, lines), the same code
/// the target runs. Returns the outputs, the frames transmitted and the frames rejected.
fn host_cycle<S: Scalar>(
    task: &mut HostTask<S>,
    codec: &mut DbcCodec,
    cy: &Cycle,
) -> Result<(Outputs, Vec<RawFrame>, u16), Error> {
    let mut bus = TraceBus::new(&cy.frames);
    let (lines, stats) = can_cycle(task, &mut bus, codec, cy.now);
    let outputs = lines.map_err(|e| Error::HostLine(e.line))?;
    Ok((outputs, bus.transmitted().to_vec(), stats.rejected))
}

/// A `can_dbc` frame as a trace frame.
pub fn raw_of(f: &CanFrame) -> Option<RawFrame> {
    RawFrame::new(f.standard_data_id()?, f.data())
}

/// Every field bit for bit (NaN patterns too), by their serialized form.
fn same_bits(a: &Outputs, b: &Outputs) -> bool {
    postcard::to_allocvec(a).ok() == postcard::to_allocvec(b).ok()
}

/// The summary figures from the comparison, the target's report and the ELF.
pub fn summary(
    target: &str,
    c: &Comparison,
    report: &TargetReport,
    sizes: Sizes,
    sil_cases: u64,
) -> Summary {
    let fixed = c.scalar == <Fixed as Scalar>::NAME;
    Summary {
        target: target.into(),
        compared_with: if fixed { "sil_fixed" } else { "sil" },
        cases: c.cases,
        sil_cases,
        cycles_compared: c.sil_cycles,
        mismatches: c.request_mismatches,
        status_mismatches: c.status_mismatches,
        max_instructions_per_cycle_replayed: c.max_replayed.0,
        max_instructions_per_step_replayed: c.max_replayed.1,
        max_instructions_per_cycle_full_load: c.max_full_load.0,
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
        f32_request_differences: fixed.then_some(c.f32_request_differences),
        f32_status_differences: fixed.then_some(c.f32_status_differences),
    }
}

/// Every reason the run fails: budgets exceeded, limits looser than targets, mismatches, an
/// instruction counter that misreads its calibration block, missed deadlines.
pub fn failures(s: &Summary, c: &Comparison, r: &TargetReport, b: &Budgets) -> Vec<String> {
    let mut f = Vec::new();
    if r.calibration_nops.abs_diff(pil_trace::CALIBRATION_NOPS) > b.counter_tolerance {
        f.push(format!(
            "instruction counter reads {} for {} nops (tolerance {}): check -icount shift against the firmware",
            r.calibration_nops,
            pil_trace::CALIBRATION_NOPS,
            b.counter_tolerance
        ));
    }
    if r.deadline_misses > b.deadline_misses {
        f.push(format!(
            "{} cycles missed their deadline (allowed: {})",
            r.deadline_misses, b.deadline_misses
        ));
    }
    let l = &b.limits;
    let t = &b.targets;
    let checks = [
        (
            "instructions per cycle (replayed, decode + step + encode)",
            s.max_instructions_per_cycle_replayed,
            l.instructions_per_cycle_replayed,
            t.instructions_per_cycle_replayed,
        ),
        (
            "instructions per step (replayed)",
            s.max_instructions_per_step_replayed,
            l.instructions_per_step_replayed,
            t.instructions_per_step_replayed,
        ),
        (
            "instructions per cycle (full load over frames)",
            s.max_instructions_per_cycle_full_load,
            l.instructions_per_cycle_full_load,
            t.instructions_per_cycle_full_load,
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
    if c.request_mismatches + c.status_mismatches + c.host_mismatches + c.missing > 0 {
        f.push(format!(
            "target differs: {} BrakeRequest and {} ControllerStatus mismatches with the {}, {} with the host run, {} cycles missing; first at (case, cycle) {:?}",
            c.request_mismatches, c.status_mismatches,
            if c.scalar == <Fixed as Scalar>::NAME { "SIL's fixed-point recording" } else { "SIL" },
            c.host_mismatches, c.missing, c.first_mismatches
        ));
    }
    if c.rejected > 0 {
        f.push(format!(
            "the target's decoder rejected {} frames",
            c.rejected
        ));
    }
    if c.sil_cycles == 0 {
        f.push("no cycle compared with the SIL".into());
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limits(n: u64) -> Limits {
        Limits {
            instructions_per_cycle_replayed: n,
            instructions_per_step_replayed: n,
            instructions_per_cycle_full_load: n,
            instructions_per_step_full_load: n,
            flash_bytes: n,
            ram_bytes: n,
        }
    }

    fn summary_at(n: u64) -> Summary {
        Summary {
            cases: 1,
            cycles_compared: 1,
            max_instructions_per_cycle_replayed: n,
            max_instructions_per_step_replayed: n,
            max_instructions_per_cycle_full_load: n,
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
            sil_cycles: 1,
            ..Comparison::default()
        }
    }

    #[test]
    fn within_limits_passes() {
        let b = Budgets {
            targets: limits(100),
            limits: limits(90),
            deadline_misses: 0,
            counter_tolerance: 0,
        };
        assert!(failures(&summary_at(90), &compared(), &report(), &b).is_empty());
    }

    #[test]
    fn each_exceeded_budget_is_reported() {
        let b = Budgets {
            targets: limits(100),
            limits: limits(90),
            deadline_misses: 0,
            counter_tolerance: 0,
        };
        assert_eq!(
            failures(&summary_at(92), &compared(), &report(), &b).len(),
            6
        );
    }

    #[test]
    fn a_limit_looser_than_its_target_is_refused() {
        let b = Budgets {
            targets: limits(100),
            limits: limits(101),
            deadline_misses: 0,
            counter_tolerance: 0,
        };
        assert_eq!(
            failures(&summary_at(10), &compared(), &report(), &b).len(),
            6
        );
    }

    #[test]
    fn a_misreading_counter_or_a_missed_deadline_fails_the_run() {
        let b = Budgets {
            targets: limits(100),
            limits: limits(90),
            deadline_misses: 0,
            counter_tolerance: 0,
        };
        let r = TargetReport {
            calibration_nops: pil_trace::CALIBRATION_NOPS + 1,
            deadline_misses: 2,
            ..TargetReport::default()
        };
        assert_eq!(failures(&summary_at(10), &compared(), &r, &b).len(), 2);
        let lenient = Budgets {
            deadline_misses: 2,
            counter_tolerance: 1,
            ..b
        };
        assert!(failures(&summary_at(10), &compared(), &r, &lenient).is_empty());
    }

    #[test]
    fn the_budget_file_has_a_table_per_target_image() {
        let text = std::fs::read_to_string(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../ci/budgets.toml"
        ))
        .unwrap();
        let file: BudgetFile = toml::from_str(&text).unwrap();
        for t in [
            "m4f-f32",
            "m3-f32",
            "m3-fixed",
            "m0-fixed",
            "m4f-fixed",
            "m4f-f32-improved",
        ] {
            assert!(file.contains_key(t), "{t}");
            assert!(scalar_of(t).is_some(), "{t}");
        }
    }

    #[test]
    fn a_mismatch_fails_the_run() {
        let b = Budgets {
            targets: limits(100),
            limits: limits(90),
            deadline_misses: 0,
            counter_tolerance: 0,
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
    use brake_can_bridge::CanLink;
    use controller::geometry::Vec2;
    use controller::io::{EgoState, Inputs, ObjectClass, V2xObject};
    use controller::params::Params;
    use controller::time::Instant;
    use controller::Controller;
    use pil_trace::{CaseHeader, Cost};

    /// How the SIL's controller steps over CAN in `S` (`sil/src/link/ecu.rs`, `Ctl::step`).
    type SilStep<S> = fn(&mut Controller<S>, Instant, &Inputs) -> Outputs;

    /// The SIL in `f32`: the step itself.
    fn sil_f32(c: &mut Controller<f32>, now: Instant, i: &Inputs) -> Outputs {
        c.step(now, i)
    }

    /// The SIL in fixed point (`--scalar fixed`): the NaN-safe boundary, the outputs to `f32`.
    fn sil_fixed(c: &mut Controller<Fixed>, now: Instant, i: &Inputs) -> Outputs {
        c.step_f32(now, i).to_f32()
    }

    /// A crossing car over V2X, 300 cycles through the SIL's `CanLink` in `f32`: the trace,
    /// the SIL's reference frames, and the host's own results as a faithful target would
    /// write them.
    fn recorded() -> (Vec<u8>, Vec<u8>, Vec<CycleResult>) {
        recorded_in::<f32>(sil_f32)
    }

    /// [`recorded`] with the SIL and the target computing in `S`, the SIL stepping with
    /// `sil_step` through its own codec (`CanLink`), the target through `fw_app`'s.
    fn recorded_in<S: Scalar>(sil_step: SilStep<S>) -> (Vec<u8>, Vec<u8>, Vec<CycleResult>) {
        let params = Params::default();
        let mut link = CanLink::new(AdapterConfig::default());
        let mut sil = Controller::<S>::new(params.validate().unwrap());
        let (mut target, mut codec) = (
            Task::with_scalar(params.validate::<S>().unwrap(), HostLine, HostLine),
            DbcCodec::new(AdapterConfig::default()),
        );
        let mut trace = pil_trace::MAGIC.to_vec();
        let header = CaseHeader {
            id: 1,
            params,
            cycles: 300,
        };
        pil_trace::write_frame(&mut trace, &Record::Case(header)).unwrap();
        let (mut reference, mut results) = (Vec::new(), Vec::new());
        for k in 0..300u32 {
            let now = Instant::from_millis(10 * i64::from(k));
            let mut input = heapless::Vec::new();
            let inputs = link
                .inputs(now, &world(k), |f| input.push(raw_of(f).unwrap()).unwrap())
                .unwrap();
            let out = sil_step(&mut sil, now, &inputs);
            let mut frames = Vec::new();
            link.request(now, &out, |f| frames.push(raw_of(f).unwrap()))
                .unwrap();
            let cy = Cycle { now, frames: input };
            pil_trace::write_frame(&mut trace, &Record::Cycle(cy.clone())).unwrap();
            let r = Reference {
                case: 1,
                cycle: k,
                frames,
            };
            pil_trace::write_frame(&mut reference, &r).unwrap();
            let (outputs, tx, rejected) = host_cycle(&mut target, &mut codec, &cy).unwrap();
            let cost = Cost {
                receive: 100,
                step: 1000 + k,
                transmit: 50,
            };
            let frames = tx.into_iter().collect();
            results.push(CycleResult {
                case: 1,
                cycle: k,
                cost,
                rejected,
                frames,
                outputs,
            });
        }
        pil_trace::write_frame(&mut trace, &Record::End).unwrap();
        (trace, reference, results)
    }

    fn world(k: u32) -> Inputs {
        let t = k as f32 * 0.01;
        let mut w = Inputs {
            ego: EgoState {
                position: Vec2::new(0.0, 10.0 * t - 30.0),
                heading: Vec2::new(0.0, 1.0),
                speed: 10.0,
                ..EgoState::default()
            },
            ..Inputs::default()
        };
        let car = V2xObject {
            id: 100,
            timestamp: Instant::from_millis(10 * i64::from(k)),
            position: Vec2::new(24.0 - 8.0 * t, 0.0),
            velocity: Vec2::new(-8.0, 0.0),
            length: 4.6,
            width: 1.8,
            class: ObjectClass::Car,
            motion: Default::default(),
            confidence: Default::default(),
            origin: Default::default(),
        };
        w.v2x.push(car).unwrap();
        w
    }

    fn encode(results: &[CycleResult]) -> Vec<u8> {
        let mut out = Vec::new();
        for r in results {
            pil_trace::write_frame(&mut out, r).unwrap();
        }
        out
    }

    #[test]
    fn identical_frames_compare_clean_and_the_worst_cycle_is_found() {
        let (trace, reference, results) = recorded();
        let c = compare::<f32>(&trace, &reference, &encode(&results)).unwrap();
        assert_eq!((c.cases, c.cycles, c.sil_cycles), (1, 300, 300));
        let bad = (
            c.request_mismatches,
            c.status_mismatches,
            c.host_mismatches,
            c.missing,
        );
        assert_eq!(bad, (0, 0, 0, 0));
        assert_eq!(c.max_replayed, (100 + 1299 + 50, 1299));
        assert!(
            results
                .iter()
                .any(|r| crate::sil::stage(&r.frames[0]) == Some(1)),
            "stage 1 braked"
        );
    }

    #[test]
    fn a_fixed_point_target_is_compared_with_the_sils_fixed_point_recording() {
        let (trace, reference, results) = recorded_in::<Fixed>(sil_fixed);
        let c = compare::<Fixed>(&trace, &reference, &encode(&results)).unwrap();
        assert_eq!(
            (c.sil_cycles, c.request_mismatches, c.status_mismatches),
            (300, 0, 0)
        );
        assert_eq!((c.host_mismatches, c.missing, c.scalar), (0, 0, "fixed"));
        let s = summary(
            "m3-fixed",
            &c,
            &TargetReport::default(),
            Sizes::default(),
            1,
        );
        assert_eq!(s.compared_with, "sil_fixed");
        assert_eq!(s.f32_status_differences, Some(c.f32_status_differences));
        // On this episode the format changes no frame: the f32 run over the same frames
        // sends what the SIL sent in f32.
        assert_eq!(
            (c.f32_request_differences, c.f32_status_differences),
            (0, 0)
        );
        let (_, reference_f32, _) = recorded();
        assert_eq!(reference_f32, reference);
        // The frames are held to the SIL's recording itself, not only to the host run: a
        // recording that differs in one bit is a mismatch although the host run agrees.
        let mut sil: Vec<Reference> = frames_of(&reference, "reference.bin").unwrap();
        sil[100].frames[1].data[2] ^= 0x10;
        let mut other = Vec::new();
        for r in &sil {
            pil_trace::write_frame(&mut other, r).unwrap();
        }
        let c = compare::<Fixed>(&trace, &other, &encode(&results)).unwrap();
        assert_eq!((c.request_mismatches, c.status_mismatches), (0, 1));
        assert_eq!(c.host_mismatches, 0);
        assert_eq!(c.first_mismatches, vec![(1, 100)]);
        // A flipped bit is a mismatch with the SIL's fixed-point frames and the host run's.
        let mut bad = results.clone();
        bad[200].frames[0].data[3] ^= 1;
        let c = compare::<Fixed>(&trace, &reference, &encode(&bad)).unwrap();
        assert_eq!((c.request_mismatches, c.host_mismatches), (1, 1));
        assert_eq!(c.first_mismatches, vec![(1, 200)]);
        assert_eq!(scalar_of("m0-fixed"), Some("fixed"));
        assert_eq!(scalar_of("m4f-f32"), Some("f32"));
        assert_eq!(scalar_of("m4f-f32-improved"), Some("f32"));
        assert_eq!(scalar_of("m4f"), None);
        assert_eq!(scalar_of("m4f-improved"), None);
    }

    #[test]
    fn one_bit_of_one_brake_request_frame_is_a_mismatch() {
        let (trace, reference, mut results) = recorded();
        results[200].frames[0].data[3] ^= 1;
        let c = compare::<f32>(&trace, &reference, &encode(&results)).unwrap();
        assert_eq!(
            (c.request_mismatches, c.status_mismatches, c.host_mismatches),
            (1, 0, 1)
        );
        assert_eq!(c.first_mismatches, vec![(1, 200)]);
    }

    #[test]
    fn a_missing_status_frame_and_a_missing_cycle_are_reported() {
        let (trace, reference, mut results) = recorded();
        results[10].frames.pop();
        let c = compare::<f32>(&trace, &reference, &encode(&results[..299])).unwrap();
        assert_eq!((c.request_mismatches, c.status_mismatches), (0, 1));
        assert_eq!(
            c.missing, 2,
            "one cycle short of the trace and of the reference"
        );
    }
}
