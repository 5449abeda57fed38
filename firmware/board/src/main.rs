//! The brake ECU firmware on QEMU, as the processor in the loop: the MPS2 AN386 (Cortex-M4F,
//! `thumbv7em-none-eabihf`), the MPS2 AN385 (Cortex-M3, `thumbv7m-none-eabi`) or the micro:bit
//! (nRF51, Cortex-M0, `thumbv6m-none-eabi`), chosen by the target (`build.rs`). The controller
//! computes in `f32`, or in Q32.32 fixed point with the `fixed` feature; with the `stop-aware`
//! feature it has the improved mode built in (the `m4f-f32-improved` image).
//!
//! Boot paints the stack and starts a 10 ms SysTick schedule. Each period replays one cycle
//! of the host's trace (`traces.bin`, see `pil-trace`): the cycle's recorded CAN frames are
//! received through an `nb::Can` (`pil_trace::TraceBus`) by `fw_app::can_io::can_cycle_metered`
//! (decode with `can_dbc`, step, encode, transmit, lines), and the transmitted frames and
//! outputs go back to the host (`outputs.bin`) with the instructions of each phase. After
//! the trace it measures the step on a synthetic full-capacity cycle, then prints the
//! summary (defmt over semihosting) and writes `report.bin`.
#![no_std]
#![no_main]
#![deny(missing_docs)]

mod clock;
mod leds;
mod replay;
mod stack;

use brake_can_bridge::AdapterConfig;
use controller::params::Params;
use cortex_m_rt::entry;
use defmt_semihosting as _;
use fw_app::can_io::{can_cycle_metered, DbcCodec, Meter, Phase};
use fw_app::load::{full_load, next_cycle, MIXES, NOW};
use fw_app::schedule::Deadlines;
use fw_app::summary::Summary;
use fw_app::Task;
use leds::Led;
use pil_trace::{Cost, Cycle, CycleResult, Record, TargetReport, TraceBus, CALIBRATION_NOPS};
use replay::{FrameWriter, ReadBuffers, ReplayError, TraceReader};

/// The scalar the controller computes with.
#[cfg(not(feature = "fixed"))]
type S = f32;
/// The scalar the controller computes with.
#[cfg(feature = "fixed")]
type S = controller::scalar::Fixed;

/// The task as the board runs it.
type BoardTask = Task<Led, Led, S>;

/// Steps of the full-load cycle measured per mix (the first triggers, the next ones hold).
const FULL_LOAD_STEPS: i64 = 3;

#[entry]
fn main() -> ! {
    stack::paint();
    let cp = cortex_m::Peripherals::take().unwrap_or_else(|| fail("peripherals taken"));
    clock::start(cp.SYST);
    match run() {
        Ok(()) => semihosting::process::exit(0),
        Err(e) => {
            defmt::error!("replay stopped: {}", e);
            semihosting::process::exit(1)
        }
    }
}

/// The whole PIL run: calibration, replay, full load, report.
fn run() -> Result<(), ReplayError> {
    let overhead = clock::overhead();
    let calibration = calibrate(overhead);
    defmt::info!(
        "counter: overhead {=u64} ticks, {=u32} nops read as {=u32}",
        overhead,
        CALIBRATION_NOPS,
        calibration
    );
    let mut task: BoardTask = Task::with_scalar(default_params(), Led::new(0), Led::new(1));
    let replayed = replay(&mut task, overhead)?;
    let full = [
        full_load_cost(&mut task, MIXES[0], overhead),
        full_load_cost(&mut task, MIXES[1], overhead),
    ];
    let stack_bytes = stack::high_water();
    print_summary(&replayed, full, stack_bytes);
    let report = TargetReport {
        cycles: replayed.deadlines.cycles(),
        deadline_misses: replayed.deadlines.misses(),
        full_load_instructions: full,
        stack_bytes,
        calibration_nops: calibration,
    };
    let mut buf = [0u8; REPORT_BYTES];
    FrameWriter::create(c"report.bin", &mut buf)?.write(&report)
}

/// Buffer of one `CycleResult` frame: at most about 200 bytes (4 frames, the outputs).
const RESULT_BYTES: usize = 384;
/// Buffer of the `TargetReport` frame (about 20 bytes).
const REPORT_BYTES: usize = 64;

/// What the replay of the trace adds up to.
struct Replayed {
    summary: Summary,
    deadlines: Deadlines,
    /// The worst cycle (decode + step + encode) and the worst step alone.
    max_cycle: u32,
    max_step: u32,
    rejected: u32,
}

/// Replays every case of the trace, one cycle per 10 ms period.
///
/// Not inlined, nor is [`replay_cycle`]: each keeps its own frame, so the trace reader's and
/// the result writer's buffers, the decoded record and the codec are on the stack once, not
/// merged with the full-load measurement's or the report's.
#[inline(never)]
fn replay(task: &mut BoardTask, overhead: u64) -> Result<Replayed, ReplayError> {
    let mut read = ReadBuffers::new();
    let mut trace = TraceReader::open(&mut read)?;
    let mut write = [0u8; RESULT_BYTES];
    let mut results = FrameWriter::create(c"outputs.bin", &mut write)?;
    let mut r = Replayed {
        summary: Summary::new(),
        deadlines: Deadlines::new(),
        max_cycle: 0,
        max_step: 0,
        rejected: 0,
    };
    let mut codec = DbcCodec::new(AdapterConfig::default());
    let mut period = 0u32;
    let (mut case, mut cycle) = (0u32, 0u32);
    loop {
        match trace.next_record()? {
            Record::Case(h) => {
                task.restart(h.params.validate::<S>().map_err(|_| ReplayError::Format)?);
                codec.reset(AdapterConfig::default());
                r.summary.start_case();
                defmt::debug!("case {=u32}: {=u32} cycles", h.id, h.cycles);
                (case, cycle) = (h.id, 0);
            }
            Record::Cycle(c) => {
                clock::wait_for_period(period);
                let result = replay_cycle(task, &mut codec, c, overhead, (case, cycle));
                r.deadlines.finished(period, clock::periods());
                r.summary.add(&result.outputs);
                r.max_cycle = r.max_cycle.max(result.cost.total());
                r.max_step = r.max_step.max(result.cost.step);
                r.rejected = r.rejected.saturating_add(u32::from(result.rejected));
                results.write(&result)?;
                period += 1;
                cycle += 1;
            }
            Record::End => return Ok(r),
        }
    }
}

