//! The brake ECU image as it would ship: no semihosting, no replay harness, no logging.
//!
//! Every 10 ms (SysTick) `fw_app::can_io::can_cycle` runs once: drain the received frames into
//! `can_dbc`'s adapter, take the inputs, step, encode and transmit `BrakeRequest` and
//! `ControllerStatus`, drive the brake-request-active line (LED0) and the warning lamp (LED1).
//! The CAN controller is a stand-in over RAM mailboxes ([`can::Mailbox`]). The controller
//! computes in `f32`, or in Q32.32 fixed point with the `fixed` feature.
//!
//! **No panic path**: the panic handler calls a function that does not exist, so the image
//! links only when the optimiser has removed every call to it, i.e. when no panic is reachable
//! (`ci/panic_never.sh` builds both variants; release only, fat LTO).
#![no_std]
#![no_main]
#![deny(missing_docs)]

mod can;

#[allow(dead_code)] // the register read is the PIL's, for its summary
#[path = "../../board/src/leds.rs"]
mod leds;

use brake_can_bridge::AdapterConfig;
use controller::params::Params;
use controller::time::Instant;
use core::sync::atomic::{AtomicU32, Ordering};
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::{entry, exception};
use embedded_hal::digital::OutputPin;
use fw_app::can_io::{can_cycle, DbcCodec};
use fw_app::Task;
use leds::Led;

/// The scalar the controller computes with.
#[cfg(not(feature = "fixed"))]
type S = f32;
/// The scalar the controller computes with.
#[cfg(feature = "fixed")]
type S = controller::scalar::Fixed;

/// AN386 core clock, which clocks SysTick (Hz).
const CORE_HZ: u32 = 25_000_000;
/// The task's period (µs).
const PERIOD_US: i64 = 10_000;

/// Periods (10 ms) begun since boot, counted by SysTick.
static PERIODS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    // Only this handler writes it: a load and a store (the Cortex-M0 has no atomic add).
    PERIODS.store(
        PERIODS.load(Ordering::Relaxed).wrapping_add(1),
        Ordering::Relaxed,
    );
}

#[entry]
fn main() -> ! {
    let mut brake = Led::new(0);
    let mut lamp = Led::new(1);
    let Some(cp) = cortex_m::Peripherals::take() else {
        safe_state(brake, lamp)
    };
    let Ok(params) = Params::default().validate::<S>() else {
        safe_state(brake, lamp)
    };
    let _ = brake.set_low();
    let _ = lamp.set_low();
    let mut syst = cp.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(CORE_HZ / 100 - 1);
    syst.clear_current();
    syst.enable_interrupt();
    syst.enable_counter();

    let mut task: Task<Led, Led, S> = Task::with_scalar(params, brake, lamp);
    let mut codec = DbcCodec::new(AdapterConfig::default());
    let mut bus = can::Mailbox::new();
    let mut period = 0u32;
    loop {
        // Released at the start of each period; a late cycle does not shift the next ones.
        while PERIODS.load(Ordering::Relaxed) < period {
            cortex_m::asm::wfi();
        }
        let now = Instant::from_micros(i64::from(period) * PERIOD_US);
        // A failed line is driven again next cycle; the frames went out before it.
        let _ = can_cycle(&mut task, &mut bus, &mut codec, now);
        period = period.wrapping_add(1);
    }
}

/// No controller without its parameters: no request ever, the warning lamp on.
fn safe_state(mut brake: Led, mut lamp: Led) -> ! {
    let _ = brake.set_low();
    let _ = lamp.set_high();
    loop {
        cortex_m::asm::wfi();
    }
}

/// Unreachable by construction: the image only links when nothing calls this (see the crate
/// documentation). A reachable panic fails the link with an undefined
/// `the_ecu_image_has_a_reachable_panic_path`.
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    extern "Rust" {
        fn the_ecu_image_has_a_reachable_panic_path() -> !;
    }
    // SAFETY: never executed; the symbol does not exist, so any call to it fails the link.
    unsafe { the_ecu_image_has_a_reachable_panic_path() }
}
