//! The brake ECU's 10 ms task without the hardware: everything here builds and is tested on
//! the host, and the board binary only wires it to real peripherals.
//!
//! - [`Task`] owns the [`Controller`] and the two output lines (embedded-hal `OutputPin`s):
//!   the brake-request-active line and the warning lamp. One [`Task::cycle`] per 10 ms. The
//!   controller computes in `f32` or, with the `fixed` feature, in `controller::scalar::Fixed`
//!   ([`Scalar`]); the task's boundary (inputs, outputs, frames) is `f32` either way.
//! - [`can_io`] is the frame boundary: receive the cycle's frames through an embedded-can
//!   [`nb::Can`](embedded_can::nb::Can), decode them into `Inputs` with `can_dbc`
//!   ([`can_io::DbcCodec`]), step, encode and transmit the outputs ([`can_io::can_cycle`]).
//! - [`schedule`] counts missed absolute deadlines; [`load`] makes the full-capacity cycle
//!   the cost budget is measured on; [`summary`] sums up a replay for the golden file.
//!
//! ```
//! use controller::{io::Inputs, params::Params, time::Instant};
//! use embedded_hal_mock::eh1::digital::{Mock, State, Transaction as T};
//! use fw_app::Task;
//!
//! let brake = Mock::new(&[T::set(State::Low)]);
//! let lamp = Mock::new(&[T::set(State::Low)]);
//! let mut task = Task::new(Params::default().validate().unwrap(), brake, lamp);
//! let out = task.cycle(Instant::from_millis(10), &Inputs::default()).unwrap();
//! assert_eq!(out.request.level, controller::io::BrakeLevel::None);
//! let (mut brake, mut lamp) = task.release();
//! brake.done();
//! lamp.done();
//! ```
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]

pub mod can_io;
pub mod load;
pub mod schedule;
pub mod summary;

use controller::io::{BrakeLevel, Inputs, Outputs};
use controller::params::ValidParams;
use controller::scalar::Real;
use controller::time::Instant;
use controller::Controller;
use embedded_hal::digital::{Error as _, ErrorKind, OutputPin, PinState};

/// Which output line failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Line {
    /// The brake-request-active line to the brake ECU.
    BrakeActive,
    /// The driver's warning lamp.
    WarningLamp,
}

/// An output line could not be driven; the step itself ran and its outputs stand.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LineError {
    /// The line.
    pub line: Line,
    /// What the pin driver reported.
    pub kind: ErrorKind,
}

/// The line levels one cycle's outputs call for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct LineLevels {
    /// High while a brake request (either stage) is out.
    pub brake_active: bool,
    /// On while a request is out or a stage's TTC condition holds (the driver is warned as
    /// soon as a crash is near enough to matter, before or while the brake acts), and while
    /// the controller's health is `Fault` (`Outputs::warning_lamp`).
    pub warning_lamp: bool,
}

impl LineLevels {
    /// The levels for `outputs`.
    ///
    /// ```
    /// use controller::io::{BrakeLevel, Outputs, BrakeRequest, Diagnostics};
    /// let mut out = Outputs { request: BrakeRequest::none(), diagnostics: Diagnostics::default() };
    /// assert_eq!(fw_app::LineLevels::of(&out), fw_app::LineLevels::default());
    /// out.diagnostics.emergency.ttc_condition = true;
    /// assert!(fw_app::LineLevels::of(&out).warning_lamp);
    /// ```
    pub fn of(outputs: &Outputs) -> Self {
        LineLevels {
            brake_active: outputs.request.level != BrakeLevel::None,
            warning_lamp: outputs.warning_lamp(),
        }
    }
}

/// The scalar the task's controller computes with, and its boundary to the `f32` values of
/// the wire: inputs come decoded as `f32`, outputs leave as `f32` for the encoder.
pub trait Scalar: Real {
    /// The scalar's name as the PIL's image names (`m3-fixed`) and the SIL's `--scalar` write
    /// it: `f32` or `fixed`.
    const NAME: &'static str;
    /// One step on `f32` inputs, its outputs in `f32`.
    fn step_wire(controller: &mut Controller<Self>, now: Instant, inputs: &Inputs) -> Outputs;
}

