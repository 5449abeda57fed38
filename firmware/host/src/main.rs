//! Host side of the processor-in-the-loop (PIL) run.
//!
//! ```text
//! pil-host record DIR --cases LIST [--min-cases N]
//!                                              read the SIL's DIR/sil/case-NNN.{log,json} for
//!                                              each line of LIST; write DIR/traces.bin (input
//!                                              frames per cycle, plus the full-load cases, in
//!                                              the recording's mode), DIR/reference.bin (the
//!                                              SIL's output frames) and DIR/cases.json; check
//!                                              the case mix (at least N cases, default 50)
//! pil-host check DIR --elf ELF --budgets TOML [--target NAME]
//!                                              compare DIR/outputs.bin with the SIL's frames
//!                                              (DIR/reference.bin, recorded by the SIL in the
//!                                              image's scalar) and with a host run of the same
//!                                              fw_app code, check NAME's budgets (default
//!                                              m4f-f32; the name's scalar part, f32 or fixed,
//!                                              picks the scalar), write DIR/summary.json
//! pil-host sizes ELF                           print an image's flash and static RAM
//! ```
//! `ci/pil.sh` runs the first two around the QEMU run, `ci/panic_never.sh` the third on the
//! ECU images. Exit status 1 when a check fails, with the error's `Display`.
#![deny(missing_docs)]

mod check;
mod elf;
mod error;
mod sil;

use brake_can_bridge::encode::VehicleEncoder;
use check::{Reference, FULL_LOAD_CASES};
use controller::params::Params;
use error::Error;
use fw_app::load::{full_load, next_cycle, MIXES, NOW};
use pil_trace::{CaseHeader, Cycle, Record, TargetReport, MAGIC};
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Cycles of each full-load case: the first triggers, the next ones hold.
const FULL_LOAD_CYCLES: i64 = 3;

/// The commands, for a usage error.
const USAGE: &str = "pil-host record DIR --cases LIST [--min-cases N] | pil-host check DIR --elf ELF --budgets TOML [--target NAME] | pil-host sizes ELF";
/// The check's usage.
const CHECK_USAGE: &str = "pil-host check DIR --elf ELF --budgets TOML [--target NAME]";
/// The target image `check` assumes without `--target`: the M4F in f32.
const DEFAULT_TARGET: &str = "m4f-f32";

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.as_slice() {
        [cmd, dir, flag, list] if cmd == "record" && flag == "--cases" => {
            record(Path::new(dir), Path::new(list), sil::MIN_CASES)
        }
        [cmd, dir, flag, list, min_flag, min]
            if cmd == "record" && flag == "--cases" && min_flag == "--min-cases" =>
        {
            match min.parse() {
                Ok(min) => record(Path::new(dir), Path::new(list), min),
                Err(_) => Err(Error::Usage(USAGE)),
            }
        }
        [cmd, rest @ ..] if cmd == "check" => parse_check(rest).and_then(|a| check(&a)),
        [cmd, elf] if cmd == "sizes" => sizes(Path::new(elf)),
        _ => Err(Error::Usage(USAGE)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // The message already holds the wrapped error's (`source()` is for callers that
            // want it apart): one line, or one per failed check.
            eprintln!("pil-host: {e}");
            ExitCode::FAILURE
        }
    }
}

/// An image's flash and static RAM, as `check` counts them.
fn sizes(elf: &Path) -> Result<(), Error> {
    let s = elf::sizes(&fs::read(elf).map_err(Error::io(elf))?).map_err(Error::Elf)?;
    println!(
        "{}: flash {} B, static RAM {} B",
        elf.display(),
        s.flash,
        s.static_ram
    );
    Ok(())
}

