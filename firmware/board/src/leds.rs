//! The two output lines as the AN386's FPGA I/O LEDs (LED0: brake request active, LED1:
//! warning lamp): embedded-hal `OutputPin`s, so the app never sees a register.

use core::convert::Infallible;
use embedded_hal::digital::{ErrorType, OutputPin};

/// FPGAIO LED register of the MPS2 AN385/AN386 images (bit n drives LED n).
const FPGAIO_LED: *mut u32 = 0x4002_8000 as *mut u32;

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
        // SAFETY: FPGAIO_LED is the AN386's always-mapped, side-effect-free LED register.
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
