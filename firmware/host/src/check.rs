//! The back-to-back check: the target's transmitted frames against the SIL's, its outputs
//! against the host's run of the same trace, the budgets, and the summary the PIL writes.

use crate::elf::Sizes;
use crate::error::Error;
use crate::sil::OUTPUT_IDS;
use brake_can_bridge::{AdapterConfig, CanFrame};
use controller::io::Outputs;
use controller::Controller;
use embedded_can::Frame as _;
use fw_app::can_io::{Codec, DbcCodec};
use fw_app::Scalar as Scalar_;
use pil_trace::{Cycle, CycleResult, RawFrame, Record, TargetReport};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};

/// `ci/budgets.toml`: one table of [`Budgets`] per target image (`m4f-f32`, `m3-f32`,
/// `m3-fixed`, `m0-fixed`, …: core and scalar).
pub type BudgetFile = BTreeMap<String, Budgets>;

/// The scalar a target image computes with, which decides what its frames must equal.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Scalar {
    /// `f32`: bit for bit the SIL's frames (the SIL computes in `f32`).
    F32,
    /// Q32.32 (`controller::scalar::Fixed`): bit for bit a host run of the same firmware code
    /// in fixed point; the difference from the SIL's `f32` frames is reported, not failed.
    Fixed,
}