/// The SIL's cases of `list`, as recorded under `dir/sil`, into the trace and the reference;
/// the mix wants at least `min_cases` cases.
fn record(dir: &Path, list: &Path, min_cases: usize) -> Result<(), Error> {
    let text = fs::read_to_string(list).map_err(Error::io(list))?;
    let cases = sil::case_lines(&text)
        .iter()
        .enumerate()
        .map(|(i, args)| sil::load(&dir.join("sil"), i as u32 + 1, args))
        .collect::<Result<Vec<_>, _>>()?;
    let mix = sil::mix(&cases);
    let full = full_load_cases(sil::full_load_params(&cases).map_err(Error::CaseMix)?)?;
    write_file(&dir.join("traces.bin"), |w| write_trace(w, &cases, &full))?;
    write_file(&dir.join("reference.bin"), |w| write_reference(w, &cases))?;
    let manifest: Vec<_> = cases
        .iter()
        .map(|c| {
            let r = &c.record;
            serde_json::json!({"case": c.id, "sil_run": c.args, "scenario": r.case.scenario.id,
                "use_case": r.case.scenario.use_case, "opponent": r.case.scenario.opponent,
                "sensor_set": r.configuration.sensor_set, "system": sil::system_label(r),
                "crash": r.crashed(), "cycles": c.slots.len()})
        })
        .collect();
    write_json(&dir.join("cases.json"), &manifest)?;
    let cycles: usize = cases.iter().map(|c| c.slots.len()).sum();
    println!(
        "recorded {} SIL cases ({} crashes, {} avoided; {} with a partial, {} with an emergency request), {} cycles; use cases {:?}, opponents {:?}, sensor sets {:?}, systems {:?}; + {} full-load cases",
        mix.cases, mix.crashes, mix.cases - mix.crashes, mix.partial_cases, mix.emergency_cases,
        cycles, mix.use_cases, mix.opponents, mix.sensor_sets, mix.systems, full.len()
    );
    let failures = sil::mix_failures(&mix, min_cases);
    if failures.is_empty() {
        Ok(())
    } else {
        Err(Error::CaseMix(failures))
    }
}

/// `value` as pretty JSON and a newline.
fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<(), Error> {
    let json = serde_json::to_string_pretty(value).map_err(|source| Error::Json {
        path: path.into(),
        source,
    })?;
    fs::write(path, json + "\n").map_err(Error::io(path))
}

/// The full-capacity cycles of `fw_app::load` (both mixes) as frames, as the vehicle's
/// encoders would send them: the frame path's cost at full load, under `params`.
fn full_load_cases(params: Params) -> Result<Vec<(CaseHeader, Vec<Cycle>)>, Error> {
    let mut out = Vec::new();
    for (i, mix) in MIXES.iter().enumerate() {
        let (mut now, mut inputs) = (NOW, full_load(*mix));
        let mut enc = VehicleEncoder::new();
        let mut cycles = Vec::new();
        for k in 0..FULL_LOAD_CYCLES {
            if k > 0 {
                next_cycle(&mut now, &mut inputs);
            }
            let frames = enc.encode_cycle(now, &inputs).map_err(Error::FullLoad)?;
            let frames = frames.iter().filter_map(check::raw_of).collect();
            cycles.push(Cycle { now, frames });
        }
        let header = CaseHeader {
            id: FULL_LOAD_CASES + i as u32,
            params,
            cycles: cycles.len() as u32,
        };
        out.push((header, cycles));
    }
    Ok(out)
}

fn write_file(
    path: &Path,
    f: impl FnOnce(&mut BufWriter<fs::File>) -> std::io::Result<()>,
) -> Result<(), Error> {
    let file = fs::File::create(path).map_err(Error::io(path))?;
    let mut out = BufWriter::new(file);
    f(&mut out)
        .and_then(|()| out.flush())
        .map_err(Error::io(path))
}

fn write_trace(
    out: &mut impl Write,
    cases: &[sil::SilCase],
    full: &[(CaseHeader, Vec<Cycle>)],
) -> std::io::Result<()> {
    out.write_all(&MAGIC)?;
    for c in cases {
        let header = CaseHeader {
            id: c.id,
            params: c.record.params,
            cycles: c.slots.len() as u32,
        };
        pil_trace::write_frame(out, &Record::Case(header))?;
        for s in &c.slots {
            pil_trace::write_frame(out, &Record::Cycle(s.cycle.clone()))?;
        }
    }
    for (header, cycles) in full {
        pil_trace::write_frame(out, &Record::Case(header.clone()))?;
        for cy in cycles {
            pil_trace::write_frame(out, &Record::Cycle(cy.clone()))?;
        }
    }
    pil_trace::write_frame(out, &Record::End)
}

fn write_reference(out: &mut impl Write, cases: &[sil::SilCase]) -> std::io::Result<()> {
    for c in cases {
        for (k, s) in c.slots.iter().enumerate() {
            let r = Reference {
                case: c.id,
                cycle: k as u32,
                frames: s.outputs.clone(),
            };
            pil_trace::write_frame(out, &r)?;
        }
    }
    Ok(())
}

/// The arguments of `check`.
struct CheckArgs {
    dir: PathBuf,
    elf: PathBuf,
    budgets: PathBuf,
    target: String,
}

