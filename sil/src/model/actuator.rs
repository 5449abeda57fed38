//! The brake actuator and the ego's longitudinal motion within a slot.
//!
//! Every request change takes effect after a dead time of whole slots; then the deceleration
//! moves towards the requested value at the requested jerk (a release ramps down at the
//! configured release jerk). Within a slot the deceleration is piecewise linear, so speed and
//! distance are integrated exactly; the vehicle stops at zero speed and never reverses.

use std::collections::VecDeque;

/// What the actuator is asked for: a deceleration (m/s², ≥ 0) built up at a jerk (m/s³).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Command {
    /// Target deceleration (0 = released).
    pub decel: f64,
    /// Rate of change towards it.
    pub jerk: f64,
}

/// A stretch of a slot over which the deceleration changes at a constant rate.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Piece {
    /// Deceleration at its start (m/s²).
    pub decel: f64,
    /// Its rate of change (m/s³, negative while releasing).
    pub rate: f64,
    /// Duration (s).
    pub duration: f64,
}

impl Piece {
    /// Distance and speed after `t` (≤ duration) from speed `v0`, stopping at zero speed.
    pub fn integrate(&self, v0: f64, t: f64) -> (f64, f64) {
        if self.decel == 0.0 && self.rate == 0.0 {
            // Coasting, the common case: no root to find.
            return (v0 * t, v0);
        }
        let t = t.min(self.stop_time(v0));
        let (d0, k) = (self.decel, self.rate);
        let v = (v0 - d0 * t - 0.5 * k * t * t).max(0.0);
        let s = v0 * t - 0.5 * d0 * t * t - k * t * t * t / 6.0;
        (s.max(0.0), v)
    }

    /// When the speed reaches zero (infinite if it does not decrease to zero).
    fn stop_time(&self, v0: f64) -> f64 {
        if v0 <= 0.0 {
            return 0.0;
        }
        let (d0, k) = (self.decel, self.rate);
        let disc = d0 * d0 + 2.0 * k * v0;
        let den = d0 + disc.max(0.0).sqrt();
        if disc < 0.0 || den <= 0.0 {
            f64::INFINITY
        } else {
            // Numerically stable smaller root of ½k t² + d0 t − v0 = 0.
            2.0 * v0 / den
        }
    }
}

/// The ego's longitudinal motion over one slot: at most two pieces.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SlotMotion {
    /// Speed at the slot's start (m/s).
    pub v0: f64,
    /// The pieces, in order; unused ones have zero duration.
    pub pieces: [Piece; 2],
}

impl SlotMotion {
    /// Distance travelled and speed `t` seconds into the slot.
    pub fn at(&self, t: f64) -> (f64, f64) {
        let mut s = 0.0;
        let mut v = self.v0;
        let mut left = t;
        for p in &self.pieces {
            let dt = left.min(p.duration);
            if dt <= 0.0 {
                break;
            }
            let (ds, v1) = p.integrate(v, dt);
            s += ds;
            v = v1;
            left -= dt;
        }
        (s, v)
    }

    /// Deceleration of the brake `t` seconds into the slot.
    pub fn decel_at(&self, t: f64) -> f64 {
        let mut left = t;
        let mut d = self.pieces[0].decel;
        for p in &self.pieces {
            let dt = left.min(p.duration);
            d = p.decel + p.rate * dt;
            left -= dt;
            if left <= 0.0 {
                break;
            }
        }
        d
    }
}

/// The brake: a dead-time queue of commands and the current deceleration.
#[derive(Clone, Debug)]
pub struct Actuator {
    queue: VecDeque<Command>,
    requested: Command,
    in_force: Command,
    decel: f64,
    release_jerk: f64,
}

impl Actuator {
    /// A released brake whose requests take effect `dead_slots` slots after they are given.
    pub fn new(dead_slots: usize, release_jerk: f64) -> Actuator {
        let released = Command {
            decel: 0.0,
            jerk: release_jerk,
        };
        Actuator {
            queue: std::iter::repeat_n(released, dead_slots).collect(),
            requested: released,
            in_force: released,
            decel: 0.0,
            release_jerk,
        }
    }

    /// The current deceleration (m/s²).
    pub fn decel(&self) -> f64 {
        self.decel
    }

    /// The command acting on the brake now.
    pub fn in_force(&self) -> Command {
        self.in_force
    }

    /// Hands over a request at the end of a slot (it stands until the next one); a zero
    /// target is a release.
    pub fn request(&mut self, decel: f64, jerk: f64) {
        self.requested = if decel <= 0.0 {
            Command {
                decel: 0.0,
                jerk: self.release_jerk,
            }
        } else {
            Command { decel, jerk }
        };
    }

