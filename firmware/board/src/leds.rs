//! The two output lines as embedded-hal `OutputPin`s, so the app never sees a register: on the
//! MPS2 boards (AN385, AN386) the FPGA I/O LEDs (LED0: brake request active, LED1: warning
//! lamp), on the micro:bit (nRF51) GPIO pins P0.0 and P0.1 (its `OUT` register).

use core::convert::Infallible;
use embedded_hal::digital::{ErrorType, OutputPin};

/// FPGAIO LED register of the MPS2 AN385/AN386 images (bit n drives LED n).
#[cfg(not(board = "microbit"))]
const FPGAIO_LED: *mut u32 = 0x4002_8000 as *mut u32;
/// nRF51 GPIO `OUT` register (bit n drives P0.n; base 0x5000_0000, offset 0x504).
#[cfg(board = "microbit")]
const FPGAIO_LED: *mut u32 = 0x5000_0504 as *mut u32;

/// One LED bit of the FPGAIO LED register.
pub struct Led {
    mask: u32,
}

impl Led {
    /// LED number `n` (0 or 1).
    pub const fn new(n: u32) -> Self {
        Led { mask: 1 << n }
    }

    /// The whole LED register, to report the final line states.
    pub fn register() -> u32 {
        // SAFETY: FPGAIO_LED is the board's always-mapped, side-effect-free output register.
        unsafe { FPGAIO_LED.read_volatile() }
    }

    fn update(&mut self, on: bool) {
        let old = Self::register();
        let new = if on {
            old | self.mask
        } else {
            old & !self.mask
        };
        // SAFETY: as above; only the main thread writes it (no interrupt does), so the
        // read-modify-write cannot lose another LED's update.
        unsafe { FPGAIO_LED.write_volatile(new) }
    }
}

impl ErrorType for Led {
    type Error = Infallible;
}

impl OutputPin for Led {
    fn set_low(&mut self) -> Result<(), Infallible> {
        self.update(false);
        Ok(())
    }

    fn set_high(&mut self) -> Result<(), Infallible> {
        self.update(true);
        Ok(())
    }
}