fn parse_check(args: &[String]) -> Result<CheckArgs, Error> {
    let (target, rest) = match args {
        [rest @ .., t, name] if t == "--target" => (name.clone(), rest),
        _ => (DEFAULT_TARGET.to_string(), args),
    };
    match rest {
        [dir, e, elf, b, budgets] if e == "--elf" && b == "--budgets" => Ok(CheckArgs {
            dir: dir.into(),
            elf: elf.into(),
            budgets: budgets.into(),
            target,
        }),
        _ => Err(Error::Usage(CHECK_USAGE)),
    }
}

/// The back-to-back comparison, the budgets and `summary.json`.
fn check(a: &CheckArgs) -> Result<(), Error> {
    let dir = &a.dir;
    let scalar = check::scalar_of(&a.target).ok_or_else(|| Error::Target(a.target.clone()))?;
    let read = |p: &Path| fs::read(p).map_err(Error::io(p));
    let text = fs::read_to_string(&a.budgets).map_err(Error::io(&a.budgets))?;
    let mut file: check::BudgetFile = toml::from_str(&text).map_err(|source| Error::Toml {
        path: a.budgets.clone(),
        source,
    })?;
    let budgets = file
        .remove(&a.target)
        .ok_or_else(|| Error::Target(a.target.clone()))?;
    let (trace, reference, outputs) = (
        read(&dir.join("traces.bin"))?,
        read(&dir.join("reference.bin"))?,
        read(&dir.join("outputs.bin"))?,
    );
    let comparison = if scalar == <f32 as fw_app::Scalar>::NAME {
        check::compare::<f32>(&trace, &reference, &outputs)?
    } else {
        check::compare::<controller::scalar::Fixed>(&trace, &reference, &outputs)?
    };
    let sil_cases = comparison.cases.saturating_sub(MIXES.len() as u64);
    let report_bytes = read(&dir.join("report.bin"))?;
    let report: TargetReport = check::frames_of(&report_bytes, "report.bin")?
        .into_iter()
        .next()
        .ok_or(Error::EmptyReport)?;
    let sizes = elf::sizes(&read(&a.elf)?).map_err(Error::Elf)?;
    let summary = check::summary(&a.target, &comparison, &report, sizes, sil_cases);
    write_json(&dir.join("summary.json"), &summary)?;
    print_table(&summary, &comparison, &report, &budgets.limits);
    let failures = check::failures(&summary, &comparison, &report, &budgets);
    if failures.is_empty() {
        Ok(())
    } else {
        Err(Error::Checks(failures))
    }
}

fn print_table(s: &check::Summary, c: &check::Comparison, r: &TargetReport, l: &check::Limits) {
    let with = if s.compared_with == "sil_fixed" {
        "the SIL's fixed-point recording"
    } else {
        "the SIL"
    };
    println!(
        "{}: cases {} ({} from the SIL), cycles compared with {with} {}: BrakeRequest mismatches {}, ControllerStatus mismatches {}; with the host run ({} cycles): {} mismatches",
        s.target, s.cases, s.sil_cases, s.cycles_compared, s.mismatches, s.status_mismatches, c.cycles, c.host_mismatches
    );
    if let (Some(req), Some(status)) = (s.f32_request_differences, s.f32_status_differences) {
        println!(
            "against an f32 run over the same frames (information): BrakeRequest differs in {req} cycles, ControllerStatus in {status}"
        );
    }
    println!(
        "deadline misses {} of {} cycles; counter check: {} nops read as {}",
        r.deadline_misses,
        r.cycles,
        pil_trace::CALIBRATION_NOPS,
        r.calibration_nops
    );
    println!(
        "worst phases (instructions): replayed receive {} transmit {}; full load receive {} transmit {}",
        c.phases_replayed.0, c.phases_replayed.1, c.phases_full_load.0, c.phases_full_load.1
    );
    println!("{:<40} {:>10} {:>10}", "measure", "measured", "limit");
    let rows = [
        (
            "instructions/cycle, replayed (max)",
            s.max_instructions_per_cycle_replayed,
            l.instructions_per_cycle_replayed,
        ),
        (
            "instructions/step, replayed (max)",
            s.max_instructions_per_step_replayed,
            l.instructions_per_step_replayed,
        ),
        (
            "instructions/cycle, full load (max)",
            s.max_instructions_per_cycle_full_load,
            l.instructions_per_cycle_full_load,
        ),
        (
            "instructions/step, full load (max)",
            s.max_instructions_per_step_full_load,
            l.instructions_per_step_full_load,
        ),
        ("flash bytes", s.flash_bytes, l.flash_bytes),
        (
            "static RAM + stack bytes",
            s.static_ram_bytes + s.stack_bytes,
            l.ram_bytes,
        ),
    ];
    for (what, m, lim) in rows {
        println!("{what:<40} {m:>10} {lim:>10}");
    }
}
