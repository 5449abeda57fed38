//! Time on the board: SysTick at the core clock, one interrupt per 10 ms period.
//!
//! Under `qemu-system-arm -icount shift=N` virtual time advances exactly 2^N ns per executed
//! instruction and SysTick counts that virtual time at the core clock (25 MHz on the AN385 and
//! AN386, 16 MHz on the micro:bit's nRF51), so a difference of two readings is an instruction
//! count (see the firmware README for the method and its resolution). DWT's cycle
//! counter is not modelled by QEMU (and the Cortex-M0 has none).

use core::sync::atomic::{AtomicU32, Ordering};
use cortex_m::peripheral::{syst::SystClkSource, SYST};
use cortex_m_rt::exception;

/// The clock SysTick counts with `SystClkSource::Core` (Hz): the MPS2 FPGA images' 25 MHz
/// (Arm AN385 and AN386 application notes).
#[cfg(not(board = "microbit"))]
pub const CORE_HZ: u32 = 25_000_000;
/// The clock SysTick counts with `SystClkSource::Core` (Hz): the nRF51's 16 MHz HCLK (nRF51
/// reference manual), as QEMU's `microbit` models it (measured: 1000 × (100 `nop`s + a
/// 3-instruction loop) = 103 000 instructions read as 105 484 counts, 62.5 ns each).
#[cfg(board = "microbit")]
pub const CORE_HZ: u32 = 16_000_000;
/// SysTick counts per 10 ms period.
pub const TICKS_PER_PERIOD: u32 = CORE_HZ / 100;
/// `-icount shift` the runner gives QEMU: 2^6 = 64 ns of virtual time per instruction.
/// Keep it equal to `ICOUNT_SHIFT` in `board/qemu-run`; more than one count per instruction
/// (64 ns against 40 ns per count at 25 MHz, 62.5 ns at 16 MHz) makes every instruction
/// visible.
pub const ICOUNT_SHIFT: u32 = 6;
const NS_PER_INSTRUCTION: u64 = 1 << ICOUNT_SHIFT;

/// Periods completed since [`start`].
static PERIODS: AtomicU32 = AtomicU32::new(0);

/// Starts the 10 ms period interrupt.
pub fn start(mut syst: SYST) {
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(TICKS_PER_PERIOD - 1);
    syst.clear_current();
    syst.enable_interrupt();
    syst.enable_counter();
}

#[exception]
fn SysTick() {
    // Only this handler writes it: a load and a store (the Cortex-M0 has no atomic add).
    PERIODS.store(
        PERIODS.load(Ordering::Relaxed).wrapping_add(1),
        Ordering::Relaxed,
    );
}

/// Periods (10 ms) completed since [`start`].
pub fn periods() -> u32 {
    PERIODS.load(Ordering::Relaxed)
}

/// Sleeps until period `k` has begun (returns at once when it already has).
pub fn wait_for_period(k: u32) {
    while periods() < k {
        cortex_m::asm::wfi();
    }
}

/// SysTick counts since [`start`], consistent across a period boundary.
#[inline(always)]
pub fn ticks() -> u64 {
    loop {
        let p = periods();
        let down = SYST::get_current();
        if periods() == p {
            return u64::from(p) * u64::from(TICKS_PER_PERIOD)
                + u64::from(TICKS_PER_PERIOD - 1 - down);
        }
    }
}

/// Instructions in `ticks` counts of virtual time, to the nearest.
pub fn instructions(ticks: u64) -> u32 {
    // ticks · (10⁹ / CORE_HZ) ns / NS_PER_INSTRUCTION, in integers.
    let num = ticks * 1_000_000_000;
    let den = u64::from(CORE_HZ) * NS_PER_INSTRUCTION;
    ((num + den / 2) / den) as u32
}

/// Measures instructions of `f`, less `overhead` (the reading of an empty `f`).
#[inline(always)]
pub fn count<R>(overhead: u64, f: impl FnOnce() -> R) -> (R, u32) {
    let t0 = ticks();
    let r = f();
    let t1 = ticks();
    (r, instructions((t1 - t0).saturating_sub(overhead)))
}

/// The counts an empty measurement reads: subtracted from every measurement.
pub fn overhead() -> u64 {
    (0..8)
        .map(|_| {
            let t0 = ticks();
            let t1 = ticks();
            t1 - t0
        })
        .min()
        .unwrap_or(0)
}