impl Scalar {
    /// The scalar of a target image's name: its part after the last `-` (`m3-fixed`: fixed).
    pub fn of_target(name: &str) -> Option<Scalar> {
        match name.rsplit('-').next() {
            Some("f32") => Some(Scalar::F32),
            Some("fixed") => Some(Scalar::Fixed),
            _ => None,
        }
    }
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
    /// SIL's recorded frames, `f32`) or `host` (a host run of the same code in the target's
    /// scalar, for fixed point).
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
    /// Fixed point only: cycles whose `BrakeRequest` frame differs from the SIL's `f32` one
    /// (the format's effect, for information; not a failure).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sil_f32_request_differences: Option<u64>,
    /// Fixed point only: the same for `ControllerStatus`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sil_f32_status_differences: Option<u64>,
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
    /// Cycles whose `BrakeRequest` frame differs from the reference's (the SIL's for `f32`,
    /// the host run's for fixed point).
    pub request_mismatches: u64,
    /// Cycles whose `ControllerStatus` frame differs from the reference's.
    pub status_mismatches: u64,
    /// Cycles whose `BrakeRequest` frame differs from the SIL's (equal to
    /// `request_mismatches` for `f32`).
    pub sil_request_differences: u64,
    /// Cycles whose `ControllerStatus` frame differs from the SIL's.
    pub sil_status_differences: u64,
    /// What the frames were compared with.
    pub scalar: Option<Scalar>,
    /// Cycles whose outputs or frames differ from the host's run of the same firmware code.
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

/// Compares the target's results with the SIL's frames (`reference`) and with the host's run
/// of the same codec and controller over the trace, in the target's `scalar`: for `f32` the
/// frames must equal the SIL's, for fixed point the host run's (the SIL computes in `f32`).
pub fn compare(
    trace: &[u8],
    reference: &[u8],
    target: &[u8],
    scalar: Scalar,
) -> Result<Comparison, Error> {
    let host = match scalar {
        Scalar::F32 => host_run::<f32>(trace)?,
        Scalar::Fixed => host_run::<controller::scalar::Fixed>(trace)?,
    };
    let results: Vec<CycleResult> = frames_of(target, "outputs.bin")?;
    let sil: Vec<Reference> = frames_of(reference, "reference.bin")?;
    let mut c = Comparison {
        cases: host.cases,
        missing: host.cycles.len().abs_diff(results.len()) as u64,
        scalar: Some(scalar),
        ..Comparison::default()
    };
    let mut sil_by_cycle: HashMap<(u32, u32), &Reference> =
        sil.iter().map(|r| ((r.case, r.cycle), r)).collect();
    for (h, got) in host.cycles.iter().zip(results.iter()) {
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
            || h.frames != got.frames.as_slice();
        c.host_mismatches += u64::from(bad);
        if let Some(r) = sil_by_cycle.remove(&(got.case, got.cycle)) {
            c.sil_cycles += 1;
            let (sil_req, sil_status) = frame_mismatches(&r.frames, &got.frames);
            c.sil_request_differences += u64::from(sil_req);
            c.sil_status_differences += u64::from(sil_status);
            let (req, status) = match scalar {
                Scalar::F32 => (sil_req, sil_status),
                Scalar::Fixed => frame_mismatches(&h.frames, &got.frames),
            };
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
}

/// The host's run of the trace: the firmware's own codec and the controller.
struct HostRun {
    cases: u64,
    cycles: Vec<HostCycle>,
}

fn host_run<S: Scalar_>(trace: &[u8]) -> Result<HostRun, Error> {
    let mut run = HostRun {
        cases: 0,
        cycles: Vec::new(),
    };
    let mut current: Option<(u32, u32, Controller<S>, DbcCodec)> = None;
    const FILE: &str = "traces.bin";
    let framing = |source| Error::Frame { file: FILE, source };
    for body in pil_trace::after_magic(trace).map_err(framing)? {
        match decode::<Record>(body.map_err(framing)?, FILE)? {
            Record::Case(h) => {
                let params = h
                    .params
                    .validate::<S>()
                    .map_err(|source| Error::Params { case: h.id, source })?;
                let codec = DbcCodec::new(AdapterConfig::default());
                current = Some((h.id, 0, Controller::new(params), codec));
                run.cases += 1;
            }
            Record::Cycle(cy) => {
                let (case, k, ctl, codec) = current.as_mut().ok_or(Error::CycleBeforeCase)?;
                let (outputs, frames) = host_cycle(ctl, codec, &cy);
                run.cycles.push(HostCycle {
                    case: *case,
                    cycle: *k,
                    outputs,
                    frames,
                });
                *k += 1;
            }
            Record::End => break,
        }
    }
    Ok(run)
}

/// What the board's `can_cycle` does with one cycle, on the host, in the scalar `S` (through
/// the task's own boundary, `fw_app::Scalar::step_wire`).
fn host_cycle<S: Scalar_>(
    ctl: &mut Controller<S>,
    codec: &mut DbcCodec,
    cy: &Cycle,
) -> (Outputs, Vec<RawFrame>) {
    for f in &cy.frames {
        let frame = CanFrame::from_parts(f.id, &f.data, usize::from(f.len));
        Codec::<CanFrame>::receive(codec, cy.now, &frame);
    }
    let inputs = Codec::<CanFrame>::inputs(codec, cy.now);
    let outputs = S::step_wire(ctl, cy.now, &inputs);
    let tx = Codec::<CanFrame>::encode(codec, cy.now, &outputs);
    let frames = tx.iter().filter_map(raw_of).collect();
    (outputs, frames)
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
    let fixed = c.scalar == Some(Scalar::Fixed);
    Summary {
        target: target.into(),
        compared_with: if fixed { "host" } else { "sil" },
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
        sil_f32_request_differences: fixed.then_some(c.sil_request_differences),
        sil_f32_status_differences: fixed.then_some(c.sil_status_differences),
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
            if c.scalar == Some(Scalar::Fixed) { "host run's frames (fixed point)" } else { "SIL" },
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
        for t in ["m4f-f32", "m3-f32", "m3-fixed", "m0-fixed"] {
            assert!(file.contains_key(t), "{t}");
            assert!(Scalar::of_target(t).is_some(), "{t}");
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
    use pil_trace::{CaseHeader, Cost};

    /// A crossing car over V2X, 300 cycles through the SIL's `CanLink`: the trace, the SIL's
    /// reference frames, and the host's own results as a faithful target would write them.
    fn recorded() -> (Vec<u8>, Vec<u8>, Vec<CycleResult>) {
        recorded_in::<f32>()
    }

    /// [`recorded`] with a target computing in `S`.
    fn recorded_in<S: Scalar_>() -> (Vec<u8>, Vec<u8>, Vec<CycleResult>) {
        let params = Params::default();
        let mut link = CanLink::new(AdapterConfig::default());
        let mut sil: Controller = Controller::new(params.validate().unwrap());
        let (mut target, mut codec) = (
            Controller::<S>::new(params.validate().unwrap()),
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
            let out = sil.step(now, &inputs);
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
            let (outputs, tx) = host_cycle(&mut target, &mut codec, &cy);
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
                rejected: 0,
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
        let c = compare(&trace, &reference, &encode(&results), Scalar::F32).unwrap();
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
    fn a_fixed_point_target_is_compared_with_the_host_run_in_fixed_point() {
        use controller::scalar::Fixed;
        let (trace, reference, results) = recorded_in::<Fixed>();
        let c = compare(&trace, &reference, &encode(&results), Scalar::Fixed).unwrap();
        assert_eq!(
            (c.sil_cycles, c.request_mismatches, c.status_mismatches),
            (300, 0, 0)
        );
        assert_eq!((c.host_mismatches, c.missing), (0, 0));
        let s = summary(
            "m3-fixed",
            &c,
            &TargetReport::default(),
            Sizes::default(),
            1,
        );
        assert_eq!(s.compared_with, "host");
        assert_eq!(s.sil_f32_status_differences, Some(c.sil_status_differences));
        // A flipped bit is a mismatch with the host's fixed-point frames, not only the SIL's.
        let mut bad = results.clone();
        bad[200].frames[0].data[3] ^= 1;
        let c = compare(&trace, &reference, &encode(&bad), Scalar::Fixed).unwrap();
        assert_eq!((c.request_mismatches, c.host_mismatches), (1, 1));
        assert_eq!(c.first_mismatches, vec![(1, 200)]);
        assert_eq!(Scalar::of_target("m0-fixed"), Some(Scalar::Fixed));
        assert_eq!(Scalar::of_target("m4f-f32"), Some(Scalar::F32));
        assert_eq!(Scalar::of_target("m4f"), None);
    }

    #[test]
    fn one_bit_of_one_brake_request_frame_is_a_mismatch() {
        let (trace, reference, mut results) = recorded();
        results[200].frames[0].data[3] ^= 1;
        let c = compare(&trace, &reference, &encode(&results), Scalar::F32).unwrap();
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
        let c = compare(&trace, &reference, &encode(&results[..299]), Scalar::F32).unwrap();
        assert_eq!((c.request_mismatches, c.status_mismatches), (0, 1));
        assert_eq!(
            c.missing, 2,
            "one cycle short of the trace and of the reference"
        );
    }
}
