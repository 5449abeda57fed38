//! Synthetic PIL cases until the SIL records real ones: one straight crossing per case, a
//! simple brake actuator, V2X and onboard-sensor reports with the SPEC's delays.
//!
//! The world is deliberately small (axis-aligned rectangles, occlusion as a visibility
//! distance): its job is to drive the controller through every use case, system and threshold
//! with crashes and avoided ones, not to reproduce the paper.

use controller::geometry::Vec2;
use controller::io::{BrakeLevel, EgoState, Inputs, ObjectClass, SensorObject, V2xObject};
use controller::params::{Params, StageParams};
use controller::time::Instant;
use controller::Controller;
use pil_trace::{CaseHeader, Cycle};
use serde::Serialize;

const DT: f32 = 0.01;
const CYCLE_US: i64 = 10_000;
/// Unbraked contact this long after the start (s): an exact number of cycles.
const CONTACT_AT: f32 = 3.0;
/// The case ends at the latest this long after the unbraked contact time (s).
const TAIL: f32 = 2.0;
const EGO_HALF_LENGTH: f32 = 2.3;
const EGO_HALF_WIDTH: f32 = 0.9;
/// Report delays in cycles (SPEC §1: 0.3 s V2X, 0.2 s sensor).
const V2X_DELAY: usize = 30;
const SENSOR_DELAY: usize = 20;
const V2X_RANGE: f32 = 56.0;
const SENSOR_RANGE: f32 = 50.0;
/// Half the sensor's field of view (medium set, 120°), as the cosine bound of the bearing.
const SENSOR_HALF_FOV_COS: f32 = 0.5;
/// Brake dead time in cycles (0.12 s).
const BRAKE_DEAD_CYCLES: usize = 12;

/// Where the opponent comes from (SPEC §2 frame: the ego drives north along x = 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Side {
    /// SCP-LD: from the west, driving east.
    Left,
    /// SCP-RD: from the east, driving west.
    Right,
}

/// The opponent's kind.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Opponent {
    /// 4.6 m × 1.8 m car.
    Car,
    /// 1.8 m × 0.6 m bicycle.
    Bicycle,
}

/// How well the onboard sensors see the opponent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum View {
    /// No obstruction: seen whenever in range and field of view.
    Open,
    /// Behind a building: seen only once its front is within 6 m of the ego's path.
    Obstructed,
    /// Never seen onboard: V2X only.
    Blind,
}

/// The system under test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub enum System {
    /// Stage 2 alone (no V2X).
    Aeb,
    /// Both stages, stage 1 at this TTC threshold (s).
    TwoStage(f32),
}

/// One case of the set.
#[derive(Clone, Debug, Serialize)]
pub struct CaseSpec {
    /// Case number.
    pub id: u32,
    /// Use case.
    pub side: Side,
    /// Opponent.
    pub opponent: Opponent,
    /// Onboard visibility.
    pub view: View,
    /// System.
    pub system: System,
    /// Ego speed (km/h).
    pub ego_kmh: f32,
    /// Opponent speed (km/h).
    pub opponent_kmh: f32,
}

/// A recorded case: its spec, its cycles, and how it ended in the host world.
#[derive(Debug)]
pub struct Recorded {
    /// The case.
    pub spec: CaseSpec,
    /// What the target will replay.
    pub cycles: Vec<Cycle>,
    /// Contact happened (with the host controller braking).
    pub crash: bool,
}

/// The case set: both sides × both opponents × three views × four systems × two ego speeds.
pub fn case_set() -> Vec<CaseSpec> {
    let mut specs = Vec::new();
    let systems = [
        System::Aeb,
        System::TwoStage(2.0),
        System::TwoStage(1.5),
        System::TwoStage(1.25),
    ];
    for side in [Side::Right, Side::Left] {
        for opponent in [Opponent::Car, Opponent::Bicycle] {
            for view in [View::Open, View::Obstructed, View::Blind] {
                for system in systems {
                    for ego_kmh in [30.0, 50.0] {
                        let opponent_kmh = match opponent {
                            Opponent::Car => 30.0,
                            Opponent::Bicycle => 15.0,
                        };
                        specs.push(CaseSpec {
                            id: specs.len() as u32,
                            side,
                            opponent,
                            view,
                            system,
                            ego_kmh,
                            opponent_kmh,
                        });
                    }
                }
            }
        }
    }
    specs
}

/// The controller parameters of `system`.
pub fn params(system: System) -> Params {
    let mut p = Params::default();
    match system {
        System::Aeb => p.partial.enabled = false,
        System::TwoStage(t) => p.partial = StageParams::partial_brake(t),
    }
    p
}