impl Scalar for f32 {
    const NAME: &'static str = "f32";
    /// `Controller::step` itself: no conversion either way.
    #[inline(always)]
    fn step_wire(controller: &mut Controller<f32>, now: Instant, inputs: &Inputs) -> Outputs {
        controller.step(now, inputs)
    }
}

/// Fixed point: the inputs enter through the controller's NaN-safe boundary
/// (`Controller::step_f32`: a NaN or an infinity is rejected and counted as in `f32`, not
/// taken as a zero), the outputs go back to `f32` with the controller's own
/// [`Outputs::to_f32`] (the conversion the SIL's fixed-point controller makes too).
#[cfg(feature = "fixed")]
impl Scalar for controller::scalar::Fixed {
    const NAME: &'static str = "fixed";
    #[inline]
    fn step_wire(controller: &mut Controller<Self>, now: Instant, inputs: &Inputs) -> Outputs {
        controller.step_f32(now, inputs).to_f32()
    }
}

/// The 10 ms task: the controller (scalar `S`, `f32` unless chosen) and the lines it drives.
pub struct Task<B, L, S: Scalar = f32> {
    controller: Controller<S>,
    brake_active: B,
    warning_lamp: L,
}

impl<B: OutputPin, L: OutputPin> Task<B, L> {
    /// A task in its initial state driving the given lines, computing in `f32`.
    pub fn new(params: ValidParams, brake_active: B, warning_lamp: L) -> Self {
        Task::with_scalar(params, brake_active, warning_lamp)
    }
}

impl<B: OutputPin, L: OutputPin, S: Scalar> Task<B, L, S> {
    /// A task in its initial state driving the given lines, computing in `S` (the parameters
    /// validated for it: `Params::validate::<S>()`).
    pub fn with_scalar(params: ValidParams<S>, brake_active: B, warning_lamp: L) -> Self {
        Task {
            controller: Controller::new(params),
            brake_active,
            warning_lamp,
        }
    }

    /// One cycle: `step`, then both lines driven to what the outputs call for.
    ///
    /// Both lines are written every cycle (a glitch on one is corrected within 10 ms); the
    /// first line that failed is reported, after the other has been attempted too.
    pub fn cycle(&mut self, now: Instant, inputs: &Inputs) -> Result<Outputs, LineError> {
        let outputs = self.step(now, inputs);
        self.drive(&outputs)?;
        Ok(outputs)
    }

    /// Only the step, lines untouched: [`Task::cycle`] in two halves, so a board can measure
    /// what `step` alone costs.
    pub fn step(&mut self, now: Instant, inputs: &Inputs) -> Outputs {
        S::step_wire(&mut self.controller, now, inputs)
    }

    /// The controller back to its initial state with new parameters (a new PIL case).
    pub fn restart(&mut self, params: ValidParams<S>) {
        self.controller = Controller::new(params);
    }

    /// The pins back, e.g. to check a mock's expectations.
    pub fn release(self) -> (B, L) {
        (self.brake_active, self.warning_lamp)
    }

    /// Both lines to what `outputs` call for: the second half of [`Task::cycle`].
    pub fn drive(&mut self, outputs: &Outputs) -> Result<(), LineError> {
        let levels = LineLevels::of(outputs);
        let brake = self
            .brake_active
            .set_state(PinState::from(levels.brake_active))
            .map_err(|e| LineError {
                line: Line::BrakeActive,
                kind: e.kind(),
            });
        let lamp = self
            .warning_lamp
            .set_state(PinState::from(levels.warning_lamp))
            .map_err(|e| LineError {
                line: Line::WarningLamp,
                kind: e.kind(),
            });
        brake.and(lamp)
    }
}