    /// Advances one slot of length `h` from speed `v0`: the request standing a dead time ago
    /// comes into force at the slot's start.
    pub fn advance(&mut self, v0: f64, h: f64) -> SlotMotion {
        self.queue.push_back(self.requested);
        if let Some(cmd) = self.queue.pop_front() {
            self.in_force = cmd;
        }
        let target = self.in_force.decel;
        let gap = target - self.decel;
        let mut motion = SlotMotion {
            v0,
            pieces: [Piece::default(); 2],
        };
        if gap == 0.0 || self.in_force.jerk <= 0.0 {
            motion.pieces[0] = Piece {
                decel: self.decel,
                rate: 0.0,
                duration: h,
            };
            return motion;
        }
        let rate = self.in_force.jerk.copysign(gap);
        let ramp = (gap / rate).min(h);
        motion.pieces[0] = Piece {
            decel: self.decel,
            rate,
            duration: ramp,
        };
        if ramp < h {
            motion.pieces[1] = Piece {
                decel: target,
                rate: 0.0,
                duration: h - ramp,
            };
            self.decel = target;
        } else {
            self.decel += rate * h;
            if (self.decel - target) * rate > 0.0 {
                self.decel = target;
            }
        }
        motion
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const H: f64 = 0.01;

    fn run(act: &mut Actuator, v: &mut f64, s: &mut f64, slots: usize) {
        for _ in 0..slots {
            let m = act.advance(*v, H);
            let (ds, v1) = m.at(H);
            *s += ds;
            *v = v1;
        }
    }

    #[test]
    fn dead_time_then_jerk_ramp_then_plateau() {
        let mut act = Actuator::new(12, 45.0);
        act.request(9.0, 45.0);
        let (mut v, mut s) = (10.0, 0.0);
        run(&mut act, &mut v, &mut s, 12);
        assert_eq!(act.decel(), 0.0, "nothing during the dead time");
        assert!((s - 1.2).abs() < 1e-12);
        run(&mut act, &mut v, &mut s, 10);
        assert!((act.decel() - 4.5).abs() < 1e-12, "45 m/s³ for 0.1 s");
        run(&mut act, &mut v, &mut s, 10);
        assert_eq!(act.decel(), 9.0, "reached the target after 0.2 s");
        // Speed after the 0.2 s ramp: 10 − ½·45·0.2² = 9.1.
        assert!((v - 9.1).abs() < 1e-9, "{v}");
    }

    #[test]
    fn stopping_distance_matches_paper_eq_1() {
        // x_stop = a v/(2j) − a³/(24 j²) + v²/(2a) + v δ, with δ the dead time.
        let (a, j, v0): (f64, f64, f64) = (9.0, 45.0, 60.0 / 3.6);
        let mut act = Actuator::new(12, 45.0);
        act.request(a, j);
        let (mut v, mut s) = (v0, 0.0);
        run(&mut act, &mut v, &mut s, 400);
        let eq1 = a * v0 / (2.0 * j) - a.powi(3) / (24.0 * j * j) + v0 * v0 / (2.0 * a) + v0 * 0.12;
        assert_eq!(v, 0.0);
        assert!((s - eq1).abs() < 1e-9, "{s} vs {eq1}");
    }

    #[test]
    fn aeb_during_partial_rises_from_the_current_value() {
        let mut act = Actuator::new(12, 45.0);
        act.request(4.0, 45.0);
        let (mut v, mut s) = (15.0, 0.0);
        run(&mut act, &mut v, &mut s, 12 + 5);
        assert!((act.decel() - 2.25).abs() < 1e-12);
        act.request(9.0, 45.0);
        run(&mut act, &mut v, &mut s, 12);
        assert_eq!(
            act.decel(),
            4.0,
            "the partial plateau during the AEB's dead time"
        );
        run(&mut act, &mut v, &mut s, 5);
        assert!((act.decel() - 6.25).abs() < 1e-12);
    }

    #[test]
    fn release_ramps_down_after_the_dead_time_and_never_reverses() {
        let mut act = Actuator::new(12, 45.0);
        act.request(4.0, 45.0);
        let (mut v, mut s) = (0.5, 0.0);
        run(&mut act, &mut v, &mut s, 12 + 20);
        assert_eq!(v, 0.0);
        act.request(0.0, 0.0);
        run(&mut act, &mut v, &mut s, 12);
        assert_eq!(act.decel(), 4.0);
        run(&mut act, &mut v, &mut s, 4);
        assert!((act.decel() - 2.2).abs() < 1e-12);
        run(&mut act, &mut v, &mut s, 20);
        assert_eq!((act.decel(), v), (0.0, 0.0));
    }

    #[test]
    fn a_stop_inside_a_slot_is_exact() {
        let p = Piece {
            decel: 9.0,
            rate: 0.0,
            duration: H,
        };
        let (s, v) = p.integrate(0.045, H);
        assert_eq!(v, 0.0);
        assert!((s - 0.045 * 0.045 / 18.0).abs() < 1e-15);
    }
}