/// The trace header of a recorded case.
pub fn header(r: &Recorded) -> CaseHeader {
    CaseHeader {
        id: r.spec.id,
        params: params(r.spec.system),
        cycles: r.cycles.len() as u32,
    }
}

/// The world state of one slot.
#[derive(Clone, Copy, Debug)]
struct Slot {
    now: Instant,
    ego_y: f32,
    ego_speed: f32,
    ego_accel: f32,
    opp_x: f32,
}

/// Runs `spec` closed-loop with the host controller and records each cycle's inputs.
pub fn record(spec: &CaseSpec) -> Recorded {
    let world = World::new(spec);
    let mut ctl = Controller::new(params(spec.system).validate().expect("case params valid"));
    let mut history: Vec<Slot> = Vec::new();
    let mut requests: Vec<(f32, f32)> = Vec::new();
    let mut cycles = Vec::new();
    let mut state = world.start();
    let last = ((CONTACT_AT + TAIL) / DT) as usize;
    let mut crash = false;
    for k in 0..=last {
        state.now = Instant::from_micros(k as i64 * CYCLE_US);
        history.push(state);
        if world.contact(&state) {
            crash = true;
            break;
        }
        if world.passed(&state) {
            break;
        }
        let inputs = world.inputs(spec, &history);
        let out = ctl.step(state.now, &inputs);
        cycles.push(Cycle {
            now: state.now,
            inputs,
        });
        let r = out.request;
        let decel = if r.level == BrakeLevel::None {
            0.0
        } else {
            r.target_decel
        };
        requests.push((decel, r.jerk));
        state = world.advance(state, &requests);
    }
    Recorded {
        spec: spec.clone(),
        cycles,
        crash,
    }
}

/// The geometry of one case.
struct World {
    side: f32,
    opp_speed: f32,
    opp_half_length: f32,
    opp_half_width: f32,
    ego_speed: f32,
    class: ObjectClass,
    view: View,
}

impl World {
    fn new(spec: &CaseSpec) -> Self {
        let (len, wid, class) = match spec.opponent {
            Opponent::Car => (4.6, 1.8, ObjectClass::Car),
            Opponent::Bicycle => (1.8, 0.6, ObjectClass::Bicycle),
        };
        World {
            side: match spec.side {
                Side::Right => 1.0,
                Side::Left => -1.0,
            },
            opp_speed: spec.opponent_kmh / 3.6,
            opp_half_length: len / 2.0,
            opp_half_width: wid / 2.0,
            ego_speed: spec.ego_kmh / 3.6,
            class,
            view: spec.view,
        }
    }

    /// Placed so that, unbraked, the ego's front centre meets the middle of the opponent's
    /// near side at [`CONTACT_AT`].
    fn start(&self) -> Slot {
        let front = -self.opp_half_width - self.ego_speed * CONTACT_AT;
        Slot {
            now: Instant::from_micros(0),
            ego_y: front - EGO_HALF_LENGTH,
            ego_speed: self.ego_speed,
            ego_accel: 0.0,
            opp_x: self.side * self.opp_speed * CONTACT_AT,
        }
    }

    fn opp_vx(&self) -> f32 {
        -self.side * self.opp_speed
    }

    fn contact(&self, s: &Slot) -> bool {
        let x_gap = s.opp_x.abs() - self.opp_half_length - EGO_HALF_WIDTH;
        let y_gap = (s.ego_y).abs() - EGO_HALF_LENGTH - self.opp_half_width;
        x_gap <= 0.0 && y_gap <= 0.0
    }

    /// The opponent's rear is past the ego's far side, or the ego's rear past its far side.
    fn passed(&self, s: &Slot) -> bool {
        let opp_rear_past = -self.side * s.opp_x - self.opp_half_length > EGO_HALF_WIDTH;
        let ego_rear_past = s.ego_y - EGO_HALF_LENGTH > self.opp_half_width;
        opp_rear_past || ego_rear_past
    }

    /// One slot on: the opponent keeps its speed, the ego follows the brake actuator.
    fn advance(&self, s: Slot, requests: &[(f32, f32)]) -> Slot {
        let (target, jerk) = requests
            .len()
            .checked_sub(BRAKE_DEAD_CYCLES + 1)
            .map_or((0.0, 45.0), |i| requests[i]);
        let decel = -s.ego_accel;
        let step = if jerk > 0.0 { jerk * DT } else { 45.0 * DT };
        let decel = if decel < target {
            (decel + step).min(target)
        } else {
            (decel - step).max(target)
        };
        let speed = (s.ego_speed - decel * DT).max(0.0);
        Slot {
            now: s.now,
            ego_y: s.ego_y + 0.5 * (s.ego_speed + speed) * DT,
            ego_speed: speed,
            ego_accel: if speed > 0.0 { -decel } else { 0.0 },
            opp_x: s.opp_x + self.opp_vx() * DT,
        }
    }

