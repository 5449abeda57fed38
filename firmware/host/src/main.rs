//! Host side of the processor-in-the-loop (PIL) run.
//!
//! ```text
//! pil-host record DIR                          write DIR/traces.bin and DIR/cases.json
//! pil-host check DIR --elf ELF --budgets TOML  compare DIR/outputs.bin with the host run,
//!                                              check budgets, write DIR/summary.json
//! ```
//! `ci/pil.sh` runs both around the QEMU run. Exit status 1 when a check fails.
#![deny(missing_docs)]

mod cases;
mod check;
mod elf;

use pil_trace::{Record, TargetReport, MAGIC};
use std::fs;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("record") if args.len() == 2 => record(Path::new(&args[1])),
        Some("check") => parse_check(&args[1..]).and_then(|(d, e, b)| check(&d, &e, &b)),
        _ => Err("usage: pil-host record DIR | pil-host check DIR --elf ELF --budgets TOML".into()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("pil-host: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Records every case of the synthetic set into `dir`.
fn record(dir: &Path) -> Result<(), String> {
    fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let recorded: Vec<cases::Recorded> = cases::case_set().iter().map(cases::record).collect();
    let path = dir.join("traces.bin");
    let file = fs::File::create(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut out = BufWriter::new(file);
    write_trace(&mut out, &recorded).map_err(|e| format!("{}: {e}", path.display()))?;
    let manifest: Vec<_> = recorded
        .iter()
        .map(|r| serde_json::json!({"case": r.spec, "cycles": r.cycles.len(), "crash": r.crash}))
        .collect();
    let json = serde_json::to_string_pretty(&manifest).map_err(|e| e.to_string())?;
    fs::write(dir.join("cases.json"), json).map_err(|e| e.to_string())?;
    let crashes = recorded.iter().filter(|r| r.crash).count();
    let cycles: usize = recorded.iter().map(|r| r.cycles.len()).sum();
    println!(
        "recorded {} cases ({} crashes, {} avoided), {} cycles",
        recorded.len(),
        crashes,
        recorded.len() - crashes,
        cycles
    );
    Ok(())
}

fn write_trace(out: &mut impl Write, recorded: &[cases::Recorded]) -> std::io::Result<()> {
    out.write_all(&MAGIC)?;
    for r in recorded {
        pil_trace::write_frame(out, &Record::Case(cases::header(r)))?;
        for c in &r.cycles {
            pil_trace::write_frame(out, &Record::Cycle(c.clone()))?;
        }
    }
    pil_trace::write_frame(out, &Record::End)?;
    out.flush()
}

fn parse_check(args: &[String]) -> Result<(PathBuf, PathBuf, PathBuf), String> {
    match args {
        [dir, e, elf, b, budgets] if e == "--elf" && b == "--budgets" => {
            Ok((dir.into(), elf.into(), budgets.into()))
        }
        _ => Err("usage: pil-host check DIR --elf ELF --budgets TOML".into()),
    }
}

/// The back-to-back comparison, the budgets and `summary.json`.
fn check(dir: &Path, elf: &Path, budgets: &Path) -> Result<(), String> {
    let read = |p: &Path| fs::read(p).map_err(|e| format!("{}: {e}", p.display()));
    let comparison = check::compare(
        &read(&dir.join("traces.bin"))?,
        &read(&dir.join("outputs.bin"))?,
    )?;
    let report_bytes = read(&dir.join("report.bin"))?;
    let report: TargetReport = pil_trace::Frames::new(&report_bytes)
        .next()
        .ok_or("report.bin is empty")?
        .and_then(pil_trace::decode)
        .map_err(|e| format!("report.bin: {e:?}"))?;
    let sizes = elf::sizes(&read(elf)?)?;
    let budgets: check::Budgets = toml::from_str(
        &fs::read_to_string(budgets).map_err(|e| format!("{}: {e}", budgets.display()))?,
    )
    .map_err(|e| format!("{}: {e}", budgets.display()))?;
    let summary = check::summary(&comparison, &report, sizes);
    let json = serde_json::to_string_pretty(&summary).map_err(|e| e.to_string())?;
    fs::write(dir.join("summary.json"), json + "\n").map_err(|e| e.to_string())?;
    print_table(&summary, &comparison, &report, &budgets.limits);
    let failures = check::failures(&summary, &comparison, &report, &budgets);
    if failures.is_empty() {
        Ok(())
    } else {
        Err(failures.join("\n  "))
    }
}

fn print_table(s: &check::Summary, c: &check::Comparison, r: &TargetReport, l: &check::Limits) {
    println!(
        "cases {}, cycles compared {}, request mismatches {}, diagnostics mismatches {}",
        s.cases, s.cycles_compared, s.mismatches, c.diagnostics_mismatches
    );
    println!(
        "deadline misses {} of {} cycles; counter check: {} nops read as {}",
        r.deadline_misses,
        r.cycles,
        pil_trace::CALIBRATION_NOPS,
        r.calibration_nops
    );
    println!("{:<40} {:>10} {:>10}", "measure", "measured", "limit");
    let rows = [
        (
            "instructions/step, replayed (max)",
            s.max_instructions_per_step_replayed,
            l.instructions_per_step_replayed,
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
