//! The 10 ms schedule's bookkeeping: absolute deadlines and a miss counter.
//!
//! Cycle `k` is released at `start + k·T` and must finish by `start + (k+1)·T`, whatever
//! happened before: a late cycle does not move later releases (no drift). Time is counted in
//! timer periods (SysTick interrupts on the board), so the logic needs no clock of its own.

/// Deadline bookkeeping of a periodic task.
///
/// ```
/// use fw_app::schedule::Deadlines;
/// let mut d = Deadlines::new();
/// d.finished(0, 0); // cycle 0 finished before the first tick: in time
/// d.finished(1, 2); // cycle 1 finished after tick 2: its deadline was tick 2 → missed
/// assert_eq!((d.cycles(), d.misses()), (2, 1));
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Deadlines {
    cycles: u32,
    misses: u32,
    worst_lateness: u32,
}

impl Deadlines {
    /// No cycle run yet.
    pub const fn new() -> Self {
        Deadlines {
            cycles: 0,
            misses: 0,
            worst_lateness: 0,
        }
    }

    /// Cycle `k` (released at period `k`) finished when `periods_elapsed` periods had passed.
    ///
    /// Its deadline is the end of period `k`: finishing once period `k + 1` has begun
    /// (`periods_elapsed > k`) is a miss.
    pub fn finished(&mut self, k: u32, periods_elapsed: u32) {
        self.cycles = self.cycles.saturating_add(1);
        if periods_elapsed > k {
            self.misses = self.misses.saturating_add(1);
            self.worst_lateness = self.worst_lateness.max(periods_elapsed - k);
        }
    }

    /// Cycles run.
    pub fn cycles(&self) -> u32 {
        self.cycles
    }

    /// Cycles that finished after their deadline.
    pub fn misses(&self) -> u32 {
        self.misses
    }

    /// The most periods any cycle finished past its deadline's period (0 if none missed).
    pub fn worst_lateness(&self) -> u32 {
        self.worst_lateness
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finishing_within_the_release_period_is_in_time() {
        let mut d = Deadlines::new();
        for k in 0..100 {
            d.finished(k, k);
        }
        assert_eq!((d.cycles(), d.misses(), d.worst_lateness()), (100, 0, 0));
    }

    #[test]
    fn an_overrun_counts_once_and_later_cycles_keep_their_absolute_deadlines() {
        let mut d = Deadlines::new();
        d.finished(0, 0);
        d.finished(1, 4); // ran 3 periods long
        d.finished(2, 4); // released at 2, done in period 4: late too
        d.finished(3, 4); // late
        d.finished(4, 4); // back in time: deadlines did not slide
        assert_eq!((d.cycles(), d.misses(), d.worst_lateness()), (5, 3, 3));
    }
}