    /// What the controller receives in the newest slot of `history`.
    fn inputs(&self, spec: &CaseSpec, history: &[Slot]) -> Inputs {
        let now = history[history.len() - 1];
        let mut inputs = Inputs {
            ego: EgoState {
                position: Vec2::new(0.0, now.ego_y),
                heading: Vec2::new(0.0, 1.0),
                speed: now.ego_speed,
                accel: now.ego_accel,
                ..EgoState::default()
            },
            ..Inputs::default()
        };
        let seen = |delay: usize| history.len().checked_sub(delay + 1).map(|i| history[i]);
        if let (System::TwoStage(_), Some(s)) = (spec.system, seen(V2X_DELAY)) {
            if self.distance(&s) <= V2X_RANGE {
                let _ = inputs.v2x.push(self.v2x(&s));
            }
        }
        if let Some(s) = seen(SENSOR_DELAY) {
            if self.sensor_sees(&s) {
                let _ = inputs.sensor.push(self.sensor(&s));
            }
        }
        inputs
    }

    fn distance(&self, s: &Slot) -> f32 {
        (s.opp_x * s.opp_x + s.ego_y * s.ego_y).sqrt()
    }

    fn sensor_sees(&self, s: &Slot) -> bool {
        let front_from_path = self.side * s.opp_x - self.opp_half_length;
        let in_view = match self.view {
            View::Open => true,
            View::Obstructed => front_from_path <= 6.0,
            View::Blind => false,
        };
        let d = self.distance(s);
        let ahead = d > 0.0 && (-s.ego_y) / d >= SENSOR_HALF_FOV_COS;
        in_view && d <= SENSOR_RANGE && ahead
    }

    fn v2x(&self, s: &Slot) -> V2xObject {
        V2xObject {
            id: 1,
            timestamp: s.now,
            position: Vec2::new(s.opp_x, 0.0),
            velocity: Vec2::new(self.opp_vx(), 0.0),
            length: 2.0 * self.opp_half_length,
            width: 2.0 * self.opp_half_width,
            class: self.class,
        }
    }

    /// Ego frame: x forward (north), y left (west); velocity relative to the ego.
    fn sensor(&self, s: &Slot) -> SensorObject {
        SensorObject {
            id: 7,
            timestamp: s.now,
            position: Vec2::new(-s.ego_y, -s.opp_x),
            velocity: Vec2::new(-s.ego_speed, -self.opp_vx()),
            length: 2.0 * self.opp_half_length,
            width: 2.0 * self.opp_half_width,
            class: self.class,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_set_covers_every_use_case_system_and_threshold_with_96_cases() {
        let set = case_set();
        assert_eq!(set.len(), 96);
        for side in [Side::Left, Side::Right] {
            assert!(set.iter().any(|c| c.side == side));
        }
        for t in [2.0, 1.5, 1.25] {
            assert_eq!(
                set.iter()
                    .filter(|c| c.system == System::TwoStage(t))
                    .count(),
                24
            );
        }
        assert_eq!(set.iter().filter(|c| c.system == System::Aeb).count(), 24);
    }

    #[test]
    fn unbraked_the_ego_meets_the_opponent_at_the_contact_time() {
        let spec = &case_set()[0];
        let world = World::new(spec);
        let mut s = world.start();
        let none = vec![(0.0, 45.0); 400];
        let mut k = 0;
        while !world.contact(&s) {
            s = world.advance(s, &none[..k]);
            k += 1;
        }
        assert!(
            (k as f32 * DT - CONTACT_AT).abs() <= 0.02,
            "contact after {k} cycles"
        );
    }

    #[test]
    fn the_set_has_crashes_and_avoided_ones() {
        let recorded: Vec<Recorded> = case_set().iter().map(record).collect();
        let crashes = recorded.iter().filter(|r| r.crash).count();
        assert!(crashes > 0 && crashes < recorded.len(), "{crashes} crashes");
        // V2X-only cases: the AEB cannot act, two-stage brakes on V2X alone.
        for r in recorded.iter().filter(|r| r.spec.view == View::Blind) {
            let sensor_seen = r.cycles.iter().any(|c| !c.inputs.sensor.is_empty());
            assert!(!sensor_seen);
            if r.spec.system == System::Aeb {
                assert!(r.crash, "case {} is blind AEB", r.spec.id);
            }
        }
    }
}
