//! What a replay adds up to, in a form both the target and the host compute, so the
//! firmware's printed summary can be diffed against a golden file and against the host run.

use crate::LineLevels;
use controller::io::{BrakeLevel, Outputs};

/// FNV-1a 64-bit offset basis and prime: a small, dependency-free, order-sensitive digest.
const FNV_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
const FNV_PRIME: u64 = 0x0000_0100_0000_01b3;

/// Totals over the cycles of a replay.
///
/// ```
/// use controller::io::{BrakeRequest, Diagnostics, Outputs};
/// use fw_app::summary::Summary;
/// let out = Outputs { request: BrakeRequest::none(), diagnostics: Diagnostics::default() };
/// let mut a = Summary::new();
/// a.add(&out);
/// let mut b = Summary::new();
/// b.add(&out);
/// assert_eq!(a, b);
/// assert_eq!(a.cycles, 1);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Summary {
    /// Cases started.
    pub cases: u32,
    /// Cycles stepped.
    pub cycles: u32,
    /// Cycles whose request was the partial brake.
    pub partial: u32,
    /// Cycles whose request was the AEB.
    pub emergency: u32,
    /// Cycles with the warning lamp on.
    pub lamp: u32,
    /// FNV-1a over every request's level and the bit patterns of its deceleration and jerk.
    pub digest: u64,
}

impl Default for Summary {
    fn default() -> Self {
        Self::new()
    }
}

impl Summary {
    /// Nothing counted.
    pub const fn new() -> Self {
        Summary {
            cases: 0,
            cycles: 0,
            partial: 0,
            emergency: 0,
            lamp: 0,
            digest: FNV_OFFSET,
        }
    }

    /// A new case begins.
    pub fn start_case(&mut self) {
        self.cases = self.cases.saturating_add(1);
    }

    /// One cycle's outputs.
    pub fn add(&mut self, outputs: &Outputs) {
        let r = &outputs.request;
        self.cycles = self.cycles.saturating_add(1);
        match r.level {
            BrakeLevel::None => {}
            BrakeLevel::Partial => self.partial = self.partial.saturating_add(1),
            BrakeLevel::Emergency => self.emergency = self.emergency.saturating_add(1),
        }
        if LineLevels::of(outputs).warning_lamp {
            self.lamp = self.lamp.saturating_add(1);
        }
        self.mix(&[r.level as u8]);
        self.mix(&r.target_decel.to_bits().to_le_bytes());
        self.mix(&r.jerk.to_bits().to_le_bytes());
    }

    fn mix(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.digest = (self.digest ^ u64::from(*b)).wrapping_mul(FNV_PRIME);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use controller::io::{BrakeRequest, Diagnostics};

    fn out(level: BrakeLevel, decel: f32) -> Outputs {
        Outputs {
            request: BrakeRequest {
                level,
                target_decel: decel,
                jerk: 45.0,
            },
            diagnostics: Diagnostics::default(),
        }
    }

    #[test]
    fn counts_levels_and_lamp_cycles() {
        let mut s = Summary::new();
        s.start_case();
        s.add(&out(BrakeLevel::None, 0.0));
        s.add(&out(BrakeLevel::Partial, 4.0));
        s.add(&out(BrakeLevel::Emergency, 9.0));
        assert_eq!(
            (s.cases, s.cycles, s.partial, s.emergency, s.lamp),
            (1, 3, 1, 1, 2)
        );
    }

    #[test]
    fn the_digest_sees_one_bit_of_a_deceleration_and_the_order_of_cycles() {
        let digest = |outs: &[Outputs]| {
            let mut s = Summary::new();
            outs.iter().for_each(|o| s.add(o));
            s.digest
        };
        let a = out(BrakeLevel::Partial, 4.0);
        let b = out(BrakeLevel::Partial, f32::from_bits(4.0f32.to_bits() + 1));
        let n = out(BrakeLevel::None, 0.0);
        assert_ne!(digest(&[a]), digest(&[b]));
        assert_ne!(digest(&[a, n]), digest(&[n, a]));
        assert_eq!(digest(&[]), FNV_OFFSET);
    }
}