/// One cycle of the trace through `can_cycle_metered`, measured phase by phase.
#[inline(never)]
fn replay_cycle(
    task: &mut BoardTask,
    codec: &mut DbcCodec,
    c: &Cycle,
    overhead: u64,
    (case, cycle): (u32, u32),
) -> CycleResult {
    let mut bus = TraceBus::new(&c.frames);
    let mut meter = Counting {
        overhead,
        cost: Cost::default(),
    };
    let (lines, stats) = can_cycle_metered(task, &mut bus, codec, c.now, &mut meter);
    let outputs = lines.unwrap_or_else(|_| fail("output line failed"));
    CycleResult {
        case,
        cycle,
        cost: meter.cost,
        rejected: stats.rejected,
        frames: bus.transmitted(),
        outputs,
    }
}

/// Counts the instructions of each phase of a cycle.
struct Counting {
    overhead: u64,
    cost: Cost,
}

impl Meter for Counting {
    #[inline(always)]
    fn measure<R>(&mut self, phase: Phase, f: impl FnOnce() -> R) -> R {
        let (r, n) = clock::count(self.overhead, f);
        match phase {
            Phase::Receive => self.cost.receive = n,
            Phase::Step => self.cost.step = n,
            Phase::Transmit => self.cost.transmit = n,
        }
        r
    }
}

/// The worst step of a few consecutive full-capacity cycles of `mix`.
fn full_load_cost(task: &mut BoardTask, mix: fw_app::load::Mix, overhead: u64) -> u32 {
    let (mut now, mut inputs) = (NOW, full_load(mix));
    task.restart(default_params());
    let mut worst = 0;
    for k in 0..FULL_LOAD_STEPS {
        if k > 0 {
            next_cycle(&mut now, &mut inputs);
        }
        let (outputs, n) = clock::count(overhead, || task.step(now, &inputs));
        defmt::debug!(
            "full load {}: {=u32} instructions, {}",
            mix,
            n,
            outputs.request.level
        );
        worst = worst.max(n);
    }
    worst
}

/// What the counter reads for exactly [`CALIBRATION_NOPS`] `nop` instructions.
fn calibrate(overhead: u64) -> u32 {
    let ((), n) = clock::count(overhead, || {
        hundred_nops();
    });
    n
}

/// [`CALIBRATION_NOPS`] inline `nop`s in a straight line.
#[inline(always)]
fn hundred_nops() {
    macro_rules! nop10 {
        () => {
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
            cortex_m::asm::nop();
        };
    }
    nop10!();
    nop10!();
    nop10!();
    nop10!();
    nop10!();
    nop10!();
    nop10!();
    nop10!();
    nop10!();
    nop10!();
}

/// The summary: `summary:` lines are compared with the golden file, `cost:` lines with the
/// budgets (by the host, from `report.bin` and `outputs.bin`).
fn print_summary(r: &Replayed, full: [u32; 2], stack_bytes: u32) {
    let s = &r.summary;
    defmt::println!(
        "summary: cases={=u32} cycles={=u32} partial={=u32} emergency={=u32} lamp={=u32}",
        s.cases,
        s.cycles,
        s.partial,
        s.emergency,
        s.lamp
    );
    defmt::println!("summary: request digest={=u64:#018x}", s.digest);
    defmt::println!(
        "summary: deadline misses={=u32} of {=u32} cycles",
        r.deadlines.misses(),
        r.deadlines.cycles()
    );
    defmt::println!("summary: frames rejected={=u32}", r.rejected);
    defmt::println!(
        "cost: instructions, every replayed case: cycle (decode+step+encode) max={=u32}, step max={=u32}",
        r.max_cycle,
        r.max_step
    );
    defmt::println!(
        "cost: instructions per step, full load: associated={=u32} distinct={=u32}",
        full[0],
        full[1]
    );
    defmt::println!(
        "cost: stack high-water mark={=u32} bytes, LEDs={=u32:#x}",
        stack_bytes,
        Led::register()
    );
}

/// The parameters before the first case and of the full-load steps: the paper's, and in the
/// improved image (`stop-aware` feature) the paper's with the improved mode on and its shipped
/// rules (`StopAware::default()`), as the SIL's `[controller] stop_aware = true` sets them and
/// as `pil-host record` writes the trace's full-load cases for a recording in that mode.
fn default_params() -> controller::params::ValidParams<S> {
    let mut p = Params::default();
    p.stop_aware.enabled = cfg!(feature = "stop-aware");
    p.validate::<S>()
        .unwrap_or_else(|_| fail("default parameters invalid"))
}

/// Logs `why` and ends the run with a failure code.
fn fail(why: &str) -> ! {
    defmt::error!("{=str}", why);
    semihosting::process::exit(2)
}

/// Panics are not expected (the controller is panic-free): log without formatting the
/// message (no core::fmt in the image) and exit with a failure code.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    defmt::error!("panic");
    semihosting::process::exit(101)
}
